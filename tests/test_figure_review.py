"""What a referee sees in the PNGs, checked on the drawn figures (matplotlib objects, from the golden CSVs):
legends with a background that nothing runs through, DSMC symbols of two series apart, an off-scale point
drawn at the edge with its value, Fig. 7's and Fig. 8's notes, ranges and markers, and the accuracy plots'
labels and time axes. Each test failed on the drawing code before these fixes (commit 16e40af)."""
from __future__ import annotations

import dataclasses
import itertools
import shutil
from pathlib import Path

import numpy as np
import pytest

from imm_ns.errors import InputError
from imm_ns.figures.records import read_csv
from imm_ns.figures.kinds import load_builtin
from imm_ns.figures.kinds import parse_config
from imm_ns.studies.golden import SHIPPED_GOLDEN as GOLDEN

ALPHA_FIGURES = ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6")
FIGURES = Path(__file__).resolve().parents[1] / "figures"


def drawn(name, columns=None, scene=None):
    """(figure, scene) of a shipped figure drawn from its golden CSV, laid out as when saved."""
    from imm_ns.figures.kinds import renderer
    scene = scene or load_builtin(name)
    columns = columns if columns is not None else read_csv(GOLDEN / f"{name}.csv")[0]
    fig = renderer(scene)(scene, columns)
    fig.draw_without_rendering()
    return fig, scene


def legends(fig):
    return [lg for lg in [*fig.legends, *(ax.get_legend() for ax in fig.axes)] if lg is not None]


def data_lines(ax):
    """Curves and DSMC symbols of ``ax`` in data coordinates (not guides such as axvline)."""
    return [ln for ln in ax.get_lines() if ln.get_transform() == ax.transData and len(ln.get_xdata()) > 0]


