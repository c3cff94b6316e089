"""``imm-ns simulate``: one DSMC point of any measured quantity, run by the one driver (resumable, cached,
forecast, Ctrl-C safe), printed as a line or as a JSON block of the same fields for every quantity."""
from __future__ import annotations

import json
import math
import sys

import click

from imm_ns.cli.common import CACHE_HELP, main
from imm_ns.errors import InputError, SweepInterrupted

MIN_SAMPLES = 1100                 # 1000 after the relaxation for an error bar (see docs/dsmc.md)
QUANTITIES = ("a2", "eta", "kappa", "mu", "eD")
EQUATIONS = {"a2": ("3.13", "b7"), "eta": ("5.14", "b1"), "kappa": ("5.15", "b2"), "mu": ("5.16", "b3"),
             "eD": ("5.17", "b11")}
NAMES = {"a2": "a2", "eta": "eta*_s", "kappa": "kappa*_s", "mu": "mu*_s", "eD": "e_D*"}
DEFAULT_N = {"a2": 20_000, "eta": 10_000, "kappa": 100_000, "mu": 100_000, "eD": 100_000}


@main.command()
@click.option("--model", default="imm", show_default=True, help="imm or ihs.")
@click.option("--d", "d", default="3", show_default=True, help="Dimension (2 to 64 for the DSMC).")
@click.option("--alpha", default="0.5", show_default=True, help="Coefficient of restitution.")
@click.option("--xi", default="0.62", show_default=True, help="xi*_s, or 'threshold' (with --beta 0: the stochastic "
              "thermostat).")
@click.option("--beta", default="0.5", show_default=True, help="Thermostat parameter (0: stochastic thermostat, "
              "needs --xi threshold).")
@click.option("--q", default="0.5", show_default=True, help="IMM collision-frequency exponent, 0 to 4 (IHS: 1/2).")
@click.option("--quantity", default="a2", show_default=True, help="a2 (steady state); eta (shear viscosity by "
              "uniform shear flow at a* = 0.1, 0.15, 0.2 extrapolated to 0; imm-ns docs dsmc_transport); kappa, mu or "
              "eD (one heat-flux run gives all three: relaxation of prepared Chapman-Enskog states, "
              "imm-ns docs dsmc_heatflux).")
@click.option("--accuracy", default=None, help="Target absolute standard error (1 sigma) of the --quantity: run "
              "until it is reached (not with --samples or --replicas).")
@click.option("--samples", default=None, help=f"a2, eta: samples per run, relaxation included (one per about two "
              f"collisions per particle; at least {MIN_SAMPLES}) [default: a2 2000, eta 3000].")
@click.option("--replicas", default=None, help="kappa, mu, eD: number of replicas (16 to 4096) [default: 32].")
@click.option("--particles", default=None, help="Number of particles N (1000 to 2e7) [default: a2 20000, eta 10000; "
              "kappa, mu, eD 100000, where their error bars are calibrated].")
@click.option("--seed", default="0", show_default=True, help="Random seed, an integer in [0, 2**63 - 1] (same seed, "
              "same numbers; a figure's CSV metadata lists the seed of each of its points).")
@click.option("--scheme", default="exact", show_default=True, help="a2 only: exact, or split (naive baseline, needs "
              "--dt).")
