"""draw._write_png draws a figure once (layout and drawing in one pass) where savefig draws twice, and lets the
layout skip the ticks of each spine (they point in), and draws minor ticks as marks (figures.minor_ticks) instead of
matplotlib's Tick objects: the PNG must be savefig's of the untouched figure, pixel for pixel, at the same size and
dpi, for every shipped figure (the alpha, unsteady and sonine kinds)."""
import io

import numpy as np
import pytest
from matplotlib import rc_context
from PIL import Image

from imm_ns.figures import draw
from imm_ns.figures.kinds import builtin_names, evaluate, load_builtin, renderer
from imm_ns.figures.records import format_csv, parse_csv
from imm_ns.figures.style import RC


def _figure(name):
    scene = load_builtin(name)
    columns = parse_csv(format_csv(*evaluate(scene, sim="cache", cache=None)))[0]
    return renderer(scene)(scene, columns)


@pytest.mark.parametrize("name", builtin_names())
def test_one_pass_png_is_savefigs(name):
    ref, out = io.BytesIO(), io.BytesIO()
    with rc_context(RC):
        _figure(name).savefig(ref, format="png")
        draw._write_png(_figure(name), out)
    a, b = Image.open(ref), Image.open(out)
    assert a.size == b.size
    assert np.allclose(a.info["dpi"], RC["savefig.dpi"]) and np.allclose(b.info["dpi"], RC["savefig.dpi"])
    assert b.info["Software"] == a.info["Software"]
    pa, pb = np.asarray(a), np.asarray(b)
    assert pa.shape == pb.shape
    assert np.array_equal(pa, pb), f"{np.sum(np.any(pa != pb, axis=-1))} pixels differ"


def _synthetic(case):
    """A small figure of the package's style with minor ticks in one of several arrangements."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(4, 3), layout="constrained")
    if case == "twinx":                          # the twin's hidden x axis shares the locator of the first
        ax = fig.subplots()
        ax.plot([0, 1], [0, 1])
        ax.minorticks_on()
        twin = ax.twinx()
        twin.plot([0, 1], [1, 3])
        twin.minorticks_on()
        return fig
    axes = fig.subplots(2, 1, sharex=(case in ("sharex", "sharex_grid_one")), squeeze=False)[:, 0]
    for k, ax in enumerate(axes):
        x = np.linspace(0.013, 0.97, 50)
        ax.plot(x, (k + 1) * x**2 + 0.1, color="C0")
        if case == "ylog":
            ax.set_yscale("log")
        if case in ("xlog", "xlog_narrow"):
            ax.set_xscale("log")
        if case == "xlog_narrow":               # less than a decade: the log formatter labels minor ticks
            ax.set_xlim(0.2, 0.9)
        ax.minorticks_on()
        if case == "styled":        # long major ticks from the corners cross the red minor ones: the order shows
            ax.tick_params(which="minor", length=6, width=1.5, color="red")
            ax.tick_params(which="major", length=30)
            ax.set_xlim(0, 1)
            ax.set_ylim(0, 2.5)
        if case == "grid" or (case == "sharex_grid_one" and k == 0):
            ax.grid(which="minor", color="0.8")
        ax.set_xlabel("x label")
        ax.set_ylabel("y label")
        kw = {"hidden_x": None, "axis_off": None, "minor_pad": {"which": "minor", "pad": 25},
              "major_labels_hidden": {"which": "major", "labelbottom": False},
              "minor_out": {"which": "minor", "direction": "out", "length": 12}}
        if case == "hidden_x":
            ax.xaxis.set_visible(False)
        elif case == "axis_off":
            ax.set_axis_off()
        elif kw.get(case):
            ax.tick_params(**kw[case])
    return fig


@pytest.mark.parametrize("case,replaced", [("plain", 4), ("sharex", 4), ("ylog", 4), ("xlog", 4), ("xlog_narrow", 2),
                                           ("styled", 4), ("grid", 0), ("sharex_grid_one", 1), ("twinx", 2),
                                           ("hidden_x", 2), ("axis_off", 0), ("minor_pad", 0),
                                           ("major_labels_hidden", 2), ("minor_out", 0)])
def test_minor_tick_marks_are_the_ticks_pixels(case, replaced):
    """Minor ticks drawn as marks (figures.minor_ticks) give matplotlib's own ticks' pixels: shared axes,
    log axes, only one axis of an axes replaced (the other's minor Ticks stay, and the drawing order x,
    x minor, y, y minor holds), ticks styled by tick_params (red, longer: the blending order shows); a minor grid
    keeps matplotlib's Ticks, and so does a log axis showing less than a decade (its minor ticks are
    labelled: the labels are there, pixel for pixel). Found by review, each once a pixel difference: a
    hidden axis or axes (nothing drawn), a shared axis of which one member has a minor grid or is a twin's
    hidden axis (the whole shared group keeps its Ticks), and tick_params under which the empty minor
    labels' boxes move the axis label (a larger minor pad, hidden major labels, minor ticks pointing out)."""
    from imm_ns.figures.minor_ticks import mark_minor_ticks
    ref, out = io.BytesIO(), io.BytesIO()
    with rc_context(RC):
        _synthetic(case).savefig(ref, format="png")
        fig = _synthetic(case)
        draw.spines_without_ticks(fig)           # as draw._write_png does
        assert mark_minor_ticks(fig) == replaced
        fig.canvas.draw()
        fig.savefig(out, format="png")
    pa, pb = np.asarray(Image.open(ref)), np.asarray(Image.open(out))
    assert pa.shape == pb.shape
    assert np.array_equal(pa, pb), f"{np.sum(np.any(pa != pb, axis=-1))} pixels differ"


