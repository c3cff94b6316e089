"""IHS (Appendix B): limits, self-consistency, and (b8)/(b9) against the first-Sonine unsteady equation."""
import itertools

import mpmath as mp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from imm_ns.models import ihs, imm
from imm_ns.models.transport import coefficients

ALPHAS = np.linspace(0.0, 1.0, 41)
DIMS = (2, 3, 4, 5)


@pytest.mark.parametrize("d", DIMS)
def test_b7_reduces_to_van_noije_ernst(d):
    """(b7) at xi* = 0 is the HCS value; with xi* = (1-a^2)/2d it is the white-noise value (van Noije & Ernst 1998)."""
    a = ALPHAS
    hcs = 16 * (1 - a) * (1 - 2 * a**2) / (9 + 24 * d + (8 * d - 41) * a + 30 * a**2 * (1 - a))
    wn = 16 * (1 - a) * (1 - 2 * a**2) / (73 + 56 * d - 3 * a * (35 + 8 * d) + 30 * a**2 * (1 - a))
    np.testing.assert_allclose(ihs.kurtosis_steady(a, d, 0.0), hcs, rtol=1e-13, atol=1e-17)
    np.testing.assert_allclose(ihs.kurtosis_steady(a, d, (1 - a**2) / (2 * d)), wn, rtol=1e-13, atol=1e-17)


@pytest.mark.parametrize("d", DIMS)
def test_threshold_is_self_consistent_to_machine_precision(d):
    """xi*_s = zeta*_s with zeta*_s of (b6) depending on a2 of (b7): the fixed point, checked against mpmath."""
    a2 = ihs.kurtosis_threshold(ALPHAS, d)
    xi = ihs.threshold_noise(ALPHAS, d)
    np.testing.assert_allclose(ihs.kurtosis_steady(ALPHAS, d, xi), a2, rtol=4e-16, atol=1e-18)
    mp.mp.dps = 40
    for al in ALPHAS[::5]:
        al = mp.mpf(al)

        def fixed(x):
            z = (1 - al**2) / (2 * d) * (1 + 3 * x / 16)
            return x - 16 * (1 - al) * (1 - 2 * al**2) / (9 + 24 * d - al * (41 - 8 * d) + 30 * (1 - al) * al**2
                                                         + 64 * d * (d + 2) / (1 + al) * z)
        want = mp.findroot(fixed, mp.mpf(0))
        got = ihs.kurtosis_threshold(float(al), d)
        assert abs(got - float(want)) <= 2e-16 * max(abs(float(want)), 1e-3)


def test_collision_frequencies_elastic_limit():
    """At alpha = 1 the IHS frequencies equal the IMM ones: nu_eta = nu02, nu_kappa = nu21, nu_gamma = nu40."""
    for d in DIMS:
        assert ihs.nu_eta(1.0, d, 0.0) == pytest.approx(imm.nu_0_2(1.0, d), rel=1e-15)
        assert ihs.nu_kappa(1.0, d, 0.0) == pytest.approx(imm.nu_2_1(1.0, d), rel=1e-15)
        assert ihs.nu_gamma(1.0, d) == pytest.approx(imm.nu_4_0(1.0, d), rel=1e-15)
        # erratum E4: the printed (b12) is 2d/3 times larger
        assert ihs.nu_gamma_printed(ALPHAS, d) == pytest.approx(2 * d / 3 * ihs.nu_gamma(ALPHAS, d), rel=1e-13)


def _b7_parts(a, d):
    """(b7) as a2 = N / (D + K xi): the pieces of the linearized c^4 moment equation."""
    n = 16 * (1 - a) * (1 - 2 * a**2)
    dd = 9 + 24 * d - a * (41 - 8 * d) + 30 * (1 - a) * a**2
    return n, dd, 64 * d * (d + 2) / (1 + a)


