r"""Navier-Stokes coefficients of IMM away from the steady state: the normal solution at fixed theta.

The paper stops at the steady point (Sec. V: the unsteady equations "which we have not done").
Here (4.16), its theta-derivative (4.18.1), (5.4)-(5.6) and (5.10) are solved for d >= 2,
0 <= q <= 100, alpha in [0, 1], 0 <= theta <= 1000 with 1e-100 <= xi*_s(theta) <= 1e100 (the measured
domain: docs/stability.md, "Domain of the unsteady solver"), on both sides of xi*_s. Each is a linear ODE singular at
xi*_s (Lambda* = 0), where it alone selects nothing; the normal (hydrodynamic) solution is selected
at the far end of each side, where the motion comes from: T -> infinity (xi* -> 0) below xi*_s,
T -> 0 (xi* -> infinity) above it. It is the solution that trajectories of the closed moment
equations from ever hotter (or colder) initial states approach (``docs/unsteady.md``).

Numerics (docs/unsteady.md, Sec. 6): on each side the variable rho = ln(xi*/(xi*_s - xi*)) (below) or
ln(xi*/xi*_s - 1) (above) maps the side to the real line and makes every equation regular (the singular
factor Lambda* cancels against d xi*/d rho); piecewise Chebyshev collocation (:mod:`imm_ns.unsteady.chebyshev`)
marches from the far end toward xi*_s, the direction in which the other solutions die out, on panels that
depend on the parameters only, with every unknown scaled so that it keeps its relative accuracy where it
vanishes or decays.
"""
from __future__ import annotations

import math
import time

import numpy as np

from imm_ns.unsteady import chebyshev as cheb
from imm_ns.unsteady import equations as eq
from imm_ns.errors import InputError
from imm_ns.models import imm

NAMES = eq.NAMES
THETA_MAX = 1e3
RATIO_MAX = 1e8                  # largest xi*/xi*_s solved above xi*_s (below, every xi* > 0, subnormals included)


def _check(d, q, alpha, theta):
    from imm_ns.models.state import as_number
    d = as_number(d, "d", integer=True, what="an integer >= 2")
    if d < 2:
        raise InputError(f"d: expected an integer >= 2, got {d}; allowed: integers >= 2")
    q = as_number(q, "q")
    if q < 0:
        raise InputError(f"q: expected a number >= 0, got {q:g}; allowed: q >= 0")
    alpha = as_number(alpha, "alpha")
    if not 0 <= alpha <= 1:
        raise InputError(f"alpha: must lie in [0, 1], got {alpha:g}; allowed: 0 <= alpha <= 1")
    theta = as_number(theta, "theta")
    if theta < 0:
        raise InputError(f"theta: expected a number >= 0, got {theta:g}; allowed: theta >= 0 (Eq. 4.12)")
    if alpha == 1 and theta == 0:
        raise InputError("theta: alpha = 1 with theta = 0 has no steady state (the gas heats for ever, xi*_s = 0); "
                         "allowed: theta > 0 when alpha = 1")
    from imm_ns.models.state import D_MAX, Q_MAX
    if d > D_MAX or q > Q_MAX or theta > THETA_MAX:
        raise InputError(f"d = {d}, q = {q:g}, theta = {theta:g}: outside the domain of the unsteady solver "
                         f"(docs/unsteady.md); allowed: d <= {D_MAX}, q <= {Q_MAX:g}, theta <= {THETA_MAX:g}")
    return d, q, alpha, theta


