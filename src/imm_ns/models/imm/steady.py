"""Inelastic Maxwell models (IMM), Secs. 2-4 of Chamorro, Garzó & Vega Reyes: collisional moments, the
homogeneous steady state and the derivatives of a2 (the Navier-Stokes coefficients of Sec. 5 are in
:mod:`.transport`; ``from imm_ns.models import imm`` gives both).

One function per equation of the paper; the equation label (``Eq. (3.13)``)
is the one of the LaTeX source. Every function is vectorized over the
coefficient of restitution ``alpha`` (and broadcasts over the other
arguments). All frequencies are reduced with the IMM collision frequency
:math:`\\nu = A n T^q` of Eq. (2.4), i.e. the functions return
:math:`\\nu^*_{k|l} = \\nu_{k|l}/\\nu`.

Notation: ``d`` is the dimension (integer >= 2), ``q`` the exponent of the
collision frequency, ``xi`` the reduced noise strength :math:`\\xi^*_s`
(Eq. 3.8). In a steady state the reduced drag is
:math:`\\gamma^*_s = (\\xi^*_s - \\zeta^*_s)/2` (Eq. 3.9.1) and
:math:`\\beta T^*_s = \\gamma^*_s/\\xi^*_s` (Eq. 4.11), so the steady
results depend on the thermostat parameter :math:`\\beta` only through the
choice of ``xi`` (``beta = 0`` forces ``xi = zeta``).

Where a printed closed form disagrees with the equation it is derived from,
the function here implements the derived form, and the printed one is kept
as ``<name>_printed`` (see ``docs/errata.md``).

References
----------
.. [CGV] M. G. Chamorro, V. Garzó, F. Vega Reyes, "Navier-Stokes transport
   coefficients for driven inelastic Maxwell models".
.. [S03] A. Santos, Physica A 321, 442 (2003).
.. [GS07] V. Garzó, A. Santos, J. Phys. A 40, 14927 (2007).
"""
from __future__ import annotations

import numpy as np

from imm_ns.models.numerics import DD, at, divide, two_sum

__all__ = [
    "nu_0_2",
    "nu_2_0",
    "nu_2_1",
    "nu_4_0",
    "lambda_1",
    "lambda_2",
    "cooling_rate",
    "kurtosis_from_moments",
    "kurtosis_steady",
    "kurtosis_steady_printed",
    "kurtosis_stochastic",
    "kurtosis_free_cooling",
    "drag_steady",
    "theta_steady",
    "theta_steady_printed",
    "kurtosis_rate",
    "kurtosis_xi_derivative",
    "kurtosis_theta_derivative",
    "theta_term",
    "theta_term_printed",
]


def _f(x):
    return np.asarray(x, dtype=float)


# --- collisional moments, Eqs. (2.17)-(2.21), (2.12.1) ----------------------

def nu_0_2(alpha, d):
    r"""Reduced shear-stress relaxation rate :math:`\nu^*_{0|2}`, Eq. (2.17).

    .. math:: \nu^*_{0|2} = \frac{(1+\alpha)(d+1-\alpha)}{d(d+2)}
    """
    a, d = _f(alpha), _f(d)
    return (1 + a) * (d + 1 - a) / (d * (d + 2))


def nu_2_0(alpha, d):
    r"""Reduced rate :math:`\nu^*_{2|0} = (1-\alpha^2)/2d`, Eq. (2.17)."""
    a, d = _f(alpha), _f(d)
    return (1 - a) * (1 + a) / (2 * d)


def nu_2_1(alpha, d):
    r"""Reduced heat-flux relaxation rate :math:`\nu^*_{2|1}`, Eq. (2.18).

    .. math:: \nu^*_{2|1} = \frac{(1+\alpha)[5d+4-\alpha(d+8)]}{4d(d+2)}
    """
    a, d = _f(alpha), _f(d)
    return (1 + a) * (5 * d + 4 - a * (d + 8)) / (4 * d * (d + 2))