@click.option("--dt", default=None, help="Time step of the split scheme only, units of 1/nu_s (1e-4 to 1).")
@click.option("--cache", "cache", default=None, help=CACHE_HELP)
@click.option("--resim", is_flag=True, help="Ignore a stored result and any checkpoint; run afresh.")
@click.option("--format", "fmt", default="text", show_default=True, help="text or json.")
def simulate(model, d, alpha, xi, beta, q, quantity, accuracy, samples, replicas, particles, seed, scheme, dt, cache,
             resim, fmt):
    """DSMC of the homogeneous driven Boltzmann equation at one point: QUANTITY +- 1 sigma and the theory."""
    from imm_ns.cli.common import check_ihs_q
    from imm_ns.dsmc.params import SimParams, check_sim_params
    from imm_ns.dsmc.store import Store
    from imm_ns.models.state import as_number, check_model, check_params
    if fmt not in ("text", "json"):
        raise InputError(f"--format: unknown format {fmt!r}; allowed: text, json")
    if quantity not in QUANTITIES:
        raise InputError(f"--quantity: unknown quantity {quantity!r}; allowed: {', '.join(QUANTITIES)}")
    kind = {"a2": "a2", "eta": "eta"}.get(quantity, "heat")
    check_model(model, "--model")
    check_ihs_q(model, q)
    p = check_params(d, q, beta, xi, where="--")
    store = Store(cache)                                    # checks --cache before anything runs
    given = [o for o, v in (("--accuracy", accuracy), ("--samples", samples), ("--replicas", replicas)) if v is not None]
    if len(given) > 1:
        raise InputError(f"{given[1]}: cannot be combined with {given[0]} (one stopping rule); allowed: one of "
                         "--accuracy, --samples (a2, eta), --replicas (kappa, mu, eD)")
    if samples is not None and kind == "heat":
        raise InputError(f"--samples: not used with --quantity {quantity}; allowed: --replicas (16 to 4096) or --accuracy")
    if replicas is not None and kind != "heat":
        raise InputError(f"--replicas: used with --quantity kappa, mu or eD only; allowed for {quantity}: --samples "
                         "or --accuracy")
    if kind != "a2" and (scheme != "exact" or dt is not None):
        raise InputError(f"--scheme: the split scheme is a baseline of the a2 runs only; allowed with --quantity "
                         f"{quantity}: --scheme exact, no --dt")
    acc = None if accuracy is None else as_number(accuracy, "--accuracy")
    if acc is not None and not 1e-7 <= acc <= 1:
        raise InputError(f"--accuracy: expected a standard error in [1e-07, 1], got {acc:g}; allowed: 1e-7 to 1")
    rule = {"accuracy": acc} if acc is not None else None
    if samples is not None:
        ns = as_number(samples, "--samples", integer=True)
        if not MIN_SAMPLES <= ns <= 10**8:
            raise InputError(f"--samples: expected an integer in [{MIN_SAMPLES}, 1e8] (1000 after the relaxation "
                             f"give an error bar); allowed: {MIN_SAMPLES} to 1e8")
        rule = {"samples": ns}
    if replicas is not None:
        nr = as_number(replicas, "--replicas", integer=True)
        if not 16 <= nr <= 4096:
            raise InputError("--replicas: expected an integer in [16, 4096] (below 16 the jackknife error is "
                             "unreliable); allowed: 16 to 4096")
        rule = {"replicas": nr}
    if kind == "heat" and acc is not None:
        rule = {"accuracy": acc, "quantity": quantity}
    params = check_sim_params(SimParams(
        model=model, d=p.d, alpha=as_number(alpha, "--alpha"), xi=p.xi, beta=p.beta, q=0.5 if model == "ihs" else p.q,
        particles=as_number(particles if particles is not None else DEFAULT_N[quantity], "--particles", integer=True),
        seed=as_number(seed, "--seed", integer=True), scheme=scheme, dt=None if dt is None else as_number(dt, "--dt")))
    m = _measurement(kind, params, rule)
    say = (lambda line: click.echo(line, err=True))
    hit = None if resim else store.load(m)
    if hit is None:
        expected = _forecast(m, say)
        if kind == "heat" and params.particles < 100_000:
            say(f"imm-ns: warning: N = {params.particles} < 100000: the kappa, mu, eD error bars are calibrated at "
                "N = 1e5 (at N = 2e4 the spread of independent runs was 1.9 error bars; imm-ns docs dsmc_heatflux)")
        from imm_ns.dsmc import driver
        from imm_ns.dsmc.sweep import graceful_interrupt
        with graceful_interrupt():
            try:
                o = driver.run(m, cache, resim, progress=True,
                               on_wait=lambda: say(f"{m.label()}: another run of the same point holds its lock; "
                                                   "waiting for it"))
            except KeyboardInterrupt:
                raise SweepInterrupted(f"interrupted: checkpoint kept in {store.folder}; run the same command again"
                                       + (" without --resim" if resim else "") + " to resume") from None
        if o.cached:
            say(f"(the result of a concurrent identical run, read from {store.where(o.source)}: its wall time is shown)")
        else:
            took = f"this run: {o.wall_run_s:.3g} s" + (f" (+ {o.compile_s:.2g} s loading or compiling the kernels)"
                                                         if o.compile_s >= 0.05 else "")
            ratio = (f"; forecast/actual {expected / o.entry['wall_s']:.2f}"
                     if expected and not o.resumed_from and o.entry["wall_s"] > 0 else "")
            say((f"resumed from {o.resumed_from}; " if o.resumed_from else "") + took
                + f"; total {o.entry['wall_s']:.3g} s" + ratio)
    else:
        o = hit
        say(f"(read from {store.where(o.source)}: the wall time shown is the original run's; --resim reruns)")
    block = result_block(quantity, m, o)
    if fmt == "json":               # strict JSON: a missing number is null
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in block.items()}
        click.echo(json.dumps(clean, indent=1, sort_keys=True, allow_nan=False))
        return 0
    click.echo(text_line(quantity, block))
    return 0


