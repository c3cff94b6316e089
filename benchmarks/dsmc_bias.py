"""Time-step bias of the naive split scheme vs the exact scheme (not a test).

IMM, d = 3, alpha = 0.5, xi*_s = 0.62: a2 from the split scheme (thermostat on all particles for
dt, then the collisions of dt) at several dt, from the exact event-driven scheme (no dt), and
from Eq. (3.13). Writes figures/dsmc_bias.csv and prints a markdown table.
Run: python benchmarks/dsmc_bias.py [--quick]
"""
import sys

import numpy as np

from imm_ns.dsmc.driver import measure
from imm_ns.dsmc.measurements import A2
from imm_ns.dsmc.params import SimParams
from imm_ns.files import atomic_write


def _flat(body):
    v = body["values"]["a2"]
    return {**body, "a2": v["value"], "a2_err": v["error"], "a2_theory": v["theory"]}


def main():
    quick = "--quick" in sys.argv
    n, samples = (5000, 300) if quick else (20000, 1500)
    rows = []
    for dt in (0.4, 0.2, 0.1, 0.05):
        r = _flat(measure(A2(SimParams("imm", 3, 0.5, 0.62, 0.5, particles=n, seed=21, scheme="split", dt=dt),
                             {"samples": samples})))
        rows.append(("split", dt, r))
    r = _flat(measure(A2(SimParams("imm", 3, 0.5, 0.62, 0.5, particles=n, seed=21), {"samples": samples})))
    rows.append(("exact", 0.0, r))
    theory = r["a2_theory"]
    dts = np.array([dt for s, dt, _ in rows if s == "split"])
    a2s = np.array([x["a2"] for s, _, x in rows if s == "split"])
    errs = np.array([x["a2_err"] for s, _, x in rows if s == "split"])
    w = 1 / errs**2
    A = np.vstack([np.ones_like(dts), dts]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * a2s))
    print(f"IMM d=3 alpha=0.5 xi*=0.62, N = {n}, {samples} samples each; (3.13): {theory:.5f}")
    print("| scheme | dt (1/nu_s) | a2 | +- | a2 - (3.13) | (a2 - (3.13))/sigma |")
    print("|---|---|---|---|---|---|")
    lines = ["scheme,dt,a2,a2_err,a2_theory,collisions,wall_s"]
    for s, dt, x in rows:
        print(f"| {s} | {dt:g} | {x['a2']:.5f} | {x['a2_err']:.1e} | {x['a2'] - theory:+.5f} | "
              f"{(x['a2'] - theory) / x['a2_err']:+.1f} |")
        lines.append(f"{s},{dt!r},{x['a2']!r},{x['a2_err']!r},{theory!r},{x['collisions']},{x['wall_s']!r}")
    print(f"linear fit of the split scheme: a2(dt) = {coef[0]:.5f} (+- {np.sqrt(cov[0, 0]):.1e}) "
          f"+ {coef[1]:.4f} dt;  extrapolated to dt = 0: {(coef[0] - theory) / np.sqrt(cov[0, 0]):+.1f} sigma from (3.13)")
    if not quick:
        atomic_write("figures/dsmc_bias.csv", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
