"""A figure config (YAML) parsed into a :class:`Scene`: panels, series, simulated series, labels.

Every key is checked: an unknown key, a wrong type or a value out of range
raises :class:`~imm_ns.errors.InputError` with a one-line message naming
the file, the key and the allowed values. Only ``yaml.safe_load`` is used.
See the README ("Config format") for the keys.
"""
from __future__ import annotations

import codecs
import math
import re
import reprlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from imm_ns.errors import InputError
from imm_ns.figures.simulated import SIM_FIELDS
from imm_ns.models.state import alpha_grid, as_number, check_model, check_params
from imm_ns.models.transport import ONLY, QUANTITIES
from imm_ns.models.variants import VARIANTS, parse_variant, variant_name

STYLE_KEYS = {"color": str, "linestyle": str, "linewidth": float, "marker": str, "markersize": float, "zorder": float}
TOP_KEYS = {"figure", "description", "params", "alpha", "panels", "series", "simulated", "axes", "output", "figsize"}
PARAM_KEYS = {"q", "beta", "xi"}

# Size limits of a config (README, "Config format"): each keeps a hostile or mistaken config to seconds
# and a few hundred MB (measured figures in tests/test_limits.py and the hardening report).
MAX_CONFIG_BYTES = 256 * 1024     # the file, read with a bounded read (shipped configs: about 1 kB)
MAX_DEPTH = 32                    # nesting of YAML mappings and lists (shipped configs: 4)
MAX_NODES = 100_000               # YAML nodes, an alias counted again at each use
MAX_POINTS = 100_000              # alpha.num
MAX_VALUES = 2_000_000            # numbers in the CSV: rows x columns (about 40 MB of CSV)
MAX_PANELS = 8
MAX_SERIES = 32
MAX_SIMULATED = 8                 # DSMC series, each with at most MAX_SIM_POINTS alpha values
MAX_SIM_POINTS = 201
MAX_PARTICLES = 10_000_000
MIN_PARTICLES = 1000              # as the simulate command (imm_ns.dsmc.params.MIN_PARTICLES)
MAX_PARTICLE_NUMBERS = 100_000_000  # N (d + 1) floats of one DSMC state: 800 MB
MAX_SEED = 2**63 - 1
MAX_LABEL = 200                   # characters of a label (panel, series, axis)
MAX_DESCRIPTION = 1000
MAX_MATH_NESTING = 10             # {...} and \left...\right nested in a label (mathtext recurses on them)
FIGSIZE_PER_PANEL = 2.0           # inches of width per panel, at least
FIGSIZE_HEIGHT = (1.5, 30.0)      # inches
FIGSIZE_WIDTH_MAX = 30.0
YLIM_MAX = 1e100                  # |low|, |high| of ylim
XLIM_RANGE = (-1.0, 2.0)          # alpha axis
MIN_SPAN = 1e-9                   # high - low, relative to max(|low|, |high|)
MAX_ALPHA_OFFSET = 0.05           # |simulated[k].alpha_offset|: a drawing offset, not a move

_SHOW = reprlib.Repr()
_SHOW.maxstring = _SHOW.maxother = 60
_SHOW.maxlist = _SHOW.maxdict = 4
_SHOW.maxlevel = 2