def _measurement(kind, params, rule):
    from imm_ns.dsmc.measurements import KINDS
    from imm_ns.errors import NoSteadyStateError
    try:
        return KINDS[kind](params, rule)
    except NoSteadyStateError as exc:
        raise InputError(f"--xi: {exc}") from None
    except InputError:
        raise
    except ValueError as exc:              # an inconsistent rule that the option checks above missed
        raise InputError(f"--quantity {kind}: {exc}") from None


def _forecast(m, say):
    from imm_ns.dsmc.forecast import MAX_SECONDS, duration
    f = m.forecast()
    if not math.isfinite(f["seconds"]):
        say(f"(no time forecast: {f['basis']})")
        return None
    if f["seconds"] > MAX_SECONDS:
        raise InputError(f"--accuracy/--samples/--replicas/--particles: this run is forecast to take about "
                         f"{duration(f['seconds'])} ({f['collisions']:.2g} collisions; {f['basis']}); allowed: runs "
                         f"forecast to finish within a day")
    say(f"expected: ~{duration(f['seconds'])} ({f['collisions']:.2e} collisions; {f['basis']})")
    return f["seconds"]


def result_block(quantity, m, o):
    """The fields ``simulate --format json`` prints, the same for every quantity."""
    e, p = o.entry, m.params
    v = e["values"]["a2" if quantity == "a2" else quantity]
    z = (v["value"] - v["theory"]) / v["error"] if v.get("theory") is not None else float("nan")
    block = {"quantity": quantity, "model": p.model, "d": p.d, "alpha": p.alpha, "xi": p.xi, "beta": p.beta, "q": p.q,
             "particles": p.particles, "seed": p.seed, "value": v["value"], "error": v["error"],
             "theory": v.get("theory"), "z": z, "xi_reached": e.get("xi_reached"), "collisions": e["collisions"],
             "wall_s": e["wall_s"], "compile_s": 0.0 if o.cached else o.compile_s, "cached": o.cached,
             "rule": e["rule"], "kind": e["kind"], "source": o.source}
    if "replicas" in e:
        block["replicas"] = e["replicas"]
    else:
        block["samples"] = e["samples"]
    if m.kind == "a2":
        block.update(T=e["values"]["T"]["value"], T_err=e["values"]["T"]["error"], xi_target=e["xi_target"],
                     tau_int=e["tau_int"], relaxation_samples=e["relaxation_samples"], scheme=p.scheme)
    elif m.kind == "eta":
        block.update(a_stars=e["a_stars"], bias=e["bias"], T0=e["T0"])
    else:
        block["all"] = {k: {"value": x["value"], "error": x["error"], "theory": x["theory"]}
                        for k, x in e["values"].items()}
    return block


def text_line(quantity, b):
    eq = EQUATIONS[quantity][b["model"] == "ihs"]
    head = (f"{b['model'].upper()} d={b['d']} alpha={b['alpha']:g} xi*_s={b['xi']} beta={b['beta']:g} q={b['q']:g}: "
            f"{NAMES[quantity]} = {b['value']:.6g} +- {b['error']:.2e}   theory ({eq}) {b['theory']:.6g}   "
            f"difference {b['z']:+.2f} sigma")
    count = f"{b['replicas']} replicas" if "replicas" in b else f"{b['samples']} samples after the relaxation"
    tail = (f"N = {b['particles']}, seed {b['seed']}, {count}; xi*_s reached {b['xi_reached']:.6g}; "
            f"{b['collisions']:.3e} collisions; {b['wall_s']:.1f} s")
    if quantity == "a2":
        tail = f"T_s = {b['T']:.6f} +- {b['T_err']:.1e}; tau_int {b['tau_int']:.2f} samples; " + tail
    return head + "\n" + tail