def nu_4_0(alpha, d):
    r"""Reduced fourth-moment relaxation rate :math:`\nu^*_{4|0}`, Eq. (2.19).

    .. math:: \nu^*_{4|0} = \frac{(1+\alpha)[12d+9-\alpha(4d+17)
              +3\alpha^2-3\alpha^3]}{8d(d+2)}
    """
    a, d = _f(alpha), _f(d)
    return (1 + a) * (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 - 3 * a**3) / (8 * d * (d + 2))


def lambda_1(alpha, d):
    r"""Reduced coefficient :math:`\lambda^*_1`, Eq. (2.20).

    .. math:: \lambda^*_1 = \frac{(1+\alpha)^2(4d-1-6\alpha+3\alpha^2)}{8d^2}
    """
    a, d = _f(alpha), _f(d)
    return (1 + a) ** 2 * (4 * d - 1 - 6 * a + 3 * a**2) / (8 * d**2)


def lambda_2(alpha, d):
    r"""Reduced coefficient :math:`\lambda^*_2`, Eq. (2.21) (first of the two labels).

    .. math:: \lambda^*_2 = \frac{(1+\alpha)^2(1+6\alpha-3\alpha^2)}{4d(d+2)}
    """
    a, d = _f(alpha), _f(d)
    return (1 + a) ** 2 * (1 + 6 * a - 3 * a**2) / (4 * d * (d + 2))


def cooling_rate(alpha, d):
    r"""Reduced cooling rate :math:`\zeta^* = (1-\alpha^2)/2d`, Eq. (2.12.1).

    Exact for IMM; it equals :math:`\nu^*_{2|0}` and is also the threshold
    noise :math:`\xi^*_{th}` below which no steady state exists (Sec. III).
    """
    return nu_2_0(alpha, d)


# --- homogeneous steady state, Sec. III -------------------------------------

def kurtosis_from_moments(alpha, d, xi):
    r"""Steady fourth cumulant as the ratio of collisional moments, Eq. (3.13).

    .. math:: a_{2,s} = \frac{2\zeta^*_s-\nu^*_{4|0}+\frac{d}{d+2}\lambda^*_1}
              {\nu^*_{4|0}-2(\zeta^*_s-\xi^*_s)}

    This is the first (exact) equality of Eq. (3.13), solving Eq. (3.12).
    It loses digits near :math:`\alpha=1` (the numerator is a difference of
    O(1) terms); :func:`kurtosis_steady` is the cancellation-free form.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    z = cooling_rate(a, d)
    n40 = nu_4_0(a, d)
    return (2 * z - n40 + d / (d + 2) * lambda_1(a, d)) / (n40 - 2 * (z - xi))


def kurtosis_steady(alpha, d, xi):
    r"""Steady fourth cumulant :math:`a_{2,s}` of IMM, Eq. (3.13), derived closed form.

    .. math:: a_{2,s} = \frac{6(1-\alpha)^2}{4d-7+3\alpha(2-\alpha)
              +16d(d+2)\xi^*_s/(1+\alpha)^2}

    Algebraically identical to the ratio of moments (first equality of
    Eq. 3.13). The printed closed form (second equality) carries a typo; it
    is kept as :func:`kurtosis_steady_printed` (errata E1).
    Exact for IMM (no Sonine truncation). Reduces to Eq. (3.14) at
    :math:`\xi^*_s=\zeta^*_s` and to the free-cooling result of [S03] at
    :math:`\xi^*_s=0`.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    return 6 * (1 - a) ** 2 / (4 * d - 7 + 3 * a * (2 - a) + 16 * d * (d + 2) * xi / (1 + a) ** 2)