def validity(m):
    """Per side ('cooling' = xi* < xi*_s, 'heating' = xi* > xi*_s) and quantity: None (normal solution
    exists and is unique) or the reason it does not. Also 'steady' (xi* = xi*_s itself)."""
    k = eq.exponents(m)
    far = eq.far_cooling_rates(m)
    out = {side: dict.fromkeys(NAMES) for side in ("cooling", "heating", "steady")}

    def bad(sides, names, why):
        for s in sides:
            for n in names:
                out[s][n] = out[s][n] or why

    both = ("cooling", "heating", "steady")
    if k["a2"] <= 1:
        bad(both, ("kappa", "mu", "eD"), f"past the pole of (4.17): k(a2) = {k['a2']:.4g} <= 1, so da2/dxi* and with it "
            "kappa*, mu*, e_D* diverge at xi*_s (no normal solution reaches the steady state)")
        bad(("steady",), ("a2_theta",), f"k(a2) = {k['a2']:.4g} <= 1: da2/dtheta diverges at xi*_s")
    if k["kappa"] <= 0:
        bad(both, ("kappa", "mu"), f"past the pole of (5.15): k(kappa) = {k['kappa']:.4g} <= 0, the heat-flux mode "
            "grows near the steady state and kappa*, mu* diverge there")
    if far["kappa"] <= 0:
        why = ("q = 0 and theta >= nu*_21 - 2 zeta*" if m.q == 0 else "past the free-cooling pole of (5.12)")
        bad(("cooling",), ("kappa", "mu"), f"{why}: P_kappa(xi* -> 0) = {far['kappa']:.4g} <= 0, so below xi*_s every "
            "solution tends to the same limit as T -> infinity and none is selected (no unique normal solution)")
    if far["mu"] <= 0:
        bad(("cooling",), ("mu",), f"past the pole of (5.13): P_mu(xi* -> 0) = {far['mu']:.4g} <= 0 (no unique normal "
            "solution of (5.6) below xi*_s)")
    hot = eq.far_heating_rates(m)
    if hot["kappa"] <= 0:         # eta* and kappa* share the limit 1 - q; mu* inherits kappa* through its source
        bad(("heating",), ("eta", "kappa", "mu"), f"q = {m.q:g} >= 1: P/xi* -> 1 - q = {hot['kappa']:.4g} <= 0 as "
            "T -> 0, so above xi*_s the solutions of (5.4)-(5.5) stay a bounded family and trajectories from ever "
            "colder states keep their initial stress and heat flux (no unique normal solution)")
    if hot["eD"] <= 0:
        bad(("heating",), ("mu", "eD"), f"q = {m.q:g} >= 2: P/xi* -> 2 - q = {hot['eD']:.4g} <= 0 as T -> 0 (no "
            "unique normal solution of (5.6), (5.10) above xi*_s)")
    return out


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


# Unknowns. a2 (4.16); f = B a2 - A0 = (1+q) Lambda* xi* a2' (its own equation, below), from which
# X = xi* a2' = f/((1+q) Lambda*) without the cancellation B a2 - A0 (the earlier form took a2' from
# a2 - a2_s and lost every digit of a2', hence of b, e*_D, as xi* -> 0); b = da2/dtheta (4.18.1);
# eta*, kappa*, mu*, e*_D. Each is carried scaled, z = y/psi with psi = x^a t^m, so that z tends to a
# nonzero constant at both ends of each side and keeps its relative accuracy where y -> 0 (b ~ xi*^(1+p),
# e*_D ~ xi* as xi* -> 0; the power decay as xi* -> infinity).
ORDER = ("a2", "f", "a2_theta", "eta", "kappa", "mu", "eD")
NEEDS = {"a2": (), "f": (), "a2_theta": ("f",), "eta": (), "kappa": ("a2", "f"), "mu": ("a2", "f", "a2_theta", "kappa"),
         "eD": ("f", "a2_theta")}


def _powers(m, side):
    """(a, m) of psi = x^a t^m for each unknown on ``side``."""
    p = m.p
    if side == "cooling":
        return {"a2": (0, 0.0), "f": (1, 1.0), "a2_theta": (0, 1 + p), "eta": (0, 0.0), "kappa": (0, 0.0),
                "mu": (0, 0.0), "eD": (0, 1.0)}
    return {"a2": (0, -1.0), "f": (1, -1.0), "a2_theta": (0, p - 2), "eta": (0, -1.0), "kappa": (0, -1.0),
            "mu": (0, -2.0), "eD": (0, -2.0)}


