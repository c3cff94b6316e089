"""Inelastic hard spheres (IHS) in the first Sonine approximation: Appendix B.

The low-density limit of the results of GCV13 (V. Garzó, M. G. Chamorro,
F. Vega Reyes, Phys. Rev. E 87, 032201 (2013)) as listed in Appendix B of
Chamorro, Garzó & Vega Reyes. One function per equation label (``b1`` ...
``b12``), vectorized over ``alpha``. Frequencies are reduced with
:math:`\\nu = (d+2)\\nu_0/2` (Eq. 2.12.2), as in the IMM module, so that
:math:`\\zeta^*_s` of (b6) reduces to the IMM value when :math:`a_{2,s}=0`.

The hard-sphere collision frequency scales as :math:`T^{1/2}`, so every
place where the IMM formulas have ``q`` the IHS ones have ``q = 1/2``.

Three printed forms disagree with the definitions of the paper and are kept
as ``*_printed`` (see ``docs/errata.md``): the reduced bath parameter (b10),
the normalization of :math:`\\theta` inside (b8)-(b9) (E3), and the
prefactor of :math:`\\nu^*_\\gamma` (b12) (E4).
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "cooling_rate", "kurtosis_steady", "kurtosis_threshold", "threshold_noise",
    "nu_eta", "nu_kappa", "nu_gamma", "nu_gamma_printed", "drag_steady",
    "theta_steady", "theta_steady_printed", "kurtosis_xi_derivative",
    "kurtosis_xi_derivative_printed", "kurtosis_xi_derivative_quadratic",
    "theta_denominator", "theta_term", "theta_term_printed",
    "kurtosis_theta_derivative", "shear_viscosity", "thermal_conductivity",
    "heat_flux_density_coefficient", "fourth_moment_coefficient",
]

Q_HS = 0.5
"""Temperature exponent of the hard-sphere collision frequency."""


def _f(x):
    return np.asarray(x, dtype=float)


def _theta_factor(d):
    r"""The factor :math:`(2^{5}/(d+2)^2)^{1/3} = 2(2/(d+2))^{2/3}` printed in (b8)-(b9)."""
    return (2.0**5 / (_f(d) + 2) ** 2) ** (1 / 3)


def _mu4_half_slope(alpha, d):
    r"""Half the :math:`a_2`-slope of the reduced fourth collisional moment.

    .. math:: S = \frac{1-\alpha^2}{2d(d+2)}\left[\frac{3}{32}(10d+39+10\alpha^2)
              +\frac{d-1}{1-\alpha}\right]

    as printed in (b8); the factor :math:`(1-\alpha^2)(d-1)/(1-\alpha)` is
    written :math:`(1+\alpha)(d-1)` so that :math:`\alpha = 1` is regular.
    """
    a, d = _f(alpha), _f(d)
    return ((1 - a) * (1 + a) * 3 / 32 * (10 * d + 39 + 10 * a**2) + (d - 1) * (1 + a)) / (2 * d * (d + 2))


# --- homogeneous steady state ------------------------------------------------

def cooling_rate(alpha, d, a2):
    r"""Reduced cooling rate of IHS, Eq. (b6).

    .. math:: \zeta^*_s = \frac{1-\alpha^2}{2d}\left(1+\frac{3}{16}a_{2,s}\right)
    """
    a, d, a2 = _f(alpha), _f(d), _f(a2)
    return (1 - a) * (1 + a) / (2 * d) * (1 + 3 / 16 * a2)


def kurtosis_steady(alpha, d, xi):
    r"""Steady fourth cumulant of IHS (first Sonine), Eq. (b7).

    .. math:: a_{2,s} = \frac{16(1-\alpha)(1-2\alpha^2)}{9+24d-\alpha(41-8d)
              +30(1-\alpha)\alpha^2+\frac{64d(d+2)}{1+\alpha}\xi^*_s}

    Linear in :math:`a_2` (products of :math:`a_2` with itself dropped).
    Reduces to the van Noije-Ernst results for the homogeneous cooling state
    (:math:`\xi^*_s=0`) and, with :math:`\xi^*_s=(1-\alpha^2)/2d`, for the
    white-noise thermostat.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    den = 9 + 24 * d - a * (41 - 8 * d) + 30 * (1 - a) * a**2 + 64 * d * (d + 2) / (1 + a) * xi
    return 16 * (1 - a) * (1 - 2 * a**2) / den


