"""A figure config (YAML) parsed into a :class:`Scene`: panels, series, simulated series, labels.

Every key is checked: an unknown key, a wrong type or a value out of range
raises :class:`~imm_ns.errors.InputError` with a one-line message naming
the file, the key and the allowed values. Only PyYAML's safe loader is used (:func:`.config.read_config`).
See the README ("Config format") for the keys.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from imm_ns.errors import InputError
from imm_ns.figures.config import (MAX_ALPHA_OFFSET, MAX_DESCRIPTION, MAX_PANELS, MAX_PARTICLE_NUMBERS,
                                   MAX_PARTICLES, MAX_POINTS, MAX_SEED, MAX_SERIES, MAX_SIM_POINTS, MAX_SIMULATED,
                                   MAX_VALUES, MIN_PARTICLES, _label, _list, _mapping, _pair, _show,
                                   _str, _style, figure_name)
from imm_ns.figures.simulated import SIM_FIELDS
from imm_ns.models.state import alpha_grid, as_number, check_model, check_params
from imm_ns.models.transport import ONLY, QUANTITIES
from imm_ns.models.variants import VARIANTS, parse_variant, variant_name

TOP_KEYS = {"figure", "description", "params", "alpha", "panels", "series", "simulated", "axes", "output", "figsize"}
PARAM_KEYS = {"q", "beta", "xi"}
SIM_QUANTITIES = ("a2", "eta_ratio", "kappa_ratio", "mu", "eD")   # what the DSMC measures: a2; eta*_s/eta*_s0 by shear
#                                                          flow; kappa*_s/kappa*_s0, mu*_s by heat-flux relaxation
LEGEND_LOCS = ("best", "upper right", "upper left", "lower left", "lower right", "right", "center left",
               "center right", "lower center", "upper center", "center",
               "outside upper center", "outside lower center", "outside right upper")   # outside: beside the panels


@dataclass(frozen=True)


class Panel:
    d: int
    label: str = ""
    ylim: tuple | None = None
    label_at: tuple = (0.05, 0.06)     # panel-label position, axes fraction
    inset: "Inset | None" = None
    note: str = ""                     # a remark drawn in the panel (e.g. why one error bar is large)
    note_at: tuple = (0.05, 0.2)       # its lower-left corner, axes fraction


@dataclass(frozen=True)


class Inset:
    """A small axes inside a panel showing series[a] - series[b] of that panel (two lines too close to
    tell apart at the panel's scale)."""
    a: int
    b: int
    bounds: tuple = (0.45, 0.12, 0.5, 0.38)    # x0, y0, width, height in axes fractions
    label: str = ""


@dataclass(frozen=True)


class Series:
    model: str
    quantity: str
    variant: frozenset = frozenset()
    label: str = ""
    style: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)   # overrides of q, beta, xi
    column: str | None = None                    # name stem; default quantity_model[_variant]

    def column_for(self, d):
        stem = self.column or "_".join(
            [self.quantity, self.model] + ([re.sub(r"[^A-Za-z0-9]+", "", variant_name(self.variant))]
                                           if self.variant else []))
        return f"{stem}_d{d}"


@dataclass(frozen=True)


class Simulated:
    """A DSMC series the figure asks for (run by the simulator of a later issue)."""

    model: str
    alpha: tuple
    accuracy: float | None = None
    particles: int | None = None
    seed: int = 0
    label: str = ""
    style: dict = field(default_factory=dict)
    quantity: str = "a2"                 # a2, or eta_ratio (uniform-shear-flow DSMC, dsmc/shear.py)
    replicas: int | None = None          # heat-flux quantities (kappa_ratio, mu, eD): replicas (default 32)
    skip_refused: bool = False           # a point outside the method's domain is left out (kind: sonine's IMM control)
    alpha_offset: float = 0.0            # drawn at alpha + offset (symbols of two series apart); CSV: true alpha


@dataclass(frozen=True)


class Scene:
    name: str
    source: str
    alpha: object                      # numpy array
    params: dict                       # q, beta, xi (validated)
    panels: tuple
    series: tuple
    simulated: tuple = ()
    xlabel: str = r"$\alpha$"
    ylabel: str = ""
    xlim: tuple | None = (0.0, 1.0)
    legend: str = "best"
    figsize: tuple | None = None
    output: str = ""
    description: str = ""

    def series_params(self, s, d):
        """The validated (d, q, beta, xi) of series ``s`` in a panel of dimension ``d``."""
        return self.params_for(d, s.params)

    def params_for(self, d, overrides=None):
        """The validated (d, q, beta, xi) of the scene in a panel of dimension ``d``."""
        merged = {**self.params, **(overrides or {})}
        return check_params(d, merged["q"], merged["beta"], merged["xi"], where=self.source)

    def sim_columns(self):
        """(stem, panel index, simulated index) of the DSMC columns: stem_{value,err,...}."""
        return [(f"{m.quantity}_dsmc_{m.model}_d{p.d}", i, k) for i, p in enumerate(self.panels)
                for k, m in enumerate(self.simulated)]

    def columns(self):
        """(column name, panel index, series index) in CSV order, after ``alpha``."""
        return [(s.column_for(p.d), i, j) for i, p in enumerate(self.panels) for j, s in enumerate(self.series)]