class _Side:
    r"""The seven equations in rho on one side, as W dz/drho = W R z - W F for the scaled unknowns z = y/psi.

    With dy/drho = G (P y - S), G = -1/((1+q) xi*_s L) below xi*_s and 1/((1+q) xi*_s L t) above (Lambda* = xi*_s x L
    cancels against d xi*/d rho): R = G P - dln|psi|/drho, F = G S/psi, S/psi written out so that no power of t
    is divided out numerically (t underflows to 0 at the far end of the cooling side; nothing breaks there).
    The rates P are the paper's, in two exact regroupings (with Lambda*, or with xi* = Lambda* + 2 gamma* + zeta*),
    e.g. P_kappa = (2-q)Lambda* - xi* - q zeta* + nu_21 + 3 gamma* = (1-q)Lambda* + gamma* + nu_21 - (1+q) zeta*
    = (1-q) xi* + (2q-1) gamma* + nu_21 - 2 zeta*, the better conditioned used at each node.
    Rows are weighted (W, W R, W F; :meth:`state`) so that no rate overflows.
    f solves -(1+q) Lambda* xi* f' + [B + 2(1+q) Lambda* xi*/B] f = -2(1+q) Lambda* xi* A0/B (from (4.16) with
    a2 = (A0 + f)/B, dB/dxi* = 2; one-to-one with the solutions of (4.16), same exponent k_a2 at xi*_s).
    """

    def __init__(self, m, side, solve):
        self.m, self.side = m, side
        self.dir = 1.0 if side == "cooling" else -1.0          # d sigma / d rho: sigma increases in time
        self.pw = _powers(m, side)
        # alpha = 1: A0 = zeta* = 0, so a2 = f = da2/dtheta = mu* = e*_D = 0 identically (their sources vanish)
        self.elastic = m.alpha == 1
        self.zero = {"a2", "f", "a2_theta", "mu", "eD"} if self.elastic else set()
        self.names = [c for c in ORDER if c in solve and c not in self.zero]
        self.xs_p = float(m.pow_p(m.xi_s))                                                   # xi*_s^p
        q, nu = m.q, _constants(m)
        # P = a Lambda* + b gamma* + k  or  a' xi* + b' gamma* + k'; the constants next to the poles of (5.12)
        # and (5.13) (nu_21 - 2 zeta*, nu_21 - (2-q) zeta*) in double-double, as in imm.py
        self.forms = {"eta": ((1 - q, 2.0, m.nu02), (1 - q, 2 * q, nu["02-(1-q)"])),
                      "kappa": ((1 - q, 1.0, nu["21-(1+q)"]), (1 - q, 2 * q - 1, nu["21-2"])),
                      "mu": ((2 - q, 3.0, m.nu21), (2 - q, 2 * q - 1, nu["21-(2-q)"])),
                      "eD": ((2 - q, 4.0, m.nu40), (2 - q, 2 * q, nu["40-(2-q)"]))}
        self.k1 = (2 * (1 + m.q) + m.d) / (2 * m.d)

    def state(self, rho):
        m = self.m
        x, t, lt = _positions(self.side, rho)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            tp = np.where(t > 1e-300, m.pow_p(np.maximum(t, 1e-300)), np.exp(m.p * lt))     # t^p
            if m.p == 0:
                sL = np.full_like(x, m.xi_s)
            else:
                sL = (m.xi_s * tp * np.expm1((1 - m.p) * lt) + m.zeta * np.expm1(m.p * lt)) / x
        xi = m.xi_s * t
        s = {"x": x, "t": t, "lt": lt, "tp": tp, "xi": xi, "sL": sL, "Lam": x * sL, "gamma": m.gamma_s * tp,
             "B": m.B0 + 2 * xi}
        # rows weighted by W = min(1, 1/|G|): W G = -1/max(u, 1), u = (1+q) xi*_s L, never overflows (at alpha = 1
        # L ~ t^p -> 0 below xi*_s and |G| exceeds float64 near xi* = 5e-324: W -> 0 makes those rows z = S/P)
        if self.side == "cooling":
            u = (1 + m.q) * sL
            s["W"], s["WG"] = np.minimum(u, 1.0), -1 / np.maximum(u, 1.0)
            s["dlpsi"] = {c: -a * t - k * x for c, (a, k) in self.pw.items()}
        else:
            s["W"], s["WG"] = np.ones_like(x), 1 / ((1 + m.q) * sL * t)
            s["dlpsi"] = {c: a + k * x / t for c, (a, k) in self.pw.items()}
        return s

    def psi(self, c, x, t, lt):
        a, k = self.pw[c]
        out = np.exp(k * lt) if k else np.ones_like(np.asarray(x, float))
        return out * x if a else out

    def rate(self, s, c):
        """W R of unknown ``c`` (W the row weight of :meth:`state`)."""
        m = self.m
        Lam, g, xi = s["Lam"], s["gamma"], s["xi"]
        if c in ("a2", "a2_theta"):
            P = s["B"]
        elif c == "f":
            P = s["B"] + 2 * (1 + m.q) * Lam * xi / s["B"]
        else:                # two exact forms of P (Lambda* = xi* - 2 gamma* - zeta*): the better conditioned per node
            (a, b, k), (a2, b2, k2) = self.forms[c]
            P = _best((a * Lam, b * g, k), (a2 * xi, b2 * g, k2))
        return s["WG"] * P - s["W"] * s["dlpsi"][c]

    def source(self, s, c, y):
        """W F = W G S/psi of unknown ``c`` (W the row weight of :meth:`state`); ``y`` holds the node values of the unknowns already solved: the
        unscaled 'a2', 'a2_theta', 'kappa' and the scaled 'zf' (z of f)."""
        m, t, sL, G = self.m, s["t"], s["sL"], s["WG"]
        q1 = 1 + m.q
        cool = self.side == "cooling"
        if c in ("kappa", "mu", "eD") or c == "a2_theta":
            zf = y["zf"]
            if self.elastic:
                X = 0.0
            else:
                X = t * zf / (q1 * sL) if cool else zf / (q1 * sL * t)      # xi* a2'
        if c == "a2":
            S = m.A0 * (1 if cool else t)
        elif c == "f":
            S = -2 * q1 * m.xi_s * sL * m.A0 / s["B"] * (1 if cool else t * t)
        elif c == "a2_theta":
            S = -2 * self.xs_p * zf / sL * (1 if cool else t)
        elif c == "eta":
            S = 2 / (m.d + 2) * (1 if cool else t)
        elif c == "kappa":
            S = m.c * (1 + 2 * y["a2"] - q1 * X) * (1 if cool else t)
        elif c == "mu":
            S = m.zeta * y["kappa"] + m.c * (y["a2"] - m.theta / q1 * y["a2_theta"] - X)
            if not cool:
                S = S * (t * t)
        elif cool:                                                           # e*_D / t
            S = -self.k1 * zf / (q1 * sL) - m.theta * y["zb"] * s["tp"] / (2 * q1)
        else:
            S = (-self.k1 * X - m.theta * y["a2_theta"] / (2 * q1)) * (t * t)
        return G * S


