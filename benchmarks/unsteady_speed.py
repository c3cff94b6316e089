"""Speed of the unsteady normal solution (not a test): `python benchmarks/unsteady_speed.py`.

All six quantities (a2, da2/dtheta, eta*, kappa*, mu*, e*_D) on 200 xi* points spanning
xi*/xi*_s in [0.05, 20] (both sides of the steady point), d = 3, q = 1/2, alpha = 1/2, xi*_s = 1
(Figs. 3-6), default tolerance. Medians of repeats, with a ratio to a baseline measured in the same
run: one 20 x 20 numpy.linalg.solve repeated as often as the solver solves panels (the floor of the
method's linear algebra), and the steady coefficients (5.14)-(5.17) on 200 alpha points. Target: <= 0.5 s.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from imm_ns.models import imm
from imm_ns.unsteady import solver as unsteady
from imm_ns.models.transport import coefficients


def median_time(fn, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    theta = float(imm.theta_steady(0.5, 3, 0.5, 1.0))
    xi = np.concatenate([np.geomspace(0.05, 0.999, 100), np.geomspace(1.001, 20, 100)])
    t = median_time(lambda: unsteady.normal_solution(xi, 3, 0.5, 0.5, theta))
    A, b = np.random.default_rng(0).normal(size=(20, 20)) + 20 * np.eye(20), np.ones(20)
    n_solves = 6 * 2 * 40                    # six equations, two sides, ~40 panels per side
    base_la = median_time(lambda: [np.linalg.solve(A, b) for _ in range(n_solves)])
    alpha = np.linspace(0, 1, 200)
    base_steady = median_time(lambda: coefficients("imm", alpha, d=3, q=0.5, beta=0.5, xi=1.0))
    print("| what | time | baseline | ratio |")
    print("|---|---|---|---|")
    print(f"| unsteady normal solution, 6 quantities, 200 xi* points | {1e3 * t:.1f} ms | {n_solves} solves of 20x20: "
          f"{1e3 * base_la:.1f} ms | {t / base_la:.1f} |")
    print(f"| same | {1e3 * t:.1f} ms | steady coefficients, 200 alpha: {1e3 * base_steady:.2f} ms | "
          f"{t / base_steady:.0f} |")
    print(f"target 0.5 s: {'met' if t <= 0.5 else 'NOT met'} ({t:.3f} s)")


if __name__ == "__main__":
    main()
