"""IMM (Secs. 2-5): every closed form against the equation it comes from and the paper's limits."""
import itertools

import mpmath as mp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from imm_ns.models import imm
from imm_ns.models.transport import coefficients

import reference as ref

ALPHAS = np.linspace(0.0, 1.0, 41)
DIMS = (2, 3, 4, 5)
XIS = (0.0, 0.05, 0.62, 1.0, 7.5)


@pytest.mark.parametrize("d,xi", list(itertools.product(DIMS, XIS)))
def test_a2_closed_form_equals_ratio_of_moments(d, xi):
    """Eq. (3.13): the derived closed form equals the first equality (the solution of (3.12)), at 50 digits."""
    got = imm.kurtosis_steady(ALPHAS, d, xi)
    want = np.array([float(ref.imm_a2_moments(mp.mpf(a), d, xi)) for a in ALPHAS])
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-16)
    # the float ratio form agrees too, away from alpha = 1 where it cancels
    np.testing.assert_allclose(imm.kurtosis_from_moments(ALPHAS[:-4], d, xi), want[:-4], rtol=1e-10)


def test_printed_a2_closed_form_disagrees():
    """Erratum E1: the printed closed form of (3.13) is not the ratio of moments (except at alpha=1)."""
    a = np.array([0.2, 0.5, 0.8])
    printed = imm.kurtosis_steady_printed(a, 3, 0.62)
    derived = imm.kurtosis_steady(a, 3, 0.62)
    assert np.all(np.abs(printed / derived - 1) > 0.01)


@pytest.mark.parametrize("d", DIMS)
def test_a2_at_threshold_is_eq_3_14(d):
    z = imm.cooling_rate(ALPHAS, d)
    np.testing.assert_allclose(imm.kurtosis_steady(ALPHAS, d, z), imm.kurtosis_stochastic(ALPHAS, d), rtol=1e-13, atol=1e-17)


@pytest.mark.parametrize("d", DIMS)
def test_a2_at_zero_noise_is_free_cooling(d):
    np.testing.assert_allclose(imm.kurtosis_steady(ALPHAS, d, 0.0), imm.kurtosis_free_cooling(ALPHAS, d), rtol=1e-14, atol=0)
    # and Santos (2003) for d = 3: a2 = 6(1-a)^2/(5 + 6a - 3a^2)
    np.testing.assert_allclose(imm.kurtosis_free_cooling(ALPHAS, 3), 6 * (1 - ALPHAS) ** 2 / (5 + 6 * ALPHAS - 3 * ALPHAS**2), rtol=1e-14)


def test_collision_rates_elastic_limit():
    """Sec. V: nu02* = 2/(d+2), nu21* = 2(d-1)/d(d+2) at alpha = 1; zeta* = nu20*."""
    for d in DIMS:
        assert imm.nu_0_2(1.0, d) == pytest.approx(2 / (d + 2), rel=1e-15)
        assert imm.nu_2_1(1.0, d) == pytest.approx(2 * (d - 1) / (d * (d + 2)), rel=1e-15)
        assert imm.cooling_rate(0.3, d) == imm.nu_2_0(0.3, d)


@pytest.mark.parametrize("d,q,xi", [(2, 0.5, 1.0), (3, 0.5, 1.0), (3, 0.0, 0.62), (5, 1.0, 3.0), (2, 0.25, "threshold")])
def test_elastic_limit(d, q, xi):
    """alpha = 1: a2 = Delta = mu* = eD* = 0 and eta*/eta0* = kappa*/kappa0* = 1, Eq. (5.19)."""
    beta = 0.0 if xi == "threshold" else 0.5
    c = coefficients("imm", [1.0], d=d, q=q, beta=beta, xi=xi)
    for k in ("a2", "Delta", "mu", "eD"):
        assert c[k][0] == 0.0, k
    assert c["eta_ratio"][0] == pytest.approx(1.0, rel=1e-14)
    assert c["kappa_ratio"][0] == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize("d,q,xi", list(itertools.product((2, 3, 5), (0.0, 0.5, 1.0), (0.62, 1.0, 4.0))))
