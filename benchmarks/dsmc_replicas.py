"""Replica study (not a test): are the DSMC error bars right, and is there a bias below them?

For each of the 12 IMM validation points (alpha in {0.2, 0.5, 0.8}, d in {2, 3}, xi*_s in {0.62, 1}),
R independent runs (N = 10^4, 1100 samples by default, seeds 5000...) give: the mean deviation from the exact
(3.13) with its standard error (a bias test R^(1/2) times sharper than one run), the ratio of the
spread of a2 between runs to the mean reported error (1 if the batch-means error is calibrated),
and mean z^2 (1 expected, ~1.12 for a t-distribution with 19 degrees of freedom, plus (bias/error)^2).
Writes figures/dsmc_replicas.csv and prints a markdown table.
Run: python benchmarks/dsmc_replicas.py [--reps R] [--samples S] [--workers W]
"""
import math
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from imm_ns.dsmc.driver import measure
from imm_ns.dsmc.measurements import A2
from imm_ns.dsmc.params import SimParams
from imm_ns.dsmc.sweep import _stop_pool, _worker_init
from imm_ns.files import atomic_write

N = 10_000


def one(args):
    d, alpha, xi, seed, samples = args
    v = measure(A2(SimParams("imm", d, alpha, xi, 0.5, 0.5, particles=N, seed=seed), {"samples": samples}))["values"]["a2"]
    return v["value"], v["error"], v["theory"]


def main():
    reps = int(sys.argv[sys.argv.index("--reps") + 1]) if "--reps" in sys.argv else 60
    workers = int(sys.argv[sys.argv.index("--workers") + 1]) if "--workers" in sys.argv else 2
    samples = int(sys.argv[sys.argv.index("--samples") + 1]) if "--samples" in sys.argv else 1100
    points = [(d, a, xi) for a in (0.2, 0.5, 0.8) for d in (2, 3) for xi in (0.62, 1.0)]
    jobs = [(d, a, xi, 5000 + r, samples) for (d, a, xi) in points for r in range(reps)]
    # the workers as the sweep's: they ignore the terminal's Ctrl-C, which the parent turns into a stop of the
    # pool (with a plain pool, a worker caught KeyboardInterrupt as a job's result and went on, and the
    # parent's exit waited for all 720 jobs)
    ex = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"), initializer=_worker_init,
                             initargs=(os.getpid(),))
    try:
        res = list(ex.map(one, jobs, chunksize=4))
    except KeyboardInterrupt:
        _stop_pool(ex, [], grace=5.0)
        sys.stderr.write("dsmc_replicas: interrupted; nothing written\n")
        sys.exit(130)
    ex.shutdown()
    print(f"IMM, N = {N}, {samples} samples per run, {reps} runs per point")
    print("| d | alpha | xi*_s | mean a2 - (3.13) | +- | in sigma of the mean | spread / mean error | mean z^2 |")
    print("|---|---|---|---|---|---|---|---|")
    lines = ["d,alpha,xi,reps,bias,bias_err,spread,mean_err,mean_z2"]
    allz = []
    for k, (d, a, xi) in enumerate(points):
        block = res[k * reps:(k + 1) * reps]
        a2 = np.array([b[0] for b in block])
        err = np.array([b[1] for b in block])
        th = block[0][2]
        z = (a2 - th) / err
        allz.extend(z)
        bias, bias_err, spread = a2.mean() - th, a2.std(ddof=1) / math.sqrt(reps), a2.std(ddof=1)
        print(f"| {d} | {a} | {xi} | {bias:+.1e} | {bias_err:.1e} | {bias / bias_err:+.2f} | "
              f"{spread / err.mean():.2f} | {np.mean(z**2):.2f} |")
        lines.append(",".join([str(d), repr(a), repr(xi), str(reps)] + [repr(float(x)) for x in (
            bias, bias_err, spread, err.mean(), np.mean(z**2))]))
    allz = np.array(allz)
    print(f"all {len(allz)} runs: mean z^2 = {np.mean(allz**2):.3f}; |z| > 2 in {np.mean(np.abs(allz) > 2):.3f} "
          f"of runs (t with 19 d.o.f.: 0.060; normal: 0.046)")
    atomic_write("figures/dsmc_replicas.csv", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
