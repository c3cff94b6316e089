"""Record (read back from CSV) + scene -> PNG, with matplotlib's ``Figure`` (no pyplot).

The numbers drawn are those of the CSV file, never recomputed. Infinite
values (poles) are drawn as gaps, not as vertical lines.
"""
from __future__ import annotations

import io
import math
import struct
import warnings
import zlib

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from imm_ns.errors import InputError
from imm_ns.figures.style import RC
from imm_ns.figures.minor_ticks import mark_minor_ticks


DEFAULT_STYLES = {"imm": {"color": "k", "linestyle": "-"}, "ihs": {"color": "k", "linestyle": "--"}}


def break_at_poles(x, y):
    """Insert NaN where the curve jumps across a pole between two grid points.

    A pole shows as a sign change with |y| growing toward it from both sides; at a zero crossing
    |y| shrinks toward it, and the line is left whole. Infinities become gaps. Returns (x, y).
    """
    y = np.asarray(y, dtype=float).copy()
    x = np.asarray(x, dtype=float)
    y[~np.isfinite(y)] = np.nan
    if y.size < 2:
        return x, y
    ay = np.abs(y)
    before = np.concatenate([[-np.inf], ay[:-2]])          # |y| left of the pair
    after = np.concatenate([ay[2:], [-np.inf]])            # |y| right of the pair
    with np.errstate(invalid="ignore"):
        flip = np.flatnonzero((np.sign(y[:-1]) * np.sign(y[1:]) < 0) & (ay[:-1] > before) & (ay[1:] > after))
    return np.insert(x, flip + 1, np.nan), np.insert(y, flip + 1, np.nan)


