"""The two first Sonine approximations of driven IHS (issue 19): Appendix B is the *modified* one (trial
functions weighted by the homogeneous distribution, Garzó, Santos, Montanero 2007); the *standard* one
(Maxwellian-weighted) is the variant ``standard``. Both are checked against two independent derivations
(docs/sonine.md and docs/sonine_independent.md, each with its own reference module written without the
package's code), at the steady states of Figs. 3-6 and at the threshold, and in the freely cooling limit."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from imm_ns.models import ihs
from imm_ns.models.transport import coefficients

DATA = Path(__file__).parent / "data"


def _module(name):
    spec = importlib.util.spec_from_file_location(name, DATA / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


REFS = [_module("sonine_reference"), _module("sonine_reference_independent")]
FORMS = {"modified": "derived", "standard": "standard"}
ALPHAS = [0.05, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 0.95]


@pytest.mark.parametrize("xi", [1.0, 0.62, 3.0, "threshold"])
@pytest.mark.parametrize("d", [2, 3, 5])
@pytest.mark.parametrize("form", list(FORMS))
@pytest.mark.parametrize("ref", REFS, ids=["derivation", "independent"])
def test_both_forms_agree_with_both_derivations(ref, form, d, xi):
    beta = 0.0 if xi == "threshold" else 0.5
    c = coefficients("ihs", ALPHAS, d=d, beta=beta, xi=xi, variant=FORMS[form])
    for k, a in enumerate(ALPHAS):
        want = ref.transport(form, a, d, float(c["xi"][k] if np.ndim(c["xi"]) else c["xi"]), float(c["a2"][k]),
                             float(c["zeta"][k]), float(c["gamma"][k]), float(c["theta"][k]), float(c["Delta"][k]),
                             float(c["a2_theta"][k]))
        for q in ("eta", "kappa", "mu", "eD"):
            assert float(c[q][k]) == pytest.approx(want[q], rel=1e-12, abs=1e-15), (form, d, xi, a, q)


def test_the_forms_differ_only_in_the_a2_terms_of_nu_eta_and_nu_kappa():
    a = np.linspace(0, 1, 11)
    for d in (2, 3):
        a2 = ihs.kurtosis_steady(a, d, 1.0)
        base_e = (3 - 3 * a + 2 * d) / (2 * d * (d + 2)) * (1 + a)
        np.testing.assert_allclose(ihs.nu_eta(a, d, a2) - ihs.nu_eta_standard(a, d, a2), base_e * a2 * (7 / 16 + 1 / 32),
                                   rtol=1e-13, atol=1e-16)
        diff = 2 * (1 + a) / (d * (d + 2)) * a2 * ((296 + 217 * d - 3 * (160 + 11 * d) * a) / 256
                                                   - (4 + 5 * d - 3 * (4 - d) * a) / 512)
        np.testing.assert_allclose(ihs.nu_kappa(a, d, a2) - ihs.nu_kappa_standard(a, d, a2), diff, rtol=1e-12, atol=1e-16)
        # e_D* is the same in both forms (its numerator is already of order a2)
        np.testing.assert_array_equal(coefficients("ihs", a, d=d, xi=1.0)["eD"],
                                      coefficients("ihs", a, d=d, xi=1.0, variant="standard")["eD"])


def test_free_cooling_limit_of_both_references_agree():
    """Both derivations' freely cooling forms (no bath; Brey et al. 1998, Garzó-Dufty 1999 for the standard,
    Garzó-Santos-Montanero 2007 for the modified) agree with each other, form by form."""
    a_, b_ = REFS
    for form in FORMS:
        for d in (2, 3):
            for al in (0.2, 0.5, 0.8):
                x, y = a_.transport_hcs(form, al, d), b_.free_cooling(form, al, d)
                for q in ("eta", "kappa", "mu"):
                    assert x[q] == pytest.approx(y[q], rel=1e-10), (form, d, al, q, x, y)


def test_the_paper_uses_the_modified_form_and_the_difference_is_largest_at_the_threshold():
    """Appendix B (the default) equals the modified form; at the threshold the forms differ by up to 19 % in
    kappa* (d = 2, alpha = 0.2), at xi*_s = 1 by under 3 % (the a2 of the driven state is 3-4 times smaller)."""
    th = {v: coefficients("ihs", [0.2], d=2, beta=0.0, xi="threshold", variant=v) for v in ("derived", "standard")}
    one = {v: coefficients("ihs", [0.2], d=2, xi=1.0, variant=v) for v in ("derived", "standard")}
    rel_th = float(th["derived"]["kappa"][0] / th["standard"]["kappa"][0] - 1)
    rel_one = float(one["derived"]["kappa"][0] / one["standard"]["kappa"][0] - 1)
    assert -0.20 < rel_th < -0.18 and -0.03 < rel_one < -0.025, (rel_th, rel_one)


def test_standard_is_selectable_and_checked_like_the_errata():
    from click.testing import CliRunner

    from imm_ns.cli import main
    r = CliRunner().invoke(main, ["table", "--model", "ihs", "--d", "2", "--alpha", "0.2", "--variant", "standard",
                                  "--format", "csv"])
    assert r.exit_code == 0 and r.output.strip().splitlines()[-1].endswith(",standard"), r.output
    r = CliRunner().invoke(main, ["table", "--model", "imm", "--variant", "standard"])
    assert r.exit_code == 2 and "variant standard concerns model ihs" in r.stderr
    r = CliRunner().invoke(main, ["table", "--model", "ihs", "--variant", "standard,E3"])
    assert r.exit_code == 0, r.output
