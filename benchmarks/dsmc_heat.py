"""DSMC heat-flux coefficients (docs/dsmc_heatflux.md): validation and cost.

    python benchmarks/dsmc_heat.py --validate [--cache DIR] [--workers 2]
        the 14 IMM validation points (dsmc/measurements/heat.py: validation_points) against (5.15), (5.16), cached (shipped
        results: --cache src/imm_ns/data/dsmc regenerates them), with the z rule of the a2 validation;
    python benchmarks/dsmc_heat.py [--replicas R]
        collisions per second of the heat-flux runs against the a2 kernel, interleaved in the same run
        (ratios per round, wall and CPU time, not an absolute time), and the time to kappa* +- 2 % and
        +- 1 % (1 sigma) at IMM d = 3, alpha = 0.5, xi*_s = 1, N = 1e5.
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


def benchmark(R=16):
    """Collisions per second of the heat-flux runs against the a2 loop, measured in the same run and
    interleaved: each round is one heat replica (IMM d = 3, alpha = 0.5, xi*_s = 1, N = 1e5) and then a2
    chunks for as many collisions. Ratios per round, wall clock and the process's CPU time (the machine
    may be shared: CPU time is the steadier), median and range. Then kappa* and its jackknife error over
    the R replicas, the error of one replica, and the time to +-2 % and +-1 % (1 sigma) it implies."""
    from imm_ns.dsmc.measurements import A2, Heat
    from imm_ns.dsmc.measurements.heat import MIN_REPLICAS
    from imm_ns.dsmc.params import SimParams
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=100_000, seed=5)
    sim = A2(p)
    sim.start()
    sim.warmup()
    h = Heat(p, {"replicas": max(R, 16)})
    h.start()
    h.warmup()
    rows = []
    for _ in range(R):
        c0, w0, u0 = h.collisions, time.perf_counter(), time.process_time()
        h.step()
        hc, hw, hu = h.collisions - c0, time.perf_counter() - w0, time.process_time() - u0
        c0, w0, u0 = sim.collisions, time.perf_counter(), time.process_time()
        while sim.collisions - c0 < hc:
            sim.step()
        ac, aw, au = sim.collisions - c0, time.perf_counter() - w0, time.process_time() - u0
        rows.append((hc / hw, hc / hu, ac / aw, ac / au, hw))
    rows = np.array(rows)
    rw, ru = rows[:, 0] / rows[:, 2], rows[:, 1] / rows[:, 3]
    print(f"a2 kernel: {np.median(rows[:, 2]):.3e} collisions/s (wall), {np.median(rows[:, 3]):.3e} (CPU); heat-flux "
          f"runs: {np.median(rows[:, 0]):.3e} (wall), {np.median(rows[:, 1]):.3e} (CPU)")
    print(f"ratio heat / a2 over {R} interleaved rounds: wall {np.median(rw):.3f} [{rw.min():.3f}, {rw.max():.3f}], "
          f"CPU {np.median(ru):.3f} [{ru.min():.3f}, {ru.max():.3f}] (target >= 0.6)")
    (k, _, _), err, _ = h.estimate()
    wall = float(np.sum(rows[:, 4]))
    rel = err[0] / k
    one = rel * math.sqrt(R)                              # relative error of one replica
    per = wall / R
    print(f"kappa* = {k:.4f} +- {err[0]:.4f} ({100 * rel:.2f} %) with {R} replicas of N = 1e5 in {wall:.1f} s "
          f"({per:.2f} s per replica, {h.collisions / R / p.particles:.1f} collisions per particle); one replica: "
          f"+-{100 * one:.1f} %")
    for target in (0.02, 0.01):
        need = max(MIN_REPLICAS, math.ceil((one / target) ** 2))
        print(f"  +-{100 * target:.0f} %: {need} replicas, {need * per:.0f} s" + (" (target <= 60 s)" if target == 0.01
                                                                                 else ""))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--validate", action="store_true")
    ap.add_argument("--ihs", action="store_true", help="IHS DSMC at Figs. 4-5's points vs Appendix B (cached only)")
    ap.add_argument("--cache", default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--resim", action="store_true")
    ap.add_argument("--replicas", type=int, default=16, help="benchmark: heat replicas (rounds)")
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
    benchmark(a.replicas)