@pytest.mark.parametrize("d", DIMS)
def test_b7_and_b8_b12_share_one_fourth_moment(d):
    """The a2-slope of the fourth collisional moment implied by (b7) is the bracket of (b8); nu_gamma = slope - 3 zeta0/8."""
    a = ALPHAS
    _, dd, _ = _b7_parts(a, d)
    z0 = (1 - a**2) / (2 * d)
    slope_b7 = (1 + a) * dd / (32 * d * (d + 2)) + 19 / 8 * z0          # M1 from (b7)
    slope_b8 = (1 - a**2) / (d * (d + 2)) * 3 / 32 * (10 * d + 39 + 10 * a**2) + (d - 1) * (1 + a) / (d * (d + 2))
    np.testing.assert_allclose(slope_b7, slope_b8, rtol=1e-13)
    np.testing.assert_allclose(ihs.nu_gamma(a, d), slope_b7 - 3 / 8 * z0, rtol=1e-13)


@pytest.mark.parametrize("d,xi", [(2, 1.0), (3, 1.0), (3, 0.62), (2, "threshold"), (3, "threshold")])
def test_elastic_limit(d, xi):
    beta = 0.0 if xi == "threshold" else 0.5
    for variant in ("derived", "printed"):
        c = coefficients("ihs", [1.0], d=d, beta=beta, xi=xi, variant=variant)
        for k in ("a2", "Delta", "Delta_quadratic", "mu", "eD"):
            assert c[k][0] == 0.0, (k, variant)
        assert c["eta_ratio"][0] == pytest.approx(1.0, rel=1e-14)
        assert c["kappa_ratio"][0] == pytest.approx(1.0, rel=1e-14)


def test_theta_definition():
    """theta_s of (4.11) with q = 1/2: gamma* = theta xi*^(1/3). The printed (b10) satisfies it only at xi* = 1."""
    a = np.linspace(0, 0.99, 12)
    for xi in (0.62, 1.0, 3.0):
        g = ihs.drag_steady(a, 3, xi)
        np.testing.assert_allclose(ihs.theta_steady(a, 3, xi) * xi ** (1 / 3), g, rtol=1e-14)
        printed = ihs.theta_steady_printed(a, 3, xi) * xi ** (1 / 3)
        if xi == 1.0:
            np.testing.assert_allclose(printed, g, rtol=1e-14)
        else:
            assert np.all(np.abs(printed / g - 1) > 0.1)


# --- the unsteady first-Sonine equation, the IHS analogue of (4.16) ------------------------

def _ihs_rhs(alpha, d, theta):
    """(3/2) xi [(2 theta xi^(-2/3) - 1) xi + zeta(a2)] da2/dxi = F, F from (b7), zeta from (b6)."""
    n, dd, k = _b7_parts(alpha, d)
    pref = (1 + alpha) / (32 * d * (d + 2))
    z0 = (1 - alpha**2) / (2 * d)

    def rhs(xi, y):
        a2 = y[0]
        f = pref * (n - (dd + k * xi) * a2)
        g = 1.5 * xi * ((2 * theta * xi ** (-2 / 3) - 1) * xi + z0 * (1 + 3 * a2 / 16))
        return [f / g]
    return rhs


def _toward(rhs, x_sing, x_eval, y0):
    x0 = x_sing + np.sign(x_eval - x_sing) * (1.0 if x_eval > x_sing else 0.9) * x_sing
    return solve_ivp(rhs, (x0, x_eval), [y0], method="Radau", rtol=1e-12, atol=1e-15).y[0, -1]


@pytest.mark.parametrize("alpha,d,xi", [(0.3, 3, 1.0), (0.5, 2, 1.0), (0.2, 3, "threshold"), (0.4, 2, "threshold"),
                                        (0.9, 3, 1.0)])
