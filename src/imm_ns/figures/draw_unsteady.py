"""Columns -> PNG for ``kind: unsteady`` figures (quantities against xi*/xi*_s at fixed theta): the
normal-solution lines, the steady points, trajectories and DSMC transients. Reads only the columns."""
from __future__ import annotations

import math

import numpy as np

from imm_ns.figures.style import RC
from imm_ns.figures.unsteady_scene import QUANTITIES

DSMC_MARKERS = "s^Dvo"
DSMC_SIZE = 3.5            # points (default; a style may set markersize)
THIN = 2.0                 # a DSMC symbol closer than THIN symbol sizes to one already drawn is not drawn
LOG_SPAN = 1000.0          # a panel whose values are all > 0 and span more than this is drawn on a log axis


def _fraction(v):
    """0.5 -> '1/2', 0.25 -> '1/4', 1.0 -> '1', 0.3 -> '0.3' (for the parameter line)."""
    from fractions import Fraction
    f = Fraction(v).limit_denominator(8)
    if abs(float(f) - v) > 1e-12 or f.denominator == 1:
        return f"{v:g}"
    return f"{f.numerator}/{f.denominator}"


def _parameters(scene):
    """The parameters every series of the figure shares, as one mathtext line: 'IMM, d = 3, q = 1/2, ...'."""
    parts = ["IMM"]
    ds = {s.d for s in scene.series}
    thetas = {s.theta for s in scene.series}
    if len(ds) == 1:
        parts.append(f"$d={next(iter(ds))}$")
    parts += [f"$q={_fraction(scene.q)}$", rf"$\alpha={_fraction(scene.alpha)}$"]
    if len(thetas) == 1:
        parts.append(rf"$\theta={next(iter(thetas)):g}$")
    return ", ".join(parts)


STEADY_SIZE = 5.5          # points: the open circle of a steady value (series 0, 2, ...)
BEAD_SIZE = 3.6            # the filled dot of series 1, 3, ...: it fits inside a circle


def _steady_style(j, color):
    """The steady-point marker of series j: open circles and filled dots (white rim: visible on their own
    curve) alternate, so that two steady values at one place (d = 2 and 3 of Fig. 8(b), (c), within a
    symbol of each other) show as a dot in a circle, and the legend shows each series' marker."""
    if j % 2 == 0:
        return {"marker": "o", "markersize": STEADY_SIZE, "mfc": "white", "mec": color, "markeredgewidth": 1.0}
    return {"marker": "o", "markersize": BEAD_SIZE, "mfc": color, "mec": "white", "markeredgewidth": 0.8}


def _points(fig, ax):
    """Data (x, y) -> points inside ``ax`` (its pre-layout size; log axes in decades)."""
    box = ax.get_position()
    w, h = box.width * fig.get_figwidth() * 72, box.height * fig.get_figheight() * 72
    fx, fy = (np.log10 if ax.get_xscale() == "log" else np.asarray), (np.log10 if ax.get_yscale() == "log" else np.asarray)
    (x0, x1), (y0, y1) = fx(ax.get_xlim()), fy(ax.get_ylim())

    def at(xx, yy):
        return np.column_stack([(fx(np.asarray(xx, float)) - x0) / (x1 - x0) * w,
                                (fy(np.asarray(yy, float)) - y0) / (y1 - y0) * h])
    return at


def _visible(xx, yy, lo, hi):
    xx, yy = np.asarray(xx, float), np.asarray(yy, float)
    ok = np.isfinite(xx) & np.isfinite(yy) & (xx >= lo) & (xx <= hi)
    return ok


def _thin(points, size_pt, taken):
    """Indices of ``points`` (axes-point coordinates) to draw: a point is dropped when it lies closer than
    size_pt (Chebyshev) to one already drawn (``taken``, updated: earlier series and the steady markers)."""
    keep = []
    for k, p in enumerate(points):
        if taken and np.min(np.max(np.abs(np.asarray(taken) - p), axis=1)) < size_pt:
            continue
        keep.append(k)
        taken.append(p)
    return np.asarray(keep, int)


