"""``imm-ns table --theta T``: the unsteady normal solution of IMM at a list of xi*, as text, CSV or JSON."""
from __future__ import annotations

import csv
import io
import json
import math
import warnings

import numpy as np

from imm_ns import __version__
from imm_ns.errors import InputError

COLUMNS = ("model", "d", "q", "theta", "xi", "xi_s", "alpha", "a2", "a2_theta", "eta", "kappa", "mu", "eD")
EXTRA = ("xi_ratio", "valid", "reason")
TEXT = ("xi", "xi_ratio", "a2", "a2_theta", "eta", "kappa", "mu", "eD")
MAX_POINTS = 100_000


class NoNormalSolutionWarning(UserWarning):
    """Some requested xi* have no unique normal solution (NaN / null there)."""


def parse_xi_list(text, xi_s, where="--xi"):
    """``'0.5,xi_s,2'`` or ``'START:STOP:NUM'`` -> array of xi* > 0 (``xi_s`` is the steady point itself)."""
    from imm_ns.models.state import as_number
    text = text.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise InputError(f"{where}: expected START:STOP:NUM or a comma list, got {text!r}; allowed: e.g. 0.1:10:50")
        start, stop = (xi_s if p.strip() == "xi_s" else as_number(p, where) for p in parts[:2])
        num = as_number(parts[2], f"{where} NUM", integer=True, what="an integer >= 1")
        if not 1 <= num <= MAX_POINTS:
            raise InputError(f"{where}: NUM must lie in [1, {MAX_POINTS}], got {num}; allowed: 1 <= NUM <= {MAX_POINTS}")
        if not (start > 0 and stop >= start):
            raise InputError(f"{where}: expected 0 < START <= STOP, got {start:g}:{stop:g}; allowed: xi* > 0")
        return np.linspace(start, stop, num)
    items = [s.strip() for s in text.split(",")]
    if not text or any(not s for s in items):
        raise InputError(f"{where}: empty item in {text!r}; allowed: numbers > 0 or xi_s, comma separated")
    if len(items) > MAX_POINTS:
        raise InputError(f"{where}: at most {MAX_POINTS} values, got {len(items)}")
    out = np.array([xi_s if s == "xi_s" else as_number(s, where) for s in items])
    bad = out[~(out > 0)]
    if bad.size:
        raise InputError(f"{where}: expected numbers > 0, got {bad[0]:g}; allowed: xi* > 0 or xi_s")
    return out


def table_rows(xi_text, d, q, alpha, theta):
    """One dict per xi* with :data:`COLUMNS` + :data:`EXTRA`; warns once where values are NaN."""
    from imm_ns.unsteady.solver import normal_solution, steady_point
    xi_s = steady_point(d, q, alpha, theta)
    xi = parse_xi_list(xi_text, xi_s)
    r = normal_solution(xi, d, q, alpha, theta)
    rows = []
    for i, x in enumerate(xi):
        row = {"model": "imm", "d": int(d), "q": float(q), "theta": float(theta), "xi": float(x), "xi_s": r["xi_s"],
               "alpha": float(alpha)}
        row.update({k: float(r[k][i]) for k in COLUMNS[7:]})
        row.update({"xi_ratio": float(x / r["xi_s"]), "valid": bool(r["valid"][i]), "reason": r["reason"][i]})
        rows.append(row)
    bad = [row for row in rows if not row["valid"]]
    if bad:
        why = sorted({row["reason"] for row in bad})
        warnings.warn(" ".join(f"no unique normal solution at {len(bad)} of {len(rows)} xi* (NaN/null there): "
                               f"{' | '.join(why)}".split()), NoNormalSolutionWarning, stacklevel=2)
    return rows


def _num(v):
    return "NaN" if isinstance(v, float) and math.isnan(v) else repr(v)


def render(rows, fmt):
    names = COLUMNS + EXTRA
    if fmt == "json":
        clean = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in rows]
        return json.dumps({"imm_ns_version": __version__, "null": "no unique normal solution there (see reason)",
                           "rows": clean}, indent=1, allow_nan=False) + "\n"
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(names)
        for r in rows:
            w.writerow([_num(r[n]) if isinstance(r[n], float) else r[n] for n in names])
        return buf.getvalue()
    r0 = rows[0]
    head = (f"# imm-ns {__version__}: IMM normal solution at fixed theta, d = {r0['d']}, q = {r0['q']:g}, "
            f"alpha = {r0['alpha']:g}, theta = {r0['theta']:g}, xi*_s = {r0['xi_s']:.10g}\n")
    cells = [[f"{r[n]:.6g}" for n in TEXT] for r in rows]
    widths = [max(len(n), *(len(c[i]) for c in cells)) for i, n in enumerate(TEXT)]
    lines = ["  ".join(n.rjust(w) for n, w in zip(TEXT, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(cell, widths)) for cell in cells]
    return head + "\n".join(lines) + "\n"