def test_delta_quadratic_is_slope_of_unsteady_solution(alpha, d, xi):
    """The root of the quadratic is the exact slope of the first-Sonine unsteady solution; (b8) drops O(Delta^2)."""
    xi_s = float(ihs.threshold_noise(alpha, d)) if xi == "threshold" else xi
    beta = 0.0 if xi == "threshold" else 0.5
    theta = 0.0 if xi == "threshold" else float(ihs.theta_steady(alpha, d, xi_s))
    a2_s = float(ihs.kurtosis_steady(alpha, d, xi_s))
    rhs = _ihs_rhs(alpha, d, theta)
    hs = np.array([2e-5, 1e-5]) * xi_s
    slopes = [(_toward(rhs, xi_s, xi_s + h, 0.0) - a2_s) / h for h in hs]
    ode = 2 * slopes[1] - slopes[0]
    c = coefficients("ihs", [alpha], d=d, beta=beta, xi=xi)
    assert ode == pytest.approx(c["Delta_quadratic"][0], rel=3e-4, abs=1e-9)
    assert c["Delta"][0] == pytest.approx(ode, rel=0.03)               # (b8): Delta^2 dropped
    if theta:
        printed = coefficients("ihs", [alpha], d=d, beta=beta, xi=xi, variant="E3")["Delta"][0]
        assert abs(printed - ode) > 3 * abs(c["Delta"][0] - ode)      # erratum E3 is visible


@pytest.mark.parametrize("alpha,d,xi", [(0.3, 3, 1.0), (0.5, 2, 1.0), (0.5, 3, 2.0)])
def test_theta_derivative_b9_from_unsteady_solution(alpha, d, xi):
    """(b9) with the factor 2 (theta of Eq. 4.12) is d a2/d theta of the unsteady solutions; the printed factor is not."""
    theta_s = float(ihs.theta_steady(alpha, d, xi))
    z0 = (1 - alpha**2) / (2 * d)

    def a2_at(theta):
        def g_zero(x):  # steady point: F = 0 (a2 from b7) and G = 0
            return 2 * theta * x ** (1 / 3) - x + z0 * (1 + 3 * float(ihs.kurtosis_steady(alpha, d, x)) / 16)
        xs = brentq(g_zero, 1e-6, 50.0, xtol=1e-15)
        return _toward(_ihs_rhs(alpha, d, theta), xs, xi, 0.0)

    eps = 1e-5 * theta_s
    fd = (a2_at(theta_s + eps) - a2_at(theta_s - eps)) / (2 * eps)
    got = float(ihs.kurtosis_theta_derivative(alpha, d, xi))
    # (b9) uses the linear (b8) Delta and keeps an O(zeta0 a2) term in its denominator: agreement to a few 1e-3
    assert got == pytest.approx(fd, rel=5e-3)
    printed_factor = (2.0**5 / (d + 2) ** 2) ** (1 / 3)
    assert abs(got * printed_factor / 2 - fd) > 5 * abs(got - fd)


@pytest.mark.parametrize("d,xi,variant", list(itertools.product((2, 3, 5), (0.62, 1.0, 4.0), ("derived", "printed"))))
def test_coefficients_match_literal_transcription(d, xi, variant):
    """The rewritten float forms of (b1)-(b12) against a literal 50-digit transcription of Appendix B."""
    import reference as ref
    a = np.linspace(0.0, 0.98, 15)
    c = coefficients("ihs", a, d=d, beta=0.5, xi=xi, variant=variant)
    for k in ("a2", "zeta", "gamma", "Delta", "eta", "kappa", "mu", "eD", "eta_ratio", "kappa_ratio"):
        want = np.array([float(ref.ihs_all(mp.mpf(x), d, xi, printed=variant == "printed")[k]) for x in a])
        np.testing.assert_allclose(c[k], want, rtol=1e-12, atol=1e-16, err_msg=k)


def test_theta_term_is_product_of_its_factors():
    a = np.linspace(0.0, 0.95, 9)
    for xi in (0.62, 1.0, 3.0):
        np.testing.assert_allclose(ihs.theta_term(a, 3, xi),
                                   ihs.theta_steady(a, 3, xi) * ihs.kurtosis_theta_derivative(a, 3, xi) / 1.5, rtol=1e-13)
        for q in (0.0, 0.5, 1.0):
            np.testing.assert_allclose(imm.theta_term(a, 3, q, xi),
                                       imm.theta_steady(a, 3, q, xi) / (1 + q) * imm.kurtosis_theta_derivative(a, 3, q, xi),
                                       rtol=1e-13)
