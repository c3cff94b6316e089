"""The DSMC columns of a figure: every simulated point of a scene (any kind: a2, eta*, the heat-flux
coefficients, transients) becomes a measurement, all of them run as one sweep (stored ones cost nothing),
and their results become CSV columns ``<quantity>_dsmc_<model>_d<d>`` with ``_err``, ``_xi_reached``,
``_particles``, ``_samples`` (alpha figures) or ``dsmc_d<d>_theta<theta>_T<T0>`` with ``_x``, ``_a2``,
``_a2_err`` (unsteady figures).

Each point's seed is derived from its series' seed and the point itself (``dsmc.rng.point_seed``: the
kind, model, d, alpha, xi, beta, q, N and, for transients, T(0)), so no two points of any figure share
a stream; the seed used is recorded in the CSV metadata, and ``imm-ns simulate --seed`` reproduces a
point (a2, eta, kappa/mu/eD) from it.
"""
from __future__ import annotations

import numpy as np

from imm_ns.errors import InputError, MissingResultError
from imm_ns.models.ihs import Q_HS

SIM_FIELDS = ("", "_err", "_xi_reached", "_particles", "_samples")

# figure quantity -> (measurement kind, the value of the kind's result it shows, default N)
FIGURE_QUANTITIES = {"a2": ("a2", "a2", 100_000), "eta_ratio": ("eta", "eta", 10_000),
                     "kappa_ratio": ("heat", "kappa", 100_000), "mu": ("heat", "mu", 100_000),
                     "eD": ("heat", "eD", 100_000)}
METHODS = {"a2": "steady state, conditional moments (imm-ns docs dsmc)",
           "eta": "uniform shear flow, a* -> 0 (imm-ns docs dsmc_transport)",
           "heat": "relaxation of a prepared Chapman-Enskog state (imm-ns docs dsmc_heatflux)"}


def sim_params(model, d, alpha, p, particles, base_seed, kind, extra=None):
    """The SimParams of one point, with its own seed derived from the series' base seed."""
    from imm_ns.dsmc.params import SimParams
    from imm_ns.dsmc.rng import point_seed
    q = Q_HS if model == "ihs" else p.q
    ident = {"kind": kind, "model": model, "d": d, "alpha": float(alpha), "xi": p.xi, "beta": p.beta, "q": q,
             "particles": particles, **(extra or {})}
    return SimParams(model=model, d=d, alpha=float(alpha), xi=p.xi, beta=p.beta, q=q, particles=particles,
                     seed=point_seed(base_seed, ident))


def measurement(kind, params, accuracy=None, replicas=None):
    from imm_ns.dsmc.measurements import A2, Eta, Heat
    if kind == "a2":
        return A2(params, {"accuracy": accuracy} if accuracy is not None else {"samples": 2000})
    if kind == "eta":
        return Eta(params)
    return Heat(params, {"replicas": replicas} if replicas is not None else None)


def run(points, sim, cache, resim, workers, scheduler, report, scene):
    """Outcomes of the measurements ``points`` (sim 'cache': stored ones only, a missing one is an error)."""
    from imm_ns.dsmc.sweep import run_points
    outs = run_points(points, cache, resim, workers, scheduler, only_cached=(sim == "cache"), report=report)
    for m, o in zip(points, outs):
        if o is None:
            raise MissingResultError(f"{scene.source}: DSMC result for {m.label()} is neither shipped nor in the "
                                     f"cache; run imm-ns plot {scene.name} (or --no-sim)")
    return outs


def points(scene):
    """Every DSMC measurement a scene (either kind) asks for."""
    kind = getattr(scene, "kind", "alpha")
    if kind == "sonine":
        return scene.dsmc_points()              # its conditions' points and the estimator's input slopes
    jobs = _transient_jobs(scene) if kind == "unsteady" else _alpha_jobs(scene)
    return [j[-1] for j in jobs]


def prefetch(scenes, cache=None, resim=False, workers=None, scheduler=None, report=None):
    """Run the DSMC points of all ``scenes`` as one sweep (identical points once), so that evaluating
    each scene afterwards reads stored results only."""
    from imm_ns.dsmc.sweep import run_points
    todo = [m for sc in scenes if sc.simulated for m in points(sc)]
    if todo:
        run_points(todo, cache, resim, workers, scheduler, report=report)


