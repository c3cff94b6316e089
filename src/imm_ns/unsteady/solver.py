r"""Navier-Stokes coefficients of IMM away from the steady state: the normal solution at fixed theta.

The paper stops at the steady point (Sec. V: the unsteady equations "which we have not done").
Here (4.16), its theta-derivative (4.18.1), (5.4)-(5.6) and (5.10) are solved for any d >= 2,
q >= 0, alpha in [0, 1], theta >= 0, on both sides of xi*_s(theta). Each is a linear ODE singular at
xi*_s (Lambda* = 0), where it alone selects nothing; the normal (hydrodynamic) solution is selected
at the far end of each side, where the motion comes from: T -> infinity (xi* -> 0) below xi*_s,
T -> 0 (xi* -> infinity) above it. It is the solution that trajectories of the closed moment
equations from ever hotter (or colder) initial states approach (``docs/unsteady.md``).

Numerics: on each side the variable rho = ln(xi*/(xi*_s - xi*)) (below) or ln(xi*/xi*_s - 1) (above)
maps the side to the real line and makes every equation regular (the singular factor
Lambda* cancels against d xi*/d rho); piecewise Chebyshev collocation (:mod:`imm_ns.unsteady.chebyshev`)
marches from the far end toward xi*_s, the direction in which the other solutions die out.
"""
from __future__ import annotations

import math
import time

import numpy as np

from imm_ns.unsteady import chebyshev as cheb
from imm_ns.unsteady import equations as eq
from imm_ns.errors import InputError

NAMES = eq.NAMES
THETA_MAX = 1e3
RATIO_MAX = 1e8                  # xi*/xi*_s solved above; beyond, a2 = a2_s + v loses its relative precision
                                 # (below xi*_s every ratio down to 1e-30 is tested against the free-cooling limit)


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


def _positions(side, rho):
    """x = xi*/xi*_s - 1, 1 + x and ln(1 + x) from rho, without subtraction near the steady point."""
    rho = np.asarray(rho, dtype=float)
    if side == "cooling":
        return -1 / (1 + np.exp(rho)), 1 / (1 + np.exp(-rho)), -np.log1p(np.exp(-rho))
    e = np.exp(rho)
    return e, 1 + e, np.log1p(e)


def _rho(side, x, xp1):
    return np.log(xp1) - np.log(-x) if side == "cooling" else np.log(x)


class _Side:
    """Coefficients of the six ODEs in rho on one side: dz/drho = R z - F, z = y (1+x)^m above xi*_s."""

    def __init__(self, m, side, ok):
        self.m, self.side, self.ok = m, side, ok
        self.dir = 1.0 if side == "cooling" else -1.0
        q = m.q
        heat = side == "heating"
        self.scale = {"v": 0.0, "a2_theta": (2 + q) / (1 + q) if heat else 0.0, "eta": 1.0 if heat else 0.0,
                      "kappa": 1.0 if heat else 0.0, "mu": 2.0 if heat else 0.0, "eD": 2.0 if heat else 0.0}

    def G(self, s):
        m = self.m
        if self.side == "cooling":
            return -1 / ((1 + m.q) * m.xi_s * s["L"])
        return 1 / ((1 + m.q) * m.xi_s * s["L"] * s["xp1"])

    def coefficients(self, s, name, y):
        """(R, F) of component ``name`` at the nodes ``s``; ``y`` holds the components already solved (unscaled)."""
        m, G = self.m, self.G(s)
        if name == "v":
            P, S = eq.rate_a2(m, s), eq.source_a2_deviation(m, s)
        elif name == "a2_theta":
            P, S = eq.rate_a2(m, s), eq.source_a2_theta(m, s, y["a2p"])
        elif name == "eta":
            P, S = eq.rate_eta(m, s), eq.source_eta(m, s)
        elif name == "kappa":
            P, S = eq.rate_kappa(m, s), eq.source_kappa(m, s, y["a2"], y["a2p"])
        elif name == "mu":
            P, S = eq.rate_mu(m, s), eq.source_mu(m, s, y["a2"], y["a2p"], y["a2_theta"], y["kappa"])
        else:
            P, S = eq.rate_eD(m, s), eq.source_eD(m, s, y["a2p"], y["a2_theta"])
        k = self.scale[name]
        R = G * P + (k * s["x"] / s["xp1"] if k else 0.0)
        F = G * S * (s["xp1"] ** k if k else 1.0)
        return R, F

    def components(self):
        return ["v", "a2_theta", "eta"] + [n for n in ("kappa", "mu", "eD") if self.ok[n]]


def _degree(tol):
    """Chebyshev degree per panel for a requested tolerance (calibrated by :func:`accuracy_points`)."""
    return int(min(40, max(6, math.ceil(4 + 1.2 * -math.log10(tol)))))


