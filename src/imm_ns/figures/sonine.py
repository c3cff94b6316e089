"""``kind: sonine`` figures: which first Sonine approximation describes driven IHS, decided by DSMC
(issue 19; docs/sonine.md).

A sonine config names the bath conditions (each a (beta, xi*_s) pair, e.g. the threshold and xi*_s = 1),
the quantities (kappa_ratio, mu, eta_ratio, eD), the dimensions and the alpha of the DSMC points. Each
condition becomes one ordinary ``kind: alpha`` :class:`~imm_ns.figures.scene.Scene` (panels d, series the
IHS modified (Appendix B, the default) and standard forms, and IMM's exact one when ``validate_imm``;
simulated series IHS and IMM), evaluated by :func:`~imm_ns.figures.evaluate.evaluate_alpha` like every
alpha figure, so that its DSMC points are the same cached, resumable, distributable measurements. The
columns are then renamed ``<condition>_<column>`` and joined by the relative columns the drawing reads:

* ``<c>_<q>_standard_rel_d<d>`` = standard / modified - 1 (the modified line is 0);
* ``<c>_<q>_dsmc_ihs_rel_d<d>``, ``_err``: IHS DSMC / modified - 1 and its 1 sigma;
* ``<c>_<q>_dsmc_imm_rel_d<d>``, ``_err``: IMM DSMC / exact IMM theory - 1 (the estimator's control).

The IHS DSMC values of kappa* and mu* are those of the heat-flux estimator with its two Sonine inputs (the
slopes s and S_Y of ln zeta*) replaced by their DSMC measurements (kinds zeta_slope, zeta_slope_steady, also
DSMC points of the figure; :mod:`imm_ns.dsmc.measurements.heat_inputs`), the slopes' errors included; the
values as stored (first Sonine inputs) are kept in ``<c>_<q>_dsmc_ihs_sonine_inputs_d<d>``, ``_err``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from imm_ns.errors import InputError
from imm_ns.figures.config import (MAX_SEED, MAX_SIM_POINTS, _label, _list, _mapping, _pair, _show, _str,
                                   figure_name, output_stem)
from imm_ns.models.state import alpha_grid, as_number

TOP_KEYS = {"figure", "kind", "description", "alpha", "conditions", "quantities", "dimensions", "simulated",
            "output", "figsize"}
QUANTITIES = {"kappa_ratio": r"$\kappa^*_\mathrm{s}$", "mu": r"$\mu^*_\mathrm{s}$", "eta_ratio": r"$\eta^*_\mathrm{s}$",
              "eD": r"$e^*_D$"}
Q_HS = 0.5


@dataclass(frozen=True)
class Condition:
    name: str              # column prefix
    label: str
    beta: float
    xi: object             # a number or "threshold"
    replicas: int | None   # heat-flux replicas per point (None: the default, 32)
    alpha: tuple           # alpha of the DSMC points
    heat_seeds: tuple      # base seeds of the heat-flux series (IHS, IMM)
    eta_seeds: tuple       # and of the shear-flow series (IHS, IMM)
    dims: tuple = ()       # its panels' dimensions (empty: the figure's)
    simulate: tuple = ()   # the quantities it simulates (empty: every quantity of the figure)


@dataclass(frozen=True)
class SonineScene:
    name: str
    source: str
    alpha: object
    conditions: tuple
    quantities: tuple
    dimensions: tuple
    validate_imm: bool = True
    heat_particles: int = 100_000
    eta_particles: int = 10_000
    description: str = ""
    output: str = ""
    figsize: tuple | None = None
    kind: str = "sonine"

    @property
    def simulated(self):
        """Every condition's simulated series (what ``plot`` prefetches)."""
        return tuple(m for c in self.conditions for m in self.alpha_scene(c).simulated)

    def dims_of(self, c):
        return c.dims or self.dimensions

    def dsmc_points(self):
        """Every DSMC measurement of the figure (:func:`dsmc_points`)."""
        return dsmc_points(self)

    def alpha_scene(self, c):
        """The ``kind: alpha`` scene of condition ``c``: what is evaluated (and simulated) for it."""
        from imm_ns.figures.scene import Panel, Scene, Series, Simulated
        series, sims = [], []
        for q in self.quantities:
            series += [Series("ihs", q), Series("ihs", q, variant=frozenset({"standard"}))]
            if self.validate_imm:
                series.append(Series("imm", q))
            if c.simulate and q not in c.simulate:
                continue
            heat = q in ("kappa_ratio", "mu", "eD")
            seeds = c.heat_seeds if heat else c.eta_seeds
            for model, seed in zip(("ihs", "imm")[: 2 if self.validate_imm else 1], seeds):
                sims.append(Simulated(model=model, alpha=c.alpha, quantity=q, seed=seed,
                                      particles=self.heat_particles if heat else self.eta_particles,
                                      replicas=c.replicas if heat else None, skip_refused=(model == "imm")))
        return Scene(name=self.name, source=self.source, alpha=self.alpha,
                     params={"q": Q_HS, "beta": c.beta, "xi": c.xi}, panels=tuple(Panel(d) for d in self.dims_of(c)),
                     series=tuple(series), simulated=tuple(sims))