@pytest.mark.parametrize("name,per_axes", [("fig3", 2), ("fig9", 2), ("fig8", None)])
def test_minor_ticks_are_marks_in_shipped_figures(name, per_axes):
    """The shipped alpha, sonine and unsteady figures do get their minor ticks as marks (the pixel test above
    is then a test of them): both axes of every alpha and sonine panel; in Fig. 8 every log axis (its four
    xi* axes and the three log y axes; its linear a2 axis has no minor ticks); no axis builds more than the
    one template minor Tick."""
    from imm_ns.figures.minor_ticks import MinorTickMarks
    fig = _figure(name)
    with rc_context(RC):
        draw._write_png(fig, io.BytesIO())
    marks = [a for ax in fig.axes for a in ax.get_children() if isinstance(a, MinorTickMarks)]
    if per_axes:
        assert len(marks) == per_axes * len(fig.axes)
    else:
        logs = [axis for ax in fig.axes for axis in (ax.xaxis, ax.yaxis) if axis.get_scale() == "log"]
        assert len(logs) == 7 and sorted(map(id, logs)) == sorted(id(m.axis) for m in marks)
    assert all(len(m.locations()) >= 5 for m in marks)
    assert max(len(axis.minorTicks) for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)) <= 1


def test_png_encoder_round_trip():
    """draw.png_encode against PIL's decoder: random pixels (every byte value, odd sizes, a strided view),
    a one-pixel image, the dpi; anything but an (h, w, 4) uint8 array is an error."""
    rng = np.random.default_rng(7)
    for shape in [(37, 53, 4), (1, 1, 4), (300, 7, 4)]:
        img = rng.integers(0, 256, size=shape, dtype=np.uint8)
        out = Image.open(io.BytesIO(draw.png_encode(img, 150)))
        assert out.mode == "RGBA" and np.allclose(out.info["dpi"], 150, rtol=1e-4)
        assert np.array_equal(np.asarray(out), img)
    for bad in (np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4, 4), float), np.zeros((4, 4), np.uint8)):
        with pytest.raises(ValueError, match="RGBA"):
            draw.png_encode(bad, 100)
    strided = rng.integers(0, 256, size=(20, 30, 4), dtype=np.uint8)[::2, ::3]      # not contiguous
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(draw.png_encode(strided, 72)))), strided)
