"""Columns -> figure for ``kind: sonine`` (fig9): one row per quantity, one column per bath condition;
in each panel, relative to the modified first Sonine form (Appendix B, the zero line), the standard form
(dashed) and the IHS DSMC points with 1 sigma bars, one colour per dimension; IMM DSMC relative to exact
IMM (small open symbols) shows what the estimator itself does at the same parameters. Reads only the
``*_rel*`` columns of :func:`imm_ns.figures.sonine.evaluate_sonine`."""
from __future__ import annotations

import numpy as np

from imm_ns.figures.sonine import QUANTITIES
from imm_ns.figures.style import RC

COLORS = {2: "k", 3: "C3"}
MARKERS = {2: "o", 3: "s"}


def render_sonine(scene, columns):
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    rows, cols = len(scene.quantities), len(scene.conditions)
    alpha = np.asarray(columns["alpha"], float)
    with rc_context(RC):
        fig = Figure(figsize=scene.figsize or (3.6 * cols, 2.3 * rows + 0.8), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
        for j, c in enumerate(scene.conditions):
            for i, q in enumerate(scene.quantities):
                ax = axes[i][j]
                ax.axhline(0.0, color="0.5", linewidth=0.8)
                for k, d in enumerate(scene.dims_of(c)):
                    color = COLORS[d]
                    ax.plot(alpha, columns[f"{c.name}_{q}_standard_rel_d{d}"], color=color, linestyle="--",
                            linewidth=1.2)
                    for model, size, shift in (("ihs", 4.5, 0.006 * (2 * k - 1)), ("imm", 3.0, 0.018 * (2 * k - 1))):
                        key = f"{c.name}_{q}_dsmc_{model}_rel_d{d}"
                        if key not in columns:
                            continue
                        y, e = np.asarray(columns[key], float), np.asarray(columns[key + "_err"], float)
                        ok = np.isfinite(y)
                        ax.errorbar(alpha[ok] + shift, y[ok], yerr=e[ok], linestyle="none", marker=MARKERS[d],
                                    markersize=size, color=color, mfc=color if model == "ihs" else "white",
                                    mec=color, ecolor=color, capsize=1.5, elinewidth=0.7,
                                    alpha=1.0 if model == "ihs" else 0.7)
                if c.simulate and q not in c.simulate:
                    ax.text(0.04, 0.25, "no DSMC at this condition", transform=ax.transAxes, ha="left",
                            va="center", fontsize="x-small", color="0.4")
                ax.minorticks_on()
                ax.set_xlim(0.0, 1.0)
                if i == 0:
                    ax.set_title(c.label, fontsize=10)
                if j == 0:
                    ax.set_ylabel(f"{QUANTITIES[q]}: rel. to (M)")
                if i == rows - 1:
                    ax.set_xlabel(r"$\alpha$")
        handles = [Line2D([], [], color="0.5", linewidth=0.8, label="modified Sonine (M), App. B"),
                   Line2D([], [], color="k", linestyle="--", label="standard Sonine (S) / (M) − 1")]
        for d in scene.dimensions:
            handles.append(Line2D([], [], color=COLORS[d], marker=MARKERS[d], linestyle="none",
                                  label=f"DSMC IHS / (M) − 1, $d={d}$"))
        if scene.validate_imm:
            handles.append(Line2D([], [], color="0.3", marker="o", mfc="white", markersize=3, linestyle="none",
                                  label="open: DSMC IMM / exact − 1 (control)"))
        fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
    return fig
