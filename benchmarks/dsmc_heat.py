"""DSMC heat-flux coefficients (docs/dsmc_heatflux.md): validation and cost.

    python benchmarks/dsmc_heat.py --validate [--cache DIR] [--workers 2]
        the 14 IMM validation points (heatflux.validation_points) against (5.15), (5.16), cached (shipped
        results: --cache src/imm_ns/data/dsmc regenerates them), with the z rule of the a2 validation;
    python benchmarks/dsmc_heat.py
        time to kappa* +- 2 % (1 sigma) at IMM d = 3, alpha = 0.5, xi*_s = 1, and collisions per second of
        the relaxation runs against the a2 kernel in the same run (ratio, not an absolute time).
"""
import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def _one(args):
    p, folder, resim = args
    from imm_ns.dsmc.heatflux import cached_heat
    return cached_heat(p, folder=folder, resim=resim)


def validate(folder, workers, resim=False):
    from imm_ns.dsmc.heatflux import validation_points, z_rule
    pts = validation_points()
    with ProcessPoolExecutor(workers) as ex:
        rows = list(ex.map(_one, [(p, folder, resim) for p in pts]))
    print(f"{'d':>2} {'alpha':>5} {'xi':>5} {'q':>4} | {'kappa*':>8} {'err':>7} {'(5.15)':>8} {'z':>6} | "
          f"{'mu*':>8} {'err':>7} {'(5.16)':>8} {'z':>6} | {'wall s':>6}")
    zs = []
    for p, r in zip(pts, rows):
        zk, zm = r["z_kappa"], r["z_mu"]
        zs += [zk, zm, r["z_eD"]]
        print(f"{p.d:>2} {p.alpha:>5.2f} {p.xi:>5.2f} {p.q:>4.1f} | {r['kappa']:8.4f} {r['kappa_err']:7.4f} "
              f"{r['kappa_theory']:8.4f} {zk:+6.2f} | {r['mu']:8.5f} {r['mu_err']:7.5f} {r['mu_theory']:8.5f} "
              f"{zm:+6.2f} | eD {r['eD']:8.5f} +- {r['eD_err']:.5f} (5.17) {r['eD_theory']:8.5f} {r['z_eD']:+6.2f} | "
              f"{r['wall_s']:6.1f}")
    zs = np.array(zs)
    print(f"{len(pts)} points, {len(zs)} coefficients: max |z| = {np.max(np.abs(zs)):.2f}, mean z^2 = "
          f"{np.mean(zs**2):.2f}, sum z^2 = {np.sum(zs**2):.1f}; rule (every |z| < 3, mean z^2 < 2.2): "
          f"{'holds' if z_rule(zs) else 'FAILS'}")
    return z_rule(zs)


def ihs_report(folder):
    """IHS: DSMC kappa*, mu* at the points of Figs. 4-5 (from the cache or the shipped results) against
    Appendix B, derived and printed variants (docs/errata.md)."""
    from imm_ns.dsmc.heatflux import cached_heat
    from imm_ns.dsmc.simulate import SimParams
    from imm_ns.models.transport import coefficients
    print("| d | alpha | kappa* DSMC | (b2) derived | z | (b2) printed | z | mu* DSMC | (b3) derived | z | (b3) printed | z "
          "| e_D* DSMC | (b11) derived | z | (b11) printed | z |")
    print("|---" * 17 + "|")
    for d in (2, 3):
        for i, a in enumerate((0.2, 0.4, 0.6, 0.8)):
            p = SimParams("ihs", d, a, 1.0, 0.5, 0.5, particles=100_000, seed=22 + i)
            r = cached_heat(p, folder=folder, only_cached=True)
            if r is None:
                print(f"| {d} | {a} | (not cached) |")
                continue
            row = [f"{d}", f"{a:g}"]
            for q in ("kappa", "mu", "eD"):
                der = float(coefficients("ihs", [a], d=d, xi=1.0)[q][0])
                pri = float(coefficients("ihs", [a], d=d, xi=1.0, variant="printed")[q][0])
                v, e = r[q], r[q + "_err"]
                row += [f"{v:.4f} +- {e:.4f}", f"{der:.4f}", f"{(v - der) / e:+.2f}", f"{pri:.4f}", f"{(v - pri) / e:+.2f}"]
            print("| " + " | ".join(row) + " |")


def benchmark():
    from imm_ns.dsmc import heatflux as hf
    from imm_ns.dsmc.simulate import SimParams, Simulation
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=100_000, seed=5)
    sim = Simulation(SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=100_000, seed=5))
    t0 = time.perf_counter()
    c0 = sim.collisions
    while time.perf_counter() - t0 < 3:
        sim._chunk()
    base = (sim.collisions - c0) / (time.perf_counter() - t0)
    R = 12
    r = hf.measure_heat(p, replicas=R, seed=5)
    rel = r["kappa_err"] / r["kappa"]
    need = R * (rel / 0.02) ** 2
    t2 = r["wall_s"] * max(need, 1) / R
    rate = r["collisions"] / r["wall_s"]
    print(f"a2 kernel: {base:.3e} collisions/s; heat-flux runs (captures, relaxation pairs, measurements every "
          f"0.05/nu): {rate:.3e} collisions/s = {rate / base:.2f} x the a2 kernel")
    print(f"kappa* = {r['kappa']:.4f} +- {r['kappa_err']:.4f} ({100 * rel:.2f} %) with {R} replicas of N = 1e5 in "
          f"{r['wall_s']:.1f} s; +-2 % needs {need:.1f} replicas: {t2:.1f} s (target <= 60 s)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--validate", action="store_true")
    ap.add_argument("--ihs", action="store_true", help="IHS DSMC at Figs. 4-5's points vs Appendix B (cached only)")
    ap.add_argument("--cache", default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--resim", action="store_true")
    a = ap.parse_args()
    if a.validate:
        sys.exit(0 if validate(a.cache, a.workers, a.resim) else 1)
    if a.ihs:
        sys.exit(ihs_report(a.cache))
    benchmark()
