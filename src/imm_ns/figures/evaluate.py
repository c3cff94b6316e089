"""Scene -> columns: calls the models for exactly what the scene asks, nothing else."""
from __future__ import annotations

from imm_ns.errors import NoSteadyStateError
from imm_ns.models.ihs import Q_HS
from imm_ns.models.transport import FREE_COOLING, coefficients
from imm_ns.models.variants import variant_name


def evaluate_alpha(scene, sim="run", cache=None, resim=False, workers=None, scheduler=None, report=None):
    """Return (columns, meta): ``columns`` maps CSV column names to arrays (``alpha`` first).

    Each (model, d, q, beta, xi, variant) is computed once, however many
    quantities of it the scene plots. ``sim``: 'run' simulates the scene's DSMC series that are
    not cached, 'cache' uses cached results only (missing: an error), 'off' skips them.
    ``report``: a function of one line of text, told about the DSMC points being simulated.
    A ``kind: alpha`` scene (:func:`imm_ns.figures.kinds.evaluate` is the entry point for every kind).
    """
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
                raise NoSteadyStateError(f"{scene.source}: series[{j}] (d = {d}): xi: {exc}") from None
        columns[col] = computed[key][s.quantity]
        described[col] = {"model": s.model, "quantity": s.quantity, "d": p.d,
                          "q": Q_HS if s.model == "ihs" else p.q, "beta": p.beta, "xi": p.xi,
                          "variant": variant_name(s.variant)}
    if scene.simulated and sim != "off":
        from imm_ns.figures.simulated import alpha_columns
        columns.update(alpha_columns(scene, sim, cache, resim, workers, scheduler, described, report))
    meta = {"figure": scene.name, "config": scene.source, "columns": described}
    return columns, meta
