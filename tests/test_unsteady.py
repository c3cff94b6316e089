"""The unsteady normal solution (imm_ns.unsteady.solver): references, limits, selection, time evolution, CLI.

Where each expected value comes from is said in each test. References written here from the paper:
a power series in xi* (q = 0) in mpmath, the closed moment equations for T and <c^4> integrated in
time with scipy, and (slow) mpmath.odefun through ``imm_ns.unsteady.reference``.
"""
import csv
import io
import json
import math

import mpmath as mp
import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from imm_ns.models import imm
from imm_ns import unsteady
from imm_ns.unsteady import equations as eq
from imm_ns.cli import main
from imm_ns.errors import InputError

NAMES = ("a2", "a2_theta", "eta", "kappa", "mu", "eD")


def rel_err(got, want, floor=1e-14):
    return np.max(np.abs(np.asarray(got) - np.asarray(want)) / np.maximum(np.abs(want), floor))


# --- reference 1: q = 0 power series (mpmath, 40 digits) ------------------------------------------

def q0_series(ratio, d, alpha, theta, side, N=600):
    """Normal solution for q = 0 as power series: in xi* about 0 (below xi*_s) or in w = 1/xi* (above).

    For q = 0, Lambda* = xi* - xi*_s is linear and every P_y is linear in xi*, so each equation
    -(xi - xi_s) xi y' + (P0 + P1 xi) y = S has only the singular points 0, xi_s, infinity. The
    bounded solution at the far end (the normal one) is the power series there; it converges up to xi_s.
    Recursions from the coefficient of xi^n (or w^n) of each equation (5.4)-(5.6), (5.10), (4.16), (4.18.1).
    """
    with mp.workdps(40):
        a, d, th = mp.mpf(alpha), mp.mpf(d), mp.mpf(theta)
        nu02 = (1 + a) * (d + 1 - a) / (d * (d + 2))
        nu21 = (1 + a) * (5 * d + 4 - a * (d + 8)) / (4 * d * (d + 2))
        nu40 = (1 + a) * (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 - 3 * a**3) / (8 * d * (d + 2))
        lam1 = (1 + a) ** 2 * (4 * d - 1 - 6 * a + 3 * a**2) / (8 * d**2)
        z, c = (1 - a**2) / (2 * d), 2 * (d - 1) / (d * (d + 2))
        xs = z + 2 * th
        A0 = d / (d + 2) * lam1 + 2 * z - nu40
        # P = P0 + P1 xi with Lambda = xi - xs, gamma = theta
        P = {"a2": (nu40 - 2 * z, 2), "b": (nu40 - 2 * z, 2), "eta": (-xs + nu02 + 2 * th, 1),
             "kappa": (-2 * xs + nu21 + 3 * th, 1), "mu": (-2 * xs + nu21 + 3 * th, 2), "eD": (-2 * xs + nu40 + 4 * th, 2)}
        xi = mp.mpf(ratio) * xs
        Z = [mp.mpf(0)] * N
        if side == "below":
            def solve(key, S):          # y_n (xs n + P0) = S_n + (n - 1 - P1) y_{n-1}
                P0, P1 = P[key]
                y = []
                for n in range(N):
                    y.append((S[n] + ((n - 1 - P1) * y[n - 1] if n else 0)) / (xs * n + P0))
                return y
            xd = lambda y: [n * y[n] for n in range(N)]          # series of xi y'  # noqa: E731
            t = xi
        else:
            def solve(key, S):          # with w = 1/xi: y_n (n + P1) = [w S]_n + (xs (n - 1) - P0) y_{n-1}
                P0, P1 = P[key]
                wS = [mp.mpf(0)] + S[:-1]
                y = []
                for n in range(N):
                    y.append((wS[n] + ((xs * (n - 1) - P0) * y[n - 1] if n else 0)) / (n + P1))
                return y
            xd = lambda y: [-n * y[n] for n in range(N)]         # xi y' = -w dy/dw  # noqa: E731
            t = 1 / xi
        one = [mp.mpf(1)] + Z[1:]
        a2 = solve("a2", [A0 * v for v in one])
        xa = xd(a2)
        b = solve("b", [-2 * v for v in xa])                       # -2 xi^{(1+2q)/(1+q)} a2' = -2 xi a2' at q = 0
        eta = solve("eta", [2 / (d + 2) * v for v in one])
        ka = solve("kappa", [c * (o + 2 * u - v) for o, u, v in zip(one, a2, xa)])
        mu = solve("mu", [z * k + c * (u - th * bb - v) for k, u, bb, v in zip(ka, a2, b, xa)])
        e = solve("eD", [-(2 + d) / (2 * d) * v - th / 2 * bb for v, bb in zip(xa, b)])
        ev = lambda y: float(mp.polyval(y[::-1], t))  # noqa: E731
        return {k: ev(y) for k, y in zip(NAMES, (a2, b, eta, ka, mu, e))}


@pytest.mark.parametrize("d,alpha,theta", [(3, 0.5, 0.05), (2, 0.8, 0.1), (5, 0.3, 0.03)])
def test_q0_against_power_series(d, alpha, theta):
    """All six quantities, both sides, within 1e-10 relative of the 40-digit series (brief: 1e-8)."""
    below, above = [0.05, 0.3, 0.6, 0.8], [1.25, 2.0, 5.0, 20.0]
    xs = unsteady.steady_point(d, 0.0, alpha, theta)
    for ratios, side in ((below, "below"), (above, "above")):
        r = unsteady.normal_solution(np.array(ratios) * xs, d, 0.0, alpha, theta)
        assert r["valid"].all()
        for i, ratio in enumerate(ratios):
            ref = q0_series(ratio, d, alpha, theta, side)
            for k in NAMES:
                assert r[k][i] == pytest.approx(ref[k], rel=1e-10, abs=1e-15), (k, ratio, side)


def test_series_reference_is_not_the_solver():
    """The series (and the solver) differ from a wrong selection: a solution of (4.16) started elsewhere
    (a2 = 0 at xi* = 0.05 xi*_s) is a different curve, by more than 1e-3 at 0.3 xi*_s."""
    d, alpha, theta = 3, 0.5, 0.05
    xs = unsteady.steady_point(d, 0.0, alpha, theta)
    m = eq.make_model(d, 0.0, alpha, theta)

    def rhs(x, y):
        return [(m.A0 - (m.nu40 - 2 * m.zeta + 2 * x) * y[0]) / (-(x - xs) * x)]
    other = solve_ivp(rhs, (0.05 * xs, 0.3 * xs), [0.0], rtol=1e-11, atol=1e-14).y[0, -1]
    assert abs(other - q0_series(0.3, d, alpha, theta, "below")["a2"]) > 1e-3