def points_px(line, dense=True):
    """Display coordinates of a line's vertices, densified along the line (a segment may cross a box
    with both ends outside it)."""
    xy = line.get_transform().transform(np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if not dense or line.get_linestyle() in ("None", "none", "") or len(xy) < 2:
        return xy
    t = np.linspace(0, 1, 20)[:, None, None]
    return (xy[:-1] * (1 - t) + xy[1:] * t).reshape(-1, 2)


@pytest.mark.parametrize("name", ALPHA_FIGURES + ("fig7", "fig8", "fig9"))
def test_legends_have_an_opaque_background(name):
    fig, _ = drawn(name)
    assert legends(fig)
    for lg in legends(fig):
        assert lg.get_frame_on() and lg.get_frame().get_alpha() >= 0.8 and lg.get_frame().get_facecolor()[:3] == (1, 1, 1)


@pytest.mark.parametrize("name", ALPHA_FIGURES + ("fig7", "fig8", "fig9"))
def test_no_curve_or_symbol_runs_through_a_legend(name):
    """Fig. 2(a): the IMM curve crossed the legend's entries; with an opaque background a legend must not
    cover a curve or a DSMC symbol either (Fig. 6(a)'s legend hid the IMM point at alpha = 0.4)."""
    fig, _ = drawn(name)
    for lg in legends(fig):
        box = lg.get_window_extent()
        for ax in fig.axes:
            for ln in data_lines(ax):
                xy = points_px(ln)
                inside = (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
                assert not inside.any(), f"{name}: {ln.get_label()!r} runs through the legend"
            for label, boxes in footprints(ax).items():          # a DSMC symbol with its error bar
                for x0, x1, y0, y1 in boxes:
                    gap = 1.5 * fig.dpi / 72                          # a visible gap, as between symbols
                    assert x1 + gap <= box.x0 or x0 - gap >= box.x1 or y1 + gap <= box.y0 or y0 - gap >= box.y1, \
                        f"{name}: {label} under or against the legend"


def footprints(ax):
    """{series label: [(x0, x1, y0, y1)] in px}: each DSMC symbol with its error bar and caps."""
    px = ax.figure.dpi / 72
    out = {}
    for c in ax.containers:
        line, caps, bars = c.lines
        if len(line.get_xdata()) == 0:
            continue
        xy = points_px(line, dense=False)
        half = max(line.get_markersize() / 2, caps[0].get_markersize() / 2 if caps else 0) * px + line.get_markeredgewidth() * px / 2
        seg = [ax.transData.transform(np.asarray(sg, float)) for sg in bars[0].get_segments()] if bars else []
        boxes = []
        for k, (x, y) in enumerate(xy):
            y0, y1 = (min(seg[k][:, 1]), max(seg[k][:, 1])) if seg else (y, y)
            boxes.append((x - half, x + half, min(y0, y - half), max(y1, y + half)))
        out[c.get_label()] = boxes
    return out


@pytest.mark.parametrize("name", ALPHA_FIGURES)
def test_dsmc_symbols_of_two_series_do_not_overlap(name):
    """Figs. 5(b), 6(a) at alpha = 0.6 and 6(b) at 0.4 (and 3(b) at 0.8): the IMM and IHS symbols, error
    bars included, overlapped; they must be apart horizontally or vertically by a visible gap (1.5 pt)."""
    fig, scene = drawn(name)
    gap = 1.5 * fig.dpi / 72
    for ax in fig.axes[: len(scene.panels)]:
        for (la, a), (lb, b) in itertools.combinations(footprints(ax).items(), 2):
            for p, q in itertools.product(a, b):
                apart = p[1] + gap <= q[0] or q[1] + gap <= p[0] or p[3] + gap <= q[2] or q[3] + gap <= p[2]
                assert apart, f"{name}: {la} and {lb} overlap at x = {p[0]:.0f} px"


def test_the_alpha_offset_moves_the_symbols_only():
    """Fig. 5: symbols drawn at alpha -+ 0.02, the CSV's alpha column and DSMC values untouched."""
    fig, scene = drawn("fig5")
    cols = read_csv(GOLDEN / "fig5.csv")[0]
    ax = fig.axes[1]
    for c, m in zip(ax.containers, scene.simulated):
        x = np.asarray(c.lines[0].get_xdata(), float)
        stem = f"mu_dsmc_{m.model}_d3"
        ok = np.isfinite(cols[stem])
        np.testing.assert_allclose(x, cols["alpha"][ok] + m.alpha_offset, atol=1e-15)
        np.testing.assert_allclose(c.lines[0].get_ydata(), cols[stem][ok])
    assert sorted(m.alpha_offset for m in scene.simulated) == [-0.02, 0.02]
    np.testing.assert_allclose(cols["alpha"], np.linspace(0, 1, 201), atol=1e-15)


def clipped(ax):
    return [t.get_text() for t in ax.texts if t.get_gid() == "clipped DSMC point"]


def test_an_off_scale_dsmc_point_is_drawn_on_the_edge_with_its_value():
    """A DSMC point outside a panel's ylim (the old Fig. 6(b) IHS alpha = 0.8 point, -0.011 +- 0.008, doubled the
    axis) is drawn at the edge with its value written out; with a range that holds it, it is an ordinary
    symbol again. The shipped Fig. 6 has no such point: every DSMC value lies inside its panel."""
    cols = read_csv(GOLDEN / "fig6.csv")[0]
    fig, scene = drawn("fig6", cols)
    for ax in fig.axes[:2]:
        assert clipped(ax) == []
    k = int(np.flatnonzero(np.isclose(cols["alpha"], 0.8))[0])
    cols = {c: v.copy() for c, v in cols.items()}
    cols["eD_dsmc_ihs_d3"][k], cols["eD_dsmc_ihs_d3_err"][k] = -0.011, 0.008
    narrow = load_builtin("fig6")
    narrow = dataclasses.replace(narrow, panels=(narrow.panels[0],
                                                 dataclasses.replace(narrow.panels[1], ylim=(-0.008, 0.0225))))
    fig, _ = drawn("fig6", cols, narrow)
    assert clipped(fig.axes[1]) == ["\u22120.011 $\\pm$ 0.008"]
    wide = dataclasses.replace(narrow, panels=(narrow.panels[0], dataclasses.replace(narrow.panels[1], ylim=(-0.025, 0.025))))
    fig, _ = drawn("fig6", cols, wide)
    assert clipped(fig.axes[1]) == []


@pytest.mark.parametrize("change,needle", [
    ({"simulated": [{"model": "imm", "alpha": [0.5], "alpha_offset": 0.5}]}, "alpha_offset: expected a number in [-0.05, 0.05]"),
    ({"simulated": [{"model": "imm", "alpha": [0.5], "alpha_offset": "left"}]}, "alpha_offset"),
    ({"panels": [{"d": 3, "note": 3}]}, "panels[0].note: expected a string"),
    ({"panels": [{"d": 3, "note": "x", "note_at": [5, 0]}]}, "panels[0].note_at: expected [x, y] in axes fractions"),
    ({"axes": {"legend": "outside left"}}, "axes.legend: unknown location 'outside left'; allowed:"),
])
def test_drawing_options_are_checked_in_one_line(change, needle):
    base = {"figure": "t", "params": {"q": 0.5, "beta": 0.5, "xi": 0.62}, "alpha": {"start": 0, "stop": 1, "num": 11},
            "panels": [{"d": 3}], "series": [{"model": "imm", "quantity": "a2"}]}
    with pytest.raises(InputError) as exc:
        parse_config({**base, **change}, "t.yaml")
    assert needle in str(exc.value) and "\n" not in str(exc.value)


# --- Figs. 7 and 8 ------------------------------------------------------------------------------------

def steady_markers(ax):
    """Steady-value markers: single-point marker lines at xi*/xi*_s = 1 (not DSMC)."""
    dsmc = {id(c.lines[0]) for c in ax.containers}
    out = []
    for ln in ax.get_lines():
        if id(ln) in dsmc or ln.get_linestyle() not in ("None", "none", "") or list(ln.get_xdata()) != [1.0]:
            continue
        out.append((points_px(ln, dense=False)[0], ln.get_markersize() * ax.figure.dpi / 72,
                    ln.get_markerfacecolor() not in ("white", "none", (1.0, 1.0, 1.0, 1.0))))
    return out


def test_fig7_dsmc_symbols_leave_each_other_and_the_steady_circles_visible():
    """The T(0)/T_s = 0.05 squares formed a black band at xi*/xi*_s ~ 1-3 over the steady circle: no drawn
    DSMC symbol may now lie within a symbol of another or of a steady marker; the CSV keeps every point."""
    fig, scene = drawn("fig7")
    ax = fig.axes[0]
    pts, size = [], 0.0
    for c in ax.containers:
        ln = c.lines[0]
        xy = points_px(ln, dense=False)
        lo, hi = ax.get_window_extent().x0, ax.get_window_extent().x1
        pts.append(xy[(xy[:, 0] >= lo) & (xy[:, 0] <= hi)])
        size = max(size, ln.get_markersize() * fig.dpi / 72)
    allp = np.concatenate(pts)
    d = np.max(np.abs(allp[:, None] - allp[None]), axis=2) + np.eye(len(allp)) * 1e9
    assert d.min() >= size, f"two DSMC symbols {d.min():.1f} px apart (symbol {size:.1f} px)"
    for xy, s, _ in steady_markers(ax):
        assert np.max(np.abs(allp - xy), axis=1).min() >= 0.5 * (s + size), "a DSMC symbol covers a steady marker"
    # the figure says the symbols are a subset, and how many; the CSV holds all 60 per transient
    note = [t.get_text() for t in ax.texts if "symbols drawn" in t.get_text()]
    assert note and f"DSMC: {len(allp)} of the 99 symbols drawn" in note[0]
    cols = read_csv(GOLDEN / "fig7.csv")[0]
    assert all(np.isfinite(cols[f"dsmc_d3_theta0.5_T{T:g}_a2"]).sum() == 60 for T in (0.05, 20, 100))


def test_fig7_one_legend_entry_says_it_stands_for_eight_trajectories():
    fig, _ = drawn("fig7")
    texts = [t.get_text() for t in legends(fig)[0].get_texts()]
    grey = [t for t in texts if t.startswith("moment equations")]
    assert len(grey) == 1 and "8 trajectories" in grey[0]
    assert sum(1 for ln in fig.axes[0].get_lines() if ln.get_color() == "0.55") == 8


def test_fig7_error_bar_note_follows_the_data_both_ways():
    """Like Fig. 1: the note appears when every drawn DSMC error bar is below half a symbol, and only then
    (the shipped transients: T(0)/T_s = 100 has bars of 0.003, visible, so no note)."""
    cols = read_csv(GOLDEN / "fig7.csv")[0]

    def note(scale):
        c = {k: (np.asarray(v) * scale if k.endswith("_a2_err") else v) for k, v in cols.items()}
        fig, _ = drawn("fig7", c)
        return any("error bars are smaller" in t.get_text() for t in fig.axes[0].texts)
    assert note(0.05) and not note(10.0)
    fig, _ = drawn("fig7", cols)
    ax = fig.axes[0]
    per_px = np.ptp(ax.get_ylim()) / ax.get_window_extent().height
    bars = [np.ptp(np.asarray(sg)[:, 1]) / 2 for c in ax.containers for sg in c.lines[2][0].get_segments()]
    half = 0.5 * ax.containers[0].lines[0].get_markersize() * fig.dpi / 72
    assert note(1.0) == (max(bars) / per_px < half)


def test_fig7_y_range_fits_what_is_drawn_inside_the_x_range():
    """The y-range ran from -0.12 to 0.32 (the trajectories' starts, outside the x-range): now it is the
    range of the curves, trajectories and DSMC bars inside the x-range, plus a small margin."""
    fig, _ = drawn("fig7")
    ax = fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    vals = []
    for ln in data_lines(ax):
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        ok = (x >= x0) & (x <= x1) & np.isfinite(y)
        vals.append(y[ok])
    v = np.concatenate(vals)
    span = v.max() - v.min()
    assert y0 <= v.min() and y1 >= v.max()
    assert y0 >= v.min() - 0.1 * span and y1 <= v.max() + 0.1 * span


def figure_text(fig):
    return " ".join([t.get_text() for t in fig.texts] + ([fig._suptitle.get_text()] if fig._suptitle else [])
                    + [t.get_text() for ax in fig.axes for t in ax.texts])


def test_fig8_states_alpha_q_and_theta():
    fig, scene = drawn("fig8")
    text = figure_text(fig)
    for needle in (r"\alpha=1/2", "q=1/2", r"\theta=0.5"):
        assert needle in text, (needle, text)


def test_fig8_steady_markers_of_d2_and_d3_are_told_apart():
    """Panels (b), (c): the two steady circles coincided. Two steady markers must be a symbol apart, or one
    a filled dot small enough to show inside the other's open circle; the legend shows each marker."""
    fig, scene = drawn("fig8")
    for ax in fig.axes[:4]:
        ms = steady_markers(ax)
        assert len(ms) == 2
        (pa, sa, fa), (pb, sb, fb) = ms
        apart = np.max(np.abs(pa - pb)) >= 0.5 * (sa + sb)
        nested = fa != fb and min(sa, sb) <= 0.75 * max(sa, sb)
        assert apart or nested, ax.get_ylabel()
    handles = legends(fig)[0].legend_handles
    assert len({(h.get_marker(), h.get_markersize(), str(h.get_markerfacecolor())) for h in handles}) == 2


@pytest.mark.parametrize("panel", [2, 3])
def test_fig8_mu_and_eD_above_the_steady_point_are_visible(panel):
    """mu* and e_D* fall by 4-5 decades above xi*_s: on a linear axis they lay flat on zero. Drawn for
    xi*/xi*_s in [2, 20], each curve must cover at least a fifth of the panel's height."""
    fig, _ = drawn("fig8")
    ax = fig.axes[panel]
    h = ax.get_window_extent().height
    for ln in data_lines(ax):
        x = np.asarray(ln.get_xdata(), float)
        if len(x) < 10:
            continue
        y = np.asarray(ln.get_ydata(), float)
        sel = (x >= 2) & (x <= 20) & np.isfinite(y)
        py = ax.transData.transform(np.column_stack([x[sel], y[sel]]))[:, 1]
        assert np.ptp(py) >= 0.2 * h, ax.get_ylabel()


# --- the accuracy plots (imm-ns accuracy --replot, from the committed CSVs) -----------------------------

@pytest.fixture
def accuracy_figures(tmp_path, monkeypatch):
    """{png name: Figure} of `imm-ns accuracy --replot` on a copy of figures/ (the figures caught at savefig)."""
    from matplotlib.figure import Figure

    from imm_ns.studies.accuracy import replot
    for name in ("accuracy_dsmc.csv", "accuracy_numerics.csv"):
        shutil.copy(FIGURES / name, tmp_path / name)
    caught = {}
    save = Figure.savefig

    def catch(self, fname, *a, **k):
        caught[Path(str(fname)).name] = self
        return save(self, fname, *a, **k)
    monkeypatch.setattr(Figure, "savefig", catch)
    replot(tmp_path)
    return caught


def test_accuracy_numerics_y_label_is_whole_once_and_clear_of_the_legend(accuracy_figures):
    """The y-label was clipped at the figure's edge, repeated beside the right panel over the left one,
    and ran into the legend."""
    fig = accuracy_figures["accuracy_numerics.png"]
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    labels = [ax.yaxis.label for ax in fig.axes if ax.yaxis.label.get_text()]
    assert len(labels) == 1
    box, page = labels[0].get_window_extent(r), fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1
    for lg in fig.legends:
        assert not box.overlaps(lg.get_window_extent(r))
    for ax in fig.axes:
        assert not box.overlaps(ax.get_window_extent(r)), "the label runs over a panel"


def test_accuracy_dsmc_shows_cpu_and_wall_time(accuracy_figures):
    """The README says CPU and wall time; the PNG had CPU time only. Now one row each, drawn from the
    CSV's cpu_s and wall_s columns."""
    import csv
    fig = accuracy_figures["accuracy_dsmc.png"]
    xlabels = [ax.get_xlabel() for ax in fig.axes]
    assert xlabels.count("CPU time (s)") == 3 and xlabels.count("wall time (s)") == 3
    rows = list(csv.DictReader((FIGURES / "accuracy_dsmc.csv").open()))
    for clock, label in (("cpu_s", "CPU time (s)"), ("wall_s", "wall time (s)")):
        want = {float(r[clock]) for r in rows}
        got = {float(x) for ax in fig.axes if ax.get_xlabel() == label for ln in ax.get_lines()
               if ln.get_linestyle() != ":" for x in ln.get_xdata()}
        assert got == want, clock
