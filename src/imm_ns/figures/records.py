"""CSV records: format, atomic write (:mod:`imm_ns.files`), read back, and the golden-file comparison.

A record is a CSV file whose first lines are ``#`` comments (the package
version, the figure and a JSON line of metadata: parameters per column),
then a header of column names and rows written with ``%.17g``.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from imm_ns import __version__
from imm_ns.errors import InputError
from imm_ns.files import atomic_write, temp_for, write_all  # noqa: F401 (the record writers)

RTOL = 1e-9
ATOL = 1e-13


def format_csv(columns, meta):
    """The text of a record: comment lines, header, rows at full precision."""
    buf = io.StringIO()
    buf.write(f"# imm-ns {__version__}\n")
    buf.write(f"# figure: {meta.get('figure', '')}\n")
    buf.write("# meta: " + json.dumps(meta, sort_keys=True) + "\n")
    names = list(columns)
    buf.write(",".join(names) + "\n")
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    for row in data:
        buf.write(",".join("%.17g" % (v + 0.0) for v in row) + "\n")          # + 0.0: no "-0"
    return buf.getvalue()


def write_csv(path, columns, meta):
    atomic_write(path, format_csv(columns, meta))


def read_csv(path):
    """Read a record back: (columns as float arrays, meta dict)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    return parse_csv(text, path)


def parse_csv(text, path="<record>"):
    """Parse the text of a record (see :func:`format_csv`)."""
    lines = text.splitlines()
    meta = {}
    body = []
    for line in lines:
        if line.startswith("# meta: "):
            meta = json.loads(line[len("# meta: "):])
        elif not line.startswith("#"):
            body.append(line)
    rows = list(csv.reader(body))
    if not rows:
        raise InputError(f"{path}: no header row")
    header, values = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in values], dtype=float).reshape(len(values), len(header))
    return {name: data[:, k] for k, name in enumerate(header)}, meta


@dataclass
class Mismatch:
    file: str
    column: str
    alpha: float
    expected: float
    got: float

    @property
    def rel(self):
        if np.isnan(self.expected) or np.isnan(self.got) or np.isinf(self.expected):
            return np.inf
        return abs(self.got - self.expected) / max(abs(self.expected), ATOL)

    xname: str = "alpha"                 # the record's first column: alpha, or xi_ratio (Figs. 7-8)

    def __str__(self):
        return (f"{self.file}: column {self.column}, {self.xname} = {self.alpha:.6g}: expected {self.expected:.17g}, "
                f"got {self.got:.17g}, relative error {self.rel:.3g}")


def column_atol(meta):
    """{column stem: absolute tolerance} of the columns whose metadata declare one (``"atol"``): the
    integrated trajectories of Fig. 7, reproducible only to the integrator's accuracy, not to rounding."""
    return {stem: float(m["atol"]) for stem, m in (meta.get("columns") or {}).items()
            if isinstance(m, dict) and isinstance(m.get("atol"), (int, float))}


def compare(name, golden, new, rtol=RTOL, atol=ATOL, atol_of=None):
    """Mismatches between two records (dicts of columns), worst first; structural ones as strings.
    ``atol_of``: {column stem: absolute tolerance} (:func:`column_atol`) for the columns ``stem`` or
    ``stem_*``, used where it is larger than ``atol``."""
    problems = []
    if list(golden) != list(new):
        missing = [c for c in golden if c not in new]
        extra = [c for c in new if c not in golden]
        problems.append(f"{name}: columns differ: missing {missing}, unexpected {extra}")
        return problems
    xname = next(iter(golden))                          # alpha (Figs. 1-6) or xi_ratio (Figs. 7-8)
    if len(golden[xname]) != len(new[xname]):
        return [f"{name}: {len(golden[xname])} rows expected, got {len(new[xname])}"]
    alpha = golden[xname]
    bad = []
    stems = sorted((atol_of or {}).items(), key=lambda kv: -len(kv[0]))
    for col in golden:
        e, g = golden[col], new[col]
        tol = max([atol] + [t for stem, t in stems if col == stem or col.startswith(stem + "_")][:1])
        same_nan = np.isnan(e) & np.isnan(g)
        same_inf = np.isinf(e) & (e == g)
        with np.errstate(invalid="ignore"):
            ok = same_nan | same_inf | (np.abs(g - e) <= tol + rtol * np.abs(e))
        for k in np.flatnonzero(~ok):
            bad.append(Mismatch(name, col, float(alpha[k]), float(e[k]), float(g[k]), xname))
    bad.sort(key=lambda m: -m.rel)
    return bad