# --- reference 2: the float check for q != 0 (scipy, the plain equations in ln xi*) ------------------

def plain_rhs(m, th, q, d):
    """dy/du, u = ln xi*, of (4.16), (4.18.1), (5.4)-(5.6), (5.10) as printed (a23 sign corrected)."""
    def rhs(u, y):
        xi = math.exp(u)
        g = th * xi ** (q / (1 + q))
        lam = xi - 2 * g - m.zeta
        W = (1 + q) * lam
        a2, b, eta, ka, mu, e = y
        B = m.nu40 - 2 * m.zeta + 2 * xi
        a2p = (B * a2 - m.A0) / (W * xi)
        Sb = -2 * (1 + q) * xi ** ((1 + 2 * q) / (1 + q)) * a2p
        P = [B, B, (1 - q) * lam + m.nu02 + 2 * g, (2 - q) * lam - xi - q * m.zeta + m.nu21 + 3 * g,
             (2 - q) * lam + m.nu21 + 3 * g, (2 - q) * lam + m.nu40 + 4 * g]
        S = [m.A0, Sb, 2 / (d + 2), m.c * (1 + 2 * a2 - (1 + q) * xi * a2p),
             m.zeta * ka + m.c * (a2 - th / (1 + q) * b - xi * a2p),
             -(2 * (1 + q) + d) / (2 * d) * xi * a2p - th / (2 * (1 + q)) * b]
        return [(Pi * yi - Si) / W for Pi, yi, Si in zip(P, y, S)]
    return rhs


@pytest.mark.parametrize("d,q,alpha,xi_s0", [(3, 0.5, 0.5, 1.0), (2, 1.0, 0.7, 2.0), (3, 0.25, 0.9, 0.62)])
def test_q_nonzero_against_radau(d, q, alpha, xi_s0):
    """Below xi*_s: Radau (rtol 1e-12) from ln xi*_s - 60 started at the xi* -> 0 limits; agreement 1e-8."""
    th = float(imm.theta_steady(alpha, d, q, xi_s0))
    m = eq.make_model(d, q, alpha, th)
    ratios = np.array([0.05, 0.3, 0.7, 0.95])
    fe = eq.free_end_values(m)
    sol = solve_ivp(plain_rhs(m, th, q, d), (math.log(m.xi_s) - 60, math.log(0.95 * m.xi_s)), [fe[k] for k in NAMES],
                    method="Radau", rtol=1e-12, atol=1e-16, t_eval=np.log(ratios * m.xi_s))
    r = unsteady.normal_solution(ratios * m.xi_s, d, q, alpha, th)
    for j, k in enumerate(NAMES):
        assert rel_err(r[k], sol.y[j], 1e-12) < 1e-8, k


@pytest.mark.slow
def test_against_mpmath_odefun():
    """d = 3, q = 1/2, alpha = 1/2, xi*_s = 1 (Figs. 3-6): both sides within 1e-10 of mpmath.odefun (~40 s)."""
    from imm_ns.unsteady.reference import reference
    th = float(imm.theta_steady(0.5, 3, 0.5, 1.0))
    for pts in ([0.05, 0.9], [1.1, 20.0]):
        ref, _ = reference(pts, 3, 0.5, 0.5, th, dps=20, U=30)
        r = unsteady.normal_solution(pts, 3, 0.5, 0.5, th)
        for j, k in enumerate(NAMES):
            assert rel_err(r[k], [float(v[j]) for v in ref]) < 1e-10, k


# --- limits ------------------------------------------------------------------------------------------

CASES = [(3, 0.5, 0.5, 1.0), (2, 0.5, 0.4, 1.0), (3, 0.0, 0.8, 0.3), (2, 1.0, 0.6, 2.0), (5, 0.5, 0.95, 0.3)]


@pytest.mark.parametrize("d,q,alpha,xi_s0", CASES)
def test_continuity_at_steady_point(d, q, alpha, xi_s0):
    """At xi*_s(1 -+ 1e-9) every coefficient is within C |x|^e of (3.13), (4.19), (5.14)-(5.17) of imm.py, with the
    local exponent e = min(1, k_y, inherited k) of docs/unsteady.md; at xi*_s itself exactly those values."""
    th = float(imm.theta_steady(alpha, d, q, xi_s0))
    m = eq.make_model(d, q, alpha, th)
    st = eq.steady_values(m)
    assert m.xi_s == pytest.approx(xi_s0, rel=1e-14)
    want = {"a2": imm.kurtosis_steady(alpha, d, xi_s0), "a2_theta": imm.kurtosis_theta_derivative(alpha, d, q, xi_s0),
            "eta": imm.shear_viscosity(alpha, d, xi_s0), "kappa": imm.thermal_conductivity(alpha, d, q, xi_s0),
            "mu": imm.heat_flux_density_coefficient(alpha, d, q, xi_s0),
            "eD": imm.fourth_moment_coefficient(alpha, d, q, xi_s0)}
    r0 = unsteady.normal_solution([m.xi_s], d, q, alpha, th)
    ex = unsteady.local_exponents(d, q, alpha, th)
    for k in NAMES:
        assert r0[k][0] == pytest.approx(float(want[k]), rel=1e-12)
        for sgn in (-1, 1):
            xs = m.xi_s * (1 + sgn * np.array([1e-7, 1e-9]))
            r = unsteady.normal_solution(xs, d, q, alpha, th)
            if sgn > 0 and q >= 1 and k in ("eta", "kappa", "mu"):     # no unique normal solution above xi*_s
                assert np.all(np.isnan(r[k])), (k, r[k])
                continue
            dev = np.abs(r[k] - st[k])
            assert dev[1] <= 1000 * abs(st[k]) * 1e-9 ** ex[k] + 1e-13, (k, sgn, dev, ex[k])
            if dev[0] > 1e-11:       # measured local exponent (two decades) matches e within 0.1
                e_meas = math.log(dev[0] / dev[1]) / math.log(100)
                assert e_meas == pytest.approx(ex[k], abs=0.1), (k, sgn, e_meas, ex[k])


def test_slopes_at_steady_point_paper_parameters():
    """Figs. 3-6 parameters (d = 3, q = 1/2, alpha = 1/2, xi*_s = 1): k(a2) = 2.0103, k(kappa) = 0.5529 (from the
    rates (2.17)-(2.19)); the one-sided slope of a2 is Delta of (4.17) on both sides, that of kappa* is -inf on both."""
    th = float(imm.theta_steady(0.5, 3, 0.5, 1.0))
    k = unsteady.exponents(3, 0.5, 0.5, th)
    assert k["a2"] == pytest.approx(2.0102941176, rel=1e-9) and k["kappa"] == pytest.approx(0.5529411765, rel=1e-9)
    s = unsteady.one_sided_slopes(3, 0.5, 0.5, th)
    delta = float(imm.kurtosis_xi_derivative(0.5, 3, 0.5, 1.0))
    assert s["a2"][0] == pytest.approx(delta, rel=1e-6) and s["a2"][1] == pytest.approx(delta, rel=1e-6)
    assert s["kappa"] == (-math.inf, -math.inf)
    assert np.isfinite(s["eta"]).all()


