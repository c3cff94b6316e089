"""The ``imm-ns`` command line: plot, table, check, list.

Heavy modules (matplotlib, yaml) are imported inside the command that needs
them, so ``imm-ns table`` starts without matplotlib. Bad input of any kind
ends with one line ``imm-ns: error: ...`` on stderr and exit status 2.
"""
from __future__ import annotations

import os
import sys
import tempfile
import warnings
from pathlib import Path

import click

from imm_ns import __version__
from imm_ns.errors import InputError, SweepInterrupted

FORMATS = ("text", "csv", "json")


def _fail(message):
    click.echo("imm-ns: error: " + " ".join(str(message).split()), err=True)     # always one line
    sys.exit(2)


def _show_warning(message, category, *args, **kwargs):
    click.echo(f"imm-ns: warning: {message}", err=True)


class _Group(click.Group):
    def main(self, *args, **kwargs):
        kwargs["standalone_mode"] = False
        warnings.showwarning = _show_warning
        try:
            rv = super().main(*args, **kwargs)
        except InputError as exc:
            _fail(str(exc))
        except SweepInterrupted as exc:
            click.echo(f"imm-ns: {exc}", err=True)
            sys.exit(130)
        except click.exceptions.NoArgsIsHelpError as exc:
            click.echo(exc.ctx.get_help())
            sys.exit(0)
        except click.UsageError as exc:
            msg = exc.format_message()
            if exc.ctx is not None and exc.ctx.parent is None and msg.startswith("No such command"):
                name, _, hint = msg.partition(". Did you mean ")
                _fail(f"{name.rstrip('.')}" + (f" (did you mean {hint.rstrip('?')}?)" if hint else "")
                      + f"; allowed commands: {', '.join(sorted(self.commands))} (see imm-ns --help)")
            cmd = f"imm-ns {exc.ctx.info_name} --help" if exc.ctx and exc.ctx.parent else "imm-ns --help"
            _fail(f"{msg} (see {cmd} for the allowed options)")
        except OSError as exc:        # outputs fail as OutputError (naming the file); this is anything else
            names = " -> ".join(str(f) for f in (exc.filename, exc.filename2) if f is not None)
            _fail(f"{names or 'imm-ns'}: {exc.strerror or exc}")
        except click.exceptions.Abort:
            _fail("aborted")
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=_Group, no_args_is_help=True)
@click.version_option(__version__, prog_name="imm-ns")
def main():
    """Navier-Stokes transport coefficients of driven inelastic Maxwell models and hard spheres."""


def _scenes(names, config):
    from imm_ns.figures.scene import builtin_names, load_builtin, load_scene
    scenes = [load_scene(Path(c)) for c in config]
    for name in names:
        scenes += [load_builtin(n) for n in (builtin_names() if name == "all" else [name])]
    if not scenes:
        raise InputError("plot: name a figure (e.g. fig3), 'all', or --config FILE")
    return scenes