def kurtosis_steady_printed(alpha, d, xi):
    r"""Printed closed form of Eq. (3.13) (second equality), kept for comparison.

    .. math:: a_{2,s} = \frac{6(1-\alpha^2)^2}{4d-7+3\alpha(2-\alpha)+16d(d+2)\xi^*_s}

    Disagrees with the first equality of Eq. (3.13), with Eq. (3.14) and with
    the free-cooling limit; see errata E1.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    return 6 * (1 - a**2) ** 2 / (4 * d - 7 + 3 * a * (2 - a) + 16 * d * (d + 2) * xi)


def kurtosis_stochastic(alpha, d):
    r"""Fourth cumulant for the pure stochastic thermostat, Eq. (3.14).

    .. math:: a_{2,s} = \frac{6(1-\alpha)^2(1+\alpha)}
              {12d+9-\alpha(4d+17)+3\alpha^2(1-\alpha)}
    """
    a, d = _f(alpha), _f(d)
    return 6 * (1 - a) ** 2 * (1 + a) / (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 * (1 - a))


def kurtosis_free_cooling(alpha, d):
    r"""Fourth cumulant of the IMM homogeneous cooling state [S03].

    .. math:: a_2 = \frac{6(1-\alpha)^2}{4d-7+3\alpha(2-\alpha)}

    The :math:`\xi^*_s = 0` limit of Eq. (3.13) quoted below Eq. (3.14).
    """
    a, d = _f(alpha), _f(d)
    return 6 * (1 - a) ** 2 / (4 * d - 7 + 3 * a * (2 - a))


def drag_steady(alpha, d, xi, zeta=None):
    r"""Steady reduced drag :math:`\gamma^*_s = (\xi^*_s-\zeta^*_s)/2`, Eq. (3.9.1).

    Negative values mean there is no steady state (:math:`\xi^*_s` below
    the threshold :math:`\zeta^*_s`). ``zeta`` (:func:`cooling_rate`) is computed if not given.
    """
    zeta = cooling_rate(alpha, d) if zeta is None else _f(zeta)
    return (_f(xi) - zeta) / 2


def theta_steady(alpha, d, q, xi, gamma=None):
    r"""Steady reduced bath parameter :math:`\theta_s`, from Eqs. (4.11)-(4.12).

    .. math:: \theta_s = \frac{\xi^*_s-\zeta^*_s}{2}\,\xi_s^{*-q/(1+q)}

    Eq. (4.11) gives :math:`\gamma^* = \theta\xi^{*q/(1+q)}`; the printed
    Eq. (5.18) has the exponent with the opposite sign (errata E2, kept as
    :func:`theta_steady_printed`). Where :math:`\gamma^*_s = 0` the result is
    0 (also at :math:`\xi^*_s = 0`). ``gamma`` (:func:`drag_steady`) is computed if not given.
    """
    g = drag_steady(alpha, d, xi) if gamma is None else _f(gamma)
    xi, q = _f(xi), _f(q)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = g * xi ** (-q / (1 + q))
    return np.where(g == 0, 0.0, out)


def theta_steady_printed(alpha, d, q, xi, gamma=None):
    r"""Printed Eq. (5.18): :math:`\theta_s = \frac{\xi^*_s-\zeta^*_s}{2}\xi_s^{*q/(1+q)}` (errata E2)."""
    xi, q = _f(xi), _f(q)
    g = drag_steady(alpha, d, xi) if gamma is None else _f(gamma)
    return g * xi ** (q / (1 + q))


# --- the vanishing denominators, without cancellation ------------------------
# Each returns K x (denominator) in double-double (numerics.DD) from the exact float inputs, with
# K > 0 the common denominator of the rates (2.17)-(2.19), so that only exact integer coefficients
# appear; written from the rates, not from the float terms. numerics.divide uses them where the
# float sum of the terms has a condition number above REFINE_COND (near a pole).

def _dd_rates(a, d):
    """(1+alpha), (1-alpha)(1+alpha) and 4d(d+2) nu*_{2|1}/(1+alpha) = 5d+4-alpha(d+8), exactly."""
    p = DD(*two_sum(1.0, a))
    m = DD(*two_sum(1.0, -a))
    return p, m * p, (5 * d + 4) - DD(a) * (d + 8)


def _xi_dd(a, d, xi, at_threshold, one_minus_a2):
    """2d xi*_s as DD: exact for a given xi*_s; (1-alpha^2), not its rounding, at the threshold."""
    return one_minus_a2 if at_threshold else DD(xi) * (2 * d)


def _den_4_17_dd(a, d, q, xi, at_threshold=False):
    r"""8d(d+2) times the denominator of Eq. (4.17), :math:`(1+q/2)\zeta^*_s-\nu^*_{4|0}/2-\xi^*_s/2`."""
    p, p_m, _ = _dd_rates(a, d)
    A = DD(a)
    quartic = ((A * -3.0 + 3.0) * a - (4 * d + 17)) * a + (12 * d + 9)          # (2.19) bracket
    s = DD(*two_sum(1.0, q / 2)) * p_m * (4 * (d + 2)) - p * quartic * 0.5
    return s - _xi_dd(a, d, xi, at_threshold, p_m) * (2 * (d + 2))


def _den_5_15_dd(a, d, q, xi, at_threshold=False):
    r"""4d(d+2) times the denominator of Eq. (5.15), :math:`\nu^*_{2|1}+\xi^*_s/2-(q+3/2)\zeta^*_s`."""
    p, p_m, lin = _dd_rates(a, d)
    return p * lin + _xi_dd(a, d, xi, at_threshold, p_m) * (d + 2) - DD(*two_sum(q, 1.5)) * p_m * (2 * (d + 2))


def _den_5_12_dd(a, d):
    r"""4d(d+2) times the denominator of Eq. (5.12), :math:`\nu^*_{2|1}-2\zeta^*`."""
    p, p_m, lin = _dd_rates(a, d)
    return p * lin - p_m * (4 * (d + 2))


def _den_5_13_dd(a, d, q):
    r"""4d(d+2) times the second denominator of Eq. (5.13), :math:`\nu^*_{2|1}-(2-q)\zeta^*`."""
    p, p_m, lin = _dd_rates(a, d)
    return p * lin - DD(*two_sum(2.0, -q)) * p_m * (2 * (d + 2))


def _exact(fn, d, alpha, *args, **kwargs):
    """``divide``'s ``exact`` callback: ``fn(alpha, d, *args)`` (K x a denominator above) on the
    masked points, divided by K = 4d(d+2) or 8d(d+2) (8d(d+2) for (4.17))."""
    def refined(mask):
        a, dm, *rest = at(mask, alpha, d, *args)          # d may be an array too (broadcasting)
        k = (8 if fn is _den_4_17_dd else 4) * dm * (dm + 2)
        return fn(a, dm, *rest, **kwargs).value() / k
    return refined


# --- derivatives of a2, Eqs. (4.16)-(4.19) ----------------------------------

def kurtosis_rate(a2, alpha, d, q, xi, beta_T):
    r"""Right-hand side :math:`\partial a_2/\partial\xi^*` of Eq. (4.16.1) (unsteady states).

    .. math:: \frac{\partial a_2}{\partial \xi^*} =
        \frac{\frac{d}{d+2}\lambda_1^*+(1+a_2)(2\zeta^*-\nu_{4|0}^*)-2\xi^*a_2}
        {(1+q)\xi^*[(2\beta T^*-1)\xi^*+\zeta^*]}

    ``beta_T`` is :math:`\beta T^*`; at fixed :math:`\theta` it is
    :math:`\theta\,\xi^{*-1/(1+q)}` (Eq. 4.11). Both numerator and denominator
    vanish in the steady state.
    """
    a2, a, d, q, xi, bT = map(_f, (a2, alpha, d, q, xi, beta_T))
    z = cooling_rate(a, d)
    num = d / (d + 2) * lambda_1(a, d) + (1 + a2) * (2 * z - nu_4_0(a, d)) - 2 * xi * a2
    return num / ((1 + q) * xi * ((2 * bT - 1) * xi + z))


def kurtosis_xi_derivative(alpha, d, q, xi, a2=None, zeta=None, gamma=None, n40=None, at_threshold=False):
    r""":math:`\Delta = (\partial a_2/\partial\xi^*)_s`, Eq. (4.17).

    .. math:: \Delta = a_{2,s}\left(\zeta^*_s-\frac{\nu^*_{4|0}}{2}
              -q\xi^*_s\beta T^*_s-\frac{1-q}{2}\xi^*_s\right)^{-1},
              \qquad \xi^*_s\beta T^*_s = \gamma^*_s .

    The l'Hôpital limit of Eq. (4.16.1) at the steady point, taken at fixed
    :math:`\theta`. The denominator vanishes at
    :math:`\xi^*_s = (2+q)\zeta^*_s-\nu^*_{4|0}`, inside the domain
    :math:`\xi^*_s\ge\zeta^*_s` only if :math:`(1+q)\zeta^*_s\ge\nu^*_{4|0}` (q > 1 at small
    alpha): there the result is +-inf (``docs/stability.md``). ``a2`` defaults to :func:`kurtosis_steady`;
    ``zeta`` (:func:`cooling_rate`), ``gamma`` (:func:`drag_steady`) and ``n40`` (:func:`nu_4_0`)
    are computed if not given. ``at_threshold`` says that ``xi`` is the threshold
    :math:`\zeta^*_s(\alpha)` (then the denominator near its zero uses the exact
    :math:`\zeta^*_s`, not its rounding).

    Near the pole the denominator is re-evaluated in double-double (``numerics.divide``): a finite
    result is accurate to ~1e-14 however close to the pole; within the guard
    :math:`|den| \le 16\epsilon\sum|terms|` it is +-inf/NaN (``docs/stability.md``).
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    zeta = cooling_rate(a, d) if zeta is None else _f(zeta)
    gamma = drag_steady(a, d, xi, zeta) if gamma is None else _f(gamma)
    n40 = nu_4_0(a, d) if n40 is None else _f(n40)
    return divide(a2, zeta, -n40 / 2, -q * gamma, -(1 - q) * xi / 2, label="Eq. (4.17)",
                  exact=_exact(_den_4_17_dd, d, a, q, xi, at_threshold=at_threshold))