def _best(*forms):
    """Sum of the terms of whichever form has the smallest sum of |terms| at each node (the same value in exact
    arithmetic; the smaller rounding error, e.g. q = 0, theta = 1000 as xi* -> 0: Lambda* -> -2000 cancels 2 gamma*
    in the Lambda form of P_eta = 0.16, not in the xi form)."""
    sums = [sum(np.asarray(t, float) for t in f) for f in forms]
    size = [sum(np.abs(t) for t in f) for f in forms]
    return np.where(size[0] <= size[1], sums[0], sums[1])


def _constants(m):
    """nu_21 - c zeta* for the c that occur, in double-double from the exact alpha (imm._dd_rates), and the
    constants of the other rates (no pole: nu_02 - (1-q) zeta* = (1+alpha)^2/(2(d+2)) + q zeta* > 0)."""
    from imm_ns.models.numerics import DD, two_sum
    p, p_m, lin = imm._dd_rates(m.alpha, m.d)
    k = 4 * m.d * (m.d + 2)

    def nu21_minus(c_hi, c_lo=0.0):
        return (p * lin - DD(c_hi, c_lo) * p_m * (2 * (m.d + 2))).value() / k
    return {"21-2": nu21_minus(2.0), "21-(1+q)": nu21_minus(*two_sum(1.0, m.q)),
            "21-(2-q)": nu21_minus(*two_sum(2.0, -m.q)),
            "02-(1-q)": (1 + m.alpha) ** 2 / (2 * (m.d + 2)) + m.q * m.zeta,
            "40-(2-q)": m.B0 + m.q * m.zeta}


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


