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

import numpy as np

from imm_ns.unsteady import chebyshev as cheb
from imm_ns.unsteady import equations as eq
from imm_ns.unsteady.grid import (MAX_PANELS, NEEDS, OVERFLOW, ORDER, RATIO_MAX, _degree, _grid,  # noqa: F401
                                  _positions, _rho)
from imm_ns.errors import InputError
from imm_ns.models import imm

NAMES = eq.NAMES
THETA_MAX = 1e3
Q_MIN_POSITIVE = 1e-300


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
    if 0 < q < Q_MIN_POSITIVE:       # 3/p, the panel length where only gamma* ~ xi*^p varies, would overflow
        raise InputError(f"q: {q:g} is positive but below {Q_MIN_POSITIVE:g}, where the normal solution is selected "
                         f"beyond ln xi* ~ -1/q, out of float range; allowed: q = 0 or {Q_MIN_POSITIVE:g} <= q <= "
                         f"{Q_MAX:g}")
    if d > D_MAX or q > Q_MAX or theta > THETA_MAX:
        raise InputError(f"d = {d}, q = {q:g}, theta = {theta:g}: outside the domain of the unsteady solver "
                         f"(imm-ns docs unsteady); allowed: d <= {D_MAX}, q <= {Q_MAX:g}, theta <= {THETA_MAX:g}")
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
                         f"is outside the domain of the unsteady solver (imm-ns docs stability, 'Domain of the unsteady "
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
