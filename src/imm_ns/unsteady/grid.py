"""The variable rho and the panels of the unsteady solver (docs/unsteady.md, Sec. 6): positions from rho
without overflow or cancellation, the Chebyshev degree for a tolerance, and the panel edges of a side,
which depend on the parameters only (never on the requested points)."""
from __future__ import annotations

import math

import numpy as np

from imm_ns.unsteady import chebyshev as cheb
from imm_ns.unsteady import equations as eq

RATIO_MAX = 1e8                  # largest xi*/xi*_s solved above xi*_s (below, every xi* > 0, subnormals included)

# Unknowns. a2 (4.16); f = B a2 - A0 = (1+q) Lambda* xi* a2' (its own equation, below), from which
# X = xi* a2' = f/((1+q) Lambda*) without the cancellation B a2 - A0 (the earlier form took a2' from
# a2 - a2_s and lost every digit of a2', hence of b, e*_D, as xi* -> 0); b = da2/dtheta (4.18.1);
# eta*, kappa*, mu*, e*_D. Each is carried scaled, z = y/psi with psi = x^a t^m, so that z tends to a
# nonzero constant at both ends of each side and keeps its relative accuracy where y -> 0 (b ~ xi*^(1+p),
# e*_D ~ xi* as xi* -> 0; the power decay as xi* -> infinity).
ORDER = ("a2", "f", "a2_theta", "eta", "kappa", "mu", "eD")
NEEDS = {"a2": (), "f": (), "a2_theta": ("f",), "eta": (), "kappa": ("a2", "f"), "mu": ("a2", "f", "a2_theta", "kappa"),
         "eD": ("f", "a2_theta")}


# --- the variable rho and positions --------------------------------------------------------------------
#
# Cooling side (xi* < xi*_s): rho = ln(t/(-x)), t = xi*/xi*_s = 1 + x in (0, 1), rho in (-inf, inf); heating side
# (xi* > xi*_s): rho = ln x. Positions come from rho in forms that neither overflow nor cancel for any rho
# (the earlier 1/(1 + exp(-rho)) overflowed below rho = -709, i.e. xi* < 1e-308 xi*_s: one subnormal xi* in the
# list made the whole side NaN).

def _positions(side, rho):
    """(x, t, ln t) at ``rho``: x = xi*/xi*_s - 1, t = 1 + x, without overflow or subtraction."""
    rho = np.asarray(rho, dtype=float)
    if side == "cooling":
        e = np.exp(-np.abs(rho))                      # <= 1
        pos = rho >= 0
        t = np.where(pos, 1 / (1 + e), e / (1 + e))
        x = np.where(pos, -e / (1 + e), -1 / (1 + e))
        lt = np.where(pos, -np.log1p(e), rho - np.log1p(e))
        return x, t, lt
    x = np.exp(rho)
    return x, 1 + x, np.log1p(x)


def _rho(side, xi, xi_s):
    """rho of the requested xi* (each side), from the differences xi* - xi*_s (exact near xi*_s)."""
    if side == "cooling":
        return np.log(xi) - np.log(xi_s - xi)
    return np.log(xi - xi_s) - math.log(xi_s)


def _degree(tol):
    """Chebyshev degree per panel for a requested tolerance (calibrated by :func:`accuracy_points`)."""
    return int(min(40, max(6, math.ceil(4 + 1.2 * -math.log10(tol)))))


SIGMA_NEAR = 40.0             # |x| = e^-40 = 4e-18: closer to xi*_s than any float xi* != xi*_s
DAMPING = 40.0                # every mode of a crude start is damped by e^-40 before the first point it can reach
MAX_PANELS = 2000
OVERFLOW = ("the normal solution leaves the float range on the way from its far end (it grows through a range of "
            "xi* where the mode decays slower than the temperature scale, e.g. small q > 0 at large theta)")
TINY = 5e-324