def _params(value, where, *, required):
    value = _mapping(value or {}, where, PARAM_KEYS)
    if required:
        missing = sorted(PARAM_KEYS - set(value))
        if missing:
            raise InputError(f"{where}: missing key {missing[0]!r}; required: q, beta, xi")
    return dict(value)


def _series(raw, where):
    raw = _mapping(raw, where, {"model", "quantity", "variant", "label", "style", "column", *PARAM_KEYS})
    for key in ("model", "quantity"):
        if key not in raw:
            raise InputError(f"{where}: missing key {key!r}")
    model = check_model(_str(raw["model"], f"{where}.model"), f"{where}.model")
    quantity = raw["quantity"]
    if quantity not in QUANTITIES:
        raise InputError(f"{where}.quantity: unknown quantity {_show(quantity)}; allowed: {', '.join(QUANTITIES)}")
    if ONLY.get(quantity, model) != model:
        raise InputError(f"{where}.quantity: {quantity!r} exists for model {ONLY[quantity]} only")
    column = raw.get("column")
    if column is not None and not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", _str(column, f"{where}.column")):
        raise InputError(f"{where}.column: expected letters, digits and underscores, got {_show(column)}")
    variant = parse_variant(raw.get("variant", "derived"), f"{where}.variant")
    foreign = sorted(e for e in variant if VARIANTS[e][0] != model)
    if foreign and raw.get("variant") != "printed":
        raise InputError(f"{where}.variant: variant {foreign[0]} concerns model {VARIANTS[foreign[0]][0]}, "
                         f"not {model}; allowed for {model}: {', '.join(e for e in VARIANTS if VARIANTS[e][0] == model)}")
    variant = frozenset(e for e in variant if VARIANTS[e][0] == model)
    return Series(
        model=model, quantity=quantity, variant=variant,
        label=_label(raw.get("label", ""), f"{where}.label"),
        style=_style(raw.get("style"), f"{where}.style"),
        params={k: raw[k] for k in PARAM_KEYS if k in raw}, column=column)


def _simulated(raw, where):
    raw = _mapping(raw, where, {"model", "alpha", "accuracy", "particles", "seed", "label", "style", "quantity",
                                "alpha_offset", "replicas"})
    quantity = raw.get("quantity", "a2")
    if quantity not in SIM_QUANTITIES:
        raise InputError(f"{where}.quantity: cannot simulate {_show(quantity)}; allowed: {', '.join(SIM_QUANTITIES)}")
    if "model" not in raw or "alpha" not in raw:
        raise InputError(f"{where}: missing key {'model' if 'model' not in raw else 'alpha'!r}")
    alphas = tuple(as_number(a, f"{where}.alpha") for a in _list(raw["alpha"], f"{where}.alpha", most=MAX_SIM_POINTS))
    if any(not 0 <= a <= 1 for a in alphas):
        raise InputError(f"{where}.alpha: alpha must lie in [0, 1], got {list(alphas)}")
    acc = raw.get("accuracy")
    if acc is not None and (acc := as_number(acc, f"{where}.accuracy")) <= 0:
        raise InputError(f"{where}.accuracy: expected a number > 0, got {acc}")
    n = raw.get("particles")
    if n is not None:
        n = as_number(n, f"{where}.particles")
        if n != int(n) or not MIN_PARTICLES <= n <= MAX_PARTICLES:
            raise InputError(f"{where}.particles: expected an integer in [{MIN_PARTICLES}, {MAX_PARTICLES}] (fewer "
                             f"bias a2 by about -0.2/N), got {n:g}")
        n = int(n)
    seed = as_number(raw.get("seed", 0), f"{where}.seed")
    if seed != int(seed) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"{where}.seed: expected an integer in [0, 2**63 - 1], got {seed:g}")
    replicas = raw.get("replicas")
    if replicas is not None:
        from imm_ns.dsmc.measurements.heat import MAX_REPLICAS, MIN_REPLICAS
        replicas = as_number(replicas, f"{where}.replicas")
        if quantity not in ("kappa_ratio", "mu", "eD") or replicas != int(replicas) or not (
                MIN_REPLICAS <= replicas <= MAX_REPLICAS):
            raise InputError(f"{where}.replicas: expected an integer in [{MIN_REPLICAS}, {MAX_REPLICAS}] with quantity "
                             f"kappa_ratio, mu or eD (heat-flux replicas), got {replicas:g} with {quantity}")
        replicas = int(replicas)
    offset = as_number(raw.get("alpha_offset", 0.0), f"{where}.alpha_offset")
    if not abs(offset) <= MAX_ALPHA_OFFSET:
        raise InputError(f"{where}.alpha_offset: expected a number in [-{MAX_ALPHA_OFFSET:g}, {MAX_ALPHA_OFFSET:g}] "
                         f"(symbols drawn at alpha + offset; the CSV keeps the true alpha), got {offset:g}")
    return Simulated(model=check_model(_str(raw["model"], f"{where}.model"), f"{where}.model"), alpha=alphas, accuracy=acc,
                     particles=n, seed=int(seed), label=_label(raw.get("label", ""), f"{where}.label"),
                     style=_style(raw.get("style"), f"{where}.style"), quantity=quantity, alpha_offset=offset,
                     replicas=replicas)