def kurtosis_threshold(alpha, d):
    r"""Fourth cumulant at the threshold :math:`\xi^*_s=\zeta^*_s` (stochastic thermostat).

    (b6) makes :math:`\zeta^*_s` depend on :math:`a_{2,s}` and (b7) makes
    :math:`a_{2,s}` depend on :math:`\xi^*_s`; with :math:`\xi^*_s=\zeta^*_s`
    the pair is a quadratic equation,

    .. math:: 6(d+2)(1-\alpha)\,a_2^2 + D\,a_2 - 16(1-\alpha)(1-2\alpha^2) = 0,
        \quad D = 73+56d-\alpha(105+24d)+30(1-\alpha)\alpha^2,

    solved here in the cancellation-free form
    :math:`a_2 = 2N/(D+\sqrt{D^2+4AN})`: exact to rounding, no iteration.
    Dropping the :math:`a_2^2` term gives the van Noije-Ernst value.
    """
    a, d = _f(alpha), _f(d)
    quad = 6 * (d + 2) * (1 - a)
    lin = 73 + 56 * d - a * (105 + 24 * d) + 30 * (1 - a) * a**2
    num = 16 * (1 - a) * (1 - 2 * a**2)
    return 2 * num / (lin + np.sqrt(lin**2 + 4 * quad * num))


def threshold_noise(alpha, d):
    r"""Threshold noise :math:`\xi^*_{th} = \zeta^*_s` of IHS, Eqs. (b6)-(b7) solved together."""
    return cooling_rate(alpha, d, kurtosis_threshold(alpha, d))


def drag_steady(alpha, d, xi, zeta=None):
    r"""Steady reduced drag :math:`\gamma^*_s = (\xi^*_s-\zeta^*_s)/2`, Eq. (3.9.1) with (b6)-(b7).

    ``zeta`` (:math:`\zeta^*_s` of (b6) at the :math:`a_{2,s}` of (b7)) is computed if not given.
    """
    xi = _f(xi)
    zeta = cooling_rate(alpha, d, kurtosis_steady(alpha, d, xi)) if zeta is None else _f(zeta)
    return (xi - zeta) / 2


def theta_steady(alpha, d, xi, gamma=None):
    r"""Steady bath parameter :math:`\theta_s = \gamma^*_s\xi_s^{*-1/3}` (Eq. 4.11 with q = 1/2).

    The printed (b10) has :math:`\xi_s^{*+1/3}` (errata E3). 0 where
    :math:`\gamma^*_s = 0`. ``gamma`` (:func:`drag_steady`) is computed if not given.
    """
    g = drag_steady(alpha, d, xi) if gamma is None else _f(gamma)
    xi = _f(xi)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = g * xi ** (-1 / 3)
    return np.where(g == 0, 0.0, out)


def theta_steady_printed(alpha, d, xi, gamma=None):
    r"""Printed Eq. (b10): :math:`\theta_s = \frac{\xi^*_s-\zeta^*_s}{2}\xi_s^{*1/3}` (errata E3)."""
    g = drag_steady(alpha, d, xi) if gamma is None else _f(gamma)
    return g * _f(xi) ** (1 / 3)


# --- collision frequencies (b4), (b5), (b12) ------------------------------

def nu_eta(alpha, d, a2):
    r"""Shear-viscosity collision frequency, Eq. (b4).

    .. math:: \nu^*_\eta = \frac{3-3\alpha+2d}{2d(d+2)}(1+\alpha)
              \left(1+\frac{7}{16}a_{2,s}\right)
    """
    a, d, a2 = _f(alpha), _f(d), _f(a2)
    return (3 - 3 * a + 2 * d) / (2 * d * (d + 2)) * (1 + a) * (1 + 7 / 16 * a2)


def nu_kappa(alpha, d, a2):
    r"""Heat-flux collision frequency, Eq. (b5).

    .. math:: \nu^*_\kappa = \frac{2(1+\alpha)}{d(d+2)}\left[\frac{d-1}{2}
        +\frac{3}{16}(d+8)(1-\alpha)+\frac{296+217d-3(160+11d)\alpha}{256}a_{2,s}\right]
    """
    a, d, a2 = _f(alpha), _f(d), _f(a2)
    br = (d - 1) / 2 + 3 / 16 * (d + 8) * (1 - a) + (296 + 217 * d - 3 * (160 + 11 * d) * a) / 256 * a2
    return 2 / (d * (d + 2)) * (1 + a) * br


