"""`imm-ns plot all` against `python -c "import matplotlib.pyplot"`, interleaved (issue 17 item 14).

    python benchmarks/plot_all_ratio.py [--runs 7] [--workers N] [--against REV]

Runs the two whole processes alternately ``--runs`` times (wall time; figures into a temporary folder)
and prints both medians and their ratio (target: at most 5). Interleaving matters on a shared machine
whose speed drifts by tens of per cent within minutes: benchmarks/run.py times each once in a block.

Both sides start from compiled bytecode, as after ``pip install``: matplotlib's modules are compiled at
install; an editable install's sources are compiled on first import and, where PYTHONDONTWRITEBYTECODE is
set (this project's shared machines), on every import (~0.1 s per process for imm-ns's ~100 modules).
The script therefore compiles the imported package's modules first (``compileall``, into the usual
``__pycache__`` folders, which git ignores) unless ``--no-compile``.
"""
import argparse
import statistics
import subprocess
import sys
import tempfile
import time


def compile_package():
    """Compile imm-ns's modules to bytecode (``__pycache__``), as ``pip install`` does: see the docstring."""
    import compileall
    from pathlib import Path

    import imm_ns
    compileall.compile_dir(str(Path(imm_ns.__file__).parent), quiet=1)


def wall(cmd, env=None):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def checkout(rev, into):
    """The package sources (``src/``) of git revision ``rev`` of this repository, unpacked under ``into``
    and compiled: a PYTHONPATH entry that runs that revision's imm-ns."""
    import compileall
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    archive = subprocess.run(["git", "-C", str(root), "archive", rev, "src"], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", into], input=archive, check=True)
    compileall.compile_dir(str(Path(into) / "src" / "imm_ns"), quiet=1)
    return str(Path(into) / "src")


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--workers", default=None)
    ap.add_argument("--no-compile", action="store_true", help="leave the package's bytecode as it is")
    ap.add_argument("--against", metavar="REV", default=None,
                    help="also time plot all of git revision REV (its src/, unpacked to a temporary folder), "
                         "alternated with the others, and print the per-run ratio of the two plot all times")
    a = ap.parse_args(argv)
    if not a.no_compile:
        compile_package()
    base, plot, other = [], [], []
    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryDirectory() as old:
        cmd = [sys.executable, "-m", "imm_ns.cli", "plot", "all", "--out", tmp]
        if a.workers:
            cmd += ["--workers", a.workers]
        env_old = None
        if a.against:
            import os
            env_old = dict(os.environ, PYTHONPATH=checkout(a.against, old))
        for _ in range(a.runs):
            base.append(wall([sys.executable, "-c", "import matplotlib.pyplot"]))
            plot.append(wall(cmd))
            if env_old is not None:
                other.append(wall(cmd, env_old))
    b, p = statistics.median(base), statistics.median(plot)
    print(f"import matplotlib.pyplot: median {b:.3f} s (min {min(base):.3f}); plot all: median {p:.3f} s "
          f"(min {min(plot):.3f}); ratio of medians {p / b:.2f} over {a.runs} interleaved runs (target <= 5)"
          + ("; package bytecode left as it was" if a.no_compile else ""))
    if other:
        o = statistics.median(other)
        paired = statistics.median(x / y for x, y in zip(plot, other))
        print(f"plot all of {a.against}: median {o:.3f} s, ratio {o / b:.2f} to the import; this code against "
              f"it: median of the per-run ratios {paired:.2f}")


if __name__ == "__main__":
    main()