def _show(value):
    """A short repr of ``value`` for a message: long strings, big lists and huge integers abridged."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    return _SHOW.repr(value)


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


def _mapping(value, where, allowed):
    if not isinstance(value, dict):
        raise InputError(f"{where}: expected a mapping with keys {', '.join(sorted(allowed))}, got {type(value).__name__}")
    unknown = sorted((k for k in value if k not in allowed), key=str)
    if unknown:
        raise InputError(f"{where}: unknown key {_show(unknown[0])}; allowed: {', '.join(sorted(allowed))}")
    return value


def _list(value, where, *, nonempty=True, most=None):
    if not isinstance(value, list) or (nonempty and not value):
        raise InputError(f"{where}: expected a non-empty list, got {_show(value)}")
    if most is not None and len(value) > most:
        raise InputError(f"{where}: {len(value)} entries; allowed: at most {most}")
    return value


def _str(value, where, *, most=None):
    if not isinstance(value, str):
        raise InputError(f"{where}: expected a string, got {_show(value)}")
    if most is not None and len(value) > most:
        raise InputError(f"{where}: {len(value)} characters; allowed: at most {most}")
    return value


def _label(value, where):
    """A label for matplotlib: a string of at most MAX_LABEL characters with shallow math nesting."""
    value = _str(value, where, most=MAX_LABEL)
    depth = deepest = 0
    for token in re.findall(r"\\left|\\right|(?<!\\)[{}]", value):
        depth += 1 if token in ("{", "\\left") else -1
        deepest = max(deepest, depth)
    if deepest > MAX_MATH_NESTING:
        raise InputError(f"{where}: braces or \\left...\\right nested {deepest} deep; allowed: at most {MAX_MATH_NESTING}")
    return value


def _check_numbers(data, where):
    """Refuse integers too large for a float (YAML reads 1 followed by 400 zeros exactly) and
    structures nested deeper than MAX_DEPTH; each object is visited once (shared ones too)."""
    seen = set()
    stack = [(data, "", 0)]
    while stack:
        value, path, depth = stack.pop()
        if isinstance(value, int) and not isinstance(value, bool):
            try:
                float(value)
            except OverflowError:
                raise InputError(f"{where}: {path.lstrip('.') or 'value'}: {_show(value)} is too large for a number; "
                                 "allowed: numbers of magnitude below 1.8e308") from None
        elif isinstance(value, (dict, list)):
            if id(value) in seen:
                continue
            seen.add(id(value))
            if depth >= MAX_DEPTH:
                raise InputError(f"{where}: {path.lstrip('.') or 'config'}: nested deeper than {MAX_DEPTH} levels; "
                                 f"allowed: at most {MAX_DEPTH}")
            items = list(value.items() if isinstance(value, dict) else enumerate(value))
            for k, v in reversed(items):                 # popped in document order
                stack.append((v, f"{path}.{k}" if isinstance(value, dict) else f"{path}[{k}]", depth + 1))


def _pair(value, where, *, kind):
    """[low, high] checked for ``kind``: 'ylim', 'xlim', 'figsize' (needs panels) or 'position'."""
    if not isinstance(value, list) or len(value) != 2:
        raise InputError(f"{where}: expected a list of two numbers [low, high], got {_show(value)}")
    lo, hi = (as_number(v, where) for v in value)
    if kind == "position":
        if not (-1 <= lo <= 2 and -1 <= hi <= 2):
            raise InputError(f"{where}: expected [x, y] in axes fractions within [-1, 2], got {_show(value)}")
        return (lo, hi)
    if kind[0] == "figsize":
        wmin = FIGSIZE_PER_PANEL * kind[1]
        hmin, hmax = FIGSIZE_HEIGHT
        if not (wmin <= lo <= FIGSIZE_WIDTH_MAX and hmin <= hi <= hmax):
            raise InputError(f"{where}: [width, height] = [{lo:g}, {hi:g}] inches; allowed: width in "
                             f"[{wmin:g}, {FIGSIZE_WIDTH_MAX:g}] ({FIGSIZE_PER_PANEL:g} per panel, {kind[1]} "
                             f"panel{'s' * (kind[1] != 1)}), height in [{hmin:g}, {hmax:g}]")
        return (lo, hi)
    if kind == "xlim":
        a, b = XLIM_RANGE
        if not (a <= lo < hi <= b and hi - lo >= MIN_SPAN):
            raise InputError(f"{where}: [low, high] = [{lo}, {hi}]; allowed: {a:g} <= low < high <= {b:g}, "
                             f"high - low >= {MIN_SPAN:g}")
        return (lo, hi)
    if not (-YLIM_MAX <= lo < hi <= YLIM_MAX and hi - lo >= MIN_SPAN * max(abs(lo), abs(hi))
            and hi - lo >= 1 / YLIM_MAX):
        raise InputError(f"{where}: [low, high] = [{lo}, {hi}]; allowed: -{YLIM_MAX:g} <= low < high <= "
                         f"{YLIM_MAX:g}, high - low at least {MIN_SPAN:g} x max(|low|, |high|) and {1 / YLIM_MAX:g}")
    return (lo, hi)


SIM_QUANTITIES = ("a2", "eta_ratio", "kappa_ratio", "mu", "eD")   # what the DSMC measures: a2; eta*_s/eta*_s0 by shear
#                                                          flow; kappa*_s/kappa*_s0, mu*_s by heat-flux relaxation
LEGEND_LOCS = ("best", "upper right", "upper left", "lower left", "lower right", "right", "center left",
               "center right", "lower center", "upper center", "center",
               "outside upper center", "outside lower center", "outside right upper")   # outside: beside the panels
LINESTYLES = ("-", "--", "-.", ":", "solid", "dashed", "dashdot", "dotted", "none", "None", "")


def _style(value, where):
    value = _mapping(value or {}, where, STYLE_KEYS)
    out = {}
    for k, v in value.items():
        out[k] = as_number(v, f"{where}.{k}") if STYLE_KEYS[k] is float else _str(v, f"{where}.{k}")
    for k in ("linewidth", "markersize"):
        if k in out and not 0 <= out[k] <= 50:
            raise InputError(f"{where}.{k}: expected a number in [0, 50], got {out[k]}")
    if "linestyle" in out and out["linestyle"] not in LINESTYLES:
        raise InputError(f"{where}.linestyle: unknown line style {_show(out['linestyle'])}; allowed: {', '.join(LINESTYLES[:8])}")
    if "color" in out:
        from matplotlib.colors import is_color_like
        if not is_color_like(out["color"]):
            raise InputError(f"{where}.color: not a matplotlib color: {_show(out['color'])} (e.g. k, C0, #1f77b4, tab:red)")
    if "marker" in out:
        from matplotlib.markers import MarkerStyle
        try:
            MarkerStyle(out["marker"])
        except ValueError:
            raise InputError(f"{where}.marker: not a matplotlib marker: {_show(out['marker'])} (e.g. o, s, ^)") from None
    return out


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
                                "alpha_offset"})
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
    offset = as_number(raw.get("alpha_offset", 0.0), f"{where}.alpha_offset")
    if not abs(offset) <= MAX_ALPHA_OFFSET:
        raise InputError(f"{where}.alpha_offset: expected a number in [-{MAX_ALPHA_OFFSET:g}, {MAX_ALPHA_OFFSET:g}] "
                         f"(symbols drawn at alpha + offset; the CSV keeps the true alpha), got {offset:g}")
    return Simulated(model=check_model(_str(raw["model"], f"{where}.model"), f"{where}.model"), alpha=alphas, accuracy=acc,
                     particles=n, seed=int(seed), label=_label(raw.get("label", ""), f"{where}.label"),
                     style=_style(raw.get("style"), f"{where}.style"), quantity=quantity, alpha_offset=offset)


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
    for m in STATED_XI.finditer(out):
        stated = float(m.group(1))
        if isinstance(xi, (int, float)) and not math.isclose(stated, xi, rel_tol=1e-9):
            warnings.warn(f"{where} says xi*_s = {m.group(1)}, but the config's xi is {xi:g}: write <xi> to have it "
                          "follow the parameters", stacklevel=2)
    return out


def parse_scene(data, source="<config>"):
    """Build a :class:`Scene` from the mapping ``data`` (a loaded YAML document); ``kind: unsteady``
    (figures against xi*/xi*_s at fixed theta) builds an :class:`imm_ns.figures.unsteady_scene.UnsteadyScene`."""
    w = str(source)
    if data is None:
        raise InputError(f"{w}: the config is empty; expected a YAML mapping with the keys figure, params, alpha, "
                         "panels, series (see imm-ns list and the shipped configs)")
    if not isinstance(data, dict):
        raise InputError(f"{w}: expected a YAML mapping of keys (figure, params, alpha, panels, series), got a "
                         f"{ {list: 'list', str: 'string'}.get(type(data), type(data).__name__)}")
    _check_numbers(data, w)
    if "kind" in data:
        from imm_ns.figures.unsteady_scene import KINDS, parse_unsteady
        if data["kind"] not in KINDS:
            raise InputError(f"{w}: kind: unknown kind {_show(data['kind'])}; allowed: {', '.join(KINDS)}")
        if data["kind"] == "unsteady":
            return parse_unsteady(data, w)
        data = {k: v for k, v in data.items() if k != "kind"}
    data = _mapping(data, w, TOP_KEYS)
    for key in ("figure", "params", "alpha", "panels", "series"):
        if key not in data:
            raise InputError(f"{w}: missing key {key!r}; required: figure, params, alpha, panels, series")
    name = _str(data["figure"], f"{w}: figure")
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise InputError(f"{w}: figure: expected letters, digits, '_', '.', '-', got {_show(name)}")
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


def _read_text(path):
    """The config's text: at most MAX_CONFIG_BYTES read (a bounded read: /dev/zero is refused at once), UTF-8."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise InputError(f"{path}: cannot read config ({exc.strerror or exc})") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise InputError(f"{path}: config larger than {MAX_CONFIG_BYTES // 1024} KiB; allowed: a YAML file of at most "
                         f"{MAX_CONFIG_BYTES} bytes")
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise InputError(f"{path}: config is UTF-16 or UTF-32 (byte-order mark {raw[:2].hex(' ')}); "
                         "allowed: UTF-8 text (save the file as UTF-8)")
    if raw.startswith(codecs.BOM_UTF8):
        raw = raw[len(codecs.BOM_UTF8):]
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputError(f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line}, column {column} "
                         "(Latin-1 or another encoding?); allowed: UTF-8 text (save the file as UTF-8)") from None


