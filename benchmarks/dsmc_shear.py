"""Shear viscosity by DSMC: time to eta*_s +- 1 %, kernel throughput with shear on vs the a2 kernel,
and (--validate) the validation sweep against (5.14) for IMM and (b1) for IHS.

    python benchmarks/dsmc_shear.py                  # benchmark (IMM, d = 3, alpha = 0.5, xi*_s = 1)
    python benchmarks/dsmc_shear.py --validate       # the sweep; table on stdout, CSV with --csv PATH

Not a timed test: the numbers depend on the machine and its load (2 shared cores here).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time

import numpy as np

from imm_ns.dsmc import kernel
from imm_ns.dsmc.driver import measure
from imm_ns.dsmc.gas import particle_state, shear_state
from imm_ns.dsmc.measurements import Eta
from imm_ns.dsmc.measurements.shear import eta_theory
from imm_ns.dsmc.params import SimParams, thermostat
from imm_ns.dsmc.rng import seed_state


def measure_eta(p, samples):
    """One shear-flow point (the Eta measurement, in memory), its result flattened for the tables below."""
    t0 = time.perf_counter()
    m = Eta(p, {"samples": samples})
    r = measure(m)
    v = r["values"]["eta"]
    out = {**r, "eta": v["value"], "eta_err": v["error"], "theory": v["theory"],
           "z": (v["value"] - v["theory"]) / v["error"], "wall_s": time.perf_counter() - t0}
    if "theory_at_xi_reached" in r:
        out["z_at_xi_reached"] = (v["value"] - r["theory_at_xi_reached"]) / v["error"]
    return out


def eta_to_accuracy(p, rel):
    """eta* to a relative standard error ``rel`` (the Eta measurement's accuracy rule)."""
    t0 = time.perf_counter()
    th = eta_theory(p)
    m = Eta(p, {"accuracy": rel * th})
    r = measure(m)
    v = r["values"]["eta"]
    return {"eta": v["value"], "eta_err": v["error"], "theory": th, "z": (v["value"] - th) / v["error"],
            "samples_per_run": min(len(x.Ts) for x in m.runs), "collisions": r["collisions"],
            "wall_s": time.perf_counter() - t0}


def time_to_accuracy(particles, rel, repeats, seed):
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=particles, seed=seed)
    eta_to_accuracy(SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=1000, seed=seed), rel=0.5)   # compile / cache
    rows = []
    for r in range(repeats):
        out = eta_to_accuracy(SimParams(**{**p.__dict__, "seed": seed + 10 * r}), rel=rel)
        rows.append(out)
        print(f"N={particles}: eta* = {out['eta']:.5f} +- {out['eta_err']:.5f} ({100 * out['eta_err'] / out['eta']:.2f} %), "
              f"(5.14) {out['theory']:.5f}, z = {out['z']:+.2f}, {out['samples_per_run']} samples x 3 a*, "
              f"{out['collisions']:.3g} collisions, {out['wall_s']:.2f} s", flush=True)
    return rows