def nu_eta_standard(alpha, d, a2):
    r"""Shear-viscosity collision frequency of the *standard* first Sonine approximation (Maxwellian-weighted
    trial function): (b4) with the a2 coefficient -1/32 instead of the modified 7/16.

    .. math:: \nu^*_\eta = \frac{3-3\alpha+2d}{2d(d+2)}(1+\alpha)\left(1-\frac{1}{32}a_{2,s}\right)

    Derived from the linearized Boltzmann equation with the bath terms, twice independently
    (docs/sonine.md, docs/sonine_independent.md); the freely cooling limit is Brey, Dufty, Kim, Santos,
    PRE 58, 4638 (1998) and Garzó, Dufty, PRE 59, 5895 (1999). Only the a2 coefficient differs from (b4).
    """
    a, d, a2 = _f(alpha), _f(d), _f(a2)
    return (3 - 3 * a + 2 * d) / (2 * d * (d + 2)) * (1 + a) * (1 - a2 / 32)


def nu_kappa_standard(alpha, d, a2):
    r"""Heat-flux collision frequency of the *standard* first Sonine approximation: (b5) with the a2
    coefficient (4+5d-3(4-d)alpha)/512 instead of the modified (296+217d-3(160+11d)alpha)/256.

    .. math:: \nu^*_\kappa = \frac{2(1+\alpha)}{d(d+2)}\left[\frac{d-1}{2}
        +\frac{3}{16}(d+8)(1-\alpha)+\frac{4+5d-3(4-d)\alpha}{512}a_{2,s}\right]

    Same derivations and references as :func:`nu_eta_standard`; mu* uses the same frequency (nu*_mu = nu*_kappa).
    """
    a, d, a2 = _f(alpha), _f(d), _f(a2)
    br = (d - 1) / 2 + 3 / 16 * (d + 8) * (1 - a) + (4 + 5 * d - 3 * (4 - d) * a) / 512 * a2
    return 2 / (d * (d + 2)) * (1 + a) * br


def nu_gamma(alpha, d):
    r"""Fourth-moment collision frequency :math:`\nu^*_\gamma`, Eq. (b12) in units of :math:`\nu`.

    .. math:: \nu^*_\gamma = \frac{1+\alpha}{32d(d+2)}\left[73+56d
              -(105+24d)\alpha+30\alpha^2(1-\alpha)\right]

    The :math:`a_2`-slope of the fourth collisional moment implied by (b7)
    and (b8), minus :math:`\frac38\zeta^*` from the first-order cooling rate;
    at :math:`\alpha=1` it equals the IMM :math:`\nu^*_{4|0}=2(d-1)/d(d+2)`.
    The printed (b12) is :math:`2d/3` times this (errata E4).
    """
    a, d = _f(alpha), _f(d)
    return (1 + a) * (73 + 56 * d - (105 + 24 * d) * a + 30 * a**2 * (1 - a)) / (32 * d * (d + 2))


def nu_gamma_printed(alpha, d):
    r"""Printed Eq. (b12): :math:`-\frac{2}{96(d+2)}(1+\alpha)[30\alpha^3-30\alpha^2+(105+24d)\alpha-56d-73]` (errata E4)."""
    a, d = _f(alpha), _f(d)
    return -2 / (96 * (d + 2)) * (1 + a) * (30 * a**3 - 30 * a**2 + (105 + 24 * d) * a - 56 * d - 73)


# --- derivatives of a2, (b8)-(b9) --------------------------------------------

def _b8_base(alpha, d, slope=None):
    a, d = _f(alpha), _f(d)
    slope = _mu4_half_slope(a, d) if slope is None else _f(slope)
    return 19 / (32 * d) * (1 - a) * (1 + a) - slope


