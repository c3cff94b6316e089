"""Scene -> columns: calls the models for exactly what the scene asks, nothing else."""
from __future__ import annotations

import json

from imm_ns.errors import InputError, MissingResultError, NoSteadyStateError
from imm_ns.models.ihs import Q_HS
from imm_ns.models.transport import FREE_COOLING, coefficients
from imm_ns.models.variants import variant_name


SIM_FIELDS = (("", "a2"), ("_err", "a2_err"), ("_xi_reached", "xi_reached"), ("_particles", "particles"),
              ("_samples", "samples"))


def evaluate(scene, sim="run", cache=None, resim=False, workers=None, scheduler=None, report=None):
    """Return (columns, meta): ``columns`` maps CSV column names to arrays (``alpha`` first).

    Each (model, d, q, beta, xi, variant) is computed once, however many
    quantities of it the scene plots. ``sim``: 'run' simulates the scene's DSMC series that are
    not cached, 'cache' uses cached results only (missing: an error), 'off' skips them.
    ``report``: a function of one line of text, told about the DSMC points being simulated.
    A ``kind: unsteady`` scene is evaluated by :func:`imm_ns.figures.unsteady_scene.evaluate_unsteady`.
    """
    if getattr(scene, "kind", "alpha") == "unsteady":
        from imm_ns.figures.unsteady_scene import evaluate_unsteady
        return evaluate_unsteady(scene, sim, cache, resim, report)
    computed = {}
    fc = any(s.quantity in FREE_COOLING for s in scene.series)
    columns = {"alpha": scene.alpha}
    described = {}
    for col, i, j in scene.columns():
        s, d = scene.series[j], scene.panels[i].d
        p = scene.series_params(s, d)
        key = (s.model, p, s.variant)
        if key not in computed:
            try:
                computed[key] = coefficients(s.model, scene.alpha, d=p.d, q=p.q, beta=p.beta, xi=p.xi,
                                          variant=variant_name(s.variant), free_cooling=fc)
            except NoSteadyStateError as exc:
                raise NoSteadyStateError(f"{scene.source}: series[{j}] (d = {d}): {exc}") from None
        columns[col] = computed[key][s.quantity]
        described[col] = {"model": s.model, "quantity": s.quantity, "d": p.d,
                          "q": Q_HS if s.model == "ihs" else p.q, "beta": p.beta, "xi": p.xi,
                          "variant": variant_name(s.variant)}
    if scene.simulated and sim != "off":
        columns.update(_simulated(scene, sim, cache, resim, workers, scheduler, described, report))
    meta = {"figure": scene.name, "config": scene.source, "columns": described}
    return columns, meta