@pytest.mark.parametrize("q", [0.5, 1.0])
def test_free_cooling_limit(q):
    """xi* -> 0 at fixed theta (q > 0): (5.11)-(5.13), Santos's a2 and e*_D = 0; error O(theta xi*^{q/(1+q)})."""
    d, alpha, th = 3, 0.6, 0.3
    xs = unsteady.steady_point(d, q, alpha, th)
    r = unsteady.normal_solution([1e-30 * xs], d, q, alpha, th)
    tol = 20 * th * (1e-30 * xs) ** (q / (1 + q))
    assert r["a2"][0] == pytest.approx(float(imm.kurtosis_free_cooling(alpha, d)), rel=tol)
    assert r["eta"][0] == pytest.approx(float(imm.shear_viscosity_free_cooling(alpha, d, q)), rel=tol)
    assert r["kappa"][0] == pytest.approx(float(imm.thermal_conductivity_free_cooling(alpha, d)), rel=tol)
    assert r["mu"][0] == pytest.approx(float(imm.heat_flux_density_coefficient_free_cooling(alpha, d, q)), rel=tol)
    assert abs(r["eD"][0]) < tol and abs(r["a2_theta"][0]) < tol


def test_q0_limit_keeps_theta():
    """q = 0: gamma* = theta does not vanish as xi* -> 0; (5.5) then gives kappa* -> c(1+2a2)/(nu21 - 2 zeta - theta)
    (derived in docs/unsteady.md), not (5.12); eta* -> (5.11) at q = 0 (theta cancels)."""
    d, alpha, th = 3, 0.6, 0.05
    r = unsteady.normal_solution([1e-12], d, 0.0, alpha, th)
    a2 = float(imm.kurtosis_free_cooling(alpha, d))
    z, n21 = float(imm.cooling_rate(alpha, d)), float(imm.nu_2_1(alpha, d))
    c = 2 * (d - 1) / (d * (d + 2))
    assert r["kappa"][0] == pytest.approx(c * (1 + 2 * a2) / (n21 - 2 * z - th), rel=1e-9)
    assert r["eta"][0] == pytest.approx(float(imm.shear_viscosity_free_cooling(alpha, d, 0.0)), rel=1e-9)


def test_elastic_limit():
    """alpha = 1: A0 = 0 so a2 = da2/dtheta = mu* = e*_D = 0 exactly; eta*, kappa* at xi*_s are (5.19);
    alpha = 1 - 1e-8 is within 1e-6 of alpha = 1 everywhere."""
    d, q, th = 3, 0.5, 0.4
    xs = unsteady.steady_point(d, q, 1.0, th)
    pts = np.array([0.05, 0.5, 1.0, 3.0, 20.0]) * xs
    r = unsteady.normal_solution(pts, d, q, 1.0, th)
    for k in ("a2", "a2_theta", "mu", "eD"):
        assert np.max(np.abs(r[k])) < 1e-15, k
    assert r["eta"][2] == pytest.approx(float(imm.shear_viscosity_elastic(d, xs)), rel=1e-13)
    assert r["kappa"][2] == pytest.approx(float(imm.thermal_conductivity_elastic(d, xs)), rel=1e-13)
    r2 = unsteady.normal_solution(pts, d, q, 1 - 1e-8, th)
    for k in ("eta", "kappa"):
        assert rel_err(r2[k], r[k]) < 1e-6, k


def test_theta_zero_limit():
    """theta = 0 (beta = 0): xi*_s = zeta*, values there = imm.py at the threshold; theta = 1e-10 within 1e-7."""
    d, q, alpha = 2, 0.5, 0.7
    z = float(imm.cooling_rate(alpha, d))
    assert unsteady.steady_point(d, q, alpha, 0.0) == z
    pts = np.array([0.1, 0.5, 1.0, 2.0, 10.0]) * z
    r = unsteady.normal_solution(pts, d, q, alpha, 0.0)
    assert r["kappa"][2] == pytest.approx(float(imm.thermal_conductivity(alpha, d, q, z)), rel=1e-13)
    assert r["eD"][2] == pytest.approx(float(imm.fourth_moment_coefficient(alpha, d, q, z)), rel=1e-13)
    r2 = unsteady.normal_solution(pts * unsteady.steady_point(d, q, alpha, 1e-10) / z, d, q, alpha, 1e-10)
    for k in NAMES:
        assert rel_err(r2[k], r[k], 1e-6) < 1e-7, k


# --- where no normal solution exists -------------------------------------------------------------------

def test_q0_large_theta_cooling_side_has_no_kappa():
    """q = 0, theta > nu21 - 2 zeta (= 0.2775 at d = 3, alpha = 0.5): kappa*, mu* NaN below xi*_s with the reason,
    valid above; eta*, a2, e*_D valid everywhere."""
    d, alpha, th = 3, 0.5, 0.5
    xs = unsteady.steady_point(d, 0.0, alpha, th)
    r = unsteady.normal_solution(np.array([0.5, 2.0]) * xs, d, 0.0, alpha, th)
    assert np.isnan(r["kappa"][0]) and np.isnan(r["mu"][0]) and np.isfinite(r["kappa"][1])
    assert np.isfinite(r["eta"]).all() and np.isfinite(r["eD"]).all() and np.isfinite(r["a2"]).all()
    assert "q = 0 and theta" in r["reason"][0] and r["reason"][1] == ""
    assert list(r["valid"]) == [False, True]


def test_past_free_cooling_pole():
    """d = 2, alpha = 0.2 < 1/3 (pole of (5.12)): no kappa* below xi*_s; alpha = 0.4: there is."""
    th = 0.4
    for alpha, has in ((0.2, False), (0.4, True)):
        xs = unsteady.steady_point(2, 0.5, alpha, th)
        r = unsteady.normal_solution([0.5 * xs], 2, 0.5, alpha, th)
        assert bool(np.isfinite(r["kappa"][0])) == has
        if not has:
            assert "(5.12)" in r["reason"][0]