def kurtosis_xi_derivative(alpha, d, xi, a2=None, gamma=None, slope=None):
    r""":math:`\Delta_\xi = (\partial a_2/\partial\xi^*)_s` of IHS, Eq. (b8) (linearized).

    .. math:: \Delta_\xi = a_{2,s}\Big/\left\{\frac{19}{32d}(1-\alpha^2)
        -\frac{1+2\beta T^*_s}{4}\xi^*_s-\frac{1-\alpha^2}{2d(d+2)}
        \left[\frac{3}{32}(10d+39+10\alpha^2)+\frac{d-1}{1-\alpha}\right]\right\}

    with :math:`2\beta T^*_s\,\xi^*_s = 2\gamma^*_s` (Eq. 4.11). The printed
    (b8) writes :math:`2\beta T^*_s` as
    :math:`(2^{5/2}/(d+2))^{2/3}\theta_s\xi_s^{*-2/3}`, which equals it only
    with GCV13's normalization of :math:`\theta` (errata E3).

    ``a2`` (b7), ``gamma`` (:func:`drag_steady`) and ``slope`` (the bracket :math:`S` of (b8)
    over :math:`2d(d+2)`, :func:`_mu4_half_slope`) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    gamma = drag_steady(a, d, xi) if gamma is None else _f(gamma)
    den = _b8_base(a, d, slope) - (xi + 2 * gamma) / 4
    return a2 / den


def kurtosis_xi_derivative_printed(alpha, d, xi, a2=None, theta=None, slope=None):
    r"""Printed Eq. (b8) with the printed :math:`\theta_s` of (b10) (errata E3).

    ``a2`` (b7), ``theta`` (the printed (b10), :func:`theta_steady_printed`) and ``slope``
    (:func:`_mu4_half_slope`) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    theta = theta_steady_printed(a, d, xi) if theta is None else _f(theta)
    # (1 + c theta xi^(-2/3)) xi / 4 written as (xi + c theta xi^(1/3)) / 4: no 0 * inf at xi = 0
    den = _b8_base(a, d, slope) - (xi + _theta_factor(d) * theta * xi ** (1 / 3)) / 4
    return a2 / den


def kurtosis_xi_derivative_quadratic(alpha, d, xi, a2=None, gamma=None, slope=None):
    r""":math:`\Delta_\xi` of IHS keeping the quadratic term dropped in (b8).

    The first-Sonine moment equation for unsteady states (the IHS analogue
    of Eq. 4.16, with :math:`\zeta^*` of (b6) depending on :math:`a_2`) gives,
    by l'Hôpital at the steady point (``docs/ihs_delta_quadratic.md``),

    .. math:: \frac{9\zeta_0^*\xi^*_s}{32}\Delta^2
        + \left[\frac{\xi^*_s}{2}+\gamma^*_s-\frac{19}{8}\zeta_0^*+2S\right]\Delta
        + 2a_{2,s} = 0, \qquad \zeta^*_0=\frac{1-\alpha^2}{2d},

    with :math:`S` the bracket of (b8). Dropping :math:`\Delta^2` gives (b8).
    The root that tends to (b8) is taken, in the cancellation-free form
    :math:`\Delta = -2C/(B+\mathrm{sgn}(B)\sqrt{B^2-4AC})`; NaN where the
    discriminant is negative (no real root). ``a2``, ``gamma`` and ``slope`` as in
    :func:`kurtosis_xi_derivative`.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    gamma = drag_steady(a, d, xi) if gamma is None else _f(gamma)
    slope = _mu4_half_slope(a, d) if slope is None else _f(slope)
    z0 = (1 - a) * (1 + a) / (2 * d)
    qa = 9 * z0 * xi / 32
    qb = xi / 2 + gamma - 19 / 8 * z0 + 2 * slope
    qc = 2 * a2
    with np.errstate(invalid="ignore"):
        root = np.sqrt(qb**2 - 4 * qa * qc)
    return -2 * qc / (qb + np.copysign(root, qb))


def theta_denominator(alpha, d, xi, delta=None, a2=None, zeta=None, slope=None):
    r"""Denominator of Eq. (b9).

    .. math:: D_\theta = \frac{3}{16d}(1-\alpha^2)\left(1+a_{2,s}-\frac34\xi^*_s\Delta_\xi\right)
        +2(\zeta^*_s-\xi^*_s)-\frac{1-\alpha^2}{d(d+2)}
        \left[\frac{3}{32}(10d+39+10\alpha^2)+\frac{d-1}{1-\alpha}\right]

    ``delta`` (b8), ``a2`` (b7), ``zeta`` (b6) and ``slope`` (:func:`_mu4_half_slope`) are
    computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    delta = kurtosis_xi_derivative(a, d, xi, a2) if delta is None else _f(delta)
    zeta = cooling_rate(a, d, a2) if zeta is None else _f(zeta)
    slope = _mu4_half_slope(a, d) if slope is None else _f(slope)
    return (3 / (16 * d) * (1 - a) * (1 + a) * (1 + a2 - 0.75 * xi * delta)
            + 2 * (zeta - xi) - 2 * slope)


