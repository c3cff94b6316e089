"""draw._write_png draws a figure once (layout and drawing in one pass) where savefig draws twice, and lets the
layout skip the ticks of each spine (they point in): the PNG must be savefig's of the untouched figure, pixel for
pixel, at the same size and dpi, for every shipped figure (the alpha, unsteady and sonine kinds)."""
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
    pa, pb = np.asarray(a), np.asarray(b)
    assert pa.shape == pb.shape
    assert np.array_equal(pa, pb), f"{np.sum(np.any(pa != pb, axis=-1))} pixels differ"
