"""``imm-ns check``, ``errata``, ``claims``, ``accuracy``: the golden check and the studies."""
from __future__ import annotations

from pathlib import Path

import click

from imm_ns.cli.common import CACHE_HELP, check_out, main
from imm_ns.errors import InputError


@main.command()
@click.option("--golden", "golden", default=None, help="Folder of golden CSVs [default: the ones shipped with imm-ns].")
@click.option("--regenerate", is_flag=True, help="Write freshly computed golden CSVs into --golden DIR (deliberate; "
              "the repository's are src/imm_ns/data/golden).")
@click.option("--rtol", default=None, type=float, help="Relative tolerance of the comparison.")
@click.option("--cache", "cache", default=None, help=CACHE_HELP)
def check(golden, regenerate, rtol, cache):
    """Regenerate every figure's CSV and compare it with the golden files; exit 1 on a mismatch."""
    from imm_ns.studies.golden import SHIPPED_GOLDEN, check_all, regenerate_all
    if regenerate and not golden:
        raise InputError("--regenerate: name the folder to write, --golden DIR (the repository's golden files "
                         "are src/imm_ns/data/golden)")
    folder = Path(golden) if golden else SHIPPED_GOLDEN
    if not folder.is_dir() and not regenerate:
        raise InputError(f"--golden: folder {folder} not found; allowed: an existing folder of golden CSVs")
    if rtol is not None and not rtol > 0:
        raise InputError(f"--rtol: expected a number > 0, got {rtol}")
    if regenerate:
        check_out(folder, "--golden")
        for path in regenerate_all(folder, cache):
            click.echo(f"wrote {path}")
        return 0
    report = check_all(folder, cache=cache, **({"rtol": rtol} if rtol is not None else {}))
    click.echo(report.text())
    return 0 if report.ok else 1


@main.command()
def errata():
    """List the errata (printed forms kept as variants) and how much each changes each figure."""
    from imm_ns.studies.impact import impact_markdown
    from imm_ns.models.variants import ERRATA
    for eid, (model, text) in ERRATA.items():
        click.echo(f"{eid} ({model.upper()}): {text}")
    click.echo("")
    click.echo(impact_markdown(), nl=False)


@main.command()
@click.option("--format", "fmt", default="text", show_default=True, help="text or markdown.")
def claims(fmt):
    """Check each qualitative statement of the paper under the implemented formulas."""
    from imm_ns.studies.claims import ledger, render
    if fmt not in ("text", "markdown"):
        raise InputError(f"--format: unknown format {fmt!r}; allowed: text, markdown")
    click.echo(render(ledger(), fmt), nl=False)


@main.command()
@click.option("--quick", is_flag=True, help="A smoke test in well under a minute (small N, one alpha).")
@click.option("--out", "out", default=None, help="Output folder [default: figures; with --quick: accuracy-quick, so "
              "that the smoke test never overwrites the committed study].")
@click.option("--replot", is_flag=True, help="Only redraw the PNGs from the CSVs already in --out (no measurement).")
def accuracy(quick, out, replot):
    """Measure error against cost for every numerical method: accuracy_*.png/.csv and a table."""
    from imm_ns.studies import accuracy as study
    out = out or ("accuracy-quick" if quick else "figures")
    if replot:
        try:
            click.echo(study.replot(out), nl=False)
        except (OSError, KeyError, ValueError) as exc:
            raise InputError(f"--replot: cannot read the study's CSVs in {out}: {exc}") from None
        return
    out = check_out(out)                          # before minutes of measuring
    click.echo(study.run_study(out, quick), nl=False)
    click.echo(f"wrote {', '.join(str(Path(out) / f) for f in study.OUTPUTS)}")




@main.command("docs")
@click.argument("name", required=False)
def docs(name):
    """The documentation shipped with imm-ns (derivations, validations, errata, domains): without NAME a list,
    with NAME (e.g. stability, dsmc_heatflux) the text."""
    folder = Path(__file__).resolve().parents[1] / "docs"
    names = sorted(p.stem for p in folder.glob("*.md"))
    if name is None:
        for n in names:
            first = next((ln.lstrip("# ").strip() for ln in (folder / f"{n}.md").read_text(encoding="utf-8").splitlines()
                          if ln.startswith("#")), "")
            click.echo(f"{n:24s} {first}")
        return
    stem = name[:-3] if name.endswith(".md") else name
    if stem not in names:
        raise InputError(f"docs: no document {name!r}; allowed: {', '.join(names)}")
    click.echo((folder / f"{stem}.md").read_text(encoding="utf-8"), nl=False)