def _grid(sd):
    """Panel edges in sigma (= dir * rho, increasing in time) from the march's start to SIGMA_NEAR, and whether
    the start is good to rounding (frozen coefficients, or every mode damped by e^-40 before the first point).

    A function of the parameters only, never of the requested points: every xi* gets the same value whatever
    else is in the list. Below xi*_s the coefficients vary through three kinds of terms, each like exp(c rho)
    where it matters: xi* and x (c = 1), gamma* ~ t^p (c = p) and, at alpha = 1 only (zeta* = 0, Lambda* ->
    -2 gamma*), xi*/gamma* ~ t^(1-p) (c = 1 - p); a term stops mattering where it is below 1e-18 of the
    constant parts. Panels have length 3/c (2 where c = 1) for the fastest term that matters;
    where none does ('frozen', not at alpha = 1) one last panel reaches below the lowest reachable point
    (xi* = 5e-324) and the start value S/P there is exact. Above xi*_s every term has c <= 1: panels of 2.
    """
    m, side = sd.m, sd.side
    if side == "cooling":
        sig_low = math.log(TINY) - math.log(m.xi_s) - 1.0
        far = eq.far_cooling_rates(m)
        zeta_eff = m.zeta + 2 * m.theta if m.q == 0 else m.zeta
        scales = [v for v in far.values() if v > 0] + [m.B0] + ([zeta_eff] if zeta_eff > 0 else [])
        small = min(scales)
        big = 100 * (4 + m.q)
        terms = [(1.0, -math.log(big * max(1.0, m.xi_s) / small) - 42)]
        if m.p > 0:
            terms.append((m.p, (-math.log(big * max(1.0, m.gamma_s) / small) - 42) / m.p if zeta_eff > 0
                          else -math.inf))
            if zeta_eff == 0:
                terms.append((1 - m.p, (-math.log(big) - 42) / (1 - m.p)))
    else:
        sig_low = -math.log(RATIO_MAX) - 1.0
        terms = [(1.0, -math.inf)]
    edges = [SIGMA_NEAR]
    damp, sig = 0.0, SIGMA_NEAR
    grown = {c: 0.0 for c in sd.names}       # integral of the growth rate from sigma to SIGMA_NEAR, and its minimum
    low = dict(grown)
    overflow = set()
    while len(edges) < MAX_PANELS:
        rho = sd.dir * sig
        rates = [c for c, start in terms if (rho > start if side == "cooling" else True)]
        if not rates:                                     # frozen: one last panel, start exact
            edges.append(min(sig, sig_low) - 2.0)
            return edges[::-1], True, overflow
        h = 2.0 if max(rates) >= 1 else max(2.0, 3.0 / max(rates))
        for _ in range(3):            # a growing mode (rate r > 0 in time) is resolved: r h <= 2 on every panel
            s = sd.state(sd.dir * cheb.panel_nodes(sig, sig - h, 8))
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                r = {c: np.where(s["W"] > 0, sd.dir * sd.rate(s, c) / s["W"], -np.inf) for c in sd.names}
            g = max([float(v.max()) for v in r.values()] + [0.0])
            if g * h <= 2.0 * (1 + 1e-12):
                break
            h = max(2.0 / g, 1e-3)
        a = sig - h
        for c in list(sd.names):
            grown[c] += float(np.mean(np.maximum(r[c], -1e300))) * h
            low[c] = min(low[c], grown[c])
            if grown[c] - low[c] > 690:                # amplified beyond the float range before xi*_s: drop it
                out = {c} | {k for k in sd.names if c in NEEDS[k]}
                overflow |= out
                sd.names = [k for k in sd.names if k not in out]
        if not sd.names:
            edges.append(a)
            return edges[::-1], True, overflow
        if a < sig_low:
            damp += max(min(float((-r[c]).min()) for c in sd.names), 0.0) * (min(sig, sig_low) - a)
        edges.append(a)
        sig = a
        if a < sig_low and damp >= DAMPING:
            return edges[::-1], True, overflow
    return edges[::-1], False, overflow
