"""How much each erratum changes each figure: every shipped figure re-evaluated with one printed form."""
from __future__ import annotations

import dataclasses

import numpy as np

from imm_ns.figures.evaluate import evaluate
from imm_ns.figures.scene import builtin_names, load_builtin
from imm_ns.models.variants import ERRATA


def errata_impact():
    """Rows (figure, erratum, column, max |change|, max relative change, alpha of the latter)."""
    rows = []
    for name in builtin_names():
        scene = load_builtin(name)
        base, _ = evaluate(scene)
        for eid, (model, _text) in ERRATA.items():
            if not any(s.model == model for s in scene.series):
                continue
            series = tuple(dataclasses.replace(s, variant=frozenset({eid})) if s.model == model else s
                           for s in scene.series)
            alt_scene = dataclasses.replace(scene, series=series)
            alt, _ = evaluate(alt_scene)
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
    return "\n".join(lines) + "\n"