def test_past_pole_of_4_17():
    """q = 2, alpha = 0.1, theta small: k(a2) < 1 (imm.beyond_pole agrees): kappa*, mu*, e*_D NaN on both sides."""
    d, q, alpha, th = 2, 2.0, 0.1, 0.01
    k = unsteady.exponents(d, q, alpha, th)
    assert k["a2"] < 1
    xs = unsteady.steady_point(d, q, alpha, th)
    assert imm.beyond_pole(alpha, d, q, xs)
    r = unsteady.normal_solution(np.array([0.5, 2.0]) * xs, d, q, alpha, th)
    assert np.isnan(r["eD"]).all() and np.isfinite(r["a2"]).all() and "(4.17)" in r["reason"][1]


# --- the physical arbiter: the closed moment equations in time ------------------------------------------

def moment_trajectory(d, q, alpha, xi_s0, T0, a20, t_end=400.0):
    """(xi*(t), a2(t)) from the homogeneous moment equations, units m = n = A = 1, T_s = 1 (so nu_s = 1):
    dT/dt = -2 gamma_b T + xi_b^2 - zeta* T^{1+q} (3.2), with xi_b^2 = xi*_s and gamma_b = gamma*_s (3.8), (3.9.1);
    dM4/dt = -nu*_{4|0} T^q M4 + lambda*_1 T^q d^2 T^2 - 4 gamma_b M4 + 2 d (d+2) xi_b^2 T  (2.15 + drag and noise
    moments), M4 = <V^4> = d(d+2) T^2 (1 + a2)."""
    z, n40, l1 = (float(f(alpha, d)) for f in (imm.cooling_rate, imm.nu_4_0, imm.lambda_1))
    g = (xi_s0 - z) / 2

    def rhs(t, y):
        T, M4 = y
        nu = T**q
        return [-2 * g * T + xi_s0 - z * T * nu, -n40 * nu * M4 + l1 * nu * d**2 * T**2 - 4 * g * M4
                + 2 * d * (d + 2) * xi_s0 * T]
    t = np.concatenate([[0], np.geomspace(1e-4, t_end, 3000)])
    sol = solve_ivp(rhs, (0, t_end), [T0, d * (d + 2) * T0**2 * (1 + a20)], method="DOP853", rtol=1e-12, atol=1e-14,
                    t_eval=t)
    T, M4 = sol.y
    return xi_s0 * T ** -(1 + q), M4 / (d * (d + 2) * T**2) - 1


P3 = (3, 0.5, 0.5, 1.0)


def _normal(d, q, alpha, xi_s0, xi):
    th = float(imm.theta_steady(alpha, d, q, xi_s0))
    return unsteady.normal_solution(xi, d, q, alpha, th)["a2"]


def test_normal_curve_is_a_trajectory():
    """A trajectory started on a2_N(xi*0) stays on the curve to 1e-9 (independent of the xi*-formulation)."""
    for T0 in (8.0, 0.2):
        xi0 = P3[3] * T0 ** -(1 + P3[1])
        xi, a2 = moment_trajectory(*P3, T0, float(_normal(*P3, [xi0])[0]))
        keep = np.abs(xi / P3[3] - 1) > 1e-6
        assert np.max(np.abs(a2[keep] - _normal(*P3, xi[keep]))) < 1e-9


def test_trajectories_bracket_the_normal_solution_and_approach_it():
    """T(0)/T_s in {0.05, 0.2, 5, 20}, a2(0) in {-0.1, 0.3}: (i) the two trajectories from one T(0) bracket a2_N
    at every later time; (ii) |a2 - a2_N| / |a2_N - a2_s| shrinks toward the steady point (like |x|^(k-1), k = 2.01)."""
    a2s = float(imm.kurtosis_steady(0.5, 3, 1.0))
    for T0 in (0.05, 0.2, 5.0, 20.0):
        (xi, lo), (_, hi) = (moment_trajectory(*P3, T0, a) for a in (-0.1, 0.3))
        x = xi / P3[3] - 1
        keep = np.abs(x) > 1e-5
        an = _normal(*P3, xi[keep])
        assert np.all(lo[keep] < an) and np.all(an < hi[keep]), T0
        ratios = []
        for target in (1e-1, 1e-2, 1e-3):
            i = np.argmin(np.abs(np.abs(x) - target))
            aN = float(_normal(*P3, [xi[i]])[0])
            ratios.append(max(abs(lo[i] - aN), abs(hi[i] - aN)) / abs(aN - a2s))
        assert ratios[0] > 3 * ratios[1] > 9 * ratios[2], (T0, ratios)


def test_hotter_and_colder_starts_follow_it_ever_more_closely():
    """Deviation from a2_N at xi* = 0.5 xi*_s for T(0)/T_s = 2, 5, 20 (a2(0) = 0.3) and at xi* = 2 xi*_s for
    T(0)/T_s = 0.5, 0.2, 0.05 (a2(0) = -0.1) decreases, each step by more than 3x."""
    for T0s, xi1, a20 in (((2.0, 5.0, 20.0), 0.5, 0.3), ((0.5, 0.2, 0.05), 2.0, -0.1)):
        devs = []
        for T0 in T0s:
            xi, a2 = moment_trajectory(*P3, T0, a20)
            a_at = np.interp(np.log(xi1), np.log(xi) if xi[0] < xi[-1] else np.log(xi[::-1]),
                             a2 if xi[0] < xi[-1] else a2[::-1])
            devs.append(abs(a_at - float(_normal(*P3, [xi1])[0])))
        assert devs[0] > 3 * devs[1] > 9 * devs[2], (T0s, devs)


# --- API and CLI -------------------------------------------------------------------------------------------

def test_bad_input():
    for args, needle in (((0.0, 3, 0.5, 0.5, 0.3), "xi"), (([1.0], 1, 0.5, 0.5, 0.3), "d"),
                         (([1.0], 3, -1, 0.5, 0.3), "q"), (([1.0], 3, 0.5, 1.5, 0.3), "alpha"),
                         (([1.0], 3, 0.5, 0.5, -1), "theta"), (([1.0], 3, 0.5, 1.0, 0.0), "theta")):
        with pytest.raises(InputError, match=needle) as exc:
            unsteady.normal_solution(*args)
        assert "allowed" in str(exc.value)


def run(*args):
    return CliRunner().invoke(main, ["table", *args])


def test_cli_csv_columns_and_values():
    r = run("--model", "imm", "--d", "3", "--alpha", "0.5", "--q", "0.5", "--theta", "0.4375", "--xi", "0.5,xi_s,2",
            "--format", "csv")
    assert r.exit_code == 0, r.output
    rows = list(csv.reader(io.StringIO(r.stdout)))
    assert rows[0][:13] == "model,d,q,theta,xi,xi_s,alpha,a2,a2_theta,eta,kappa,mu,eD".split(",")
    assert float(rows[2][7]) == pytest.approx(float(imm.kurtosis_steady(0.5, 3, 1.0)), rel=1e-12)   # xi_s row
    want = unsteady.normal_solution([0.5], 3, 0.5, 0.5, 0.4375)
    assert float(rows[1][11]) == want["mu"][0]