def _dimensions(raw, where, nonempty=True):
    """Distinct dimensions among 2 and 3 (Appendix B's IHS results are for hard disks and spheres)."""
    dims = tuple(_list(raw, where, nonempty=nonempty, most=2))
    if any(d not in (2, 3) or isinstance(d, bool) for d in dims) or len(set(dims)) != len(dims):
        raise InputError(f"{where}: expected distinct values among 2, 3 (IHS, Appendix B), got {_show(list(dims))}")
    return dims


def _seeds(raw, where):
    v = _list(raw, where, most=2)
    out = tuple(as_number(x, where) for x in v)
    if len(out) != 2 or any(x != int(x) or not 0 <= x <= MAX_SEED for x in out):
        raise InputError(f"{where}: expected two integer seeds [IHS, IMM] in [0, 2**63 - 1], got {_show(v)}")
    return tuple(int(x) for x in out)


def _condition(raw, where, names, grid):
    raw = _mapping(raw, where, {"name", "label", "beta", "xi", "replicas", "alpha", "heat_seeds", "eta_seeds",
                                "dimensions", "simulate"})
    for key in ("name", "beta", "xi"):
        if key not in raw:
            raise InputError(f"{where}: missing key {key!r}; required: name, beta, xi")
    name = _str(raw["name"], f"{where}.name", most=20)
    if not re.fullmatch(r"[a-z][a-z0-9]*", name) or name in names:
        raise InputError(f"{where}.name: expected a new lower-case word (letters, digits), got {_show(name)}")
    from imm_ns.dsmc.measurements.heat import MAX_REPLICAS, MIN_REPLICAS
    from imm_ns.models.state import check_params
    xi = raw["xi"]
    p = check_params(2, Q_HS, raw["beta"], xi, where=where)
    replicas = raw.get("replicas")
    if replicas is not None:
        replicas = as_number(replicas, f"{where}.replicas")
        if replicas != int(replicas) or not MIN_REPLICAS <= replicas <= MAX_REPLICAS:
            raise InputError(f"{where}.replicas: expected an integer in [{MIN_REPLICAS}, {MAX_REPLICAS}], got {replicas:g}")
        replicas = int(replicas)
    alpha = tuple(as_number(x, f"{where}.alpha") for x in
                  _list(raw.get("alpha", []), f"{where}.alpha", nonempty=False, most=MAX_SIM_POINTS))
    if any(not 0 < x <= 1 for x in alpha):
        raise InputError(f"{where}.alpha: expected values in (0, 1], got {list(alpha)}")
    if any(np.min(np.abs(grid - x)) > 1e-9 for x in alpha):
        raise InputError(f"{where}.alpha: every DSMC alpha must be a point of the alpha grid")
    dims = _dimensions(raw.get("dimensions", []), f"{where}.dimensions", nonempty=False)
    simulate = tuple(_list(raw.get("simulate", []), f"{where}.simulate", nonempty=False, most=4))
    if any(q not in QUANTITIES for q in simulate):
        raise InputError(f"{where}.simulate: expected quantities among {', '.join(QUANTITIES)}, got {_show(list(simulate))}")
    return Condition(name, _label(raw.get("label", name), f"{where}.label"), p.beta, p.xi, replicas, alpha,
                     _seeds(raw.get("heat_seeds", [0, 1]), f"{where}.heat_seeds"),
                     _seeds(raw.get("eta_seeds", [2, 3]), f"{where}.eta_seeds"), dims, simulate)