def render(scene, columns):
    """Build the matplotlib Figure of ``scene`` from the record ``columns``."""
    n = len(scene.panels)
    with rc_context(RC):
        fig = Figure(figsize=scene.figsize or (3.4 * n, 2.9), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(1, n, squeeze=False)[0]
        alpha = np.asarray(columns["alpha"], dtype=float)
        hidden = []                       # (panel index, errors, marker size) of the DSMC series
        for col, i, j in scene.columns():
            s = scene.series[j]
            x, y = break_at_poles(alpha, columns[col])    # poles: a gap, not a vertical line
            style = {**DEFAULT_STYLES[s.model], **s.style}
            axes[i].plot(x, y, label=s.label or f"{s.model.upper()}", **style)
        for stem, i, k in scene.sim_columns():
            if stem not in columns:
                continue
            m, ylim = scene.simulated[k], scene.panels[i].ylim
            y, e = np.asarray(columns[stem], float), np.asarray(columns[stem + "_err"], float)
            ok = np.isfinite(y)
            out = ok & ((y < ylim[0]) | (y > ylim[1])) if ylim else np.zeros_like(ok)
            style = {"marker": "o" if m.model == "imm" else "s", "color": "k", "markersize": 4.5, **m.style}
            color = style.pop("color")
            x = alpha + m.alpha_offset            # drawn beside the other model's symbol; the CSV keeps alpha
            inside = ok & ~out
            axes[i].errorbar(x[inside], y[inside], yerr=e[inside], linestyle="none", mfc="white", mec=color,
                             ecolor=color, capsize=2, elinewidth=0.8, label=m.label or f"DSMC, {m.model.upper()}",
                             **style)
            for xk, yk, ek in zip(x[out], y[out], e[out]):
                _draw_clipped(axes[i], xk, yk, ek, yk < ylim[0], style, color)
            hidden.append((i, e[inside], style["markersize"]))
        for i, (ax, panel) in enumerate(zip(axes, scene.panels)):
            ax.set_xlabel(scene.xlabel)
            if i == 0 or scene.panels[i].ylim != scene.panels[0].ylim:
                ax.set_ylabel(scene.ylabel)
            if scene.xlim:
                ax.set_xlim(*scene.xlim)
            if panel.ylim:
                ax.set_ylim(*panel.ylim)
            if panel.label:
                ax.text(*panel.label_at, panel.label, transform=ax.transAxes, ha="left", va="bottom")
            if panel.note:
                ax.text(*panel.note_at, panel.note, transform=ax.transAxes, ha="left", va="bottom",
                        fontsize="x-small")
            ax.minorticks_on()
            if panel.inset:                 # series[a] - series[b], from the same CSV columns
                _draw_inset(ax, panel.inset, alpha, columns, scene, i)
        noted = set()                     # a reader should not take invisible error bars for missing ones
        for i, e, size in hidden:
            ax, panel = axes[i], scene.panels[i]
            per_px = np.ptp(ax.get_ylim()) / ax.get_window_extent().height
            if e.size and np.nanmax(e) / per_px < 0.5 * size * fig.dpi / 72 and i not in noted:
                noted.add(i)
                x0, y0 = panel.label_at if panel.label else (0.04, -0.05)
                ax.text(x0, y0 + 0.09, "DSMC error bars are smaller\nthan the symbols", transform=ax.transAxes,
                        ha="left", va="bottom", fontsize="x-small")
        legend(fig, axes[0], scene.legend)
    return fig


def legend(fig, ax, loc):
    """The legend of ``ax``'s entries: in the axes at ``loc``, or beside the panels ("outside ..."),
    where no curve can run through it. Its background is opaque (RC)."""
    if not loc.startswith("outside"):
        return ax.legend(loc=loc)
    handles, labels = ax.get_legend_handles_labels()
    ncol = 1 if "right" in loc else (len(labels) if len(labels) <= 4 else math.ceil(len(labels) / 2))
    return fig.legend(handles, labels, loc=loc, ncol=max(ncol, 1))


def _draw_clipped(ax, x, y, e, below, style, color):
    """A DSMC point outside the panel's ylim: its symbol on the spine it lies beyond, an arrow pointing
    at it from inside and its value written beside the arrow (off the scale, not hidden)."""
    from matplotlib.transforms import blended_transform_factory
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    edge, start, end, at = (0.0, 0.12, 0.03, 0.075) if below else (1.0, 0.88, 0.97, 0.925)
    ax.plot([x], [edge], transform=tr, linestyle="none", mfc="white", mec=color, clip_on=False, zorder=6,
            **{k: v for k, v in style.items() if k in ("marker", "markersize")})
    ax.annotate("", xy=(x, end), xytext=(x, start), xycoords=tr, textcoords=tr,
                arrowprops={"arrowstyle": "->", "color": color, "linewidth": 0.8, "shrinkA": 0, "shrinkB": 0})
    ax.annotate(_value_text(y, e), xy=(x, at), xycoords=tr, xytext=(-4, 0), textcoords="offset points",
                ha="right", va="center", fontsize="x-small", gid="clipped DSMC point")


def _value_text(y, e):
    """'-0.011 +- 0.008' (mathtext, a true minus): the error to one significant digit, the value to match."""
    if np.isfinite(e) and e > 0:
        digits = max(0, -math.floor(math.log10(e)))
        text = f"{y:.{digits}f} $\\pm$ {e:.{digits}f}"
    else:
        text = f"{y:.3g}"
    return text.replace("-", "\u2212")


def _labels(scene):
    """(where, text) of every label a scene draws."""
    out = [("axes.xlabel", scene.xlabel), ("axes.ylabel", scene.ylabel)]
    out += [(f"panels[{i}].label", p.label) for i, p in enumerate(scene.panels)]
    out += [(f"panels[{i}].note", getattr(p, "note", "")) for i, p in enumerate(scene.panels)]
    out += [(f"series[{j}].label", s.label) for j, s in enumerate(scene.series)]
    out += [(f"simulated[{k}].label", m.label) for k, m in enumerate(getattr(scene, "simulated", []))]
    out += [(f"trajectories[{k}].label", t.label) for k, t in enumerate(getattr(scene, "trajectories", []))]
    return [(w, t) for w, t in out if t]


def _bad_label(scene):
    """(where, label, parser message) of the first label mathtext cannot parse, or None."""
    from matplotlib.mathtext import MathTextParser
    parser = MathTextParser("path")
    for where, text in _labels(scene):
        if text.count("$") < 2:
            continue
        try:
            parser.parse(text)
        except (ValueError, RecursionError) as exc:
            first = " ".join(str(exc).split("\n")[-1].split()) or type(exc).__name__
            return where, text, first
    return None


def _draw_inset(ax, inset, alpha, columns, scene, i):
    sa, sb = scene.series[inset.a], scene.series[inset.b]
    d = scene.panels[i].d
    y = np.asarray(columns[sa.column_for(d)], float) - np.asarray(columns[sb.column_for(d)], float)
    sub = ax.inset_axes(list(inset.bounds))
    x, y = break_at_poles(alpha, y)
    style = {**DEFAULT_STYLES[sa.model], **sa.style}
    sub.plot(x, y, **{k: v for k, v in style.items() if k in ("color", "linestyle", "linewidth")})
    sub.axhline(0.0, color="0.6", linewidth=0.5)
    sub.tick_params(labelsize="x-small")
    if scene.xlim:
        sub.set_xlim(*scene.xlim)
    if inset.label:
        sub.set_title(inset.label, fontsize="x-small")


_PARSER = []


def _mathtext_parser():
    if not _PARSER:
        from matplotlib.mathtext import MathTextParser
        _PARSER.append(MathTextParser("path"))   # what RendererAgg makes for itself
    return _PARSER[0]


PNG_COMPRESS_LEVEL = 3     # zlib level 3: about half level 6's time; with filter 0 the nine PNGs are 5 % smaller than PIL's at 3


def _png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_encode(rgba, dpi):
    """PNG bytes of the 8-bit RGBA image ``rgba`` (rows top first) at ``dpi``: the chunks matplotlib's savefig
    writes (IHDR, tEXt Software, pHYs, IDAT, IEND), every row with PNG filter 0 (none), zlib level
    :data:`PNG_COMPRESS_LEVEL`.

    PIL's encoder chooses a filter for each row by trying all five, which took ~10 % of ``plot all``'s
    drawing; on these mostly white figures filter 0 compresses as well (within ~3 %) in half the time.
    tests/test_png_writer.py decodes the result with PIL and compares pixels, dpi and the Software text."""
    import matplotlib
    rgba = np.asarray(rgba)
    if rgba.dtype != np.uint8 or rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ValueError(f"png_encode: an 8-bit RGBA image (h, w, 4) of uint8 is required, got {rgba.dtype} "
                         f"of shape {rgba.shape}")
    h, w, _ = rgba.shape
    rows = np.zeros((h, 4 * w + 1), dtype=np.uint8)       # a leading 0 (filter none) on every row
    rows[:, 1:] = rgba.reshape(h, 4 * w)
    per_metre = int(dpi / 0.0254 + 0.5)
    software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/".encode("latin-1")
    return b"".join([b"\x89PNG\r\n\x1a\n",
                     _png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)),
                     _png_chunk(b"tEXt", b"Software\x00" + software),
                     _png_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
                     _png_chunk(b"IDAT", zlib.compress(rows, PNG_COMPRESS_LEVEL)),
                     _png_chunk(b"IEND", b"")])


