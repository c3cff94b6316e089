r"""The unsteady equations of IMM at fixed :math:`\theta`: (4.16), its :math:`\theta`-derivative (4.18.1),
(5.4)-(5.6) and (5.10), each written as one linear first-order ODE

.. math:: -(1+q)\Lambda^*\xi^*\,y'(\xi^*) + P_y(\xi^*)\,y = S_y(\xi^*),
          \qquad \Lambda^* = \xi^* - 2\gamma^* - \zeta^*\ \text{(5.7)},\quad
          \gamma^* = \theta\xi^{*q/(1+q)}\ \text{(4.11)}.

The prefactor is the paper's :math:`(1+q)[(2\beta T^*-1)\xi^*+\zeta^*]\xi^*` of (4.16), since
:math:`2\beta T^*\xi^* = 2\gamma^*` by (4.11). In time, :math:`d\xi^*/d\tau = -(1+q)\xi^*\Lambda^*` and
:math:`dy/d\tau = S_y - P_y y` (:math:`d\tau = \nu\,dt`): every solution is a trajectory.

Positions are written through :math:`x = \xi^*/\xi^*_s - 1` (and :math:`1+x`) so that
:math:`\Lambda^* = \xi^*_s\,x\,L(x)` has no cancellation near the steady point; ``x`` and ``xp1`` come
from the solver's variable exactly. ``docs/unsteady.md`` derives every line.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from imm_ns.models import imm

NAMES = ("a2", "a2_theta", "eta", "kappa", "mu", "eD")


@dataclass(frozen=True)
class Model:
    """Constants of one (d, q, alpha, theta): the collisional rates (2.17)-(2.20), zeta* (2.12.1), xi*_s, gamma*_s."""

    d: int
    q: float
    alpha: float
    theta: float
    zeta: float
    nu02: float
    nu21: float
    nu40: float
    lam1: float
    xi_s: float
    gamma_s: float

    @property
    def p(self):
        return self.q / (1 + self.q)

    def pow_p(self, x):
        r""":math:`x^{q/(1+q)}` to rounding: ``x ** p`` with p = q/(1+q) rounded has the relative error
        :math:`|\ln x|\,\delta p`, 2.5e-14 at x = 1e100 (then (1+q) times more in xi*_s); the rounding of p is
        added back, :math:`x^p = x^{p_{hi}}(1 + p_{lo}\ln x)`."""
        hi, lo = _split_p(self.q)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.asarray(x) > 0, np.power(x, hi) * (1 + lo * np.log(np.where(np.asarray(x) > 0, x, 1.0))),
                            0.0) if np.ndim(x) else (x**hi * (1 + lo * math.log(x)) if x > 0 else 0.0)

    @property
    def c(self):
        return 2 * (self.d - 1) / (self.d * (self.d + 2))

    @property
    def B0(self):
        """Rate of (4.16) at xi* -> 0: nu*_{4|0} - 2 zeta* (> 0 for every alpha, d)."""
        return self.nu40 - 2 * self.zeta

    @property
    def A0(self):
        r"""Inhomogeneous term of (4.16), :math:`d\lambda^*_1/(d+2) + 2\zeta^* - \nu^*_{4|0}`, evaluated as
        :math:`(\nu^*_{4|0} - 2\zeta^*)\,a_{2}^{fc}` with Santos's closed free-cooling :math:`a_2^{fc}`
        (:func:`imm.kurtosis_free_cooling`, the ratio of the two): the sum as printed is a difference of O(1)
        terms that vanishes as :math:`(1-\alpha)^2` (at alpha = 1 - 1e-6 it keeps ~4 digits)."""
        return self.B0 * float(imm.kurtosis_free_cooling(self.alpha, self.d))

    @property
    def a2_s(self):
        """Steady a2, Eq. (3.13) (closed form of :func:`imm.kurtosis_steady`)."""
        return float(imm.kurtosis_steady(self.alpha, self.d, self.xi_s))

    @property
    def lambda_T(self):
        r"""Relaxation rate of the temperature at the steady point, :math:`(1+q)\xi_s\Lambda'_s = \xi^*_s + q\zeta^*`."""
        return self.xi_s + self.q * self.zeta


@functools.lru_cache(maxsize=256)
def _split_p(q):
    """p = q/(1+q) as hi + lo (hi the rounded value), exactly from the float q."""
    from fractions import Fraction
    exact = Fraction(q) / (1 + Fraction(q))
    hi = float(exact)
    return hi, float(exact - Fraction(hi))


XI_S_RANGE = (1e-100, 1e100)
"""xi*_s(theta) accepted by the unsteady solver: the steady module's bound xi*_s <= 1e100 (docs/stability.md,
"Domain"), and 1e-100 below (reached only at alpha = 1, where xi*_s = (2 theta)^(1+q) -> 0 with theta)."""


class SteadyPointOutOfRange(ValueError):
    """xi*_s(theta) lies outside :data:`XI_S_RANGE` (``args``: a short reason, the bound crossed)."""


def steady_point(zeta, q, theta):
    r"""The root :math:`\xi^*_s` of :math:`\Lambda^*(\xi) = \xi - 2\theta\xi^{q/(1+q)} - \zeta^* = 0` (Eq. 5.7).

    :math:`\Lambda^*` is convex with :math:`\Lambda^*(0) < 0`, so the root is unique; it lies between
    :math:`\max(\zeta^*, (2\theta)^{1+q})` and the Young bound :math:`(2\theta)^{1+q} + (1+q)\zeta^*`, from
    which Newton's method decreases monotonically to it. Raises :class:`SteadyPointOutOfRange` (before any
    overflow or underflow) when the root lies outside :data:`XI_S_RANGE`.
    """
    lo_s, hi_s = XI_S_RANGE
    if theta == 0:
        x = float(zeta)
    elif q == 0:
        x = float(zeta + 2 * theta)
    else:
        log_low = (1 + q) * math.log(2 * theta)            # ln (2 theta)^(1+q) <= ln xi*_s
        if log_low > math.log(hi_s):
            raise SteadyPointOutOfRange("above", math.exp(log_low) if log_low < 709 else math.inf)
        if zeta == 0:
            if log_low < math.log(lo_s):
                raise SteadyPointOutOfRange("below", math.exp(log_low) if log_low > -745 else 0.0)
            return float((2 * theta) ** (1 + q))
        p = q / (1 + q)
        hi, lo = _split_p(q)
        x = (2 * theta) ** (1 + q) + (1 + q) * zeta
        for _ in range(400):
            xp = x**hi * (1 + lo * math.log(x))
            f = x - 2 * theta * xp - zeta
            fp = 1 - 2 * theta * p * xp / x
            step = f / fp
            x_new = x - step
            if not x_new < x or x_new <= 0:
                break
            x = x_new
    if not lo_s <= x <= hi_s:
        raise SteadyPointOutOfRange("above" if x > hi_s else "below", x)
    return float(x)


def make_model(d, q, alpha, theta):
    """A :class:`Model` from the paper's parameters (collisional rates from :mod:`imm_ns.models.imm`)."""
    f = lambda v: float(v)  # noqa: E731
    z = f(imm.cooling_rate(alpha, d))
    xi_s = steady_point(z, q, theta)
    hi, lo = _split_p(q)
    # gamma*_s = theta xi*_s^p (4.11), not (xi*_s - zeta*)/2: that difference cancels for small theta
    # (theta = 1e-10: 6 digits lost, and with them those of da2/dtheta ~ xi*_s^p)
    gamma_s = theta * xi_s**hi * (1 + lo * math.log(xi_s)) if theta > 0 else 0.0
    return Model(d, q, alpha, theta, z, f(imm.nu_0_2(alpha, d)), f(imm.nu_2_1(alpha, d)), f(imm.nu_4_0(alpha, d)),
                 f(imm.lambda_1(alpha, d)), xi_s, gamma_s)


