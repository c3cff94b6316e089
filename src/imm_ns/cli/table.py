"""``imm-ns table``: every coefficient on an alpha grid, or the unsteady normal solution (``--theta``)."""
from __future__ import annotations

import click

from imm_ns.cli.common import FORMATS, check_ihs_q, main
from imm_ns.errors import InputError


@main.command()
@click.option("--d", "d", default="2", show_default=True, help="Dimension (integer >= 2).")
@click.option("--alpha", "alpha", default="0:1:11", show_default=True, help="Comma list (0.3,0.5) or START:STOP:NUM.")
@click.option("--xi", "xi", default="1", show_default=True, help="Reduced noise strength xi*_s, or 'threshold'.")
@click.option("--beta", "beta", default="0.5", show_default=True, help="Thermostat parameter beta >= 0.")
@click.option("--q", "q", default="0.5", show_default=True, help="IMM collision-frequency exponent q >= 0.")
@click.option("--model", "model", default="both", show_default=True, help="imm, ihs or both.")
@click.option("--variant", "variant", default="derived", show_default=True, help="derived, printed, or errata ids (E1,E3).")
@click.option("--format", "fmt", default="text", show_default=True, help="text, csv or json.")
@click.option("--theta", "theta", default=None, help="Unsteady IMM at fixed theta (Eq. 4.12): one --alpha, --xi "
              "a list of xi* (may include xi_s) or START:STOP:NUM (imm-ns docs unsteady).")
@click.pass_context
def table(ctx, d, alpha, xi, beta, q, model, variant, fmt, theta):
    """Every coefficient of both models on an alpha grid (defaults: the parameters of Figs. 3-6)."""
    from imm_ns.models.state import check_params, parse_alpha_option
    from imm_ns.figures.table import render_table, table_rows
    from imm_ns.errors import NoSteadyStateError
    from imm_ns.models.variants import VARIANTS, parse_variant, variant_name
    if fmt not in FORMATS:
        raise InputError(f"--format: unknown format {fmt!r}; allowed: {', '.join(FORMATS)}")
    if theta is not None:
        return _table_theta(ctx, d, alpha, xi, q, model, variant, fmt, theta)
    if model not in ("imm", "ihs", "both"):
        raise InputError(f"--model: unknown model {model!r}; allowed: imm, ihs, both")
    check_ihs_q(model, q)
    ids = parse_variant(variant, "--variant")
    models = ("imm", "ihs") if model == "both" else (model,)
    foreign = sorted(e for e in ids if VARIANTS[e][0] not in models)
    if foreign and variant.strip() != "printed":     # the same rule as a config's series.variant
        raise InputError(f"--variant: variant {foreign[0]} concerns model {VARIANTS[foreign[0]][0]}, not "
                         f"{' or '.join(models)}; allowed: derived, printed, or "
                         f"{', '.join(e for e in VARIANTS if VARIANTS[e][0] in models)}")
    p = check_params(d, q, beta, xi, where="--")
    a = parse_alpha_option(alpha)
    try:
        rows = table_rows(models, a, p, variant_name(ids))
    except NoSteadyStateError as exc:
        raise InputError(f"--xi: {exc}") from None
    click.echo(render_table(rows, fmt, p, variant_name(ids)), nl=False)


def _table_theta(ctx, d, alpha, xi, q, model, variant, fmt, theta):
    """``table --theta``: the unsteady normal solution (:mod:`imm_ns.figures.unsteady_table`)."""
    from click.core import ParameterSource
    from imm_ns.models.state import as_number
    from imm_ns.figures.unsteady_table import render, table_rows
    given = lambda name: ctx.get_parameter_source(name) != ParameterSource.DEFAULT  # noqa: E731
    if given("model") and model != "imm":
        raise InputError(f"--model: --theta (unsteady states) is solved for IMM only, got {model!r}; allowed: imm")
    for name in ("beta", "variant"):
        if given(name):
            raise InputError(f"--{name}: not used with --theta (theta fixes the bath, Eq. 4.12; the derived "
                             f"equations are used); allowed: omit --{name}")
    if not given("alpha") or "," in alpha or ":" in alpha:
        raise InputError(f"--alpha: --theta needs one coefficient of restitution, got {alpha!r}; allowed: one number "
                         "in [0, 1]")
    rows = table_rows(xi, d, q, as_number(alpha, "--alpha"), as_number(theta, "--theta"))
    click.echo(render(rows, fmt), nl=False)