def _march(m, side, solve, rho_req, tol):
    """Solve one side on the panels of :func:`_grid` from the start to the requested point nearest xi*_s;
    the scaled unknowns z at ``rho_req`` (dict name -> array)."""
    sd = _Side(m, side, solve)
    n = _degree(tol)
    sig = sd.dir * np.asarray(rho_req, dtype=float)
    if not sd.names:                                  # alpha = 1 with no eta*, kappa* on this side: all zero
        return sd, {c: np.zeros(sig.size) for c in sd.zero}, True, set()
    edges, converged, overflow = _grid(sd)
    if not sd.names:
        return sd, {c: np.zeros(sig.size) for c in sd.zero}, converged, overflow
    last = min(int(np.searchsorted(edges, sig.max(), side="left")), len(edges) - 1)
    panels, z_last = [], None
    for a, b in zip(edges[:last], edges[1:last + 1]):
        ra, rb = sd.dir * a, sd.dir * b
        s = sd.state(cheb.panel_nodes(ra, rb, n))
        y = {c: np.zeros(n + 1) for c in ("a2", "zf", "a2_theta", "zb")} if sd.elastic else {}
        zs = {}
        for c in sd.names:
            R = sd.rate(s, c)
            F = sd.source(s, c, y)
            z0 = z_last[c] if z_last is not None else F[0] / R[0]
            z = cheb.solve_panel(ra, rb, n, R, F, z0, s["W"])
            zs[c] = z
            if c == "f":
                y["zf"] = z
            else:
                y[c] = z * sd.psi(c, s["x"], s["t"], s["lt"])
                if c == "a2_theta":
                    y["zb"] = z
        z_last = {c: zs[c][-1] for c in sd.names}
        panels.append((ra, rb, zs))
    out = {c: np.full(sig.size, np.nan) for c in sd.names}
    out.update({c: np.zeros(sig.size) for c in sd.zero})
    bounds = np.array([sd.dir * p[1] for p in panels])
    idx = np.minimum(np.searchsorted(bounds, sig, side="left"), len(panels) - 1)
    for j in np.unique(idx):
        sel = idx == j
        ra, rb, zs = panels[j]
        for c in sd.names:
            out[c][sel] = cheb.interpolate(ra, rb, n, zs[c], sd.dir * sig[sel])
    return sd, out, converged, overflow


def normal_solution(xi, d, q, alpha, theta, *, tol=1e-12):
    r"""The normal solution of the unsteady IMM equations at fixed theta, at the points ``xi`` (= xi*).

    Parameters
    ----------
    xi : array_like
        Reduced noise strengths xi* > 0 (Eq. 4.12.1). A value equal to ``xi_s`` gets the steady
        values (3.13), (4.19), (5.14)-(5.17), the limits of the normal solution there.
    d, q, alpha, theta
        Dimension, collision-frequency exponent (2.4), coefficient of restitution, and the bath
        parameter theta of Eq. (4.12) (theta = 0: stochastic thermostat, beta = 0).
    tol : float
        Target accuracy of the collocation (sets the Chebyshev degree).

    Returns
    -------
    dict
        ``a2`` (4.16), ``a2_theta`` (da2/dtheta at fixed xi*, from (4.18.1)), ``eta`` (5.4),
        ``kappa`` (5.5), ``mu`` (5.6), ``eD`` (5.10), arrays like ``xi``; ``xi_s`` (root of
        Lambda* = 0, Eq. 5.7); ``valid`` (bool array: all six exist there); ``reason`` (list of str,
        '' where valid); ``invalid`` (quantity -> bool array); ``why`` (quantity -> its reasons, '' where it
        is valid everywhere); ``exponents`` (k of each equation).
        NaN where no unique normal solution exists.
    """
    d, q, alpha, theta = _check(d, q, alpha, theta)
    xi_arr = np.asarray(xi, dtype=float)
    flat = np.atleast_1d(xi_arr).ravel()
    if flat.size == 0:
        raise InputError("xi: empty list; allowed: one or more numbers > 0")
    bad = flat[~(np.isfinite(flat) & (flat > 0))]
    if bad.size:
        raise InputError(f"xi: expected numbers > 0, got {float(bad[0]):g}; allowed: finite xi* > 0")
    m = _model(d, q, alpha, theta)
    with np.errstate(over="ignore", under="ignore"):
        ratio = flat / m.xi_s
    out_of = flat[ratio > RATIO_MAX]
    if out_of.size:
        r0 = float(out_of[0]) / m.xi_s
        raise InputError(f"xi: {float(out_of[0]):g} is {'more than 1e308' if math.isinf(r0) else f'{r0:.3g}'} xi*_s "
                         f"(xi*_s = {m.xi_s:.6g}); allowed: 0 < xi*/xi*_s <= {RATIO_MAX:g}")
    val = validity(m)
    out = {k: np.full(flat.size, np.nan) for k in NAMES}
    invalid = {k: np.zeros(flat.size, bool) for k in NAMES}
    reasons = [[] for _ in range(flat.size)]
    for side, sel in (("cooling", flat < m.xi_s), ("heating", flat > m.xi_s), ("steady", flat == m.xi_s)):
        if not np.any(sel):
            continue
        ok = {k: val[side][k] is None for k in NAMES}
        if side == "steady":
            res = eq.steady_values(m)
            res = {k: np.full(sel.sum(), res[k]) for k in NAMES}
        else:
            res, converged, overflow = _side_values(m, side, ok, flat[sel], tol)
            if not converged:                # not met inside the domain (tests/test_unsteady.py, domain sweep)
                why = (f"the start of the march could not be damped within {MAX_PANELS} panels (a rate of the "
                       "equations is too close to 0 at the far end); no value to the stated accuracy")
                for k in NAMES:
                    if ok[k]:
                        ok[k], val[side][k] = False, why
            for k in overflow:
                if ok[k]:
                    ok[k], val[side][k] = False, OVERFLOW
        for k in NAMES:
            if ok[k]:
                out[k][sel] = res[k]
            else:
                invalid[k][sel] = True
                for i in np.flatnonzero(sel):
                    reasons[i].append((k, val[side][k]))
    shape = xi_arr.shape
    valid = ~np.any([invalid[k] for k in NAMES], axis=0)
    why = {k: " | ".join(sorted({w for r in reasons for q_, w in r if q_ == k})) for k in NAMES}
    return {**{k: out[k].reshape(shape) for k in NAMES}, "xi_s": m.xi_s, "valid": valid.reshape(shape),
            "reason": [_join(r) for r in reasons], "invalid": {k: v.reshape(shape) for k, v in invalid.items()},
            "why": why, "exponents": eq.exponents(m)}


