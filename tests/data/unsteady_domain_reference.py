#!/usr/bin/env python3
"""Reference values for the domain of the unsteady solver (docs/stability.md, "Domain of the unsteady solver").

Evaluates the independent 45-digit reference (``unsteady_reference_independent.py``: Frobenius series at the
singular end in w = xi*^(1/B), analytic continuation by Taylor re-expansion, p = q/(1+q) = A/B exact) at the
corners of the domain, at the *float* points the solver is given: alpha, theta and xi* are passed to mpmath
exactly (mp.mpf of the float), xi* = ratio * xi*_s with xi*_s the solver's float root (so both evaluate the same
xi*). Only the root finder is replaced (bisection to full precision: the original's Anderson solver fails for
xi*_s >~ 1e10). Where that reference fails (ODEFUN_SETS), the mpmath.odefun reference of imm_ns.unsteady.reference
at 30 digits. Writes ``unsteady_domain_values.csv`` (25 digits; NaN where no unique normal solution; column
``source``: frobenius or odefun).

    python tests/data/unsteady_domain_reference.py [--jobs 2]        # about an hour on 2 cores
"""
import argparse
import csv
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from fractions import Fraction

import mpmath as mp

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import unsteady_reference_independent as R  # noqa: E402

NAMES = ("a2", "a2_theta", "eta", "kappa", "mu", "eD")
KEY = {"a2": "a2", "a2_theta": "b", "eta": "eta", "kappa": "kap", "mu": "mu", "eD": "eD"}
FAR = ["1e-300", "1e-100", "1e-20"]
SETS = [  # (d, q, alpha, theta, ratios xi*/xi*_s)
    (3, 0.5, 0.5, 0.5, FAR + ["1e-5", "0.05", "0.5", "0.99", "0.999999", "1.000001", "1.01", "2", "20", "1e4", "1e8"]),
    (3, 10.0, 0.5, 100.0, ["1e-200", "1e-20", "1e-5", "0.5", "0.99", "1.01", "2", "1e3", "1e8"]),
    (3, 100.0, 0.5, 1.0, ["1e-200", "1e-20", "0.5", "1.5", "1e8"]),
    (3, 20.0, 0.5, 5.0, ["1e-100", "1e-5", "0.5", "2", "1e8"]),
    (3, 5.0, 0.5, 1000.0, ["1e-100", "1e-5", "0.5", "2", "1e8"]),
    (3, 0.0, 0.5, 1000.0, FAR + ["0.5", "2", "1e8"]),
    (3, 0.1, 0.5, 0.5, FAR + ["0.5", "2", "1e8"]),
    (3, 0.5, 0.0, 0.5, FAR + ["0.5", "2", "1e8"]),
    (100, 0.5, 0.5, 0.5, FAR + ["0.5", "2", "1e8"]),
    (2, 0.5, 0.7, 0.0, FAR + ["0.5", "2", "1e8"]),
    (2, 0.25, 0.3, 2.0, FAR + ["0.5", "2", "1e8"]),
    (5, 1.5, 0.9, 0.05, FAR + ["0.5", "2", "1e8"]),
    (2, 1.0, 0.5, 0.5, FAR + ["0.5", "2", "1e8"]),
    (2, 0.5, 0.34, 0.3, FAR + ["0.5", "2"]),                                  # 2e-3 above the (5.12) pole 1/3
    (3, 2.5, 0.6, 0.2, FAR + ["0.5", "2", "1e8"]),
    (10, 0.75, 0.2, 10.0, FAR + ["0.5", "2", "1e8"]),
    (2, 0.95, 0.34, 1e-3, ["1e-20", "0.5", "0.99", "1.01", "2"]),         # k_kappa = 0.031: next to the (5.15) pole
    (3, 1.5, 0.05, 0.05572671913396098, ["1e-20", "0.5", "0.99", "1.01", "2"]),   # k_a2 = 1.02: next to (4.17)'s
]
# Where the Frobenius reference above fails (its continuation diverges once zeta*/theta <~ 1e-2, i.e. alpha >~ 0.99
# at theta = 1/2, and at alpha = 1; at q = 32, theta = 500 (xi*_s = 1e99, B = 33) it gives another function, 30 %
# off mpmath.odefun and three scipy integrators, which agree with each other): the mpmath.odefun reference of
# imm_ns.unsteady.reference (Taylor series in ln xi*, written separately from the paper), at 30 digits.
ODEFUN_SETS = [  # (d, q, alpha, theta, ratios below xi*_s, ratios above, U below, U above)
    (3, 0.5, 0.99, 0.5, ["1e-5", "0.05", "0.5"], ["2", "20"], 30, 30),
    (3, 0.5, 0.999999, 0.5, ["0.05", "0.5"], ["2", "20"], 30, 30),
    (3, 0.5, 1.0, 0.3, ["1e-3", "0.5"], ["2", "20"], 15, 60),     # above: the eta* mode decays as xi*^(-1/3) only
    (3, 0.0, 0.999999, 0.3, ["0.01", "0.5"], ["2", "20"], 30, 30),
]