def lambda_factor(m, x, lxp1):
    r""":math:`L(x) = \Lambda^*/(\xi^*_s x)`, without cancellation anywhere on (-1, inf):
    :math:`L = [(1+x)^p\,\mathrm{expm1}((1-p)\ln(1+x)) + (\zeta^*/\xi^*_s)\,\mathrm{expm1}(p\ln(1+x))]/x`,
    :math:`p = q/(1+q)` (uses :math:`2\theta\xi_s^{*p} = \xi^*_s-\zeta^*` and
    :math:`\mathrm{expm1}(a)-\mathrm{expm1}(b) = e^b\,\mathrm{expm1}(a-b)`): both terms have the sign of x/x > 0.
    (The earlier form 1 - (1 - zeta/xi_s) expm1(p ln(1+x))/x cancelled to 0 as x -> -1 when zeta << xi_s.)
    ``lxp1`` is ln(1+x), computed by the caller without rounding 1+x."""
    x = np.asarray(x, dtype=float)
    lxp1 = np.asarray(lxp1, dtype=float)
    if m.p == 0:
        return np.ones_like(x)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        e = (np.exp(m.p * lxp1) * np.expm1((1 - m.p) * lxp1) + m.zeta / m.xi_s * np.expm1(m.p * lxp1)) / x
    return np.where(x == 0, 1 - m.p * (1 - m.zeta / m.xi_s), e)


