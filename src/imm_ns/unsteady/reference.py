r"""Independent high-precision reference for :mod:`imm_ns.unsteady.solver` (mpmath; test and accuracy use only).

Written again from the paper, sharing no code with the solver: the rates (2.17)-(2.20) and
(2.12.1) are transcribed here, the six equations (4.16), (4.18.1), (5.4)-(5.6), (5.10) are taken in
the plain variable u = ln xi* (dy/du = (P y - S)/((1+q) Lambda*)), the steady point is found by
mpmath's root finder, and the integration is mpmath's Taylor-series method (``mpmath.odefun``)
from a far-end start: u0 = ln xi*_s - U (below xi*_s; start value: the xi* -> 0 limit S/P) or
u0 = ln xi*_s + U (above; start value: the quasi-static S/P). The start's error is damped by the
equations themselves by at least exp(-36) at the requested points (checked by the caller through
two values of U).
"""
from __future__ import annotations

import mpmath as mp


def _rates(a, d):
    return dict(nu02=(1 + a) * (d + 1 - a) / (d * (d + 2)), nu21=(1 + a) * (5 * d + 4 - a * (d + 8)) / (4 * d * (d + 2)),
                nu40=(1 + a) * (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 - 3 * a**3) / (8 * d * (d + 2)),
                lam1=(1 + a) ** 2 * (4 * d - 1 - 6 * a + 3 * a**2) / (8 * d**2), zeta=(1 - a**2) / (2 * d))


def reference(xi, d, q, alpha, theta, dps=30, U=None):
    """(a2, a2_theta, eta, kappa, mu, eD) at each xi* (list of mpf tuples), and xi*_s; points on one side only."""
    with mp.workdps(dps):
        a, d, q, th = mp.mpf(alpha), mp.mpf(d), mp.mpf(q), mp.mpf(theta)
        r = _rates(a, d)
        z, c = r["zeta"], 2 * (d - 1) / (d * (d + 2))
        A0 = d / (d + 2) * r["lam1"] + 2 * z - r["nu40"]
        p = q / (1 + q)
        lam = lambda x: x - 2 * th * x**p - z  # noqa: E731
        xs = z + 2 * th if q == 0 else mp.findroot(lam, (2 * th) ** (1 + q) + (1 + q) * z + 1)
        xi = [mp.mpf(x) for x in xi]
        below = xi[0] < xs
        if any((x < xs) != below for x in xi):
            raise ValueError("reference: all points on one side of xi*_s")

        def coef(u, y):
            x = mp.exp(u)
            g = th * x**p
            L = (1 + q) * (x - 2 * g - z)
            a2, b, eta, ka, mu, e = y
            B = r["nu40"] - 2 * z + 2 * x
            a2p = (B * a2 - A0) / (L * x)
            Sb = -2 * (1 + q) * x ** ((1 + 2 * q) / (1 + q)) * a2p
            Lam = x - 2 * g - z
            P = [B, B, (1 - q) * Lam + r["nu02"] + 2 * g, (2 - q) * Lam - x - q * z + r["nu21"] + 3 * g,
                 (2 - q) * Lam + r["nu21"] + 3 * g, (2 - q) * Lam + r["nu40"] + 4 * g]
            S = [A0, Sb, 2 / (d + 2), c * (1 + 2 * a2 - (1 + q) * x * a2p),
                 z * ka + c * (a2 - th / (1 + q) * b - x * a2p),
                 -(2 * (1 + q) + d) / (2 * d) * x * a2p - th / (2 * (1 + q)) * b]
            return P, S, L

        def f(u, y):
            P, S, L = coef(u, y)
            return [(Pi * yi - Si) / L for Pi, yi, Si in zip(P, y, S)]

        if U is None:
            U = 40
        if below:
            u0 = mp.log(xs) - U
            lam0, g0 = (-(z + 2 * th), th) if q == 0 else (-z, 0)
            a20 = A0 / (r["nu40"] - 2 * z)
            ka0 = c * (1 + 2 * a20) / ((2 - q) * lam0 - q * z + r["nu21"] + 3 * g0)
            y0 = [a20, mp.mpf(0), 2 / (d + 2) / ((1 - q) * lam0 + r["nu02"] + 2 * g0), ka0,
                  (z * ka0 + c * a20) / ((2 - q) * lam0 + r["nu21"] + 3 * g0), mp.mpf(0)]
        else:
            u0 = mp.log(xs) + U
            y0 = [mp.mpf(0)] * 6
            for _ in range(6):                       # quasi-static start: S/P with the slopes of the previous guess
                P, S, _ = coef(u0, y0)
                y0 = [Si / Pi for Pi, Si in zip(P, S)]
        sgn = 1 if below else -1                     # mpmath.odefun integrates toward increasing abscissa only
        sol = mp.odefun(lambda w, y: [sgn * v for v in f(sgn * w, y)], sgn * u0, y0)
        order = sorted(range(len(xi)), key=lambda i: abs(mp.log(xi[i]) - u0))
        out = [None] * len(xi)
        for i in order:
            out[i] = tuple(sol(sgn * mp.log(xi[i])))
        return out, xs