def parse_sonine(data, source="<config>"):
    """A ``kind: sonine`` config (already read and size-checked by :func:`imm_ns.figures.kinds.load_scene`)."""
    w = str(source)
    data = _mapping(data, w, TOP_KEYS)
    for key in ("figure", "alpha", "conditions"):
        if key not in data:
            raise InputError(f"{w}: missing key {key!r}; required: figure, alpha, conditions")
    name = figure_name(data["figure"], f"{w}: figure")
    a = _mapping(data["alpha"], f"{w}: alpha", {"start", "stop", "num"})
    alpha = alpha_grid(a.get("start", 0.0), a.get("stop", 1.0), a.get("num", 101), where=f"{w}: alpha",
                       max_points=1001)
    conds = []
    for k, c in enumerate(_list(data["conditions"], f"{w}: conditions", most=4)):
        conds.append(_condition(c, f"{w}: conditions[{k}]", {x.name for x in conds}, alpha))
    qs = tuple(_list(data.get("quantities", ["kappa_ratio", "mu", "eta_ratio"]), f"{w}: quantities", most=4))
    for q in qs:
        if q not in QUANTITIES or qs.count(q) > 1:
            raise InputError(f"{w}: quantities: {_show(q)} unknown or repeated; allowed: {', '.join(QUANTITIES)}")
    dims = _dimensions(data.get("dimensions", [2, 3]), f"{w}: dimensions")
    sim = _mapping(data.get("simulated") or {}, f"{w}: simulated", {"validate_imm", "heat_particles", "eta_particles"})
    validate = sim.get("validate_imm", True)
    if not isinstance(validate, bool):
        raise InputError(f"{w}: simulated.validate_imm: expected true or false, got {_show(validate)}")
    counts = {}
    for key, default in (("heat_particles", 100_000), ("eta_particles", 10_000)):
        n = as_number(sim.get(key, default), f"{w}: simulated.{key}")
        if n != int(n) or not 1000 <= n <= 10_000_000:
            raise InputError(f"{w}: simulated.{key}: expected an integer in [1000, 10000000], got {n:g}")
        counts[key] = int(n)
    out = output_stem(data.get("output", name), f"{w}: output")
    fs = data.get("figsize")
    return SonineScene(name=name, source=w, alpha=alpha, conditions=tuple(conds), quantities=qs, dimensions=dims,
                       validate_imm=validate, **counts,
                       description=_str(data.get("description", ""), f"{w}: description", most=1000), output=out,
                       figsize=_pair(fs, f"{w}: figsize", kind=("figsize", len(conds))) if fs is not None else None)


def _ihs_heat_jobs(sc):
    """The jobs (simulated._alpha_jobs) of an alpha scene that are IHS heat-flux measurements."""
    from imm_ns.figures.simulated import _alpha_jobs
    return [j for j in _alpha_jobs(sc) if j[3] == "heat" and j[-1].params.model == "ihs"]


def dsmc_points(scene):
    """Every DSMC measurement of a sonine scene: its conditions' points and the slope measurements that
    replace the heat-flux estimator's Sonine inputs (:func:`~imm_ns.dsmc.measurements.heat_inputs.slope_measurements`)."""
    from imm_ns.dsmc.measurements.heat_inputs import slope_measurements
    from imm_ns.figures.simulated import points
    scenes = [scene.alpha_scene(c) for c in scene.conditions]
    slopes, steadies, _, _ = slope_measurements([j[-1] for sc in scenes for j in _ihs_heat_jobs(sc)])
    return [m for sc in scenes for m in points(sc)] + slopes + steadies


def _input_slopes(scene, jobs, cache):
    """For the IHS heat jobs of each condition (``jobs``: one list per condition), [(job, stored heat entry,
    slope entry, steady-slope entry or None)] per condition, from the store only (a missing one: the error of
    every figure's missing DSMC result)."""
    from imm_ns.dsmc.measurements.heat_inputs import stored_inputs
    from imm_ns.figures.simulated import run
    flat = [j for js in jobs for j in js]
    rows = [(j, *r) for j, r in zip(flat, stored_inputs([j[-1] for j in flat],
                                                        lambda ms: run(ms, "cache", cache, False, None, None, None, scene)))]
    out, i = [], 0
    for js in jobs:
        out.append(rows[i: i + len(js)])
        i += len(js)
    return out