def _check_events(text, path):
    """One pass over the YAML events, before anything is built: nesting depth, size with every alias
    expanded, aliases to a node that contains them, and repeated mapping keys (PyYAML keeps the last
    silently). Linear in the text; stops at the first problem, so a hostile file costs little."""
    stack = []                      # per open collection: [is_mapping, keys seen, next is a key, size, anchor]
    sizes = {}                      # anchor -> expanded size of its finished node
    total = 0

    def done(size, key=None):       # a node of ``size`` nodes finished inside stack[-1]
        nonlocal total
        if not stack:
            total += size
            return
        top = stack[-1]
        top[3] += size
        if top[0]:
            if top[2] and key is not None:
                if key.value in top[1]:
                    raise InputError(f"{path}: key {_show(key.value)} appears twice (line {key.start_mark.line + 1}); "
                                     "keep one")
                top[1].add(key.value)
            top[2] = not top[2]

    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            if len(stack) >= MAX_DEPTH:
                raise InputError(f"{path}: YAML nested deeper than {MAX_DEPTH} levels (line {event.start_mark.line + 1}); "
                                 f"allowed: at most {MAX_DEPTH}")
            stack.append([isinstance(event, yaml.MappingStartEvent), set(), True, 1, event.anchor])
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            _, _, _, size, anchor = stack.pop()
            if anchor is not None:
                sizes[anchor] = size
            done(size)
        elif isinstance(event, yaml.ScalarEvent):
            if event.anchor is not None:
                sizes[event.anchor] = 1
            done(1, key=event)
        elif isinstance(event, yaml.AliasEvent):
            if event.anchor not in sizes:
                what = "the node that contains it" if any(f[4] == event.anchor for f in stack) else "no earlier node"
                raise InputError(f"{path}: alias *{_show(event.anchor)[1:-1]} (line {event.start_mark.line + 1}) refers to "
                                 f"{what}; allowed: aliases of earlier, complete nodes")
            done(sizes[event.anchor])
        else:
            continue
        if total + sum(f[3] for f in stack) > MAX_NODES:
            raise InputError(f"{path}: the config expands to more than {MAX_NODES} YAML nodes (line "
                             f"{event.start_mark.line + 1}; aliases count again at each use); allowed: at most {MAX_NODES}")