def _check_out(out, where="--out"):
    """An output folder that exists or can be created, checked before any work is done."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{where}: {out} exists and is not a folder")
    probe = out.absolute()
    while not probe.exists():
        probe = probe.parent
    try:                                           # a real trial (permission bits do not stop root)
        if not probe.is_dir():
            raise NotADirectoryError(str(probe))
        os.rmdir(tempfile.mkdtemp(prefix=".imm-ns-probe.", dir=probe))
    except OSError:
        raise InputError(f"{where}: cannot write into {out} ({probe} is not a writable folder)") from None
    return out


def _stderr_line(text):
    click.echo(text, err=True)


CACHE_HELP = "Writable DSMC cache folder [default: $IMM_NS_CACHE, else the per-user cache folder]; the results " \
             "shipped with imm-ns are always found."


@main.command()
@click.argument("names", nargs=-1)
@click.option("--config", "config", multiple=True, type=str, help="A YAML figure config to run (repeatable).")
@click.option("--out", "out", default="figures", show_default=True, help="Output folder.")
@click.option("--no-png", is_flag=True, help="Write the CSV only.")
@click.option("--no-sim", is_flag=True, help="Theory only: skip the DSMC series.")
@click.option("--resim", is_flag=True, help="Rerun the DSMC series even if cached.")
@click.option("--cache", "cache", default=None, help=CACHE_HELP)
@click.option("--workers", default=None, help="Local processes for DSMC sweeps (integer >= 1) [default: all cores].")
@click.option("--scheduler", default=None, help="Dask scheduler ADDRESS for DSMC sweeps (pip install imm-ns[dask]).")
def plot(names, config, out, no_png, no_sim, resim, cache, workers, scheduler):
    """Compute figure NAMES (fig1 ... fig6, or all): write OUT/NAME.csv, then draw OUT/NAME.png from it."""
    from imm_ns.dsmc.sweep import check_workers
    from imm_ns.figures.evaluate import evaluate
    from imm_ns.figures.records import format_csv, parse_csv, write_all
    from imm_ns.models.state import as_number
    workers = None if workers is None else check_workers(as_number(workers, "--workers", integer=True,
                                                                   what="an integer >= 1"))
    scenes = _scenes(names, config)
    outputs = [s.output for s in scenes]
    dup = sorted({o for o in outputs if outputs.count(o) > 1})
    if dup:
        raise InputError(f"plot: two configs write the same output {dup[0]!r}; give one a distinct 'output'")
    out = _check_out(out)
    # everything is computed and drawn in memory first: any input error surfaces before a file is written
    products = []
    for scene in scenes:
        text = format_csv(*evaluate(scene, sim="off" if no_sim else "run", cache=cache, resim=resim,
                                   workers=workers, scheduler=scheduler, report=_stderr_line))
        png = None
        if not no_png:
            from imm_ns.figures.draw import png_bytes
            png = png_bytes(scene, parse_csv(text)[0])        # drawn from the CSV's own numbers
        products.append((scene, text, png))
    files = [(out / f"{scene.output}.{ext}", data) for scene, text, png in products
             for ext, data in (("csv", text), ("png", png)) if data is not None]
    write_all(files)              # all written, or (disk full, permissions) none
    for scene, text, png in products:
        msg = f"wrote {out / (scene.output + '.csv')}"
        if png is not None:
            msg += f", {out / (scene.output + '.png')}"
        if scene.simulated and no_sim:
            msg += " (DSMC series skipped: --no-sim)"
        click.echo(msg)


@main.command("list")
def list_figures():
    """List the figure configs shipped with imm-ns."""
    from imm_ns.figures.scene import builtin_names, load_builtin
    for name in builtin_names():
        click.echo(f"{name:8s} {load_builtin(name).description}")


def _given(name):
    """Whether the option ``name`` was set on the command line (not left at its default)."""
    src = click.get_current_context().get_parameter_source(name)
    return src not in (None, click.core.ParameterSource.DEFAULT)


def _check_ihs_q(model, q):
    """IHS has the hard-sphere exponent q = 1/2: another --q with --model ihs is an error."""
    from imm_ns.models.ihs import Q_HS
    from imm_ns.models.state import as_number
    if model == "ihs" and _given("q") and as_number(q, "--q") != Q_HS:
        raise InputError(f"--q: inelastic hard spheres have the exponent q = 1/2 fixed, got {q}; allowed: "
                         "omit --q (or 0.5) with --model ihs, or --model imm")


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
              "a list of xi* (may include xi_s) or START:STOP:NUM (docs/unsteady.md).")
@click.pass_context
def table(ctx, d, alpha, xi, beta, q, model, variant, fmt, theta):
    """Every coefficient of both models on an alpha grid (defaults: the parameters of Figs. 3-6)."""
    from imm_ns.models.state import check_params, parse_alpha_option
    from imm_ns.figures.table import render_table, table_rows
    from imm_ns.errors import NoSteadyStateError
    from imm_ns.models.variants import ERRATA, parse_variant, variant_name
    if fmt not in FORMATS:
        raise InputError(f"--format: unknown format {fmt!r}; allowed: {', '.join(FORMATS)}")
    if theta is not None:
        return _table_theta(ctx, d, alpha, xi, q, model, variant, fmt, theta)
    if model not in ("imm", "ihs", "both"):
        raise InputError(f"--model: unknown model {model!r}; allowed: imm, ihs, both")
    _check_ihs_q(model, q)
    ids = parse_variant(variant, "--variant")
    models = ("imm", "ihs") if model == "both" else (model,)
    foreign = sorted(e for e in ids if ERRATA[e][0] not in models)
    if foreign and variant.strip() != "printed":     # the same rule as a config's series.variant
        raise InputError(f"--variant: erratum {foreign[0]} concerns model {ERRATA[foreign[0]][0]}, not "
                         f"{' or '.join(models)}; allowed: derived, printed, or "
                         f"{', '.join(e for e in ERRATA if ERRATA[e][0] in models)}")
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
        _check_out(folder, "--golden")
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


MIN_SAMPLES = 1100                 # 1000 after the relaxation for an error bar (see docs/dsmc.md)
MAX_FORECAST_S = 86_400.0          # --accuracy targets forecast to take longer than a day are refused


@main.command()
@click.option("--model", default="imm", show_default=True, help="imm or ihs.")
@click.option("--d", "d", default="3", show_default=True, help="Dimension.")
@click.option("--alpha", default="0.5", show_default=True, help="Coefficient of restitution.")
@click.option("--xi", default="0.62", show_default=True, help="xi*_s, or 'threshold'.")
@click.option("--beta", default="0.5", show_default=True, help="Thermostat parameter (0: stochastic thermostat).")
@click.option("--q", default="0.5", show_default=True, help="IMM collision-frequency exponent, 0 to 4 (IHS: 1/2).")
@click.option("--accuracy", default=None, help="Target standard error of a2: stop when reached (not with --samples).")
@click.option("--samples", default=None, help=f"Stop after this many samples, relaxation included (one per about "
              f"two collisions per particle; at least {MIN_SAMPLES}: an error bar needs 1000 after the relaxation) "
              f"[default without --accuracy: 2000].")
@click.option("--particles", default=None, help="Number of particles N (1000 to 2e7) [default: 20000; kappa, mu: "
              "100000, where their error bars are calibrated].")
@click.option("--seed", default="0", show_default=True, help="Random seed >= 0 (same seed, same numbers).")
@click.option("--scheme", default="exact", show_default=True, help="exact, or split (naive baseline, needs --dt).")
@click.option("--dt", default=None, help="Time step of the split scheme only, units of 1/nu_s (1e-4 to 1).")
@click.option("--cache", "cache", default=None, help=CACHE_HELP)
@click.option("--resim", is_flag=True, help="Ignore a cached result (and any checkpoint).")
@click.option("--format", "fmt", default="text", show_default=True, help="text or json.")
@click.option("--quantity", default="a2", show_default=True, help="a2; eta (shear viscosity by uniform shear flow "
              "at a* = 0.1, 0.15, 0.2 extrapolated to 0; docs/dsmc_transport.md); kappa or mu (heat-flux coefficients "
              "by relaxation of a prepared Chapman-Enskog state, docs/dsmc_heatflux.md); eD (the same runs, the <v^4> "
              "relaxation of the divergence source D); one run gives kappa, mu and eD. Cached.")
@click.option("--replicas", default=None, help="kappa, mu: number of replicas (16 to 4096) [default: 32; with "
              "--accuracy: as many as the target needs].")
def simulate(model, d, alpha, xi, beta, q, accuracy, samples, particles, seed, scheme, dt, cache, resim, fmt,
             quantity, replicas):
    """DSMC of the homogeneous driven Boltzmann equation at one point; prints a2 +- error and the theory."""
    import json as _json

    import math

    from imm_ns.dsmc.simulate import MIN_TAIL, SimParams, check_sim_params
    from imm_ns.dsmc.sweep import graceful_interrupt, run_point, stopping_rule
    from imm_ns.models.state import as_number, check_model, check_params
    if fmt not in ("text", "json"):
        raise InputError(f"--format: unknown format {fmt!r}; allowed: text, json")
    check_model(model, "--model")
    _check_ihs_q(model, q)
    p = check_params(d, q, beta, xi, where="--")
    if accuracy is not None and samples is not None:
        raise InputError("--samples: cannot be combined with --accuracy (the run stops when the accuracy is reached); "
                         "allowed: one of them")
    acc = None if accuracy is None else as_number(accuracy, "--accuracy")
    if acc is not None and not 1e-7 <= acc <= 1:
        raise InputError(f"--accuracy: expected a standard error in [1e-07, 1], got {acc:g}")
    ns = None if samples is None else as_number(samples, "--samples", integer=True)
    if ns is not None and not MIN_SAMPLES <= ns <= 10**8:
        raise InputError(f"--samples: expected an integer in [{MIN_SAMPLES}, 1e8] ({MIN_TAIL} after the relaxation "
                         f"give an error bar), got {ns}")
    params = check_sim_params(SimParams(
        model=model, d=p.d, alpha=as_number(alpha, "--alpha"), xi=p.xi, beta=p.beta, q=0.5 if model == "ihs" else p.q,
        particles=as_number(particles or ("100000" if quantity in ("kappa", "mu", "eD") else "20000"), "--particles",
                            integer=True), seed=as_number(seed, "--seed", integer=True),
        scheme=scheme, dt=None if dt is None else as_number(dt, "--dt")))
    if quantity not in ("a2", "eta", "kappa", "mu", "eD"):
        raise InputError(f"--quantity: unknown quantity {quantity!r}; allowed: a2, eta, kappa, mu, eD")
    if replicas is not None and quantity not in ("kappa", "mu", "eD"):
        raise InputError("--replicas: used with --quantity kappa, mu or eD only")
    if quantity == "eta":
        return _simulate_eta(params, acc, ns, fmt, cache, resim)
    if quantity in ("kappa", "mu", "eD"):
        if ns is not None:
            raise InputError(f"--samples: not used with --quantity {quantity} (see --replicas)")
        nr = None if replicas is None else as_number(replicas, "--replicas", integer=True)
        if nr is not None and not 16 <= nr <= 4096:
            raise InputError(f"--replicas: expected an integer in [16, 4096], got {nr}")
        return _simulate_heat(params, quantity, acc, nr, fmt, cache, resim)
    from imm_ns.dsmc import cache as _cache
    if acc is None and quantity == "a2":       # a sample-count run: refuse what cannot finish in a day
        from imm_ns.studies.accuracy import seconds_per_collision
        spc = seconds_per_collision(model, params.particles)
        if spc and scheme == "split":      # every step moves all N particles: about 1/dt steps per sample
            spc *= 1 + 1 / params.dt
        n_samples = ns or 2000
        if spc and n_samples * params.particles * spc > MAX_FORECAST_S:
            raise InputError(f"--samples: {n_samples} samples of N = {params.particles} are about "
                             f"{n_samples * params.particles:.2g} collisions, ~{n_samples * params.particles * spc:.2g} s "
                             f"on this machine's measured speed; allowed: runs forecast to finish within "
                             f"{MAX_FORECAST_S:.0f} s (fewer samples or particles)")
    rule = stopping_rule(acc, ns)
    hit = None if resim else _cache.load(params, rule, cache)
    cached = hit is not None
    predicted = None
    if acc is not None and not cached:
        from imm_ns.studies.accuracy import predict
        predicted = predict(model, params.particles, acc) if scheme == "exact" else None
        if predicted is None:
            click.echo(f"(no time forecast: the accuracy study has no fit for {model.upper()} with the {scheme} "
                       f"scheme)", err=True)
        elif predicted[1] > MAX_FORECAST_S:
            raise InputError(f"--accuracy: a standard error of {acc:g} would take about {predicted[1]:.2g} s "
                             f"({predicted[0]:.2g} collisions, from SE = c/sqrt(collisions)); allowed: a target "
                             f"reachable within {MAX_FORECAST_S:.0f} s")
        else:
            click.echo(f"expected: ~{predicted[1]:.3g} s ({predicted[0]:.2e} collisions) for a standard error of "
                       f"{acc:g}, from the accuracy study's fit SE = c/sqrt(collisions) ({predicted[2]})", err=True)
    if cached:
        r = hit
        click.echo(f"(cached result, {_cache.where(params, rule, cache)}: the wall time shown is the original "
                   f"run's; --resim reruns)", err=True)
    else:
        with graceful_interrupt():
            try:
                r = run_point(params, rule, cache, resim, progress=sys.stderr.isatty())
            except KeyboardInterrupt:
                raise SweepInterrupted(f"interrupted: checkpoint kept in {_cache.cache_dir(cache)}; run the same "
                                       "command again" + (" without --resim" if resim else "") + " to resume") from None
        if sys.stderr.isatty():
            click.echo("", err=True)
        if "wall_run_s" not in r:          # a concurrent identical run finished it while this one waited
            cached = True
            click.echo("(result of a concurrent identical run, reused: the wall time shown is that run's)", err=True)
        again = r.get("resumed_from")
        took = "" if cached else (f"this run: {r['wall_run_s']:.3g} s of simulation" + (
            f" (+ {r['compile_s']:.2g} s loading or compiling the kernels)" if r["compile_s"] >= 0.05 else ""))
        if cached:
            pass
        elif again:
            click.echo(f"resumed from a checkpoint at sample {again['samples']} ({again['collisions']:.3e} "
                       f"collisions, {again['wall_s']:.3g} s in earlier runs); {took}; total {r['wall_s']:.3g} s",
                       err=True)
        else:
            click.echo(took + (f"; predicted/actual time {predicted[1] / r['wall_s']:.2f}"
                               if predicted and r["wall_s"] > 0 else ""), err=True)
    r = {**r, "cached": cached}
    if fmt == "json":               # strict JSON: a missing error (too few samples) or tau_int is null
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
        click.echo(_json.dumps(clean, indent=1, sort_keys=True, default=str, allow_nan=False))
        return 0
    theory = f"theory ({'3.13' if model == 'imm' else 'b7'}) {r['a2_theory']:.6f}"
    if math.isfinite(r["a2_err"]):
        a2_line = (f"a2 = {r['a2']:.6f} +- {r['a2_err']:.2e}   {theory}   difference "
                   f"{(r['a2'] - r['a2_theory']) / r['a2_err']:+.2f} sigma")
        t_line = f"T_s = {r['T']:.6f} +- {r['T_err']:.1e}"
    else:
        a2_line = (f"a2 = {r['a2']:.6f} (no error bar: {r['samples']} samples after relaxation, {MIN_TAIL} needed)"
                   f"   {theory}")
        t_line = f"T_s = {r['T']:.6f}"
    click.echo(f"{model.upper()} d={p.d} alpha={params.alpha:g} xi*_s target {r['xi_target']:.6g}, reached "
               f"{r['xi_reached']:.6g}; N = {params.particles}, seed {params.seed}, scheme {scheme}\n"
               f"{a2_line}\n"
               f"{t_line}; {r['samples']} samples after a relaxation of "
               f"{r['relaxation_samples']}; tau_int {r['tau_int']:.2f} samples; {r['collisions']:.3e} collisions; "
               f"{r['wall_s']:.1f} s")


def _simulate_eta(params, acc, ns, fmt, cache=None, resim=False):
    """``simulate --quantity eta``: eta*_s +- 1 sigma from the uniform-shear-flow DSMC (dsmc/shear.py)."""
    import json as _json

    from imm_ns.dsmc import shear
    if params.scheme != "exact" or params.xi == "threshold" or params.beta == 0:
        raise InputError("--quantity eta: needs the exact scheme and a drag (beta > 0, a number for --xi); "
                         "allowed: --scheme exact with beta > 0")
    if acc is not None:
        r = shear.eta_to_accuracy(params, rel=acc / shear.eta_theory(params))
        value, err, th, coll, wall, extra = r["eta"], r["eta_err"], r["theory"], r["collisions"], r["wall_s"], {}
        xi_reached = None
        if err > acc:
            click.echo(f"imm-ns: warning: stopped at the time limit with error {err:.2g}, above the target {acc:g}",
                       err=True)
        cached = False
    else:                              # a sample count: cached like a2 (--cache, --resim; shipped results too)
        r = shear.cached_eta(params, samples=ns or 3000, folder=cache, resim=resim)
        cached = r["cached"]
        if cached:
            click.echo("(cached result: the wall time shown is the original run's; --resim reruns)", err=True)
        value, err, th, coll, wall = r["eta"], r["eta_err"], r["theory"], r["collisions"], r["wall_s"]
        xi_reached = r["xi_reached"]
        extra = {"a_stars": r["a_stars"], "bias": r["bias"], "T0": r["T0"]}
    out = {"quantity": "eta", "model": params.model, "d": params.d, "alpha": params.alpha, "value": value,
           "error": err, "theory": th, "z": (value - th) / err, "xi_reached": xi_reached, "collisions": coll,
           "wall_s": wall, "cached": cached, **extra}
    if fmt == "json":
        click.echo(_json.dumps(out, indent=1, sort_keys=True, allow_nan=False))
        return 0
    click.echo(f"{params.model.upper()} d={params.d} alpha={params.alpha:g} xi*_s={params.xi}: eta*_s = {value:.5f} "
               f"+- {err:.1e}   theory ({'5.14' if params.model == 'imm' else 'b1'}) {th:.5f}   difference "
               f"{(value - th) / err:+.2f} sigma; {coll:.3e} collisions; {wall:.1f} s")
    return 0


def _simulate_heat(params, quantity, acc, replicas, fmt, cache=None, resim=False):
    """``simulate --quantity kappa|mu|eD``: kappa*_s, mu*_s or e_D* +- 1 sigma (dsmc/heatflux.py), cached per point
    and replica count. ``acc`` (absolute 1-sigma target): a 16-replica run first, then the replica count
    its error says the target needs (at most 4096), run and cached in turn."""
    import json as _json
    import math

    from imm_ns.dsmc import heatflux
    if params.scheme != "exact" or params.xi == "threshold" or params.beta == 0:
        raise InputError(f"--quantity {quantity}: needs the exact scheme and a drag (beta > 0, a number for --xi); "
                         "allowed: --scheme exact with beta > 0")
    if params.particles < 100_000:
        click.echo(f"imm-ns: warning: N = {params.particles} < 100000: the kappa, mu error bars are calibrated at "
                   "N = 1e5 (at N = 2e4 the spread of independent runs was 1.9 error bars; docs/dsmc_heatflux.md)",
                   err=True)
    R = replicas or heatflux.DEFAULT_REPLICAS

    def report(msg):
        click.echo(msg, err=True)
    try:
        if acc is not None:
            R = replicas or 16
            r = heatflux.cached_heat(params, R, folder=cache, resim=resim, report=report)
            need = math.ceil(R * (r[quantity + "_err"] / acc) ** 2 * 1.1)
            if need > R:
                R = min(4096, max(need, 16))
                r = heatflux.cached_heat(params, R, folder=cache, resim=resim, report=report)
        else:
            r = heatflux.cached_heat(params, R, folder=cache, resim=resim, report=report)
    except KeyboardInterrupt:
        click.echo("imm-ns: interrupted; the finished replicas are saved in the cache: the same command resumes",
                   err=True)
        raise SystemExit(130)
    if r["cached"]:
        click.echo("(cached result: the wall time shown is the original run's; --resim reruns)", err=True)
    value, err, th = r[quantity], r[quantity + "_err"], r[quantity + "_theory"]
    if acc is not None and err > acc:
        click.echo(f"imm-ns: warning: error {err:.2g} above the target {acc:g} at {R} replicas", err=True)
    out = {"quantity": quantity, "model": params.model, "d": params.d, "alpha": params.alpha, "value": value,
           "error": err, "theory": th, "z": (value - th) / err, "xi_reached": r["xi_reached"],
           "collisions": r["collisions"], "wall_s": r["wall_s"], "cached": r["cached"], "replicas": R,
           "particles": params.particles}
    if fmt == "json":
        click.echo(_json.dumps(out, indent=1, sort_keys=True, allow_nan=False))
        return 0
    eq = {"kappa": ("5.15", "b2"), "mu": ("5.16", "b3"), "eD": ("5.17", "b11")}[quantity][params.model == "ihs"]
    name = {"kappa": "kappa*_s", "mu": "mu*_s", "eD": "e_D*"}[quantity]
    click.echo(f"{params.model.upper()} d={params.d} alpha={params.alpha:g} xi*_s={params.xi}: {name} = {value:.5f} "
               f"+- {err:.1e}   theory ({eq}) {th:.5f}   difference {(value - th) / err:+.2f} sigma; "
               f"{R} replicas of N = {params.particles}; {r['collisions']:.3e} collisions; {r['wall_s']:.1f} s")
    return 0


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
    out = _check_out(out)                          # before minutes of measuring
    click.echo(study.run_study(out, quick), nl=False)
    click.echo(f"wrote {', '.join(str(Path(out) / f) for f in study.OUTPUTS)}")


if __name__ == "__main__":
    main()