def kurtosis_theta_derivative(alpha, d, xi, delta=None, d_theta=None):
    r""":math:`(\partial a_2/\partial\theta)_s` of IHS, from Eq. (b9), in this paper's :math:`\theta`.

    (b9) gives :math:`\Delta_\theta = \frac{1}{1+q}(\partial a_2/\partial\theta)_s`
    with q = 1/2; with :math:`\theta` normalized as in Eq. (4.12) the
    prefactor is 2 (the printed :math:`(2^5/(d+2)^2)^{1/3}` belongs to GCV13's
    :math:`\theta`, errata E3):

    .. math:: \left(\frac{\partial a_2}{\partial\theta}\right)_s
              = \frac32\,\frac{2\,\xi_s^{*4/3}\Delta_\xi}{D_\theta}

    ``delta`` (b8) and ``d_theta`` (:func:`theta_denominator`) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    delta = kurtosis_xi_derivative(a, d, xi) if delta is None else _f(delta)
    d_theta = theta_denominator(a, d, xi, delta) if d_theta is None else _f(d_theta)
    return (1 + Q_HS) * 2 * xi ** (4 / 3) * delta / d_theta


def theta_term(alpha, d, xi, delta=None, gamma=None, d_theta=None):
    r"""The combination :math:`\theta_s\Delta_\theta` of (b3) and (b11), normalization-free.

    .. math:: \theta_s\Delta_\theta = \frac{2\gamma^*_s\xi^*_s\Delta_\xi}{D_\theta}

    (:math:`\theta_s = \gamma^*_s\xi_s^{*-1/3}` times
    :math:`\Delta_\theta = 2\xi_s^{*4/3}\Delta_\xi/D_\theta`). ``delta`` (b8), ``gamma``
    (:func:`drag_steady`) and ``d_theta`` (:func:`theta_denominator`) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    delta = kurtosis_xi_derivative(a, d, xi) if delta is None else _f(delta)
    gamma = drag_steady(a, d, xi) if gamma is None else _f(gamma)
    d_theta = theta_denominator(a, d, xi, delta) if d_theta is None else _f(d_theta)
    return 2 * gamma * xi * delta / d_theta


def theta_term_printed(alpha, d, xi, delta=None, theta=None, d_theta=None):
    r"""Printed :math:`\theta_s\Delta_\theta`: (b10) times (b9) with the printed (b8) (errata E3).

    ``delta`` (the printed (b8)), ``theta`` (the printed (b10)) and ``d_theta`` (the denominator
    of (b9) at that ``delta``) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    delta = kurtosis_xi_derivative_printed(a, d, xi) if delta is None else _f(delta)
    theta = theta_steady_printed(a, d, xi) if theta is None else _f(theta)
    d_theta = theta_denominator(a, d, xi, delta) if d_theta is None else _f(d_theta)
    return theta * (_theta_factor(d) * xi ** (4 / 3) * delta / d_theta)


# --- Navier-Stokes coefficients (b1)-(b3), (b11) --------------------------

def shear_viscosity(alpha, d, xi, a2=None, gamma=None, nu_e=None):
    r"""Reduced shear viscosity of IHS, Eq. (b1).

    .. math:: \eta^*_s = \frac{2}{d+2}\frac{1}{\nu^*_\eta+2\gamma^*_s}

    ``a2`` (b7), ``gamma`` (:func:`drag_steady`) and ``nu_e`` (b4; :func:`nu_eta_standard` for the standard
    Sonine form) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    gamma = drag_steady(a, d, xi) if gamma is None else _f(gamma)
    nu_e = nu_eta(a, d, a2) if nu_e is None else _f(nu_e)
    return 2 / (d + 2) / (nu_e + 2 * gamma)


