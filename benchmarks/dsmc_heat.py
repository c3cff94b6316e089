"""DSMC heat-flux coefficients (docs/dsmc_heatflux.md): validation and cost.

    python benchmarks/dsmc_heat.py --validate [--cache DIR] [--workers 2]
        the 14 IMM validation points (dsmc/measurements/heat.py: validation_points) against (5.15), (5.16), cached (shipped
        results: --cache src/imm_ns/data/dsmc regenerates them), with the z rule of the a2 validation;
    python benchmarks/dsmc_heat.py
        time to kappa* +- 1 % (1 sigma; issue 19 item 3: <= 60 s) at IMM d = 3, alpha = 0.5, xi*_s = 1, N = 1e5,
        extrapolated from 24 replicas, and collisions per second of the heat-flux runs against the a2 kernel in
        the same run (ratio, not an absolute time; target >= 0.6).
"""
import argparse
import math
import sys
import time

import numpy as np


def _row(o):
    v = o.entry["values"]
    return {q: (v[q]["value"], v[q]["error"], v[q]["theory"], (v[q]["value"] - v[q]["theory"]) / v[q]["error"])
            for q in ("kappa", "mu", "eD")}


def validate(folder, workers, resim=False):
    """The 14 validation points as one sweep of the run driver (resumable, Ctrl-C safe, stored)."""
    from imm_ns.dsmc.estimate import z_rule, z_rule_words
    from imm_ns.dsmc.measurements import Heat
    from imm_ns.dsmc.measurements.heat import validation_points
    from imm_ns.dsmc.sweep import run_points
    pts = validation_points()
    outs = run_points([Heat(p) for p in pts], folder, resim, workers, report=lambda line: print(line, file=sys.stderr))
    print(f"{'d':>2} {'alpha':>5} {'xi':>5} {'q':>4} | {'kappa*':>8} {'err':>7} {'(5.15)':>8} {'z':>6} | "
          f"{'mu*':>8} {'err':>7} {'(5.16)':>8} {'z':>6} | e_D* | {'wall s':>6}")
    zs = []
    for p, o in zip(pts, outs):
        r = _row(o)
        zs += [r[q][3] for q in ("kappa", "mu", "eD")]
        (k, ke, kt, zk), (m, me, mt, zm), (e, ee, et, ze) = r["kappa"], r["mu"], r["eD"]
        print(f"{p.d:>2} {p.alpha:>5.2f} {p.xi:>5.2f} {p.q:>4.1f} | {k:8.4f} {ke:7.4f} {kt:8.4f} {zk:+6.2f} | "
              f"{m:8.5f} {me:7.5f} {mt:8.5f} {zm:+6.2f} | eD {e:8.5f} +- {ee:.5f} (5.17) {et:8.5f} {ze:+6.2f} | "
              f"{o.entry['wall_s']:6.1f}")
    zs = np.array(zs)
    print(f"{len(pts)} points, {len(zs)} coefficients: max |z| = {np.max(np.abs(zs)):.2f}, mean z^2 = "
          f"{np.mean(zs**2):.2f}, sum z^2 = {np.sum(zs**2):.1f}; rule ({z_rule_words(len(zs))}): "
          f"{'holds' if z_rule(zs) else 'FAILS'}")
    return z_rule(zs)


def ihs_report(folder):
    """IHS: DSMC kappa*, mu*, e_D* at the points of Figs. 4-6 (stored results only) against Appendix B,
    derived and printed variants (docs/errata.md)."""
    from imm_ns.dsmc.store import Store
    from imm_ns.figures import simulated
    from imm_ns.figures.kinds import load_builtin
    from imm_ns.models.transport import coefficients
    store = Store(folder)
    print("| d | alpha | kappa* DSMC | (b2) derived | z | (b2) printed | z | mu* DSMC | (b3) derived | z | (b3) printed | z "
          "| e_D* DSMC | (b11) derived | z | (b11) printed | z |")
    print("|---" * 17 + "|")
    for m in simulated.points(load_builtin("fig4")):
        p = m.params
        if p.model != "ihs":
            continue
        o = store.load(m)
        if o is None:
            print(f"| {p.d} | {p.alpha:g} | (not stored) |")
            continue
        row = [f"{p.d}", f"{p.alpha:g}"]
        for q in ("kappa", "mu", "eD"):
            der = float(coefficients("ihs", [p.alpha], d=p.d, xi=1.0)[q][0])
            pri = float(coefficients("ihs", [p.alpha], d=p.d, xi=1.0, variant="printed")[q][0])
            v, e = o.entry["values"][q]["value"], o.entry["values"][q]["error"]
            row += [f"{v:.4f} +- {e:.4f}", f"{der:.4f}", f"{(v - der) / e:+.2f}", f"{pri:.4f}", f"{(v - pri) / e:+.2f}"]
        print("| " + " | ".join(row) + " |")