def kurtosis_theta_derivative(alpha, d, q, xi, delta=None, zeta=None, n40=None):
    r""":math:`(\partial a_2/\partial\theta)_s`, Eq. (4.19).

    .. math:: \left(\frac{\partial a_2}{\partial\theta}\right)_s = (1+q)
              \frac{\xi_s^{*(1+2q)/(1+q)}}{\zeta^*_s-\frac12\nu^*_{4|0}-\xi^*_s}\Delta

    ``delta`` (4.17), ``zeta`` (:func:`cooling_rate`) and ``n40`` (:func:`nu_4_0`) are computed
    if not given.
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    delta = kurtosis_xi_derivative(a, d, q, xi) if delta is None else _f(delta)
    zeta = cooling_rate(a, d) if zeta is None else _f(zeta)
    n40 = nu_4_0(a, d) if n40 is None else _f(n40)
    den = zeta - n40 / 2 - xi
    return (1 + q) * xi ** ((1 + 2 * q) / (1 + q)) / den * delta


def theta_term(alpha, d, q, xi, delta=None, zeta=None, gamma=None, n40=None):
    r"""The combination :math:`\frac{\theta_s}{1+q}(\partial a_2/\partial\theta)_s` of Eqs. (5.16)-(5.17).

    With :math:`\theta_s` of :func:`theta_steady` and Eq. (4.19) the powers
    of :math:`\xi^*_s` cancel:

    .. math:: \frac{\theta_s}{1+q}\left(\frac{\partial a_2}{\partial\theta}\right)_s
              = \frac{\gamma^*_s\,\xi^*_s\,\Delta}{\zeta^*_s-\frac12\nu^*_{4|0}-\xi^*_s}

    This form has no negative power of :math:`\xi^*_s`. ``delta`` (4.17), ``zeta``, ``gamma`` and
    ``n40`` are computed if not given.
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    delta = kurtosis_xi_derivative(a, d, q, xi) if delta is None else _f(delta)
    zeta = cooling_rate(a, d) if zeta is None else _f(zeta)
    gamma = drag_steady(a, d, xi, zeta) if gamma is None else _f(gamma)
    n40 = nu_4_0(a, d) if n40 is None else _f(n40)
    den = zeta - n40 / 2 - xi
    return gamma * xi * delta / den


def theta_term_printed(alpha, d, q, xi, delta=None, theta=None, a2_theta=None):
    r"""The same combination with the printed :math:`\theta_s` of Eq. (5.18) (errata E2).

    ``theta`` (printed (5.18)) and ``a2_theta`` (4.19) are computed if not given.
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    theta = theta_steady_printed(a, d, q, xi) if theta is None else _f(theta)
    a2_theta = kurtosis_theta_derivative(a, d, q, xi, delta) if a2_theta is None else _f(a2_theta)
    return theta / (1 + q) * a2_theta