def load_scene(path, label=None):
    """Read and parse one YAML config file; ``label`` names it in messages and records."""
    path = Path(path)
    text = _read_text(path)
    try:
        _check_events(text, path)                          # events only, nothing constructed
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise InputError(f"{path}: not valid YAML{at}: {problem}") from None
    except ValueError as exc:     # Python refuses int() of more than 4300 digits (sys.get_int_max_str_digits)
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{path}: not a usable YAML number: {' '.join(str(exc).split(';')[0].split())}; "
                         "allowed: numbers of magnitude below 1.8e308") from None
    return parse_scene(data, source=label or str(path))


def builtin_dir():
    """The folder of the configs shipped with the package (``configs/`` in the repository)."""
    return Path(__file__).resolve().parents[1] / "configs"


def builtin_names():
    return sorted(p.stem for p in builtin_dir().glob("*.yaml"))


def load_builtin(name):
    """The shipped config ``name``, labelled ``configs/<name>.yaml``."""
    return load_scene(find_config(name), label=f"configs/{name}.yaml")


def find_config(name):
    """Path of the shipped config ``name`` (e.g. 'fig3')."""
    path = builtin_dir() / f"{name}.yaml"
    if not path.is_file():
        raise InputError(f"figure: unknown figure {name!r}; allowed: {', '.join(builtin_names())}, all")
    return path
