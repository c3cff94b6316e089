"""The claims ledger runs, covers the paper's statements, and docs/claims.md is current."""
import re
from pathlib import Path

from click.testing import CliRunner

from imm_ns.studies.claims import ledger, render
from imm_ns.cli import main

import pytest


DOC = Path(__file__).parents[1] / "docs" / "claims.md"


def test_ledger_covers_the_statements():
    claims = ledger()
    assert [c.id for c in claims] == [f"C{k}" for k in range(1, 19)]
    for c in claims:
        assert c.sentence and c.check and c.evidence and isinstance(c.holds, bool)
    by_id = {c.id: c for c in claims}
    # limits that the independent tests establish must hold here too
    assert by_id["C10"].holds and by_id["C11"].holds and by_id["C5"].holds and by_id["C13"].holds
    # the IMM transport coefficients measured by DSMC (14 heat-flux validation points, Fig. 3's eta)
    assert by_id["C15"].holds and "worst z" in by_id["C15"].evidence and "values;" in by_id["C15"].evidence
    # IHS DSMC vs (b7) judged by the error bars: resolved above (b7) at strong dissipation (more than 3 sigma at
    # alpha <= 0.2 in every regeneration of Fig. 1 so far: +6.8 with the old seeds, +4.3 with independent streams)
    m = re.search(r"worst z = \+(\d+\.\d\d) at alpha = (0\.\d)", by_id["C14"].evidence)
    assert not by_id["C14"].holds and m and float(m.group(1)) > 3 and float(m.group(2)) <= 0.2, by_id["C14"].evidence
    # findings documented in docs/errata.md / docs/claims.md
    assert not by_id["C12"].holds          # printed (3.13) closed form (errata E1)
    assert not by_id["C6"].holds           # IHS kappa ratio is monotonic under Appendix B
    # fig9 (issue 19): the standard form's chi^2 is over ten times the modified one's; neither fits
    chi = [float(x) for x in re.findall(r"(?:modified|standard): chi\^2 = ([0-9.]+)", by_id["C17"].evidence)]
    assert by_id["C17"].holds and len(chi) == 2 and chi[1] > 10 * chi[0], by_id["C17"].evidence
    assert not by_id["C18"].holds


def test_docs_claims_is_generated_from_the_ledger():
    text = DOC.read_text()
    verdicts = dict(re.findall(r"^## (C\d+) — (holds|DOES NOT HOLD|NOT CHECKED)$", text, flags=re.M))
    assert verdicts == {c.id: c.verdict for c in ledger()}
    assert "imm-ns claims --format markdown" in text


def test_claims_command():
    r = CliRunner().invoke(main, ["claims"])
    assert r.exit_code == 0 and "claims hold" in r.output
    assert render(ledger(), "markdown").startswith("# Claims ledger")
    r = CliRunner().invoke(main, ["claims", "--format", "pdf"])
    assert r.exit_code == 2


def test_missing_evidence_is_not_a_failure(monkeypatch):
    """Without Fig. 1's DSMC results (neither shipped nor cached) C13/C14 say 'not checked' and are
    left out of the count instead of counting as claims that do not hold."""
    import imm_ns.dsmc.store as store
    monkeypatch.setattr(store, "SHIPPED", Path("/nonexistent-imm-ns"))
    claims = ledger()
    by_id = {c.id: c for c in claims}
    assert by_id["C13"].holds is None and by_id["C14"].holds is None
    assert by_id["C15"].holds is None and by_id["C16"].holds is None
    assert by_id["C17"].holds is None and by_id["C18"].holds is None and "imm-ns plot fig9" in by_id["C17"].evidence
    assert "not checked" in by_id["C13"].evidence and "not checked" in by_id["C15"].evidence
    text = render(claims)
    assert "C13 [NOT CHECKED]" in text
    n_hold = sum(c.holds is True for c in claims)
    assert text.rstrip().endswith(f"{n_hold} of 12 claims hold (6 could not be checked: their evidence is missing)")