def _inset(raw, where, n_series):
    raw = _mapping(raw, where, {"difference", "bounds", "label"})
    diff = _list(raw.get("difference"), f"{where}.difference", most=2)
    idx = [as_number(v, f"{where}.difference", integer=True) for v in diff]
    if len(idx) != 2 or idx[0] == idx[1] or not all(0 <= k < n_series for k in idx):
        raise InputError(f"{where}.difference: expected [a, b], two different series indices in [0, {n_series - 1}] "
                         f"(the inset draws series[a] - series[b]), got {_show(diff)}")
    bounds = raw.get("bounds", [0.45, 0.12, 0.5, 0.38])
    ok = isinstance(bounds, list) and len(bounds) == 4
    b = tuple(as_number(v, f"{where}.bounds") for v in bounds) if ok else ()
    if not ok or not (0 <= b[0] < 1 and 0 <= b[1] < 1 and 0.1 <= b[2] <= 1 - b[0] and 0.1 <= b[3] <= 1 - b[1]):
        raise InputError(f"{where}.bounds: expected [x0, y0, width, height] in axes fractions inside the panel, "
                         f"width and height >= 0.1, got {_show(bounds)}")
    return Inset(idx[0], idx[1], b, _label(raw.get("label", ""), f"{where}.label"))


PLACEHOLDER = re.compile(r"<(xi|beta|q|d)>")
STATED_XI = re.compile(r"xi(?:\^?\*)?(?:_\\mathrm\{s\}|_\{s\}|_s)?\$?\s*=\s*\$?([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)")


def _shown_value(v):
    return v if isinstance(v, str) else f"{v:g}"


def fill_labels(text, values, where):
    """A label or description with its placeholders ``<xi>``, ``<beta>``, ``<q>``, ``<d>`` replaced by the
    scene's (or panel's) values, so that a copied config with another xi*_s says so; a value stated
    literally that contradicts the parameters (e.g. "xi*_s = 0.62" with xi: 1) is warned about."""
    import warnings
    out = PLACEHOLDER.sub(lambda m: _shown_value(values[m.group(1)]) if m.group(1) in values else m.group(0), text)
    xi = values.get("xi")
    for m in STATED_XI.finditer(text):              # the literal values only: a filled <xi> is shown to 6 digits
        stated = float(m.group(1))
        if isinstance(xi, (int, float)) and not math.isclose(stated, xi, rel_tol=1e-9):
            warnings.warn(f"{where} says xi*_s = {m.group(1)}, but the config's xi is {xi:g}: write <xi> to have it "
                          "follow the parameters", stacklevel=2)
    return out


