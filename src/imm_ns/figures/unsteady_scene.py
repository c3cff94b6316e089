"""Figures against xi*/xi*_s at fixed theta (``kind: unsteady``, Figs. 7-8): config -> scene ->
columns (the IMM normal solution of :mod:`imm_ns.unsteady.solver`, trajectories of the exact moment
equations, DSMC transients) -> CSV -> PNG, as the alpha figures do.

Config (every key checked; PyYAML's safe loader and the limits of :mod:`imm_ns.figures.scene`)::

    figure: fig7
    kind: unsteady
    params: {q: 0.5, alpha: 0.5}
    xi_ratio: {start: 0.05, stop: 20, num: 241}      # log grid of xi*/xi*_s (1 is always on it)
    panels: [{quantity: a2, label: "..."}]            # one panel per quantity: a2 a2_theta eta kappa mu eD
    series: [{d: 3, theta: 0.5, label: "...", style: {...}, mark_steady: true}]   # drawn in every panel
    trajectories: [{d: 3, theta: 0.5, T0: [0.05, 20], a2_0: [-0.1, 0.3]}]        # a2 panels only
    simulated: [{d: 3, theta: 0.5, T0: [0.05, 20], replicas: 20, particles: 10000, seed: 500}]
    axes: {xlabel: "...", ylabel: "..."}
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from imm_ns.errors import InputError
from imm_ns.models.state import as_number

KINDS = ("alpha", "unsteady")
TOP_KEYS = {"figure", "kind", "description", "params", "xi_ratio", "panels", "series", "trajectories", "simulated",
            "axes", "output", "figsize"}
QUANTITIES = {"a2": r"$a_2$", "a2_theta": r"$\partial a_2/\partial\theta$", "eta": r"$\eta^*$",
              "kappa": r"$\kappa^*$", "mu": r"$\mu^*$", "eD": r"$e^*_D$"}
RATIO_RANGE = (1e-4, 1e4)
MAX_GRID = 5000
MAX_T0 = 8
T0_RANGE = (1e-3, 1e3)
TRAJECTORY_T_END = 60.0            # units of 1/nu_s (evaluate_unsteady)
MAX_TRAJECTORIES = 32              # all entries together: len(T0) x len(a2_0) each
MAX_TRAJECTORY_EVALUATIONS = 1e5   # a priori right-hand-side evaluations, all trajectories (2-5 s here)


@dataclass(frozen=True)
class UPanel:
    quantity: str
    label: str = ""
    label_at: tuple = (0.05, 0.88)


@dataclass(frozen=True)
class USeries:
    d: int
    theta: float
    label: str = ""
    style: dict = field(default_factory=dict)
    mark_steady: bool = True

    def stem(self, quantity):
        return f"{quantity}_imm_d{self.d}_theta{self.theta:g}"


@dataclass(frozen=True)
class Trajectories:
    d: int
    theta: float
    T0: tuple
    a2_0: tuple = (0.0,)
    style: dict = field(default_factory=dict)
    label: str = "moment equations"

    def stems(self):
        return [(T0, a0, f"traj_d{self.d}_theta{self.theta:g}_T{T0:g}_a{a0:g}") for T0 in self.T0 for a0 in self.a2_0]


@dataclass(frozen=True)
class Transients:
    d: int
    theta: float
    T0: tuple
    replicas: int = 20
    particles: int = 10_000
    seed: int = 0
    t_end: float = 20.0
    style: dict = field(default_factory=dict)
    label: str = "DSMC"

    def stems(self):
        return [(T0, self.seed + 1000 * k, f"dsmc_d{self.d}_theta{self.theta:g}_T{T0:g}") for k, T0 in enumerate(self.T0)]


@dataclass
class UnsteadyScene:
    name: str
    source: str
    q: float
    alpha: float
    x: np.ndarray
    panels: list
    series: list
    trajectories: list
    simulated: list
    xlabel: str
    ylabel: str
    description: str = ""
    output: str = ""
    figsize: tuple | None = None
    kind: str = "unsteady"


def _d(v, where):
    d = as_number(v, where, integer=True, what="an integer >= 2")
    if not 2 <= d <= 10:
        raise InputError(f"{where}: expected an integer in [2, 10], got {d}")
    return d


def _theta(v, where):
    th = as_number(v, where)
    if not 0 < th <= 100:
        raise InputError(f"{where}: expected a number in (0, 100] (Eq. 4.12), got {th:g}")
    return th


def _numbers(v, where, lo, hi, most=MAX_T0):
    from imm_ns.figures.config import _list
    vals = tuple(as_number(x, f"{where}[{k}]") for k, x in enumerate(_list(v, where, most=most)))
    bad = [x for x in vals if not lo <= x <= hi]
    if bad:
        raise InputError(f"{where}: {bad[0]:g} is out of range; allowed: {lo:g} to {hi:g}")
    return vals


def _steady(d, q, alpha, theta, where):
    """xi*_s of one entry, its domain error (:func:`imm_ns.unsteady.solver.steady_point`) prefixed by ``where``."""
    from imm_ns.unsteady.solver import steady_point
    try:
        return steady_point(d, q, alpha, theta)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _solution(x, d, q, alpha, theta):
    """The normal solution (:func:`imm_ns.unsteady.solver.normal_solution`, numpy's warnings held back: the NaN
    reasons are its ``why``, said by :func:`warn_nan_columns`) on the grid x * xi*_s(theta)."""
    import warnings

    from imm_ns.unsteady.solver import normal_solution, steady_point
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return normal_solution(np.asarray(x, float) * steady_point(d, q, alpha, theta), d, q, alpha, theta)


def warn_nan_columns(r, s, x, panels, where):
    """One :class:`~imm_ns.figures.unsteady_table.NoNormalSolutionWarning` for each column of series ``s`` that
    holds NaN in the solution ``r``, saying why (the reasons of :func:`imm_ns.unsteady.solver.normal_solution`:
    no unique normal solution on that side, ...). Said when the scene is evaluated (in ``plot``'s worker
    processes: the solution is computed there, in parallel, not before the fork)."""
    import warnings

    from imm_ns.figures.unsteady_table import NoNormalSolutionWarning
    for qty in dict.fromkeys(p.quantity for p in panels):
        bad = int(np.count_nonzero(np.isnan(r[qty])))
        if bad:
            warnings.warn(f"{where}: column {s.stem(qty)} is NaN at {bad} of {len(x)} grid points: {r['why'][qty]}",
                          NoNormalSolutionWarning, stacklevel=3)


def parse_unsteady(data, source="<config>"):
    """A ``kind: unsteady`` config (already read and size-checked by :func:`imm_ns.figures.kinds.load_scene`)."""
    from imm_ns.figures.config import _label, _list, _mapping, _pair, _show, _str, _style, output_stem
    from imm_ns.unsteady.moments import evaluations_estimate
    from imm_ns.unsteady.solver import _check
    _mapping(data, source, TOP_KEYS)
    name = _str(data.get("figure", "figure"), f"{source}: figure", most=100)
    params = _mapping(data.get("params") or {}, f"{source}: params", {"q", "alpha"})
    q = as_number(params.get("q", 0.5), f"{source}: params.q")
    alpha = as_number(params.get("alpha", 0.5), f"{source}: params.alpha")
    grid = _mapping(data.get("xi_ratio") or {}, f"{source}: xi_ratio", {"start", "stop", "num"})
    lo, hi = (as_number(grid.get(k, v), f"{source}: xi_ratio.{k}") for k, v in (("start", 0.05), ("stop", 20.0)))
    num = as_number(grid.get("num", 241), f"{source}: xi_ratio.num", integer=True)
    if not (RATIO_RANGE[0] <= lo < 1 < hi <= RATIO_RANGE[1]):
        raise InputError(f"{source}: xi_ratio: start = {lo:g}, stop = {hi:g}; allowed: {RATIO_RANGE[0]:g} <= start < 1 "
                         f"< stop <= {RATIO_RANGE[1]:g} (both sides of the steady point)")
    if not 3 <= num <= MAX_GRID:
        raise InputError(f"{source}: xi_ratio.num: expected an integer in [3, {MAX_GRID}], got {num}")
    x = np.unique(np.concatenate([np.geomspace(lo, hi, num), [1.0]]))
    panels = []
    for i, p in enumerate(_list(data.get("panels"), f"{source}: panels", most=8)):
        w = f"{source}: panels[{i}]"
        p = _mapping(p, w, {"quantity", "label", "label_at"})
        qty = p.get("quantity")
        if not isinstance(qty, str) or qty not in QUANTITIES:
            raise InputError(f"{w}.quantity: unknown quantity {_show(qty)}; allowed: {', '.join(QUANTITIES)}")
        panels.append(UPanel(qty, _label(p.get("label", ""), f"{w}.label"),
                             _pair(p["label_at"], f"{w}.label_at", kind="position") if "label_at" in p else (0.05, 0.88)))
    series = []
    for j, s in enumerate(_list(data.get("series"), f"{source}: series", most=16)):
        w = f"{source}: series[{j}]"
        s = _mapping(s, w, {"d", "theta", "label", "style", "mark_steady"})
        d, th = _d(s.get("d", 3), f"{w}.d"), _theta(s.get("theta"), f"{w}.theta")
        _check(d, q, alpha, th)
        _steady(d, q, alpha, th, w)
        series.append(USeries(d, th, _label(s.get("label", ""), f"{w}.label"), _style(s.get("style"), f"{w}.style"),
                              bool(s.get("mark_steady", True))))
    trajectories, count, cost = [], 0, 0.0
    for k, t in enumerate(_list(data.get("trajectories") or [], f"{source}: trajectories", nonempty=False, most=8)):
        w = f"{source}: trajectories[{k}]"
        t = _mapping(t, w, {"d", "theta", "T0", "a2_0", "style", "label"})
        tr = Trajectories(_d(t.get("d", 3), f"{w}.d"), _theta(t.get("theta"), f"{w}.theta"),
                          _numbers(t.get("T0"), f"{w}.T0", *T0_RANGE),
                          _numbers(t.get("a2_0", [0.0]), f"{w}.a2_0", -0.5, 1.0),
                          _style(t.get("style"), f"{w}.style"),
                          _label(t.get("label", "moment equations"), f"{w}.label"))
        _check(tr.d, q, alpha, tr.theta)
        xs = _steady(tr.d, q, alpha, tr.theta, w)
        count += len(tr.T0) * len(tr.a2_0)
        if count > MAX_TRAJECTORIES:
            raise InputError(f"{w}: {count} trajectories so far (T0 x a2_0 of each entry); allowed: at most "
                             f"{MAX_TRAJECTORIES} in all")
        cost += len(tr.a2_0) * sum(evaluations_estimate(tr.d, q, alpha, xs, T0, TRAJECTORY_T_END) for T0 in tr.T0)
        if cost > MAX_TRAJECTORY_EVALUATIONS:
            raise InputError(f"{w}: the moment equations would take about {cost:.2g} integrator evaluations so far "
                             f"(stiff for a large theta, here xi*_s = {xs:.3g}, or a hot T0); allowed: at most "
                             f"{MAX_TRAJECTORY_EVALUATIONS:.0e} in all (imm-ns docs unsteady): fewer T0, a2_0 or a "
                             "smaller theta")
        trajectories.append(tr)
    simulated = []
    for k, m in enumerate(_list(data.get("simulated") or [], f"{source}: simulated", nonempty=False, most=4)):
        w = f"{source}: simulated[{k}]"
        m = _mapping(m, w, {"d", "theta", "T0", "replicas", "particles", "seed", "t_end", "style", "label"})
        reps = as_number(m.get("replicas", 20), f"{w}.replicas", integer=True)
        n = as_number(m.get("particles", 10_000), f"{w}.particles", integer=True)
        seed = as_number(m.get("seed", 0), f"{w}.seed", integer=True)
        t_end = as_number(m.get("t_end", 20.0), f"{w}.t_end")
        if not (2 <= reps <= 200 and 1000 <= n <= 1_000_000 and 0 <= seed < 2**62 and 0 < t_end <= 200):
            raise InputError(f"{w}: replicas {reps}, particles {n}, seed {seed}, t_end {t_end:g}; allowed: replicas "
                             "2-200, particles 1000-1e6, seed >= 0, 0 < t_end <= 200")
        d_m, th_m = _d(m.get("d", 3), f"{w}.d"), _theta(m.get("theta"), f"{w}.theta")
        _check(d_m, q, alpha, th_m)
        _steady(d_m, q, alpha, th_m, w)
        simulated.append(Transients(d_m, th_m,
                                    _numbers(m.get("T0"), f"{w}.T0", *T0_RANGE), reps, n, seed, t_end,
                                    _style(m.get("style"), f"{w}.style"), _label(m.get("label", "DSMC"), f"{w}.label")))
    axes = _mapping(data.get("axes") or {}, f"{source}: axes", {"xlabel", "ylabel"})
    fs = data.get("figsize")
    scene = UnsteadyScene(
        name=name, source=source, q=q, alpha=alpha, x=x, panels=panels, series=series, trajectories=trajectories,
        simulated=simulated, xlabel=_label(axes.get("xlabel", r"$\xi^*/\xi^*_\mathrm{s}$"), f"{source}: axes.xlabel"),
        ylabel=_label(axes.get("ylabel", ""), f"{source}: axes.ylabel"),
        description=_str(data.get("description", ""), f"{source}: description", most=1000),
        output=output_stem(data.get("output", name), f"{source}: output"),
        figsize=_pair(fs, f"{source}: figsize", kind=("figsize", min(len(panels), 2))) if fs is not None else None)
    return scene


# DOP853 at rtol 1e-12 accumulates ~1e-11 relative in M4 and T^2 over a trajectory; a2 = M4/(d(d+2)T^2) - 1
# is then reproducible to ~1e-10 absolute, not to rounding (measured: 7e-11 between two CPUs of the same
# NumPy and SciPy): the golden comparison of the trajectory columns uses this absolute tolerance.
TRAJECTORY_ATOL = 1e-9

# --- scene -> columns ---------------------------------------------------------------------------------

def evaluate_unsteady(scene, sim="run", cache=None, resim=False, report=None, workers=None, scheduler=None):
    """(columns, meta): ``xi_ratio`` first, then per series and panel quantity the normal solution,
    the trajectories (``_x``, ``_a2``, resampled to the grid's length) and the DSMC transients
    (``_x``, ``_a2``, ``_a2_err``, NaN-padded)."""
    from imm_ns.unsteady import solver as unsteady
    from imm_ns.unsteady.moments import moment_trajectories
    x = scene.x
    cols = {"xi_ratio": x}
    described = {}
    for j, s in enumerate(scene.series):
        xs = unsteady.steady_point(s.d, scene.q, scene.alpha, s.theta)
        solved = _solution(x, s.d, scene.q, scene.alpha, s.theta)
        warn_nan_columns(solved, s, x, scene.panels, f"{scene.source}: series[{j}]")
        for p in scene.panels:
            cols[s.stem(p.quantity)] = np.asarray(solved[p.quantity], float)
            described[s.stem(p.quantity)] = {"model": "imm", "quantity": p.quantity, "d": s.d, "q": scene.q,
                                             "alpha": scene.alpha, "theta": s.theta, "xi_s": xs}
    n = len(x)
    for tr in scene.trajectories:
        xs = unsteady.steady_point(tr.d, scene.q, scene.alpha, tr.theta)
        stems = tr.stems()
        solved = moment_trajectories(tr.d, scene.q, scene.alpha, xs, [(T0, a0) for T0, a0, _ in stems], t_end=60.0,
                                     num=n - 1)
        for (T0, a0, stem), (t, xi, a2) in zip(stems, solved):
            cols[stem + "_x"], cols[stem + "_a2"] = xi / xs, a2
            described[stem] = {"moment_equations": True, "d": tr.d, "theta": tr.theta, "T0": T0, "a2_0": a0,
                                "atol": TRAJECTORY_ATOL}
    if scene.simulated and sim != "off":
        from imm_ns.figures.simulated import transient_columns
        cols.update(transient_columns(scene, sim, cache, resim, workers, scheduler, described, report))
    return cols, {"figure": scene.name, "config": scene.source, "kind": "unsteady", "columns": described}
