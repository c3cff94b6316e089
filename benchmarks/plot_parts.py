"""What each of plot all's savings is worth, each measured against its own "before" in the same process.

    python benchmarks/plot_parts.py [--rounds 8]

The nine shipped figures are computed once; then, for ``--rounds`` rounds, all nine are drawn to PNG with
and without each saving, alternately (CPU time of this process; medians of the per-round ratios, which a
machine whose speed drifts within minutes disturbs less than either time alone):

- minor ticks as marks (``figures.minor_ticks``) against matplotlib's own minor Ticks;
- the cyclic collector at plot's thresholds (``cli.plot.DRAWING_GC_THRESHOLDS``) against Python's defaults;
- the PNG encoder ``draw.png_encode`` against PIL's (``matplotlib.image.imsave`` at the same zlib level), on
  the nine figures' rendered pixels;

and, as whole processes (wall time, medians), ``import numpy, scipy.integrate`` against ``import numpy``:
the import that ``imm_ns.unsteady.dop853`` spares Fig. 7's process. Last, what is left of one kind: the
mathtext parses of one drawing of all nine (count, and CPU time).
"""
import argparse
import gc
import io
import os
import signal
import statistics
import subprocess
import sys
import time


def _cpu(fn):
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _interrupted(signum, frame):
    # Ctrl-C: leave at once, quietly. The default KeyboardInterrupt can land inside one of matplotlib's weakref
    # callbacks, where Python prints it as an ignored exception and goes on drawing.
    sys.stderr.write("plot_parts: interrupted\n")
    sys.stderr.flush()
    os._exit(130)


def main(argv=None):
    signal.signal(signal.SIGINT, _interrupted)
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=8)
    a = ap.parse_args(argv)
    import numpy as np
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.image import imsave

    import imm_ns.figures.draw as draw
    from imm_ns.cli.plot import DRAWING_GC_THRESHOLDS
    from imm_ns.figures.kinds import builtin_names, evaluate, load_builtin, png_bytes, renderer
    from imm_ns.figures.records import format_csv, parse_csv
    from imm_ns.figures.style import RC

    figures = []
    for name in builtin_names():
        scene = load_builtin(name)
        figures.append((scene, parse_csv(format_csv(*evaluate(scene, sim="cache", cache=None)))[0]))
    png_bytes(*figures[0])                                   # imports and first-use caches
    real_marks, defaults = draw.mark_minor_ticks, gc.get_threshold()

    def draw_all():
        for scene, columns in figures:
            png_bytes(scene, columns)

    def marks(on):
        draw.mark_minor_ticks = real_marks if on else (lambda fig: 0)

    def collector(on):
        gc.set_threshold(*(DRAWING_GC_THRESHOLDS if on else defaults))

    pixels = []
    with rc_context(RC):
        for scene, columns in figures:
            fig = renderer(scene)(scene, columns)
            fig.set_dpi(RC["savefig.dpi"])
            canvas = FigureCanvasAgg(fig)
            canvas.draw()
            pixels.append(np.asarray(canvas.buffer_rgba()).copy())

    def encode(ours):
        for p in pixels:
            if ours:
                draw.png_encode(p, 200)
            else:
                imsave(io.BytesIO(), p, format="png", dpi=200, pil_kwargs={"compress_level": draw.PNG_COMPRESS_LEVEL})

    rows = []
    for what, toggle, work in (("minor ticks as marks, drawing all nine", marks, draw_all),
                               ("collector at plot's thresholds, drawing all nine", collector, draw_all),
                               ("draw.png_encode against PIL, encoding all nine", None, None)):
        before, after = [], []
        for _ in range(a.rounds):
            for on in (False, True):
                if toggle is None:
                    t = _cpu(lambda: encode(on))
                else:
                    toggle(on)
                    t = _cpu(work)
                    toggle(True if toggle is marks else False)
                (after if on else before).append(t)
        marks(True)
        collector(False)
        ratio = statistics.median(x / y for x, y in zip(after, before))
        rows.append((what, statistics.median(before), statistics.median(after), ratio))

    # what is left: the mathtext parses of one drawing of all nine from a fresh shared parser
    import matplotlib.mathtext as mathtext
    parse, spent = mathtext.MathTextParser._parse_cached, []

    def timed(self, *args):
        t0 = time.process_time()
        out = parse(self, *args)
        spent.append(time.process_time() - t0)
        return out
    draw._PARSER.clear()
    mathtext.MathTextParser._parse_cached = timed
    try:
        draw_all()
    finally:
        mathtext.MathTextParser._parse_cached = parse
    misses = [t for t in spent if t > 5e-4]          # a cache hit costs microseconds

    def wall(code):
        ts = []
        for _ in range(a.rounds):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True)
            ts.append(time.perf_counter() - t0)
        return statistics.median(ts)
    np_only, with_scipy = wall("import numpy"), wall("import numpy, scipy.integrate")

    print("| saving | before (CPU s) | after (CPU s) | median ratio of rounds |")
    print("|---|---|---|---|")
    for what, b, t, r in rows:
        print(f"| {what} | {b:.3f} | {t:.3f} | {r:.2f} |")
    print(f"\nimport scipy.integrate (whole process, wall, medians): {with_scipy - np_only:.3f} s beyond "
          f"import numpy ({with_scipy:.3f} s against {np_only:.3f} s)")
    print(f"mathtext, one drawing of all nine from a fresh parser: {len(spent)} parse calls, {len(misses)} of them "
          f"parsed (not cached), {sum(spent):.3f} s of CPU")


if __name__ == "__main__":
    main()