class Model(R.Model):
    def __init__(self, d, q, alpha, theta, dps=45):
        mp.mp.dps = dps
        fq = Fraction(q).limit_denominator(1000)
        self.d = mp.mpf(d)
        self.q = mp.mpf(fq.numerator) / fq.denominator
        fp = fq / (1 + fq)
        self.A, self.B = fp.numerator, fp.denominator
        self.p = mp.mpf(self.A) / self.B
        self.alpha, self.theta = mp.mpf(alpha), mp.mpf(theta)
        d, a = self.d, self.alpha
        self.zeta = (1 - a**2) / (2 * d)
        self.nu02 = (1 + a) * (d + 1 - a) / (d * (d + 2))
        self.nu21 = (1 + a) * (5 * d + 4 - a * (d + 8)) / (4 * d * (d + 2))
        self.nu40 = (1 + a) * (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 - 3 * a**3) / (8 * d * (d + 2))
        self.lam1 = (1 + a) ** 2 * (4 * d - 1 - 6 * a + 3 * a**2) / (8 * d**2)
        self.N0 = d * self.lam1 / (d + 2) + 2 * self.zeta - self.nu40
        self.c = 2 * (d - 1) / (d * (d + 2))
        f = lambda w: w**self.B - 2 * self.theta * w**self.A - self.zeta  # noqa: E731
        lo, hi = mp.mpf(0), mp.mpf(1)
        while f(hi) < 0:
            hi *= 2
        while f(hi / 2) > 0:
            hi /= 2
        lo = hi / 2 if f(hi / 2) < 0 else lo
        for _ in range(4000):                       # bisection to full precision (f(0) = 0 at alpha = 1)
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
            if hi - lo < hi * mp.mpf(10) ** (3 - dps):
                break
        self.ws = (lo + hi) / 2
        self.xis = self.ws**self.B
        self.gs = self.theta * self.xis**self.p
        self.lamT = self.xis + self.q * self.zeta


def one(case):
    if case[0] == "odefun":
        return odefun_rows(*case[1:])
    d, q, alpha, theta, ratio, xi = case
    m = Model(d, q, alpha, theta)
    v = m.normal(mp.mpf(xi))
    return [[d, repr(q), repr(alpha), repr(theta), ratio, repr(xi), mp.nstr(m.xis, 25)] +
            ["NaN" if mp.isnan(v[KEY[k]]) else mp.nstr(v[KEY[k]], 25) for k in NAMES] + ["frobenius"]]


def odefun_rows(d, q, alpha, theta, ratios, xis, U, nan):
    """Rows from imm_ns.unsteady.reference (one side per call); NaN where the solver's validity says so (that
    reference integrates whatever it is given)."""
    from imm_ns.unsteady.reference import reference
    vals, xs = reference(xis, d, q, alpha, theta, dps=30, U=U)
    # at alpha = 1, A0 = 0 exactly and a2, da2/dtheta, mu*, e*_D vanish identically; that reference carries A0 as the
    # printed sum at 30 digits, i.e. 1e-31 of rounding, which it integrates: written as the exact 0
    zero = {"a2", "a2_theta", "mu", "eD"} if alpha == 1 else set()
    return [[d, repr(q), repr(alpha), repr(theta), r, repr(x), mp.nstr(xs, 25)] +
            ["NaN" if k in nan else "0.0" if k in zero else mp.nstr(v[j], 25) for j, k in enumerate(NAMES)] +
            ["odefun"] for r, x, v in zip(ratios, xis, vals)]


def cases():
    sys.path.insert(0, os.path.join(HERE, "..", "..", "src"))
    from imm_ns.unsteady.solver import steady_point
    from imm_ns.unsteady import equations as eq
    from imm_ns.unsteady.solver import validity
    out = []
    for d, q, alpha, theta, below, above, u_below, u_above in ODEFUN_SETS:
        xs = steady_point(d, q, alpha, theta)
        val = validity(eq.make_model(d, q, alpha, theta))
        for side, ratios, U in (("cooling", below, u_below), ("heating", above, u_above)):
            nan = {k for k, why in val[side].items() if why}
            out.append(("odefun", d, q, alpha, theta, ratios, [float(r) * xs for r in ratios], U, nan))
    for d, q, alpha, theta, ratios in SETS:
        xs = steady_point(d, q, alpha, theta)
        out += [(d, q, alpha, theta, r, float(r) * xs) for r in ratios]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(HERE, "unsteady_domain_values.csv"))
    ap.add_argument("--alpha", type=float, default=None, help="only the sets with this alpha (to redo a few rows)")
    args = ap.parse_args()
    todo = [c for c in cases() if args.alpha is None or (c[3] if c[0] == "odefun" else c[2]) == args.alpha]
    with ProcessPoolExecutor(args.jobs) as ex:
        rows = [row for rs in ex.map(one, todo) for row in rs]
    with open(args.out, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["d", "q", "alpha", "theta", "ratio", "xi", "xi_s"] + list(NAMES) + ["source"])
        w.writerows(rows)
    print(f"wrote {args.out}: {len(rows)} rows")


if __name__ == "__main__":
    main()