def benchmark(R=24, slice_s=0.25):
    """Collisions per second of the heat-flux runs against the a2 loop, measured in the same run, and the
    time to kappa* +- 1 % (and 2 %) extrapolated from R replicas.

    Each replica (about 0.4 s) is sandwiched between two ``slice_s`` slices of the a2 loop, and its ratio is
    its collision rate over the mean a2 rate of its two slices; the median over the R replicas is reported.
    The shared machine's speed drifts on a scale of a second (the a2 rate alone moves between 8e6 and 1.05e7
    per CPU second in consecutive half-second slices): one a2 timing before the heat runs gave 0.52 to 0.84 in
    consecutive runs, alternating blocks of about 1 s gave medians 0.55 to 0.65 for the same code. The ratio of
    the summed collisions over the summed times (the whole run) is printed beside it, and the rate of the
    relaxation pairs alone (the runs the issue's 0.23 x was about) from the same replicas."""
    import statistics

    from imm_ns.dsmc.measurements import A2, Heat, heat_states
    from imm_ns.dsmc.params import SimParams
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=100_000, seed=5)
    sim = A2(p)
    sim.start()
    sim.warmup()
    h = Heat(p, {"replicas": max(16, R)})
    h.start()
    h.warmup()
    relax = [0.0, 0]                                       # the relaxation pairs' own time and collisions
    plain = heat_states.relax_pair

    def timed(*a, **k):
        t0 = time.perf_counter()
        out = plain(*a, **k)
        relax[0] += time.perf_counter() - t0
        relax[1] += out[2]
        return out
    heat_states.relax_pair = timed

    def a2_slice():
        c0, t0 = sim.collisions, time.perf_counter()
        while time.perf_counter() - t0 < slice_s:
            sim.step()
        return sim.collisions - c0, time.perf_counter() - t0

    ratios, rel_ratios, tot = [], [], np.zeros(4)           # a2 collisions, a2 time, heat collisions, heat time
    try:
        before = a2_slice()
        tot[:2] += before
        for _ in range(R):
            c1, w1, r0 = h.collisions, sum(h.walls), tuple(relax)
            h.step()
            after = a2_slice()
            base = (before[0] + after[0]) / (before[1] + after[1])
            hc, hw = h.collisions - c1, sum(h.walls) - w1
            ratios.append(hc / hw / base)
            rel_ratios.append((relax[1] - r0[1]) / (relax[0] - r0[0]) / base)
            tot += (*after, hc, hw)                          # every a2 slice once
            before = after
    finally:
        heat_states.relax_pair = plain
    (k, _, _), err, _ = h.estimate()
    wall = sum(h.walls)
    rel = err[0] / k
    print(f"heat-flux runs (steady samples, captures, relaxation pairs, setup) against the a2 kernel, each of {R} "
          f"replicas between two {slice_s:g} s slices of the a2 loop: median {statistics.median(ratios):.2f} x "
          f"(quartiles {np.percentile(ratios, 25):.2f}, {np.percentile(ratios, 75):.2f}), all collisions over all "
          f"time {tot[2] / tot[3] / (tot[0] / tot[1]):.2f} x (target >= 0.6); the relaxation pairs alone (both "
          f"states' collisions, each draw serving the two): median {statistics.median(rel_ratios):.2f} x")
    line = f"kappa* = {k:.4f} +- {err[0]:.4f} ({100 * rel:.2f} %) with {R} replicas of N = 1e5 in {wall:.1f} s"
    for target in (0.02, 0.01):
        need = R * (rel / target) ** 2
        line += f"; +-{100 * target:g} % needs {need:.1f} replicas: {wall * max(need, 1) / R:.1f} s"
    print(line + " (target: +-1 % in <= 60 s)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--validate", action="store_true")
    ap.add_argument("--ihs", action="store_true", help="IHS DSMC at Figs. 4-5's points vs Appendix B (cached only)")
    ap.add_argument("--cache", default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--resim", action="store_true")
    a = ap.parse_args()
    from imm_ns.errors import SweepInterrupted
    if a.validate:
        try:
            ok = validate(a.cache, a.workers, a.resim)
        except SweepInterrupted as exc:      # Ctrl-C: every checkpoint kept, the same command resumes
            print(f"dsmc_heat: {exc}", file=sys.stderr)
            sys.exit(130)
        sys.exit(0 if ok else 1)
    if a.ihs:
        sys.exit(ihs_report(a.cache))
    benchmark()