def _march(m, side, ok, rho_req, tol):
    """Solve one side on panels from its far end to the requested point nearest xi*_s; values at ``rho_req``."""
    sd = _Side(m, side, ok)
    n, h = _degree(tol), 2.0
    sig = sd.dir * np.asarray(rho_req, dtype=float)        # increasing in time
    lo, hi = float(sig.min()), float(sig.max())
    names = sd.components()
    # panels inside the requested range, then backwards in time until every mode is damped by e^-36
    edges = list(np.linspace(lo, hi, max(1, math.ceil((hi - lo) / h)) + 1)) if hi > lo else [lo - 1e-3, lo]
    damp, length, start = 0.0, h, edges[0]
    far = -600.0 if side == "cooling" else -300.0    # sigma limit: exp(|rho|) stays finite
    while damp < 36 and start > far:
        a = start - length
        s = eq.state(m, *_positions(side, sd.dir * cheb.panel_nodes(start, a, 8)))
        y0 = {"a2": np.zeros(9), "a2p": np.zeros(9), "a2_theta": np.zeros(9), "kappa": np.zeros(9)}
        rates = [(-sd.dir * sd.coefficients(s, c, y0)[0]).min() for c in names]
        damp += max(min(rates), 0.0) * length
        edges.insert(0, a)
        start, length = a, min(1.3 * length, 12.0)
    panels, z_last = [], None
    for a, b in zip(edges[:-1], edges[1:]):
        ra, rb = sd.dir * a, sd.dir * b
        s = eq.state(m, *_positions(side, cheb.panel_nodes(ra, rb, n)))
        y, zs = {}, {}
        for c in names:
            R, F = sd.coefficients(s, c, y)
            z0 = z_last[c] if z_last is not None else F[0] / R[0]
            z = cheb.solve_panel(ra, rb, n, R, F, z0)
            zs[c] = z
            val = z / s["xp1"] ** sd.scale[c] if sd.scale[c] else z
            if c == "v":
                y["a2"] = m.a2_s + val
                y["a2p"] = eq.a2_slope(m, s, val / s["x"])
            else:
                y[c] = val
        z_last = {c: zs[c][-1] for c in names}
        panels.append((ra, rb, zs))
    # evaluate at the requested points
    out = {k: np.full(sig.size, np.nan) for k in ("v",) + NAMES}
    bounds = np.array([sd.dir * p[1] for p in panels])          # time-ordered panel ends
    idx = np.minimum(np.searchsorted(bounds, sig, side="left"), len(panels) - 1)
    for j in np.unique(idx):
        sel = idx == j
        ra, rb, zs = panels[j]
        rr = sd.dir * sig[sel]
        x, xp1, _ = _positions(side, rr)
        for c in names:
            val = cheb.interpolate(ra, rb, n, zs[c], rr)
            out[c][sel] = val / xp1 ** sd.scale[c] if sd.scale[c] else val
    out["a2"] = m.a2_s + out.pop("v")
    return out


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
        '' where valid); ``invalid`` (quantity -> bool array); ``exponents`` (k of each equation).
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
    try:
        m = eq.make_model(d, q, alpha, theta)
    except OverflowError:
        raise InputError(f"theta = {theta:g}, q = {q:g}: xi*_s overflows; allowed: a smaller theta or q") from None
    ratio = flat / m.xi_s
    out_of = flat[ratio > RATIO_MAX]
    if out_of.size:
        raise InputError(f"xi: {float(out_of[0]):g} is {float(out_of[0]) / m.xi_s:.3g} xi*_s (xi*_s = {m.xi_s:.6g}); "
                         f"allowed: 0 < xi*/xi*_s <= {RATIO_MAX:g} (beyond, the normal solution, which decays as "
                         "powers of 1/xi*, loses its relative precision)")
    val = validity(m)
    x = flat / m.xi_s - 1
    out = {k: np.full(flat.size, np.nan) for k in NAMES}
    invalid = {k: np.zeros(flat.size, bool) for k in NAMES}
    reasons = [[] for _ in range(flat.size)]
    for side, sel in (("cooling", x < 0), ("heating", x > 0), ("steady", x == 0)):
        if not np.any(sel):
            continue
        ok = {k: val[side][k] is None for k in NAMES}
        if side == "steady":
            res = eq.steady_values(m)
            res = {k: np.full(sel.sum(), res[k]) for k in NAMES}
        else:
            xs = x[sel]
            res = _march(m, side, ok, _rho(side, xs, flat[sel] / m.xi_s), tol)
        for k in NAMES:
            if ok[k]:
                out[k][sel] = res[k]
            else:
                invalid[k][sel] = True
                for i in np.flatnonzero(sel):
                    reasons[i].append((k, val[side][k]))
    shape = xi_arr.shape
    valid = ~np.any([invalid[k] for k in NAMES], axis=0)
    return {**{k: out[k].reshape(shape) for k in NAMES}, "xi_s": m.xi_s, "valid": valid.reshape(shape),
            "reason": [_join(r) for r in reasons], "invalid": {k: v.reshape(shape) for k, v in invalid.items()},
            "exponents": eq.exponents(m)}


def _join(pairs):
    """'eta, kappa: <why>; mu: <why>' from (quantity, reason) pairs (quantities that share a reason together)."""
    by_reason = {}
    for k, why in pairs:
        by_reason.setdefault(why, []).append(k)
    return "; ".join(f"{', '.join(ks)}: {why}" for why, ks in by_reason.items())


def steady_point(d, q, alpha, theta):
    """xi*_s(theta): the root of Lambda* = 0 (Eqs. 5.7, 4.11)."""
    d, q, alpha, theta = _check(d, q, alpha, theta)
    return eq.make_model(d, q, alpha, theta).xi_s


def exponents(d, q, alpha, theta):
    """k_y = P_y(xi*_s)/lambda_T for each equation (``docs/unsteady.md``, local analysis)."""
    d, q, alpha, theta = _check(d, q, alpha, theta)
    return eq.exponents(eq.make_model(d, q, alpha, theta))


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
