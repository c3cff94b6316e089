"""Benchmarks (not tests): run with `python benchmarks/run.py`. Prints a markdown table.

Each timing is the median of several repeats (CPU time of this process for in-process work, wall
time for whole processes) and is reported with a ratio to a baseline measured in the same run on
the same machine, so the numbers survive a noisy, shared machine. The whole-process rows start from
compiled bytecode, as after ``pip install`` (``plot_all_ratio.compile_package``).
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

from imm_ns.models import imm
from imm_ns.models.transport import coefficients


def best(fn, repeat=5, clock=time.process_time):
    """Median over ``repeat`` runs; in-process timings use this process's CPU time, which a busy
    shared machine disturbs less than wall time (numpy runs these on one thread)."""
    times = []
    for _ in range(repeat):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return statistics.median(times)


def wall(cmd, repeat=5):
    return best(lambda: subprocess.run(cmd, check=True, capture_output=True), repeat, clock=time.perf_counter)


def main():
    from plot_all_ratio import compile_package        # benchmarks/ is this script's folder
    compile_package()
    rows = []
    alpha = np.linspace(0.0, 1.0, 1_000_000)
    base = best(lambda: imm.nu_4_0(alpha, 3))
    for model in ("imm", "ihs"):
        t = best(lambda: coefficients(model, alpha, d=3, q=0.5, beta=0.5, xi=1.0))
        rows.append((f"all coefficients, {model.upper()}, 10^6 alpha points", t, base, "one polynomial (2.19) on the same grid"))
    for model in ("imm", "ihs"):
        t = best(lambda: coefficients(model, alpha, d=3, q=0.5, beta=0.0, xi="threshold"))
        rows.append((f"all coefficients, {model.upper()}, threshold, 10^6 alpha points", t, base,
                     "one polynomial (2.19) on the same grid"))
    with warnings.catch_warnings():       # q = 100: every point past a pole, every denominator re-evaluated
        warnings.simplefilter("ignore")   # in double-double (worst case of numerics.divide)
        t = best(lambda: coefficients("imm", alpha, d=3, q=100.0, beta=0.5, xi=1.0))
    rows.append(("all coefficients, IMM, q = 100 (double-double everywhere), 10^6 alpha points", t, base,
                 "one polynomial (2.19) on the same grid"))
    imp = wall([sys.executable, "-c", "import numpy"])
    exe = [sys.executable, "-m", "imm_ns.cli"]
    rows.append(("`imm-ns table --d 2` (whole process)", wall(exe + ["table", "--d", "2"]), imp, '`python -c "import numpy"`'))
    mpl = wall([sys.executable, "-c", "import matplotlib.pyplot"])
    with tempfile.TemporaryDirectory() as tmp:
        from imm_ns.figures.kinds import builtin_names
        rows.append((f"`imm-ns plot all` (whole process, {len(builtin_names())} PNG + CSV)", wall(exe + ["plot", "all", "--out", tmp], 3), mpl,
                     '`python -c "import matplotlib.pyplot"`'))
    print("| what | time | baseline | ratio |")
    print("|---|---|---|---|")
    for what, t, b, bname in rows:
        print(f"| {what} | {t * 1e3:.1f} ms | {bname}: {b * 1e3:.1f} ms | {t / b:.1f} |")


if __name__ == "__main__":
    main()