def thermal_conductivity(alpha, d, xi, delta=None, a2=None, zeta=None, nu_k=None):
    r"""Reduced thermal conductivity of IHS, Eq. (b2).

    .. math:: \kappa^*_s = \frac{2(d-1)}{d(d+2)}\frac{1+2a_{2,s}-\frac32\xi^*_s\Delta_\xi}
        {\nu^*_\kappa+\frac{\xi^*_s}{2}\left[1+\frac{9}{32d}(1-\alpha^2)\Delta_\xi\right]-2\zeta^*_s}

    ``delta`` (b8), ``a2`` (b7), ``zeta`` (b6) and ``nu_k`` (b5) are computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    delta = kurtosis_xi_derivative(a, d, xi, a2) if delta is None else _f(delta)
    zeta = cooling_rate(a, d, a2) if zeta is None else _f(zeta)
    nu_k = nu_kappa(a, d, a2) if nu_k is None else _f(nu_k)
    den = (nu_k + xi / 2 * (1 + 9 / (32 * d) * (1 - a) * (1 + a) * delta)
           - 2 * zeta)
    return 2 * (d - 1) / (d * (d + 2)) * (1 + 2 * a2 - 1.5 * xi * delta) / den


def heat_flux_density_coefficient(alpha, d, xi, delta=None, theta_t=None, kappa=None, a2=None, zeta=None,
                                  gamma=None, nu_k=None):
    r"""Reduced coefficient :math:`\mu^*_s` of IHS, Eq. (b3).

    .. math:: \mu^*_s = \frac{\kappa^*_s\left[\zeta^*_s-\frac{3(1-\alpha^2)}{32d}
        (\theta_s\Delta_\theta+\xi^*_s\Delta_\xi)\right]+\frac{2(d-1)}{d(d+2)}
        \left[a_{2,s}-\theta_s\Delta_\theta-\xi^*_s\Delta_\xi\right]}{\nu^*_\kappa+3\gamma^*_s}

    Every optional argument (``delta`` (b8), ``theta_t`` :func:`theta_term`, ``kappa`` (b2),
    ``a2`` (b7), ``zeta`` (b6), ``gamma`` (3.9.1), ``nu_k`` (b5)) is computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    delta = kurtosis_xi_derivative(a, d, xi, a2) if delta is None else _f(delta)
    theta_t = theta_term(a, d, xi, delta) if theta_t is None else _f(theta_t)
    kappa = thermal_conductivity(a, d, xi, delta, a2) if kappa is None else _f(kappa)
    zeta = cooling_rate(a, d, a2) if zeta is None else _f(zeta)
    gamma = drag_steady(a, d, xi, zeta) if gamma is None else _f(gamma)
    nu_k = nu_kappa(a, d, a2) if nu_k is None else _f(nu_k)
    num = (kappa * (zeta - 3 * (1 - a) * (1 + a) / (32 * d) * (theta_t + xi * delta))
           + 2 * (d - 1) / (d * (d + 2)) * (a2 - theta_t - xi * delta))
    return num / (nu_k + 3 * gamma)


def fourth_moment_coefficient(alpha, d, xi, delta=None, theta_t=None, nu_g=None, gamma=None):
    r"""Reduced first-order fourth moment :math:`e^*_D` of IHS, Eq. (b11).

    .. math:: e^*_D = -\frac{\frac{d+3}{2d}\xi^*_s\Delta_\xi+\frac12\theta_s\Delta_\theta}
              {\nu^*_\gamma+4\gamma^*_s}

    ``delta`` (b8), ``theta_t`` (:func:`theta_term`), ``nu_g`` (b12) and ``gamma`` (3.9.1) are
    computed if not given.
    """
    a, d, xi = _f(alpha), _f(d), _f(xi)
    delta = kurtosis_xi_derivative(a, d, xi) if delta is None else _f(delta)
    theta_t = theta_term(a, d, xi, delta) if theta_t is None else _f(theta_t)
    nu_g = nu_gamma(a, d) if nu_g is None else _f(nu_g)
    gamma = drag_steady(a, d, xi) if gamma is None else _f(gamma)
    num = (d + 3) / (2 * d) * xi * delta + theta_t / 2
    return -num / (nu_g + 4 * gamma)
