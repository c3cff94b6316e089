"""``imm-ns table``: every coefficient of the chosen models on an alpha grid, as text, CSV or JSON."""
from __future__ import annotations

import csv
import io
import json
import math

from imm_ns import __version__
from imm_ns.models.ihs import Q_HS
from imm_ns.models.transport import coefficients
from imm_ns.models.variants import VARIANTS, parse_variant, variant_name

COLUMNS = ("model", "d", "q", "beta", "xi", "alpha", "a2", "Delta", "eta", "eta_ratio",
           "kappa", "kappa_ratio", "mu", "eD")
EXTRA = ("zeta", "gamma", "theta", "a2_theta", "eta0", "kappa0", "variant")
TEXT = ("model", "alpha", "xi", "a2", "Delta", "eta", "eta_ratio", "kappa", "kappa_ratio", "mu", "eD")


def table_rows(models, alpha, p, variant="derived"):
    """One dict per (model, alpha) with :data:`COLUMNS` and :data:`EXTRA`."""
    rows = []
    for model in models:
        own = variant if variant in ("derived", "printed") else \
            variant_name(e for e in parse_variant(variant) if VARIANTS[e][0] == model)     # the errata applied
        c = coefficients(model, alpha, d=p.d, q=p.q, beta=p.beta, xi=p.xi, variant=own)
        q = Q_HS if model == "ihs" else p.q
        for k, a in enumerate(alpha):
            row = {"model": model, "d": p.d, "q": q, "beta": p.beta, "alpha": float(a)}
            row.update({name: float(c[name][k]) + 0.0 for name in COLUMNS + EXTRA if name in c})   # no -0
            row["variant"] = own
            rows.append({name: row[name] for name in COLUMNS + EXTRA})
    return rows


def render_table(rows, fmt, p, variant):
    if fmt == "json":
        clean = [{k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in r.items()} for r in rows]
        return json.dumps({"imm_ns_version": __version__, "non_finite": "null marks a pole (an infinite or undefined value)",
                           "rows": clean}, indent=1, allow_nan=False) + "\n"
    if fmt == "csv":
        buf = io.StringIO()
        names = COLUMNS + EXTRA
        w = csv.writer(buf, lineterminator="\n")           # quotes a variant such as "E1,E3"
        w.writerow(names)
        w.writerows([r[n] if isinstance(r[n], str) else repr(r[n]) for n in names] for r in rows)
        return buf.getvalue()
    head = (f"# imm-ns {__version__}: steady states, d = {p.d}, q = {p.q:g} (IMM; IHS uses 1/2), "
            f"beta = {p.beta:g}, xi*_s = {p.xi if isinstance(p.xi, str) else format(p.xi, 'g')}, variant = {variant}\n")
    cells = [[r["model"]] + [f"{r[n]:.6g}" for n in TEXT[1:]] for r in rows]
    widths = [max(len(n), *(len(c[i]) for c in cells)) for i, n in enumerate(TEXT)]
    lines = ["  ".join(n.rjust(w) for n, w in zip(TEXT, widths))]
    lines += ["  ".join(c.rjust(w) for c, w in zip(cell, widths)) for cell in cells]
    return head + "\n".join(lines) + "\n"
