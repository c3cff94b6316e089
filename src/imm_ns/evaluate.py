"""Scene -> columns: calls the models for exactly what the scene asks, nothing else."""
from __future__ import annotations

import json

from .errors import MissingResultError, NoSteadyStateError
from .ihs import Q_HS
from .transport import FREE_COOLING, coefficients
from .variants import variant_name


SIM_FIELDS = (("", "a2"), ("_err", "a2_err"), ("_xi_reached", "xi_reached"), ("_particles", "particles"),
              ("_samples", "samples"))


def evaluate(scene, sim="run", cache=None, resim=False, workers=None, scheduler=None, report=None):
    """Return (columns, meta): ``columns`` maps CSV column names to arrays (``alpha`` first).

    Each (model, d, q, beta, xi, variant) is computed once, however many
    quantities of it the scene plots. ``sim``: 'run' simulates the scene's DSMC series that are
    not cached, 'cache' uses cached results only (missing: an error), 'off' skips them.
    ``report``: a function of one line of text, told about the DSMC points being simulated.
    A ``kind: unsteady`` scene is evaluated by :func:`imm_ns.unsteady_scene.evaluate_unsteady`.
    """
    if getattr(scene, "kind", "alpha") == "unsteady":
        from .unsteady_scene import evaluate_unsteady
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

    from .dsmc.simulate import SimParams
    from .dsmc.sweep import run_points, stopping_rule
    jobs = []
    for stem, i, k in scene.sim_columns():
        m, d = scene.simulated[k], scene.panels[i].d
        p = scene.params_for(d)
        for n, a in enumerate(m.alpha):       # independent streams: seed + index of the point
            jobs.append((stem, a, m, SimParams(model=m.model, d=d, alpha=float(a), xi=p.xi, beta=p.beta,
                                               q=Q_HS if m.model == "ihs" else p.q,
                                               particles=m.particles or 100_000, seed=m.seed + n)))
    by_rule = {}
    for job in jobs:
        by_rule.setdefault(json.dumps(stopping_rule(job[2].accuracy)), []).append(job)
    out = {}
    for rule, group in by_rule.items():
        results = run_points([j[3] for j in group], json.loads(rule), cache, resim, workers, scheduler,
                             only_cached=(sim == "cache"), report=report)
        for (stem, a, m, params), r in zip(group, results):
            if r is None:
                raise MissingResultError(f"{scene.source}: DSMC result for {m.model.upper()} d = {params.d} "
                                         f"alpha = {a:g} is neither shipped nor in the cache; run imm-ns plot "
                                         + scene.name)
            for suffix, key in SIM_FIELDS:
                col = out.setdefault(stem + suffix, np.full(len(scene.alpha), np.nan))
                col[int(np.argmin(np.abs(scene.alpha - a)))] = r["params"]["particles"] if key == "particles" else r[key]
            described[stem] = {"model": m.model, "quantity": "a2", "d": params.d, "q": params.q,
                               "beta": params.beta, "xi": params.xi, "dsmc": True, "seed": m.seed,
                               "accuracy": m.accuracy, "simulator": r["sim_version"]}
    return out