def test_cli_nan_null_and_one_warning():
    args = ("--d", "3", "--alpha", "0.5", "--q", "0", "--theta", "0.5", "--xi", "0.2:2:4")
    r = run(*args, "--format", "csv")
    assert r.exit_code == 0
    rows = list(csv.DictReader(io.StringIO(r.stdout)))
    assert rows[0]["kappa"] == "NaN" and rows[-1]["kappa"] != "NaN"
    warn = [ln for ln in r.stderr.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "q = 0 and theta" in warn[0]
    j = json.loads(run(*args, "--format", "json").stdout)
    assert j["rows"][0]["kappa"] is None and j["rows"][-1]["kappa"] is not None


@pytest.mark.parametrize("args,needle", [(("--model", "ihs"), "allowed: imm"), (("--model", "both"), "allowed: imm"),
                                         (("--xi", "0,1"), "--xi"), (("--xi", "1:0.5:3"), "--xi"),
                                         (("--beta", "0.5"), "--beta")])
def test_cli_errors(args, needle):
    r = run("--d", "3", "--alpha", "0.5", "--theta", "0.3", *args)
    assert r.exit_code == 2
    err = r.stderr.strip()
    assert err.startswith("imm-ns: error: ") and "\n" not in err and needle in err, err


def test_cli_without_theta_unchanged():
    r = run("--d", "2", "--format", "csv")
    assert r.exit_code == 0 and r.stdout.startswith("model,d,q,beta,xi,alpha,a2,Delta")


def _eta_from_cold_start(d, q, alpha, theta, xi0_ratio, eta0, at_ratio=2.0):
    """eta* along the trajectory of the homogeneous evolution from xi* = xi0_ratio xi*_s (a cold start,
    T -> 0) with initial eta* = eta0: dy/d ln xi* = (S - P y)/(-(1+q) Lambda*), the time form of (5.4)."""
    m = eq.make_model(d, q, alpha, theta)

    def rhs(u, y):
        xp1 = math.exp(u) / m.xi_s
        s = eq.state(m, np.array([xp1 - 1]), np.array([xp1]), np.array([math.log(xp1)]))
        return (eq.source_eta(m, s) - eq.rate_eta(m, s) * y) / (-(1 + q) * s["Lam"])
    sol = solve_ivp(rhs, (math.log(xi0_ratio * m.xi_s), math.log(at_ratio * m.xi_s)), [eta0], method="LSODA",
                    rtol=1e-10, atol=1e-12)
    return float(sol.y[0, -1])


def test_heating_side_selection_fails_for_q_at_least_one():
    """Above xi*_s, trajectories from ever colder starts with eta*(0) = 0 and 1 close in on one curve
    for q = 1/2 (the spread at 2 xi*_s shrinks by orders of magnitude), but not for q = 3/2 (it stays
    O(1)): there the normal solution of (5.4) is not unique, and the solver says so (NaN + reason)."""
    d, alpha, theta = 3, 0.5, 0.5
    spread = {q: [abs(_eta_from_cold_start(d, q, alpha, theta, r, 1.0) - _eta_from_cold_start(d, q, alpha, theta, r, 0.0))
                  for r in (1e2, 1e4, 1e6)] for q in (0.5, 1.5)}
    # q = 1/2: the homogeneous solutions grow as xi*^{(1-q)/(1+q)} = xi*^{1/3}: x 1/4.6 per two decades
    assert spread[0.5][1] < spread[0.5][0] / 3 and spread[0.5][2] < spread[0.5][1] / 3, spread
    assert spread[1.5][2] > 0.5 * spread[1.5][0] > 0.05, spread
    xs = unsteady.steady_point(d, 1.5, alpha, theta)
    out = unsteady.normal_solution([0.5 * xs, 2 * xs], d, 1.5, alpha, theta)
    assert np.isfinite(out["eta"][0]) and np.isnan(out["eta"][1]) and np.isnan(out["kappa"][1])
    assert np.isfinite(out["a2"][1]) and np.isfinite(out["eD"][1])
    assert "eta, kappa, mu: q = 1.5 >= 1" in out["reason"][1] and out["reason"][0] == "" and not out["valid"][1]
    ok = unsteady.normal_solution([2 * unsteady.steady_point(d, 0.5, alpha, theta)], d, 0.5, alpha, theta)
    assert np.isfinite(ok["eta"][0]) and np.isfinite(ok["kappa"][0])


def test_against_the_independent_rederivation():
    """tests/data/unsteady_reference_values.csv was produced by an independent re-derivation (a helper with no
    access to this code or its docs; docs/unsteady_independent.md; tests/data/unsteady_reference_independent.py,
    mpmath at 45 digits, agreeing with a 60-digit run to 1e-45) at 5 parameter sets x 9 xi*/xi*_s in [0.05, 20].
    Same values to 1e-10 relative and the same NaN pattern (where no unique normal solution exists)."""
    from pathlib import Path
    rows = list(csv.DictReader(open(Path(__file__).parent / "data" / "unsteady_reference_values.csv")))
    groups = {}
    for r in rows:
        groups.setdefault((int(r["d"]), float(r["q"]), float(r["alpha"]), float(r["theta"])), []).append(r)
    assert len(rows) == 45 and len(groups) == 5
    for (d, q, alpha, theta), rs in groups.items():
        xi = np.array([float(r["xi"]) for r in rs])
        out = unsteady.normal_solution(xi, d, q, alpha, theta)
        assert out["xi_s"] == pytest.approx(float(rs[0]["xi_s"]), rel=1e-14)
        for k in NAMES:
            want = np.array([float(r[k]) for r in rs])
            got = np.asarray(out[k], float)
            assert np.array_equal(np.isnan(want), np.isnan(got)), (d, q, alpha, theta, k, want, got)
            ok = ~np.isnan(want)
            assert np.all(np.abs(got[ok] - want[ok]) <= 1e-10 * np.abs(want[ok]) + 1e-15), (d, q, alpha, theta, k)


@pytest.mark.parametrize("args,needle", [
    (["--q", "2000"], "outside the domain of the unsteady solver"),
    (["--theta", "1e300"], "outside the domain of the unsteady solver"),
    (["--xi", "1e12"], "allowed: 0 < xi*/xi*_s <= 1e+08"),
])
def test_unsteady_domain_is_one_line_errors(args, needle):
    """Review finding: these were OverflowError tracebacks or silently imprecise numbers."""
    base = {"--theta": "0.5", "--xi": "1", "--q": "0.5"}
    base.update(dict(zip(args[::2], args[1::2])))
    r = CliRunner().invoke(main, ["table", "--model", "imm", "--d", "3", "--alpha", "0.5",
                                  *[x for kv in base.items() for x in kv]])
    assert r.exit_code == 2 and needle in r.stderr and "\n" not in r.stderr.strip(), r.stderr


# --- adversarial trial (issue: domain of the unsteady solver) -------------------------------------------
# Each test below failed on 16e40af (tracebacks, NaN marked valid, absolute instead of relative accuracy).

DOMAIN_CSV = "unsteady_domain_values.csv"


def _table(*args):
    r = CliRunner().invoke(main, ["table", "--model", "imm", *args, "--format", "csv"])
    rows = list(csv.DictReader(io.StringIO(r.stdout))) if r.exit_code == 0 else []
    return r, rows


def _one_line(r, *needles):
    assert r.exit_code == 2, (r.exit_code, r.output)
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    err = r.stderr.splitlines()
    assert len(err) == 1 and err[0].startswith("imm-ns: error: "), r.stderr
    for n in needles:
        assert n in err[0], err[0]
    return err[0]


def test_each_xi_gets_its_value_whatever_else_is_in_the_list():
    """Finding 1: a subnormal xi* (1e-310) made a2_theta, kappa, mu, e*_D NaN at every cooling-side point of the list,
    marked valid with no reason, after seven raw numpy warnings. Now every row is finite, valid, warning-free and
    bit-identical to the same xi* asked alone (the panels are a function of the parameters only)."""
    base = ("--d", "3", "--alpha", "0.5", "--theta", "0.5")
    r, rows = _table(*base, "--xi", "1e-310,0.5,1.1,2")
    assert r.exit_code == 0 and r.stderr == "", r.output
    for row in rows:
        assert row["valid"] == "True" and row["reason"] == "", row
        assert all(math.isfinite(float(row[k])) for k in NAMES), row
        alone = _table(*base, "--xi", row["xi"])[1][0]
        assert all(alone[k] == row[k] for k in NAMES), (row, alone)
    assert 0 < float(rows[0]["eD"]) < 1e-300                 # e*_D ~ xi*: subnormal, not 0, not NaN
    for lst in ([1e-300, 0.3, 0.9, 1.5], [0.3, 2.0, 1e-20, 0.9], [0.9, 1e6, 0.3]):
        together = unsteady.normal_solution(lst, 3, 0.5, 0.5, 0.5)
        for i, x in enumerate(lst):
            alone = unsteady.normal_solution([x], 3, 0.5, 0.5, 0.5)
            assert all(alone[k][0] == together[k][i] for k in NAMES), (lst, x)


@pytest.mark.parametrize("args,needle", [
    (("--d", "3", "--alpha", "0.5", "--q", "100", "--theta", "1000", "--xi", "1"), "xi*_s(theta) > 1e308"),
    (("--d", "3", "--alpha", "1", "--q", "0.5", "--theta", "1e-300", "--xi", "1"), "allowed: 1e-100 <= xi*_s"),
    (("--d", "3", "--alpha", "1", "--q", "10", "--theta", "1e-40", "--xi", "1"), "allowed: 1e-100 <= xi*_s"),
    (("--d", "3", "--alpha", "1", "--q", "100", "--theta", "1e-6", "--xi", "1"), "allowed: 1e-100 <= xi*_s"),
    (("--d", "3", "--alpha", "0.5", "--q", "100", "--theta", "100", "--xi", "5.07e232"), "here theta <= "),
    (("--d", "3", "--alpha", "0.5", "--q", "50", "--theta", "1000", "--xi", "xi_s"), "outside the domain"),
    (("--d", "3", "--alpha", "0.5", "--q", "5e-324", "--theta", "0.5", "--xi", "1"), "allowed: q = 0 or 1e-300"),
])
def test_steady_point_outside_the_domain_is_one_line(args, needle):
    """Findings 2 and 3: OverflowError, ZeroDivisionError and LinAlgError tracebacks, and a steady row of NaN marked
    valid (q = 50, theta = 1000: xi*_s = 2e168, whose mu*, e*_D underflow): xi*_s(theta) is now kept in
    [1e-100, 1e100] (the steady module's bound, docs/stability.md) and the error names the theta that is allowed."""
    r = CliRunner().invoke(main, ["table", "--model", "imm", *args])
    _one_line(r, needle, "q: " if "5e-324" in args else "theta: xi*_s(theta)")


def test_tiny_xi_s_is_refused_before_any_warning():
    """Finding 4: alpha = 1, q = 0, theta = 5e-324 printed 11 numpy warnings, then 'xi: 1 is inf xi*_s'."""
    r = CliRunner().invoke(main, ["table", "--model", "imm", "--alpha", "1", "--q", "0", "--theta", "5e-324",
                                  "--xi", "1"])
    line = _one_line(r, "theta: xi*_s(theta) = 9.88e-324", "theta >= 5e-101")
    assert "inf" not in line


def _domain_rows():
    from pathlib import Path
    return list(csv.DictReader(open(Path(__file__).parent / "data" / DOMAIN_CSV)))


DOMAIN_RTOL = 1e-12


def test_domain_corners_match_the_independent_reference():
    """The corners of the domain (tests/data/unsteady_domain_reference.py: the independent 45-digit reference of
    docs/unsteady_independent.md at the float inputs): xi*/xi*_s from 1e-300 to 1e8, q from 0 to 100, theta from 0
    to 1000, xi*_s from 3e-90 to 1e99, alpha 0, 0.34 (next to the pole 1/3 of (5.12) in d = 2), 1 - 1e-6 and 1,
    d = 2 to 100. Same NaN pattern; every other value within DOMAIN_RTOL relative (absolute below 1e-300, where
    float64 rounds to subnormals). On 16e40af: NaN marked valid, b and e*_D wrong in every digit as xi* -> 0."""
    rows = _domain_rows()
    groups = {}
    for r in rows:
        groups.setdefault((int(r["d"]), float(r["q"]), float(r["alpha"]), float(r["theta"])), []).append(r)
    worst = {}
    for (d, q, alpha, theta), rs in groups.items():
        xi = np.array([float(r["xi"]) for r in rs])
        out = unsteady.normal_solution(xi, d, q, alpha, theta)
        for k in NAMES:
            want = np.array([float(mp.mpf(r[k])) if r[k] != "NaN" else np.nan for r in rs])
            got = np.asarray(out[k], float)
            assert np.array_equal(np.isnan(want), np.isnan(got)), (d, q, alpha, theta, k, want, got)
            ok = ~np.isnan(want)
            err = np.abs(got[ok] - want[ok]) / np.maximum(np.abs(want[ok]), 1e-300 / DOMAIN_RTOL)
            if err.size:
                worst[(d, q, alpha, theta, k)] = float(err.max())
            assert np.all(err <= DOMAIN_RTOL), (d, q, alpha, theta, k, got[ok], want[ok], err)
    assert len(worst) > 80


def test_q0_relative_accuracy_as_xi_goes_to_zero():
    """Finding 4: at xi* = 1e-100 (d = 3, q = 0, alpha = 1/2, theta = 0.1) e*_D was -3.3e-16 and da2/dtheta -6.7e-16
    (both positive, of order 1e-100), rounding noise of O(1) terms. Against the 40-digit power series, relative."""
    d, alpha, theta = 3, 0.5, 0.1
    xs = unsteady.steady_point(d, 0.0, alpha, theta)
    for ratio in (1e-300, 1e-100, 1e-20, 1e-5):
        r = unsteady.normal_solution([ratio * xs], d, 0.0, alpha, theta)
        ref = q0_series(ratio, d, alpha, theta, "below", N=60)
        for k in ("a2", "a2_theta", "eta", "eD"):
            assert r[k][0] == pytest.approx(ref[k], rel=1e-12, abs=0), (ratio, k, r[k][0], ref[k])
        assert np.isnan(r["kappa"][0]) and not r["valid"][0]         # theta = 0.1 > nu21 - 2 zeta (q = 0)


def test_cooling_side_at_large_q_and_theta_is_computed():
    """Finding 3: q = 10, theta = 100 (xi*_s = 2e25) made every cooling-side value NaN, a2 included, marked valid with
    no reason (L = 1 - (1 - zeta/xi_s) expm1(p ln t)/x cancelled to 0); also q = 5/theta = 1000, q = 20/theta = 5,
    q = 100/theta = 1. Now finite, valid and equal to the reference (tests/data/unsteady_domain_values.csv)."""
    r, rows = _table("--d", "3", "--alpha", "0.5", "--q", "10", "--theta", "100", "--xi", "1e-5,1e9,xi_s")
    assert r.exit_code == 0, r.output
    for row in rows[:2]:
        assert row["valid"] == "True" and all(math.isfinite(float(row[k])) for k in NAMES), row
    ref = {(float(r_["q"]), float(r_["theta"]), r_["ratio"]): r_ for r_ in _domain_rows()}
    want = ref[(10.0, 100.0, "1e-5")]
    got = unsteady.normal_solution([float(want["xi"])], 3, 10.0, 0.5, 100.0)
    for k in NAMES:
        assert got[k][0] == pytest.approx(float(mp.mpf(want[k])), rel=DOMAIN_RTOL), k
    for q, theta in ((5.0, 1000.0), (20.0, 5.0), (100.0, 1.0)):
        xs = unsteady.steady_point(3, q, 0.5, theta)
        out = unsteady.normal_solution(np.array([1e-5, 0.5, 0.99]) * xs, 3, q, 0.5, theta)
        assert out["valid"].all() and all(np.isfinite(out[k]).all() for k in NAMES), (q, theta)


def test_nan_always_comes_with_its_reason():
    """No value is NaN where ``valid`` is True, and every NaN has its quantity's reason (random corners of the
    domain: d up to 1e6, q from 0 to 100, alpha 0 to 1, theta up to 1e3, xi*/xi*_s from 1e-320 to 1e8)."""
    rng = np.random.default_rng(7)
    for _ in range(60):
        d = int(rng.choice([2, 3, 10, 10**6]))
        q = float(rng.choice([0.0, 10 ** rng.uniform(-6, 2), rng.uniform(0, 3)]))
        alpha = float(rng.choice([0.0, 1.0, 1 - 10 ** rng.uniform(-15, -1), rng.uniform(0, 1)]))
        theta = float(rng.choice([0.0, 10 ** rng.uniform(-40, 3), 10 ** rng.uniform(-5, 3)]))
        if alpha == 1 and theta == 0:
            continue
        try:
            xs = unsteady.steady_point(d, q, alpha, theta)
        except InputError as exc:
            assert "allowed: 1e-100 <= xi*_s <= 1e+100" in str(exc)
            continue
        ratios = np.concatenate([10 ** rng.uniform(-320, 0, 3), 1 - 10 ** rng.uniform(-15, 0, 2),
                                 1 + 10 ** rng.uniform(-15, 8, 3)])
        xi = ratios * xs
        xi = xi[(xi > 0) & (xi <= 1e8 * xs)]
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            r = unsteady.normal_solution(xi, d, q, alpha, theta)
        for k in NAMES:
            assert np.array_equal(np.isnan(r[k]), r["invalid"][k]), (d, q, alpha, theta, k)
            if r["invalid"][k].any():
                assert r["why"][k], (d, q, alpha, theta, k)
        assert all(bool(v) == (not why) for v, why in zip(r["valid"], r["reason"]))


def _eta_in_log(d, q, alpha, theta, xis, method, u0=-80.0):
    """eta* from (5.4) alone, integrated in u = ln xi* for w = ln eta* from u0, where gamma* << zeta* (xi* -> 0 limit
    exact to 1e-30): dw/du = (P - S e^-w)/((1+q) Lambda*). ``method``: a scipy method, or 'mpmath' (odefun, 20 digits)."""
    z, n02 = float(imm.cooling_rate(alpha, d)), float(imm.nu_0_2(alpha, d))
    p = q / (1 + q)
    if method == "mpmath":
        with mp.workdps(20):
            a, th, qq, dd = mp.mpf(alpha), mp.mpf(theta), mp.mpf(q), mp.mpf(d)
            zz, nn = (1 - a**2) / (2 * dd), (1 + a) * (dd + 1 - a) / (dd * (dd + 2))
            pp = qq / (1 + qq)

            def f(u, w):
                x = mp.exp(u)
                g = th * x**pp
                lam = x - 2 * g - zz
                return ((1 - qq) * lam + nn + 2 * g - 2 / (dd + 2) * mp.exp(-w)) / ((1 + qq) * lam)
            x0 = mp.exp(u0)
            lam0 = x0 - 2 * th * x0**pp - zz
            sol = mp.odefun(f, u0, mp.log(2 / (dd + 2) / ((1 - qq) * lam0 + nn + 2 * th * x0**pp)))
            return [float(mp.exp(sol(mp.log(x)))) for x in xis]

    def rhs(u, w):
        x = math.exp(u)
        g = theta * x**p
        lam = x - 2 * g - z
        return [((1 - q) * lam + n02 + 2 * g - 2 / (d + 2) * math.exp(-w[0])) / ((1 + q) * lam)]
    x0 = math.exp(u0)
    g0 = theta * x0**p
    w0 = math.log(2 / (d + 2) / ((1 - q) * (x0 - 2 * g0 - z) + n02 + 2 * g0))
    sol = solve_ivp(rhs, (u0, math.log(max(xis))), [w0], method=method, rtol=1e-12, atol=1e-12,
                    t_eval=np.log(xis))
    return list(np.exp(sol.y[0]))


def test_xi_s_1e99_against_three_integrators():
    """d = 3, q = 32, alpha = 1/2, theta = 500 (xi*_s = 1e99, the largest tested): eta* at 1e-5 and 1/2 xi*_s
    against scipy's Radau, LSODA and DOP853 on (5.4) in ln eta* (the independent reference gives another
    function here, 25 % off; these agree with each other and with mpmath, test below)."""
    xs = unsteady.steady_point(3, 32.0, 0.5, 500.0)
    assert xs == pytest.approx(1e99, rel=1e-3)
    pts = [1e-5 * xs, 0.5 * xs]
    got = unsteady.normal_solution(pts, 3, 32.0, 0.5, 500.0)["eta"]
    for method in ("Radau", "LSODA", "DOP853"):
        assert rel_err(got, _eta_in_log(3, 32.0, 0.5, 500.0, pts, method), 1e-300) < 1e-8, method


@pytest.mark.slow
def test_xi_s_1e99_against_mpmath():
    """The same against mpmath.odefun (20 digits; about 2.5 minutes): measured 1.9e-14."""
    xs = unsteady.steady_point(3, 32.0, 0.5, 500.0)
    pts = [1e-5 * xs, 0.5 * xs]
    got = unsteady.normal_solution(pts, 3, 32.0, 0.5, 500.0)["eta"]
    assert rel_err(got, _eta_in_log(3, 32.0, 0.5, 500.0, pts, "mpmath"), 1e-300) < 1e-12


def test_small_positive_q_tends_to_q0():
    """q -> 0+ at theta = 0.01 (every q = 0 rate positive): the values tend to those of q = 0, down to q = 1e-300
    (the panel [-3e20, -52] once ended at 0: (s_a + (s_b - s_a)) rounds; found by the config fuzz, q = 5e-324)."""
    xs0 = unsteady.steady_point(3, 0.0, 0.5, 0.01)
    want = unsteady.normal_solution(np.array([1e-300, 1e-5, 0.5, 2.0]) * xs0, 3, 0.0, 0.5, 0.01)
    for q in (1e-300, 1e-100, 1e-20):
        xs = unsteady.steady_point(3, q, 0.5, 0.01)
        got = unsteady.normal_solution(np.array([1e-300, 1e-5, 0.5, 2.0]) * xs, 3, q, 0.5, 0.01)
        for k in NAMES:
            assert rel_err(got[k], want[k], 1e-300) < 1e-12, (q, k, got[k], want[k])


# --- the moment equations' integrator: solve_ivp's DOP853 step for step, without scipy.integrate -------------

def test_dop853_tableau_is_scipys():
    from scipy.integrate._ivp import dop853_coefficients as theirs

    from imm_ns.unsteady import _dop853_tableau as ours
    for name in ("N_STAGES", "N_STAGES_EXTENDED", "INTERPOLATOR_POWER", "A", "B", "C", "E3", "E5", "D"):
        assert np.array_equal(getattr(ours, name), getattr(theirs, name)), name


@pytest.mark.parametrize("ratio", [1.5, 3.0, 30.0])
def test_dop853_is_solve_ivp_step_for_step(ratio):
    """Fig. 7's system (8 starts, d = 3, q = 1/2, alpha = 1/2) at three baths: the same numbers as
    solve_ivp(method="DOP853") at every one of the 3001 output times, bit for bit, and the same evaluation
    count."""
    from imm_ns.unsteady import dop853
    d, q, alpha = 3, 0.5, 0.5
    z, n40, l1 = (float(f(alpha, d)) for f in (imm.cooling_rate, imm.nu_4_0, imm.lambda_1))
    xs = ratio * z
    g, k = (xs - z) / 2, 8
    T0 = np.array([0.01, 0.05, 100, 1000.0] * 2)
    count = {"ours": 0, "scipy": 0}

    def rhs(who):
        def f(t, y):
            count[who] += 1
            T, M4 = y[:k], y[k:]
            nu = T**q
            return np.concatenate([-2 * g * T + xs - z * T * nu,
                                   -n40 * nu * M4 + l1 * nu * d**2 * T**2 - 4 * g * M4 + 2 * d * (d + 2) * xs * T])
        return f
    t = np.concatenate([[0], np.geomspace(1e-4, 400, 3000)])
    y0 = np.concatenate([T0, d * (d + 2) * T0**2 * (1 + np.repeat([-0.1, 0.3], 4))])
    ref = solve_ivp(rhs("scipy"), (0, 400), y0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
    ours = dop853.solve(rhs("ours"), (0, 400), y0, t, rtol=1e-12, atol=1e-14)
    assert ref.status == 0 and ours.shape == ref.y.shape
    assert np.array_equal(ours, ref.y)                   # the same floating-point operations
    assert count["ours"] == count["scipy"] == ref.nfev


def test_dop853_against_closed_forms():
    """Independent of scipy: the harmonic oscillator (sin, cos) and the logistic equation, with output
    times off the steps (the interpolant) and at t_end, to 1e-10 at rtol 1e-12."""
    from imm_ns.unsteady import dop853
    t = np.linspace(0, 20, 57)
    y = dop853.solve(lambda s, u: np.array([u[1], -u[0]]), (0, 20), [0.0, 1.0], t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(y[0], np.sin(t), atol=1e-10)
    np.testing.assert_allclose(y[1], np.cos(t), atol=1e-10)
    y = dop853.solve(lambda s, u: u * (1 - u), (0, 30), [1e-3], t, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(y[0], 1 / (1 + 999 * np.exp(-t)), rtol=1e-10)


def test_dop853_refuses_what_solve_ivp_fails():
    """A blow-up (y' = y^2 from 1: y = 1/(1-t)) drives the step below ten spacings of t: an error, not a
    silent array; times outside the span are an error too."""
    from imm_ns.unsteady import dop853
    with pytest.raises(RuntimeError, match="step size"):
        dop853.solve(lambda s, u: u**2, (0, 2), [1.0], [0, 1.5], rtol=1e-10, atol=1e-12)
    with pytest.raises(ValueError):
        dop853.solve(lambda s, u: -u, (0, 1), [1.0], [0, 2])
