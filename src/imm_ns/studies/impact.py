"""How much each erratum changes each figure: every shipped figure re-evaluated with one printed form."""
from __future__ import annotations

import dataclasses

import numpy as np

from imm_ns.figures.kinds import evaluate
from imm_ns.figures.kinds import builtin_names, load_builtin
from imm_ns.models.variants import ERRATA


def errata_impact():
    """Rows (figure, erratum, column, max |change|, max relative change, alpha of the latter). Theory only
    (the DSMC symbols do not depend on a printed form); the unsteady figures (``kind: unsteady``, Figs. 7-8)
    solve the derived equations (4.16), (5.4)-(5.10) and have no printed variant, so they are left out."""
    rows = []
    for name in builtin_names():
        scene = load_builtin(name)
        if getattr(scene, "kind", "alpha") != "alpha":
            continue
        base, _ = evaluate(scene, sim="off")
        for eid, (model, _text) in ERRATA.items():
            if not any(s.model == model for s in scene.series):
                continue
            series = tuple(dataclasses.replace(s, variant=frozenset({eid})) if s.model == model else s
                           for s in scene.series)
            alt_scene = dataclasses.replace(scene, series=series)
            alt, _ = evaluate(alt_scene, sim="off")
            for (col, _i, j), (alt_col, _, _) in zip(scene.columns(), alt_scene.columns()):
                if scene.series[j].model != model:
                    continue
                b, a = base[col], alt[alt_col]
                diff = np.abs(a - b)
                with np.errstate(divide="ignore", invalid="ignore"):
                    rel = np.where(np.abs(b) > 1e-12, diff / np.abs(b), 0.0)
                k = int(np.nanargmax(rel))
                rows.append((name, eid, col, float(np.nanmax(diff)), float(rel[k]), float(scene.alpha[k])))
    return rows


def impact_markdown():
    lines = ["| figure | erratum | column | max abs change | max rel change | at alpha |",
             "|---|---|---|---|---|---|"]
    for name, eid, col, dmax, rmax, at in errata_impact():
        if rmax < 1e-12:          # no effect on this figure (beyond rounding)
            continue
        lines.append(f"| {name} | {eid} | `{col}` | {dmax:.3g} | {rmax:.3g} | {at:.3g} |")
    lines.append("")
    lines.append("Figs. 7-8 (unsteady states) solve the derived equations only: no erratum applies to them.")
    return "\n".join(lines) + "\n"