def throughput(n, chunks, seed):
    """Collisions/s of exact_chunk with shear on (a* = 0.2) and off, IMM d = 3, alpha = 0.5, xi*_s = 1, on
    states relaxed alike, alternating chunks in the same process (kernel alone, then + measurement)."""
    from imm_ns.dsmc.kernel import conditional_stress
    d = 3
    p = SimParams("imm", d, 0.5, 1.0, 0.5, 0.5, particles=n, seed=seed)
    gamma, xi2 = thermostat(p)
    dims = kernel.dims(d)
    rng = np.random.default_rng(seed)
    v = rng.standard_normal((n, d))
    s0 = particle_state(n, d)
    s0[:, :d], s0[:, d] = v, 1.0
    s1 = shear_state(n, d)
    s1[:, :d], s1[:, d], s1[:, d + 1] = v, 1.0, 0.0
    st0, st1 = seed_state(seed, 8), seed_state(seed + 1, 8)
    rate = n / 2
    t0 = t1 = 0.0
    F0 = F1 = 1.0
    # compile
    kernel.exact_chunk(s0[:4].copy(), dims, 0.0, 1.0, 1.0, 1, st0.copy(), 0.5, gamma, xi2, False, 10.0)
    kernel.exact_chunk(s1[:4].copy(), dims, 0.0, 1.0, 1.0, 1, st1.copy(), 0.5, gamma, xi2, False, 10.0, 0.2)
    res = {"off": [0.0, 0.0, 0], "on": [0.0, 0.0, 0]}         # kernel s, kernel + measurement s, collisions
    for c in range(chunks):
        w = time.perf_counter()
        t0, F0, coll, *_ = kernel.exact_chunk(s0, dims, t0, F0, rate, n, st0, 0.5, gamma, xi2, False, 10.0)
        w1 = time.perf_counter()
        kernel.conditional_moments(s0, dims, t0, F0, gamma, xi2)
        F0 = 1.0
        w2 = time.perf_counter()
        if c:
            res["off"][0] += w1 - w
            res["off"][1] += w2 - w
            res["off"][2] += coll
        w = time.perf_counter()
        t1, F1, coll, *_ = kernel.exact_chunk(s1, dims, t1, F1, rate, n, st1, 0.5, gamma, xi2, False, 10.0, 0.2)
        w1 = time.perf_counter()
        conditional_stress(s1, dims, t1, F1, gamma, xi2, 0.2)
        F1 = 1.0
        w2 = time.perf_counter()
        if c:
            res["on"][0] += w1 - w
            res["on"][1] += w2 - w
            res["on"][2] += coll
    off = (res["off"][2] / res["off"][0], res["off"][2] / res["off"][1])
    on = (res["on"][2] / res["on"][0], res["on"][2] / res["on"][1])
    print(f"N={n}: collisions/s, kernel alone: a2 {off[0]:.3g}, shear {on[0]:.3g} (ratio {on[0] / off[0]:.2f}); "
          f"with the measurement: a2 {off[1]:.3g}, shear {on[1]:.3g} (ratio {on[1] / off[1]:.2f})", flush=True)
    return off, on


VALIDATION = ([("imm", 3, 0.5, 1.0, 0.5)]
              + [("imm", d, a, xi, 0.5) for d in (2, 3) for a in (0.2, 0.5, 0.8) for xi in (0.62, 1.0)
                 if (d, a, xi) != (3, 0.5, 1.0)]
              + [("imm", 3, 0.5, 1.0, 0.0), ("imm", 2, 0.2, 0.62, 0.0)]
              + [("ihs", 3, a, 1.0, 0.5) for a in (0.2, 0.5, 0.8)] + [("ihs", 2, 0.5, 1.0, 0.5)]
              + [("ihs", 3, 0.2, 0.62, 0.5), ("ihs", 2, 0.2, 1.0, 0.5)])


def validate(particles, samples, seed, csv_path, only_imm, only_ihs=False):
    cols = ["model", "d", "alpha", "xi", "q", "eta", "eta_err", "rel_err", "theory", "z", "theory_xi_reached",
            "z_xi_reached", "T0", "xi_reached", "c", "c_err", "bias_at_amin", "bias_at_amax", "truncation_bias", "chi2",
            "max_abs_z_finite_a", "eta_a0.1", "eta_a0.15", "eta_a0.2", "collisions", "wall_s"]
    rows = []
    print("| " + " | ".join(cols) + " |")
    for k, (m, d, a, xi, q) in enumerate(VALIDATION):
        if (only_imm and m != "imm") or (only_ihs and m != "ihs"):
            continue
        p = SimParams(m, d, a, xi, 0.5, q, particles=particles, seed=seed + 10 * k)
        r = measure_eta(p, samples=samples)
        f = r["fit"]
        row = dict(model=m, d=d, alpha=a, xi=xi, q=q, eta=r["eta"], eta_err=r["eta_err"],
                   rel_err=r["eta_err"] / r["eta"], theory=r["theory"], z=r["z"],
                   theory_xi_reached=r.get("theory_at_xi_reached", r["theory"]),
                   z_xi_reached=r.get("z_at_xi_reached", r["z"]), T0=r["T0"], xi_reached=r["xi_reached"],
                   c=f["c"], c_err=f["c_err"], bias_at_amin=r["bias"][0], bias_at_amax=r["bias"][-1],
                   truncation_bias=r.get("truncation_bias", float("nan")),
                   chi2=f["chi2"],
                   max_abs_z_finite_a=max(abs(z) for z in r["z_finite_a"]) if "z_finite_a" in r else float("nan"),
                   **{f"eta_a{x:g}": run["eta"] for x, run in zip(r["a_stars"], r["runs"])},
                   collisions=r["collisions"], wall_s=r["wall_s"])
        rows.append(row)
        print("| " + " | ".join(f"{row[c]:.6g}" if isinstance(row[c], float) else str(row[c]) for c in cols) + " |",
              flush=True)
        if csv_path:
            with open(csv_path, "w", newline="") as fh:
                w = csv.DictWriter(fh, cols)
                w.writeheader()
                w.writerows(rows)
    zi = [r["z"] for r in rows if r["model"] == "imm"]
    if zi:
        print(f"IMM: {len(zi)} points, largest |z| = {max(map(abs, zi)):.2f}, sum z^2 = {sum(z * z for z in zi):.2f}")
    return rows