def _alpha_jobs(scene):
    jobs = []
    for stem, i, k in scene.sim_columns():
        m, d = scene.simulated[k], scene.panels[i].d
        p = scene.params_for(d)
        kind, key, default_n = FIGURE_QUANTITIES[m.quantity]
        for a in m.alpha:
            params = sim_params(m.model, d, a, p, m.particles or default_n, m.seed, kind)
            try:
                jobs.append((stem, a, m, kind, key, measurement(kind, params, m.accuracy, m.replicas)))
            except InputError as exc:
                if m.skip_refused:                 # outside the method's domain: no point (NaN in the CSV)
                    continue
                raise InputError(f"{scene.source}: simulated[{k}] at alpha = {a:g}, d = {d}: {exc}") from None
    return jobs


def reference(quantity, params):
    """What a DSMC value of ``quantity`` is divided by in the figure's columns: the theory lines' elastic
    reference for the ratios (eta_ratio, kappa_ratio, at the point's xi*_s, itself at the threshold), else 1."""
    from imm_ns.dsmc.params import theory
    from imm_ns.models.imm import shear_viscosity_elastic, thermal_conductivity_elastic
    if quantity == "eta_ratio":
        return float(shear_viscosity_elastic(params.d, theory(params)[0]))
    if quantity == "kappa_ratio":
        return float(thermal_conductivity_elastic(params.d, theory(params)[0]))
    return 1.0


def alpha_columns(scene, sim, cache, resim, workers, scheduler, described, report=None):
    """The DSMC columns of an alpha scene: value, error, xi reached, N and samples (or replicas) at the
    simulated alpha (NaN elsewhere)."""
    jobs = _alpha_jobs(scene)
    outs = run([j[-1] for j in jobs], sim, cache, resim, workers, scheduler, report, scene)
    out = {}
    for (stem, a, m, kind, key, meas), o in zip(jobs, outs):
        e, params = o.entry, meas.params
        v = e["values"][key]
        ref = reference(m.quantity, params)
        row = int(np.argmin(np.abs(scene.alpha - a)))
        for suffix, value in zip(SIM_FIELDS, (v["value"] / ref, v["error"] / ref, e["xi_reached"], params.particles,
                                              e.get("samples", e.get("replicas")))):
            out.setdefault(stem + suffix, np.full(len(scene.alpha), np.nan))[row] = value
        desc = described.setdefault(stem, {"model": m.model, "quantity": m.quantity, "d": params.d, "q": params.q,
                                           "beta": params.beta, "xi": params.xi, "dsmc": True, "kind": kind,
                                           "base_seed": m.seed, "accuracy": m.accuracy, "method": METHODS[kind],
                                           "simulator": e["sim_version"], "version": e["version"], "seeds": {}})
        desc["seeds"][f"{a:g}"] = params.seed
    return out


def _transient_jobs(scene):
    from imm_ns.dsmc.measurements import Transient
    from imm_ns.models.state import check_params
    from imm_ns.unsteady import solver as unsteady
    jobs = []
    for m in scene.simulated:
        xs = unsteady.steady_point(m.d, scene.q, scene.alpha, m.theta)
        p = check_params(m.d, scene.q, 0.5, xs)
        for T0, _, stem in m.stems():
            params = sim_params("imm", m.d, scene.alpha, p, m.particles, m.seed, "transient", {"T0": T0})
            jobs.append((stem, m, T0, Transient(params, T0, {"replicas": m.replicas}, t_end=m.t_end)))
    return jobs


def transient_columns(scene, sim, cache, resim, workers, scheduler, described, report=None):
    """The DSMC transient columns of an unsteady scene (``_x``, ``_a2``, ``_a2_err``, NaN-padded)."""
    n = len(scene.x)
    jobs = _transient_jobs(scene)
    outs = run([j[-1] for j in jobs], sim, cache, resim, workers, scheduler, report, scene)
    cols = {}
    for (stem, m, T0, meas), o in zip(jobs, outs):
        e = o.entry
        for suffix, key in (("_x", "xi_ratio"), ("_a2", "a2"), ("_a2_err", "a2_err")):
            col = np.full(n, np.nan)
            v = np.asarray(e[key], float)[:n]
            col[: len(v)] = v
            cols[stem + suffix] = col
        described[stem] = {"dsmc": True, "d": m.d, "theta": m.theta, "T0": T0, "replicas": m.replicas,
                           "particles": m.particles, "seed": meas.params.seed, "base_seed": m.seed,
                           "simulator": e["sim_version"], "version": e["version"]}
    return cols