def test_steady_coefficients_match_reference(d, q, xi):
    """(5.14)-(5.17) with (4.17), (4.19), (5.18) against an mpmath solution of (5.4)-(5.6), (5.10) at Lambda* = 0."""
    a = np.linspace(0.0, 0.95, 20)
    c = coefficients("imm", a, d=d, q=q, beta=0.5, xi=xi)
    for k in ("a2", "Delta", "eta", "kappa", "mu", "eD", "eta_ratio", "kappa_ratio"):
        want = np.array([float(ref.imm_all(mp.mpf(x), d, q, xi)[k]) for x in a])
        np.testing.assert_allclose(c[k], want, rtol=1e-12, atol=1e-15, err_msg=k)


def _general_free_cooling(alpha, d, q):
    """Solve (5.4)-(5.6) and (5.10) with gamma* = xi* = 0 (Lambda* = -zeta*), theta = 0, as linear algebra."""
    z = imm.cooling_rate(alpha, d)
    a2 = imm.kurtosis_steady(alpha, d, 0.0)
    lam = -z
    c = 2 * (d - 1) / (d * (d + 2))
    # xi d/dxi terms vanish at xi = 0 for regular solutions
    eta = (2 / (d + 2)) / (lam * (1 - q) + imm.nu_0_2(alpha, d))
    kappa = c * (1 + 2 * a2) / (lam * (1 - q) + lam - q * z + imm.nu_2_1(alpha, d))
    mu = (z * kappa + c * a2) / (lam * (2 - q) + imm.nu_2_1(alpha, d))
    eD = 0.0 / (lam * (2 - q) + imm.nu_4_0(alpha, d))
    return eta, kappa, mu, eD


@pytest.mark.parametrize("d,q", list(itertools.product(DIMS, (0.0, 0.5, 1.0))))
def test_free_cooling_forms_follow_from_general_equations(d, q):
    a = np.linspace(0.05, 1.0, 30)
    a = a[np.abs(imm.nu_2_1(a, d) - 2 * imm.cooling_rate(a, d)) > 1e-3]   # away from the (5.12) pole
    a = a[np.abs(imm.nu_2_1(a, d) - (2 - q) * imm.cooling_rate(a, d)) > 1e-3]
    eta, kappa, mu, eD = _general_free_cooling(a, d, q)
    np.testing.assert_allclose(imm.shear_viscosity_free_cooling(a, d, q), eta, rtol=1e-13)
    np.testing.assert_allclose(imm.thermal_conductivity_free_cooling(a, d), kappa, rtol=1e-13)
    np.testing.assert_allclose(imm.heat_flux_density_coefficient_free_cooling(a, d, q), mu, rtol=1e-12, atol=1e-15)
    assert np.all(eD == 0.0)


# --- (4.17) and (4.19) against the unsteady equation (4.16) integrated numerically -------------

def _imm_rhs(alpha, d, q, theta):
    """d a2/d xi of (4.16) at fixed theta: beta T* = theta xi^(-1/(1+q)), Eq. (4.11)."""
    def rhs(xi, y):
        return [float(imm.kurtosis_rate(y[0], alpha, d, q, xi, theta * xi ** (-1 / (1 + q))))]
    return rhs


def _regular_value(rhs, xi_sing, xi_eval, start_offset):
    """a2 at xi_eval on the regular solution through the singular point xi_sing.

    Every solution approaches the regular one as xi -> xi_sing (the exponent of the
    singular part is > 1, checked by the caller), so we integrate *toward* xi_sing
    from an arbitrary start, far away on the side of xi_eval.
    """
    side = np.sign(xi_eval - xi_sing)
    x0 = xi_sing + side * start_offset
    sol = solve_ivp(rhs, (x0, xi_eval), [0.0], method="Radau", rtol=1e-12, atol=1e-15)
    return sol.y[0, -1]


@pytest.mark.parametrize("alpha,d,q,xi,beta", [(0.5, 3, 0.5, 1.0, 0.5), (0.3, 2, 0.5, 1.0, 0.5), (0.8, 3, 0.0, 0.62, 0.5),
                                              (0.5, 3, 0.5, "threshold", 0.0), (0.2, 2, 1.0, 2.0, 0.5)])