def spines_without_ticks(fig):
    """Let the layout skip each spine's tick update where every tick of the axes points in.

    A spine's extent takes in its axis's ticks only where they point out of the axes; with every tick
    (major and minor, of both axes) pointing in, as the style sets, it is the spine's own, so the layout
    need not update an axis's ticks for each of its spines (four per axes and layout pass: 14 % of plot
    all's drawing; the same pixels, tested). Axes with a tick pointing out (tick_params) keep theirs."""
    for ax in fig.axes:
        ticks = [t for axis in (ax.xaxis, ax.yaxis) for t in (axis.get_major_ticks(1)[0], axis.get_minor_ticks(1)[0])]
        if all(t.get_tickdir() == "in" for t in ticks):
            for spine in ax.spines.values():
                spine.register_axis(None)


def _write_png(fig, buf):
    """``fig.savefig(buf, format="png")`` at the style's dpi, pixel for pixel, in one pass over the artists
    instead of two: savefig runs the constrained layout in a drawing pass of its own (rendering disabled, every
    tick and label still laid out) and then draws again; the Agg canvas's draw runs the layout and draws once.
    About a quarter of the drawing time of ``plot all``; tests/test_png_writer.py checks the pixels against savefig's."""
    fig.set_dpi(RC["savefig.dpi"])
    spines_without_ticks(fig)
    mark_minor_ticks(fig)        # minor ticks as marks, not one Tick each (a fifth of the drawing; the same pixels)
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    # every Agg renderer brings its own MathTextParser, whose parse cache is then per figure: one parser for
    # the whole process lets the figures share the parses of their common labels (a pyparsing parse costs
    # ~10 ms; plot all parses ~60 labels). The parses are read-only images: the same pixels, tested.
    canvas.get_renderer().mathtext_parser = _mathtext_parser()
    canvas.draw()
    buf.write(png_encode(np.asarray(canvas.buffer_rgba()), fig.dpi))


def png_bytes(scene, columns, draw=None):
    """The PNG of ``scene`` drawn from ``columns`` by ``draw`` (default :func:`render`, a kind: alpha figure;
    :func:`imm_ns.figures.kinds.png_bytes` passes each kind's own); a label matplotlib cannot typeset is an InputError.

    matplotlib's warnings while drawing are held back: shown if the figure is drawn, dropped if it is
    not (the error is then the one line). A figure too small for its panels and labels (constrained
    layout collapsing, which can also make matplotlib spin for minutes) is an error, not a warning.
    """
    where = f"{scene.source}: cannot draw the figure"
    with warnings.catch_warnings(record=True) as held:
        warnings.filterwarnings("error", message="constrained_layout not applied", category=UserWarning)
        try:
            fig = (render if draw is None else draw)(scene, columns)
            buf = io.BytesIO()
            with rc_context(RC):
                _write_png(fig, buf)
        except UserWarning:
            w, h = scene.figsize or (3.4 * len(scene.panels), 2.9)
            n = len(scene.series) + len(scene.simulated)
            raise InputError(f"{where}: the figure ({w:g} x {h:g} in) is too small for its {len(scene.panels)} "
                             f"panel(s), labels and legend ({n} entries); allowed: a larger figsize, shorter "
                             "labels or fewer series") from None
        except ValueError as exc:
            bad = _bad_label(scene)
            if bad:
                raise InputError(f"{scene.source}: {bad[0]}: {bad[1]!r} is not valid mathtext "
                                 f"({bad[2]}); allowed: plain text or matplotlib mathtext ($...$)") from None
            msg = " ".join(str(exc).split())
            raise InputError(f"{where} (check labels and styles): {msg}") from None
        except RecursionError:          # mathtext parses nested groups recursively
            raise InputError(f"{where}: a label nests too deeply for mathtext; allowed: fewer nested braces") from None
    for w in held:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return buf.getvalue()