def _simulated(scene, sim, cache, resim, workers, scheduler, described, report=None):
    """The DSMC columns: value, error, xi reached, N and samples at the simulated alpha (NaN elsewhere)."""
    import numpy as np

    from imm_ns.dsmc.simulate import SimParams
    from imm_ns.dsmc.sweep import run_points, stopping_rule
    jobs = []
    for stem, i, k in scene.sim_columns():
        m, d = scene.simulated[k], scene.panels[i].d
        p = scene.params_for(d)
        default_n = 10_000 if m.quantity == "eta_ratio" else 100_000
        for n, a in enumerate(m.alpha):       # independent streams: seed + index of the point
            jobs.append((stem, a, m, SimParams(model=m.model, d=d, alpha=float(a), xi=p.xi, beta=p.beta,
                                               q=Q_HS if m.model == "ihs" else p.q,
                                               particles=m.particles or default_n, seed=m.seed + n)))
    out = {}

    def put(stem, a, values):
        for suffix, v in values.items():
            col = out.setdefault(stem + suffix, np.full(len(scene.alpha), np.nan))
            col[int(np.argmin(np.abs(scene.alpha - a)))] = v

    def missing(m, params, a):
        return MissingResultError(f"{scene.source}: DSMC result for {m.model.upper()} d = {params.d} alpha = {a:g} "
                                  f"is neither shipped nor in the cache; run imm-ns plot {scene.name}")
    by_rule = {}
    for job in jobs:
        if job[2].quantity == "a2":
            by_rule.setdefault(json.dumps(stopping_rule(job[2].accuracy)), []).append(job)
    for rule, group in by_rule.items():
        results = run_points([j[3] for j in group], json.loads(rule), cache, resim, workers, scheduler,
                             only_cached=(sim == "cache"), report=report)
        for (stem, a, m, params), r in zip(group, results):
            if r is None:
                raise missing(m, params, a)
            put(stem, a, {suffix: r["params"]["particles"] if key == "particles" else r[key]
                          for suffix, key in SIM_FIELDS})
            described[stem] = {"model": m.model, "quantity": "a2", "d": params.d, "q": params.q,
                               "beta": params.beta, "xi": params.xi, "dsmc": True, "seed": m.seed,
                               "accuracy": m.accuracy, "simulator": r["sim_version"]}
    eta_jobs = [j for j in jobs if j[2].quantity == "eta_ratio"]
    if eta_jobs:
        from imm_ns.dsmc.shear import cached_eta
        from imm_ns.models.imm import shear_viscosity_elastic
        for stem, a, m, params in eta_jobs:
            if params.beta == 0 or params.xi == "threshold":
                raise InputError(f"{scene.source}: simulated eta_ratio needs a drag: beta > 0 and a number for xi")
            r = cached_eta(params, folder=cache, resim=resim, only_cached=(sim == "cache"), report=report)
            if r is None:
                raise missing(m, params, a)
            eta0 = float(shear_viscosity_elastic(params.d, float(params.xi)))   # the theory lines' reference
            put(stem, a, {"": r["eta"] / eta0, "_err": r["eta_err"] / eta0, "_xi_reached": r["xi_reached"],
                          "_particles": params.particles, "_samples": r["samples"]})
            described[stem] = {"model": m.model, "quantity": "eta_ratio", "d": params.d, "q": params.q,
                               "beta": params.beta, "xi": params.xi, "dsmc": True, "seed": m.seed,
                               "method": "uniform shear flow, a* -> 0 (docs/dsmc_transport.md)",
                               "simulator": r["sim_version"]}
    heat_jobs = [j for j in jobs if j[2].quantity in ("kappa_ratio", "mu", "eD")]
    if heat_jobs:
        from imm_ns.dsmc.heatflux import cached_heat, cached_heat_many
        from imm_ns.models.imm import thermal_conductivity_elastic
        if sim != "cache":                  # the missing points first, in parallel (one process per point)
            cached_heat_many([j[3] for j in heat_jobs], folder=cache, resim=resim, workers=workers, report=report)
        for stem, a, m, params in heat_jobs:
            if params.beta == 0 or params.xi == "threshold":
                raise InputError(f"{scene.source}: simulated {m.quantity} needs a drag: beta > 0 and a number for xi")
            r = cached_heat(params, folder=cache, only_cached=True)
            if r is None:
                raise missing(m, params, a)
            ref = float(thermal_conductivity_elastic(params.d, float(params.xi))) if m.quantity == "kappa_ratio" else 1.0
            key = {"kappa_ratio": "kappa", "mu": "mu", "eD": "eD"}[m.quantity]
            put(stem, a, {"": r[key] / ref, "_err": r[key + "_err"] / ref, "_xi_reached": r["xi_reached"],
                          "_particles": params.particles, "_samples": r["replicas"]})
            described[stem] = {"model": m.model, "quantity": m.quantity, "d": params.d, "q": params.q,
                               "beta": params.beta, "xi": params.xi, "dsmc": True, "seed": m.seed,
                               "method": "relaxation of a prepared Chapman-Enskog state (docs/dsmc_heatflux.md)",
                               "replicas": r["replicas"], "simulator": r["sim_version"]}
    return out