def replicas(n_rep, particles, samples, seed, point=("imm", 3, 0.5, 1.0, 0.5)):
    """Calibration of the error bars: n_rep independent extrapolations at one IMM point; the spread of
    eta* between them against the mean reported error, mean z^2 against (5.14), and the same for every
    finite-a* run against the exact finite-shear state."""
    m, d, a, xi, q = point
    z, zf, e, errs, spread_f = [], [], [], [], {}
    for r in range(n_rep):
        out = measure_eta(SimParams(m, d, a, xi, 0.5, q, particles=particles, seed=seed + 10 * r), samples=samples)
        z.append(out["z"])
        e.append(out["eta"])
        errs.append(out["eta_err"])
        zf += out["z_finite_a"]
        for x, run in zip(out["a_stars"], out["runs"]):
            spread_f.setdefault(x, []).append((run["eta"], run["eta_err"]))
    z, zf = np.array(z), np.array(zf)
    print(f"{n_rep} replicas of {point}, N = {particles}, {samples} samples per a*:")
    print(f"  extrapolated: mean eta* - (5.14) = {np.mean(e) - out['theory']:+.2e} +- {np.std(e, ddof=1) / math.sqrt(n_rep):.1e}, "
          f"spread / mean error = {np.std(e, ddof=1) / np.mean(errs):.3f}, mean z^2 = {np.mean(z * z):.3f}, "
          f"|z| > 2: {np.mean(abs(z) > 2):.3f}")
    for x, v in spread_f.items():
        v = np.array(v)
        print(f"  a* = {x:g}: spread / mean error = {v[:, 0].std(ddof=1) / v[:, 1].mean():.3f}")
    print(f"  finite a* against the exact state: mean z^2 = {np.mean(zf * zf):.3f} ({len(zf)} runs), "
          f"|z| > 2: {np.mean(abs(zf) > 2):.3f}, |z| > 3: {np.mean(abs(zf) > 3):.3f}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--validate", action="store_true")
    ap.add_argument("--imm-only", action="store_true")
    ap.add_argument("--ihs-only", action="store_true")
    ap.add_argument("--replicas", type=int, default=0, help="calibration study with this many replicas")
    ap.add_argument("--particles", type=int, default=None)
    ap.add_argument("--samples", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--csv", default=None)
    a = ap.parse_args(argv)
    if a.replicas:
        replicas(a.replicas, a.particles or 2000, a.samples, a.seed)
        return
    if a.validate:
        validate(a.particles or 10_000, a.samples, a.seed, a.csv, a.imm_only, a.ihs_only)
        return
    for n in ((a.particles,) if a.particles else (1000, 2000, 10_000)):
        time_to_accuracy(n, 0.01, a.repeats, a.seed)
    for n in (10_000, 100_000):
        throughput(n, 12 if n == 100_000 else 60, a.seed)


if __name__ == "__main__":
    sys.exit(main())