def _side_values(m, side, ok, xi, tol):
    """The valid quantities at the points ``xi`` of one side (dict name -> array)."""
    solve = {k for k in NAMES if ok[k]} | {"a2", "f"}
    for c in list(solve):
        solve |= set(NEEDS[c])
    with np.errstate(all="ignore"):
        sd, z, converged, grown = _march(m, side, solve, _rho(side, xi, m.xi_s), tol)
        t = xi / m.xi_s                                  # psi from the exact ratio, not from rho (|rho| eps)
        res = {}
        for c in NAMES:
            if c in z:
                a, k = sd.pw[c]
                res[c] = z[c] * (np.power(t, k) if k else 1.0)
    overflow = sorted({c for c in res if not np.all(np.isfinite(res[c]))} | (grown & set(NAMES)))
    return res, converged, overflow


def _model(d, q, alpha, theta):
    """:func:`equations.make_model` with xi*_s outside :data:`equations.XI_S_RANGE` as a one-line InputError."""
    try:
        return eq.make_model(d, q, alpha, theta)
    except eq.SteadyPointOutOfRange as exc:
        where, value = exc.args
        lo, hi = eq.XI_S_RANGE
        z = float(imm.cooling_rate(alpha, d))
        p = q / (1 + q)
        if where == "above":          # theta at which xi*_s = 1e100: 2 theta xi^p = xi - zeta
            bound = f"theta <= {(hi - z) / (2 * hi ** p):.4g}"
            shown = f">= {value:.3g}" if math.isfinite(value) else "> 1e308"
        else:
            bound = f"theta >= {(lo - z) / 2 if q == 0 else lo ** (1 - p) / 2:.4g}"
            shown = f"= {value:.3g}"
        raise InputError(f"theta: xi*_s(theta) {shown} at d = {d}, q = {q:g}, alpha = {alpha:g}, theta = {theta:g} "
                         f"is outside the domain of the unsteady solver (docs/stability.md, 'Domain of the unsteady "
                         f"solver'); allowed: {lo:g} <= xi*_s <= {hi:g}, here {bound}") from None


def _join(pairs):
    """'eta, kappa: <why>; mu: <why>' from (quantity, reason) pairs (quantities that share a reason together)."""
    by_reason = {}
    for k, why in pairs:
        by_reason.setdefault(why, []).append(k)
    return "; ".join(f"{', '.join(ks)}: {why}" for why, ks in by_reason.items())