def test_delta_is_slope_of_unsteady_solution(alpha, d, q, xi, beta):
    """Eq. (4.17) is the slope at the steady point of the regular solution of (4.16) at fixed theta."""
    xi_s = imm.cooling_rate(alpha, d) if xi == "threshold" else xi
    theta = float(imm.theta_steady(alpha, d, q, xi_s))
    delta = float(imm.kurtosis_xi_derivative(alpha, d, q, xi_s))
    a2_s = float(imm.kurtosis_steady(alpha, d, xi_s))
    rhs = _imm_rhs(alpha, d, q, theta)
    # exponent of the singular solutions |xi - xi_s|^lam: > 1, so all solutions share the slope at xi_s
    z, n40 = imm.cooling_rate(alpha, d), imm.nu_4_0(alpha, d)
    lam = (2 * z - n40 - 2 * xi_s) / (xi_s * (2 * q * (xi_s - z) / (2 * xi_s) - 1 - q))
    assert lam > 1.3
    hs = np.array([2e-5, 1e-5]) * xi_s
    slopes = np.array([(_regular_value(rhs, xi_s, xi_s + h, 1.0 * xi_s) - a2_s) / h for h in hs])
    richardson = 2 * slopes[1] - slopes[0]
    assert richardson == pytest.approx(delta, rel=2e-4, abs=1e-9)


@pytest.mark.parametrize("alpha,d,q,xi", [(0.5, 3, 0.5, 1.0), (0.3, 2, 0.5, 1.0), (0.6, 3, 1.0, 2.0)])
def test_theta_derivative_from_unsteady_solution(alpha, d, q, xi):
    """Eq. (4.19), with theta_s from (4.11), equals d a2/d theta at fixed xi of the regular solutions of (4.16)."""
    theta_s = float(imm.theta_steady(alpha, d, q, xi))
    z = float(imm.cooling_rate(alpha, d))

    def a2_at(theta):
        # steady point of this theta: 2 theta xi^(q/(1+q)) - xi + zeta = 0
        xs = brentq(lambda x: 2 * theta * x ** (q / (1 + q)) - x + z, 1e-9, 100.0, xtol=1e-15)
        return _regular_value(_imm_rhs(alpha, d, q, theta), xs, xi, (1.0 if xi > xs else 0.9) * xs)

    eps = 1e-5 * theta_s
    fd = (a2_at(theta_s + eps) - a2_at(theta_s - eps)) / (2 * eps)
    assert fd == pytest.approx(float(imm.kurtosis_theta_derivative(alpha, d, q, xi)), rel=1e-4)
    # and the theta_s of (4.11) is the one that makes xi the steady point; the printed (5.18) is not (unless xi = 1)
    assert 2 * theta_s * xi ** (q / (1 + q)) - xi + z == pytest.approx(0.0, abs=1e-14)
    if xi != 1.0:
        th_p = float(imm.theta_steady_printed(alpha, d, q, xi))
        assert abs(2 * th_p * xi ** (q / (1 + q)) - xi + z) > 1e-3


def test_a2_closed_form_symbolically():
    """Eq. (3.13) for all alpha, d, xi (sympy): derived closed form == ratio of moments; printed form != ."""
    import sympy as sp
    a, d, xi = sp.symbols("alpha d xi", positive=True)
    nu40 = (1 + a) * (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 - 3 * a**3) / (8 * d * (d + 2))
    lam1 = (1 + a) ** 2 * (4 * d - 1 - 6 * a + 3 * a**2) / (8 * d**2)
    z = (1 - a**2) / (2 * d)
    ratio = (2 * z - nu40 + d / (d + 2) * lam1) / (nu40 - 2 * (z - xi))
    derived = 6 * (1 - a) ** 2 / (4 * d - 7 + 3 * a * (2 - a) + 16 * d * (d + 2) * xi / (1 + a) ** 2)
    printed = 6 * (1 - a**2) ** 2 / (4 * d - 7 + 3 * a * (2 - a) + 16 * d * (d + 2) * xi)
    assert sp.simplify(ratio - derived) == 0
    assert sp.simplify(ratio - printed) != 0
    stochastic = 6 * (1 - a) ** 2 * (1 + a) / (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 * (1 - a))
    assert sp.simplify(ratio.subs(xi, z) - stochastic) == 0