def state(m, x, xp1, lxp1):
    """xi*, Lambda*, gamma* and L at positions ``x`` (dict of arrays); ``lxp1`` = ln(1+x) exactly."""
    L = lambda_factor(m, x, lxp1)
    xi = m.xi_s * xp1
    return {"x": x, "xp1": xp1, "xi": xi, "L": L, "Lam": m.xi_s * x * L, "gamma": m.gamma_s * np.exp(m.p * lxp1)}


# --- P_y and S_y of each equation --------------------------------------------------------------

def rate_a2(m, s):
    """P of (4.16) (also of its theta-derivative (4.18.1)): nu*_{4|0} - 2 zeta* + 2 xi*."""
    return m.nu40 - 2 * m.zeta + 2 * s["xi"]


def source_a2_deviation(m, s):
    """S for v = a2 - a2_s in (4.16): A0 - B a2_s = -2 xi*_s x a2_s (since B_s a2_s = A0, Eq. 3.12)."""
    return -2 * m.xi_s * s["x"] * m.a2_s


def a2_slope(m, s, u):
    r""":math:`\partial a_2/\partial\xi^*` from (4.16) given :math:`u = (a_2-a_{2,s})/x`: (B u + 2ξ_s a2_s)/((1+q)ξ_s L ξ)."""
    return (rate_a2(m, s) * u + 2 * m.xi_s * m.a2_s) / ((1 + m.q) * m.xi_s * s["L"] * s["xi"])


def source_a2_theta(m, s, a2p):
    """S of (4.18.1) for b = da2/dtheta at fixed xi*: -2(1+q) xi*^{(1+2q)/(1+q)} da2/dxi*."""
    return -2 * (1 + m.q) * s["xi"] ** ((1 + 2 * m.q) / (1 + m.q)) * a2p


def rate_eta(m, s):
    """P of (5.4): (1-q) Lambda* + nu*_{0|2} + 2 gamma*."""
    return (1 - m.q) * s["Lam"] + m.nu02 + 2 * s["gamma"]


def source_eta(m, s):
    """S of (5.4): 2/(d+2)."""
    return np.full_like(s["xi"], 2 / (m.d + 2))


def rate_kappa(m, s):
    """P of (5.5): (1-q) Lambda* + Lambda* - xi* - q zeta* + nu*_{2|1} + 3 gamma*."""
    return (2 - m.q) * s["Lam"] - s["xi"] - m.q * m.zeta + m.nu21 + 3 * s["gamma"]


def source_kappa(m, s, a2, a2p):
    """S of (5.5): 2(d-1)/(d(d+2)) [1 + 2 a2 - (1+q) xi* da2/dxi*]."""
    return m.c * (1 + 2 * a2 - (1 + m.q) * s["xi"] * a2p)


def rate_mu(m, s):
    """P of (5.6): (2-q) Lambda* + nu*_{2|1} + 3 gamma*."""
    return (2 - m.q) * s["Lam"] + m.nu21 + 3 * s["gamma"]


def source_mu(m, s, a2, a2p, b, kappa):
    """S of (5.6): zeta* kappa* + 2(d-1)/(d(d+2)) [a2 - theta/(1+q) da2/dtheta - xi* da2/dxi*]."""
    return m.zeta * kappa + m.c * (a2 - m.theta / (1 + m.q) * b - s["xi"] * a2p)


def rate_eD(m, s):
    """P of (5.10): (2-q) Lambda* + nu*_{4|0} + 4 gamma*."""
    return (2 - m.q) * s["Lam"] + m.nu40 + 4 * s["gamma"]


def source_eD(m, s, a2p, b):
    """S of (5.10) (sign of (a23) corrected, errata): -(2(1+q)+d)/(2d) xi* da2/dxi* - theta/(2(1+q)) da2/dtheta."""
    return -(2 * (1 + m.q) + m.d) / (2 * m.d) * s["xi"] * a2p - m.theta / (2 * (1 + m.q)) * b