def parse_scene(data, source="<config>"):
    """Build a :class:`Scene` (``kind: alpha``, the default: quantities against alpha) from the mapping
    ``data`` (a loaded YAML document, already checked to be a mapping of finite-size numbers by
    :func:`imm_ns.figures.kinds.parse_config`, which dispatches on ``kind``)."""
    w = str(source)
    if data.get("kind", "alpha") != "alpha":
        raise InputError(f"{w}: kind: {_show(data['kind'])} is not a kind: alpha config (imm_ns.figures.kinds)")
    data = {k: v for k, v in data.items() if k != "kind"}
    data = _mapping(data, w, TOP_KEYS)
    for key in ("figure", "params", "alpha", "panels", "series"):
        if key not in data:
            raise InputError(f"{w}: missing key {key!r}; required: figure, params, alpha, panels, series")
    name = figure_name(data["figure"], f"{w}: figure")
    params = _params(data["params"], f"{w}: params", required=True)
    grid = _mapping(data["alpha"], f"{w}: alpha", {"start", "stop", "num"})
    missing = sorted({"start", "stop", "num"} - set(grid))
    if missing:
        raise InputError(f"{w}: alpha: missing key {missing[0]!r}; required: start, stop, num")
    alpha = alpha_grid(grid["start"], grid["stop"], grid["num"], where=f"{w}: alpha", max_points=MAX_POINTS)

    panels = []
    for i, raw in enumerate(_list(data["panels"], f"{w}: panels", most=MAX_PANELS)):
        where = f"{w}: panels[{i}]"
        raw = _mapping(raw, where, {"d", "label", "ylim", "label_at", "inset", "note", "note_at"})
        if "d" not in raw:
            raise InputError(f"{where}: missing key 'd'")
        d = check_params(raw["d"], 0.5, 0.5, 1.0, where=where).d
        panels.append(Panel(d=d, label=fill_labels(_label(raw.get("label", ""), f"{where}.label"), {**params, "d": d},
                                                   f"{where}.label"),
                            ylim=_pair(raw["ylim"], f"{where}.ylim", kind="ylim") if "ylim" in raw else None,
                            label_at=_pair(raw["label_at"], f"{where}.label_at", kind="position")
                            if "label_at" in raw else (0.05, 0.06),
                            inset=_inset(raw["inset"], f"{where}.inset", len(data["series"]))
                            if "inset" in raw else None,
                            note=_label(raw.get("note", ""), f"{where}.note"),
                            note_at=_pair(raw["note_at"], f"{where}.note_at", kind="position")
                            if "note_at" in raw else (0.05, 0.2)))
    series = tuple(_series(raw, f"{w}: series[{j}]") for j, raw in enumerate(_list(data["series"], f"{w}: series",
                                                                               most=MAX_SERIES)))
    simulated = tuple(_simulated(raw, f"{w}: simulated[{k}]")
                      for k, raw in enumerate(_list(data.get("simulated") or [], f"{w}: simulated", nonempty=False,
                                                  most=MAX_SIMULATED)))
    axes = _mapping(data.get("axes") or {}, f"{w}: axes", {"xlabel", "ylabel", "xlim", "legend"})
    legend = axes.get("legend", "best")
    if legend not in LEGEND_LOCS:
        raise InputError(f"{w}: axes.legend: unknown location {_show(legend)}; allowed: {', '.join(LEGEND_LOCS)}")
    figsize = _pair(data["figsize"], f"{w}: figsize", kind=("figsize", len(panels))) if "figsize" in data else None
    output = _str(data.get("output", name), f"{w}: output")
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", output):
        raise InputError(f"{w}: output: expected a file stem (letters, digits, '_', '.', '-'), got {_show(output)}")

    scene = Scene(name=name, source=w, alpha=alpha, params=params, panels=tuple(panels), series=series,
                  simulated=simulated, xlabel=_label(axes.get("xlabel", r"$\alpha$"), f"{w}: axes.xlabel"),
                  ylabel=_label(axes.get("ylabel", ""), f"{w}: axes.ylabel"),
                  xlim=_pair(axes["xlim"], f"{w}: axes.xlim", kind="xlim") if "xlim" in axes else (0.0, 1.0),
                  legend=legend,
                  figsize=figsize, output=output,
                  description=fill_labels(_str(data.get("description", ""), f"{w}: description", most=MAX_DESCRIPTION),
                                          params, f"{w}: description"))
    for k, sim in enumerate(simulated):
        n = sim.particles or 100_000
        d = max(p.d for p in panels)
        if n * (d + 1) > MAX_PARTICLE_NUMBERS:
            raise InputError(f"{w}: simulated[{k}].particles: {n} particles in d = {d} are {n * (d + 1):.3g} numbers "
                             f"of DSMC state; allowed: particles x (d + 1) <= {MAX_PARTICLE_NUMBERS:.0e}")
        for a in sim.alpha:
            if not np.any(np.abs(alpha - a) <= 1e-9):
                raise InputError(f"{w}: simulated[{k}].alpha: {a:g} is not on the alpha grid "
                                 f"(start {alpha[0]:g}, stop {alpha[-1]:g}, num {len(alpha)})")
    n_values = len(alpha) * (1 + len(scene.columns()) + len(SIM_FIELDS) * len(scene.sim_columns()))
    if n_values > MAX_VALUES:
        raise InputError(f"{w}: the CSV would hold {n_values} numbers (alpha.num {len(alpha)} x "
                         f"{n_values // len(alpha)} columns); allowed: at most {MAX_VALUES} (fewer points or series)")
    # validate every (series, panel) parameter set and the column names now, before any work
    seen = {}
    for col, i, j in scene.columns():
        scene.series_params(series[j], panels[i].d)
        if col in seen or col == "alpha":
            raise InputError(f"{w}: series[{j}]: column {col!r} repeats series[{seen.get(col, j)}]; give one a distinct 'column'")
        seen[col] = j
    return scene