def render_unsteady(scene, columns):
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    n = len(scene.panels)
    x = np.asarray(columns["xi_ratio"], float)
    one = int(np.argmin(np.abs(x - 1)))
    lo, hi = x[0], x[-1]
    with rc_context(RC):
        fig = Figure(figsize=scene.figsize or (3.4 * min(n, 2), 2.9 * math.ceil(n / 2)), layout="constrained")
        FigureCanvasAgg(fig)
        rows, ncol = math.ceil(n / 2) if n > 2 else 1, min(n, 2)
        axes = np.atleast_1d(fig.subplots(rows, ncol, squeeze=False).ravel())
        for ax in axes[n:]:
            ax.set_visible(False)
        proxies = {}                         # curve -> legend handle (the curve with its steady marker)
        for i, p in enumerate(scene.panels):
            ax = axes[i]
            seen = []                        # values drawn inside the x range: the y range
            steady = []                      # (value at xi* = xi*_s, color, series index)
            if p.quantity == "a2":
                for tr in scene.trajectories:
                    stems = tr.stems()
                    label = tr.label + (f"\n({len(stems)} trajectories)" if len(stems) > 1 else "")
                    for k, (T0, a0, stem) in enumerate(stems):
                        style = {"color": "0.55", "linewidth": 0.7, "linestyle": "-", **tr.style}
                        xx, yy = columns[stem + "_x"], columns[stem + "_a2"]
                        ax.plot(xx, yy, label=label if k == 0 else None, **style)
                        seen.append(np.asarray(yy, float)[_visible(xx, yy, lo, hi)])
            for j, s in enumerate(scene.series):
                y = np.asarray(columns[s.stem(p.quantity)], float)
                style = {"color": "k", "linestyle": "-", **s.style}
                (curve,) = ax.plot(x, y, label=s.label or None, **style)
                seen.append(y[np.isfinite(y)])
                if s.mark_steady and np.isfinite(y[one]):
                    steady.append((y[one], style["color"], j))
                    proxies[curve] = Line2D([], [], **{k: v for k, v in style.items() if k != "zorder"},
                                            **_steady_style(j, style["color"]))
            sims = []
            if p.quantity == "a2":
                for m in scene.simulated:
                    for k, (T0, seed, stem) in enumerate(m.stems()):     # one marker per initial state
                        if stem + "_a2" not in columns:                     # --no-sim: theory only
                            continue
                        xx, yy, ee = (np.asarray(columns[stem + s], float) for s in ("_x", "_a2", "_a2_err"))
                        ok = _visible(xx, yy, lo, hi)
                        sims.append((m, k, T0, xx[ok], yy[ok], ee[ok]))
                        seen.append(np.concatenate([yy[ok] - ee[ok], yy[ok] + ee[ok]]))
            ax.set_xscale("log")
            ax.set_xlim(lo, hi)
            vals = np.concatenate([v for v in seen if v.size]) if seen else np.array([])
            if vals.size and np.all(vals > 0) and vals.max() / vals.min() > LOG_SPAN:
                ax.set_yscale("log")         # mu*, e_D* above xi*_s: decades below their values before it
                ax.set_ylim(vals.min() / 1.6, vals.max() * 1.6)
            elif vals.size:
                pad = 0.05 * (vals.max() - vals.min() or 1.0)
                ax.set_ylim(vals.min() - pad, vals.max() + pad)
            for y1, color, j in steady:
                ax.plot([1.0], [y1], linestyle="none", zorder=5 + j % 2, color=color, gid="steady value",
                        **_steady_style(j, color))
            if sims:
                _draw_transients(fig, ax, sims, [y1 for y1, _, _ in steady], p)
            ax.axvline(1.0, color="0.8", linewidth=0.6, zorder=0, gid="steady point")
            ax.set_xlabel(scene.xlabel)
            ax.set_ylabel(scene.ylabel or QUANTITIES[p.quantity])
            if p.label:
                ax.text(*p.label_at, p.label, transform=ax.transAxes, ha="left", va="bottom")
        fig.suptitle(_parameters(scene), fontsize="medium")
        handles, labels = axes[0].get_legend_handles_labels()
        handles = [proxies.get(h, h) for h in handles]
        axes[0].legend(handles, labels, loc="upper right", fontsize="small", handlelength=3.0)
    return fig


def _draw_transients(fig, ax, sims, steady, panel):
    """The DSMC transients of an a2 panel, their symbols thinned where they would overlap one already
    drawn (an earlier point, another transient or a steady marker; every point stays in the CSV), open
    and under the curves; a note says so, and says when every error bar is smaller than its symbol."""
    at = _points(fig, ax)
    taken = [tuple(p) for p in at(np.ones(len(steady)), steady)] if steady else []
    drawn = total = 0
    small = True
    for m, k, T0, xx, yy, ee in sims:
        style = {"color": "k", "markersize": DSMC_SIZE, **m.style, "marker": DSMC_MARKERS[k % len(DSMC_MARKERS)]}
        color = style.pop("color")
        keep = _thin(at(xx, yy), THIN * style["markersize"], taken)
        drawn, total = drawn + len(keep), total + len(xx)
        ax.errorbar(xx[keep], yy[keep], yerr=ee[keep], linestyle="none", mfc="none", mec=color, ecolor=color,
                    markeredgewidth=0.7, capsize=1.2, elinewidth=0.6, zorder=1.5,
                    label=rf"{m.label}, $T(0)/T_\mathrm{{s}}={T0:g}$", **style)
        if len(keep):
            bar = at(xx[keep], yy[keep] + ee[keep])[:, 1] - at(xx[keep], yy[keep])[:, 1]     # points, up
            small &= bool(np.max(bar) < 0.5 * style["markersize"])
    lines = []
    if drawn < total:
        lines.append(f"DSMC: {drawn} of the {total} symbols drawn\n(no two overlap; all in the CSV)")
    if drawn and small:
        lines.append("DSMC error bars are smaller\nthan the symbols")
    if lines:                        # lower left; above the panel label if that is there too
        x0, y0 = panel.label_at if panel.label and panel.label_at[1] < 0.3 else (0.03, -0.06)
        ax.text(x0, y0 + 0.09, "\n".join(lines), transform=ax.transAxes, ha="left", va="bottom",
                fontsize="x-small", gid="dsmc note")