# --- the two ends and the steady point -----------------------------------------------------------

def far_cooling_rates(m):
    r"""Limits :math:`P_y(\xi^*\to 0)` (T -> infinity at fixed theta); y's normal solution is selected there iff > 0.

    For q > 0, :math:`\Lambda^* \to -\zeta^*`, :math:`\gamma^*\to 0`; for q = 0,
    :math:`\Lambda^*\to-(\zeta^*+2\theta)`, :math:`\gamma^* = \theta`.
    """
    lam0, g0 = (-(m.zeta + 2 * m.theta), m.theta) if m.q == 0 else (-m.zeta, 0.0)
    return {"a2": m.nu40 - 2 * m.zeta, "a2_theta": m.nu40 - 2 * m.zeta,
            "eta": (1 - m.q) * lam0 + m.nu02 + 2 * g0,
            "kappa": (2 - m.q) * lam0 - m.q * m.zeta + m.nu21 + 3 * g0,
            "mu": (2 - m.q) * lam0 + m.nu21 + 3 * g0,
            "eD": (2 - m.q) * lam0 + m.nu40 + 4 * g0}


def far_heating_rates(m):
    r"""Limits :math:`P_y/\xi^*` as :math:`\xi^*\to\infty` (T -> 0 at fixed theta): 2 (a2, b), 1 - q (eta*, kappa*),
    2 - q (mu*, e*_D), since :math:`\Lambda^*/\xi^*\to 1` and :math:`\gamma^*/\xi^*\to 0`. A homogeneous solution
    then grows as :math:`\xi^{*\,\tilde P_y/(1+q)}`: y's normal solution is selected there iff the limit is > 0
    (at 0 the homogeneous solutions tend to constants, below 0 to zero: a family of bounded solutions, none
    of which the trajectories from ever colder states single out)."""
    return {"a2": 2.0, "a2_theta": 2.0, "eta": 1 - m.q, "kappa": 1 - m.q, "mu": 2 - m.q, "eD": 2 - m.q}


def free_end_values(m):
    r"""The normal solution at :math:`\xi^*\to 0` (S_y/P_y there): (5.11)-(5.13) and e*_D = 0 for q > 0."""
    r = far_cooling_rates(m)
    a2 = m.A0 / r["a2"]
    kappa = m.c * (1 + 2 * a2) / r["kappa"]
    return {"a2": a2, "a2_theta": 0.0, "eta": 2 / (m.d + 2) / r["eta"], "kappa": kappa,
            "mu": (m.zeta * kappa + m.c * a2) / r["mu"], "eD": 0.0}


def exponents(m):
    r"""k_y = P_y(xi*_s)/lambda_T: near xi*_s two solutions of y's equation differ by C|xi* - xi*_s|^{k_y}."""
    P = {"a2": m.nu40 - 2 * m.zeta + 2 * m.xi_s, "eta": m.nu02 + 2 * m.gamma_s,
         "kappa": m.nu21 + 3 * m.gamma_s - m.xi_s - m.q * m.zeta, "mu": m.nu21 + 3 * m.gamma_s,
         "eD": m.nu40 + 4 * m.gamma_s}
    P["a2_theta"] = P["a2"]
    return {k: P[k] / m.lambda_T for k in NAMES}


def steady_values(m):
    """Every coefficient at xi* = xi*_s: Eqs. (3.13), (4.19), (5.14)-(5.17) as implemented in :mod:`imm_ns.models.imm`."""
    a, d, q, xs = m.alpha, m.d, m.q, m.xi_s
    f = lambda v: float(v)  # noqa: E731
    return {"a2": m.a2_s, "a2_theta": f(imm.kurtosis_theta_derivative(a, d, q, xs)),
            "eta": f(imm.shear_viscosity(a, d, xs)), "kappa": f(imm.thermal_conductivity(a, d, q, xs)),
            "mu": f(imm.heat_flux_density_coefficient(a, d, q, xs)), "eD": f(imm.fourth_moment_coefficient(a, d, q, xs))}


def isclose_int(k, tol=0.05):
    """Distance of k to the nearest integer >= 1 when below ``tol`` (resonance: Taylor series ill-conditioned)."""
    n = max(1, round(k))
    return abs(k - n) < tol and math.isfinite(k)