def _measured_inputs(scene, rows, got, described):
    """Replace, in the columns ``got`` of one condition, the IHS kappa* and mu* DSMC values by those of the
    estimator with the measured slopes (``rows`` of :func:`_input_slopes`;
    :func:`~imm_ns.dsmc.measurements.heat_inputs.measured_values`); the stored values move to
    ``<q>_dsmc_ihs_sonine_inputs_d<d>``."""
    from imm_ns.dsmc.measurements.heat_inputs import measured_values
    from imm_ns.figures.simulated import reference
    done = {}
    for (stem, a, m, _, key, meas), entry, slope, steady in rows:
        p = meas.params
        if id(entry) not in done:                        # kappa* and mu* of one heat result: once
            done[id(entry)] = measured_values(entry, p, slope, steady)
        v, e = done[id(entry)][key]
        ref = reference(m.quantity, p)
        row = int(np.argmin(np.abs(scene.alpha - a)))
        kept = stem.replace("_dsmc_ihs_", "_dsmc_ihs_sonine_inputs_")
        for suffix in ("", "_err"):
            got.setdefault(kept + suffix, np.full(len(scene.alpha), np.nan))[row] = got[stem + suffix][row]
        got[stem][row], got[stem + "_err"][row] = v / ref, e / ref
        described[stem]["estimator_inputs"] = "measured (zeta_slope, zeta_slope_steady)"
        described[kept] = {**described[stem], "estimator_inputs": "first Sonine (as stored)"}


def evaluate_sonine(scene, sim="run", cache=None, resim=False, report=None, workers=None, scheduler=None):
    """(columns, meta): every condition's alpha-scene columns, prefixed, and the relative columns."""
    from imm_ns.figures.evaluate import evaluate_alpha
    from imm_ns.figures.simulated import prefetch
    scenes = [scene.alpha_scene(c) for c in scene.conditions]
    if sim == "run":                               # one sweep for every condition's DSMC points (and slopes)
        prefetch([scene], cache, resim, workers, scheduler, report)
        sim = "cache"
    cols, described = {"alpha": scene.alpha}, {}
    inputs = _input_slopes(scene, [_ihs_heat_jobs(sc) for sc in scenes], cache) if sim != "off" else None
    for k, (c, sc) in enumerate(zip(scene.conditions, scenes)):
        got, meta = evaluate_alpha(sc, sim, cache, resim, workers, scheduler, report)
        if inputs is not None:
            _measured_inputs(scene, inputs[k], got, meta["columns"])
        for key, v in got.items():
            if key != "alpha":
                cols[f"{c.name}_{key}"] = v
        for key, v in meta["columns"].items():
            described[f"{c.name}_{key}"] = {**v, "condition": c.name}
        for q in scene.quantities:
            for d in scene.dims_of(c):
                mod = got[f"{q}_ihs_d{d}"]
                with np.errstate(divide="ignore", invalid="ignore"):
                    cols[f"{c.name}_{q}_standard_rel_d{d}"] = got[f"{q}_ihs_standard_d{d}"] / mod - 1
                    for model in ("ihs", "imm")[: 2 if scene.validate_imm else 1]:
                        stem = f"{q}_dsmc_{model}_d{d}"
                        if stem in got:
                            ref = mod if model == "ihs" else got[f"{q}_imm_d{d}"]
                            cols[f"{c.name}_{q}_dsmc_{model}_rel_d{d}"] = got[stem] / ref - 1
                            cols[f"{c.name}_{q}_dsmc_{model}_rel_d{d}_err"] = got[stem + "_err"] / np.abs(ref)
    return cols, {"figure": scene.name, "config": scene.source, "kind": "sonine", "columns": described}


def chi2_of_forms(columns, scene):
    """{(condition, quantity, model form): (chi^2, n)} of the IHS DSMC points against each Sonine form
    (``modified``, ``standard``), and of the IMM points against exact IMM (``imm``), from the CSV columns."""
    out = {}
    for c in scene.conditions:
        for q in scene.quantities:
            for form in ("modified", "standard", "imm"):
                chi, n = 0.0, 0
                for d in scene.dims_of(c):
                    model = "imm" if form == "imm" else "ihs"
                    key = f"{c.name}_{q}_dsmc_{model}_d{d}"
                    if key not in columns:
                        continue
                    th = columns[f"{c.name}_{q}_{model}_d{d}" if form != "standard" else f"{c.name}_{q}_ihs_standard_d{d}"]
                    v, e = columns[key], columns[key + "_err"]
                    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
                    chi += float(np.sum(((v[ok] - th[ok]) / e[ok]) ** 2))
                    n += int(np.count_nonzero(ok))
                out[(c.name, q, form)] = (chi, n)
    return out
