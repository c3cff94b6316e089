"""What every figure config shares, whatever its kind: the bounded, event-checked YAML read (never
``yaml.load``), the size limits, the shipped configs, and the validators of keys, lists, strings, labels,
pairs and line styles. Each raises :class:`~imm_ns.errors.InputError` with a one-line message naming the
file, the key and the allowed values. The kinds (:mod:`.scene`, :mod:`.unsteady_scene`) build on these;
:mod:`.kinds` dispatches between them."""
from __future__ import annotations

import codecs
import math
import re
import reprlib
from pathlib import Path

import yaml

from imm_ns.errors import InputError
from imm_ns.models.state import as_number

STYLE_KEYS = {"color": str, "linestyle": str, "linewidth": float, "marker": str, "markersize": float, "zorder": float}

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


def figure_name(value, where):
    """A config's ``figure`` name (also the default output stem): letters, digits, '_', '.', '-'."""
    name = _str(value, where)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise InputError(f"{where}: expected letters, digits, '_', '.', '-', got {_show(name)}")
    return name


def output_stem(value, where):
    """An ``output`` file stem, so that ``output: ../x`` or an absolute path cannot write outside ``--out``."""
    value = _str(value, where, most=100)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", value) or value in (".", ".."):
        raise InputError(f"{where}: expected a file stem (letters, digits, '_', '.', '-'), got {_show(value)}")
    return value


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


def _check_events(text, path, loader_class):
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

    for event in yaml.parse(text, Loader=loader_class):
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


# libyaml's scanner and parser where PyYAML has them (every wheel does), with the same safe constructor as
# yaml.safe_load: plot all's nine configs spent ~0.15 s in the pure-Python parser. A document libyaml
# refuses is parsed again by the pure-Python one, whose messages (and nesting check: libyaml stops at its
# own depth of 1000 while scanning ahead, before our limit is seen) are the ones the errors quote.
FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _safe_load(text, loader_class):
    """The body of ``yaml.safe_load(text)`` with ``loader_class`` (SafeLoader or its libyaml twin CSafeLoader)."""
    loader = loader_class(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def _load(text, path, loader_class):
    _check_events(text, path, loader_class)                # events only, nothing constructed
    return _safe_load(text, loader_class)


def read_config(path):
    """The YAML document of the config file ``path`` (bounded read, event check, safe loading)."""
    path = Path(path)
    text = _read_text(path)
    # libyaml takes a tab for whitespace where the pure-Python scanner refuses it (after a value, before a
    # comment, in flow collections): a text with a tab is read by the pure-Python parser alone, so that the
    # configs accepted are exactly those yaml.safe_load accepts
    fast = FAST_LOADER if "\t" not in text else yaml.SafeLoader
    try:
        try:
            return _load(text, path, fast)
        except yaml.YAMLError:
            if fast is yaml.SafeLoader:
                raise
            return _load(text, path, yaml.SafeLoader)      # the error, in the pure-Python parser's words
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


def builtin_dir():
    """The folder of the configs shipped with the package (``configs/`` in the repository)."""
    return Path(__file__).resolve().parents[1] / "configs"


def builtin_names():
    return sorted(p.stem for p in builtin_dir().glob("*.yaml"))




def find_config(name):
    """Path of the shipped config ``name`` (e.g. 'fig3')."""
    path = builtin_dir() / f"{name}.yaml"
    if not path.is_file():
        raise InputError(f"figure: unknown figure {name!r}; allowed: {', '.join(builtin_names())}, all")
    return path