def steady_point(d, q, alpha, theta):
    """xi*_s(theta): the root of Lambda* = 0 (Eqs. 5.7, 4.11)."""
    d, q, alpha, theta = _check(d, q, alpha, theta)
    return _model(d, q, alpha, theta).xi_s


def exponents(d, q, alpha, theta):
    """k_y = P_y(xi*_s)/lambda_T for each equation (``docs/unsteady.md``, local analysis)."""
    d, q, alpha, theta = _check(d, q, alpha, theta)
    return eq.exponents(_model(d, q, alpha, theta))


def local_exponents(d, q, alpha, theta):
    r"""Leading power e_y of :math:`|y - y_s| \propto |\xi^*-\xi^*_s|^{e_y}` on the normal solution (generic C != 0).

    e = min(1, k_y, and the powers y inherits through its source): a2' carries :math:`|x|^{k_{a2}-1}` into
    da2/dtheta, kappa*, mu*, e*_D, and kappa* its own :math:`|x|^{k_\kappa}` into mu*. The slope at
    xi*_s is finite where e = 1 and infinite where e < 1.
    """
    k = exponents(d, q, alpha, theta)
    ka = k["a2"] - 1
    e = {"a2": min(1, k["a2"]), "a2_theta": min(1, ka), "eta": min(1, k["eta"])}
    e["kappa"] = min(1, k["kappa"], ka)
    e["mu"] = min(1, k["mu"], e["kappa"], ka)
    e["eD"] = min(1, k["eD"], ka)
    return e


def one_sided_slopes(d, q, alpha, theta, h=1e-8):
    """(left, right) slope dy/dxi* at xi*_s of each quantity: +-inf where :func:`local_exponents` < 1 (sign from the
    solution at |x| = h), else the difference quotient at |x| = h (its error is O(h) plus the next power of
    ``docs/unsteady.md``; near a resonance k(a2) ~ 2 that power is |x|^(k-2) and converges slowly)."""
    e = local_exponents(d, q, alpha, theta)
    xs = steady_point(d, q, alpha, theta)
    pts = xs * np.array([1 - h, 1 + h])
    r = normal_solution(np.append(pts, xs), d, q, alpha, theta)
    out = {}
    for k in NAMES:
        quot = (r[k][:2] - r[k][2]) / (pts - xs)
        out[k] = tuple(float(np.copysign(np.inf, v)) if e[k] < 1 else float(v) for v in quot)
    return out


REFERENCE_CASE = (3, 0.5, 0.5, 1.0)          # d, q, alpha, xi*_s of Figs. 3-6
REFERENCE_POINTS = ((0.05, 0.5, 0.9), (1.1, 2.0, 20.0))


def accuracy_points(tolerances=(1e-4, 1e-6, 1e-8, 1e-10, 1e-12), reference=None, repeats=5):
    """(tolerance, error, seconds) rows: the solver against the mpmath.odefun reference
    (:mod:`imm_ns.unsteady.reference`, 20 digits) at :data:`REFERENCE_CASE`, both sides.

    ``error`` is the largest relative error of the six quantities at :data:`REFERENCE_POINTS` (x xi*_s);
    ``seconds`` the best of ``repeats`` solver calls. ``reference`` may pass precomputed reference values
    (list of 6-tuples, points in order); computing them takes about a minute.
    """
    from imm_ns.models import imm
    d, q, alpha, xi_s = REFERENCE_CASE
    theta = float(imm.theta_steady(alpha, d, q, xi_s))
    xs = steady_point(d, q, alpha, theta)
    pts = [[r * xs for r in side] for side in REFERENCE_POINTS]
    if reference is None:
        from imm_ns.unsteady.reference import reference as ref_fn
        reference = [tuple(float(v) for v in row) for side in pts for row in ref_fn(side, d, q, alpha, theta, dps=20,
                                                                                     U=30)[0]]
    ref = np.array(reference)
    flat = np.concatenate(pts)
    rows = []
    for tol in tolerances:
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = normal_solution(flat, d, q, alpha, theta, tol=tol)
            best = min(best, time.perf_counter() - t0)
        got = np.array([r[k] for k in NAMES]).T
        err = float(np.max(np.abs(got - ref) / np.abs(ref)))
        rows.append((tol, err, best))
    return rows
