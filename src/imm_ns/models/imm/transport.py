"""Inelastic Maxwell models (IMM), Sec. 5 of Chamorro, Garzó & Vega Reyes: the Navier-Stokes transport
coefficients in the steady state, Eqs. (5.14)-(5.19), their elastic and freely cooling limits, and their
poles. Notation and references as in :mod:`.steady`."""
from __future__ import annotations

import numpy as np

from imm_ns.models.imm.steady import *  # noqa: F401,F403  (the rates and a2 derivatives these are built of)
from imm_ns.models.imm.steady import _den_5_12_dd, _den_5_13_dd, _den_5_15_dd, _exact, _f
from imm_ns.models.numerics import at, divide

__all__ = [
    "shear_viscosity",
    "thermal_conductivity",
    "heat_flux_density_coefficient",
    "fourth_moment_coefficient",
    "shear_viscosity_elastic",
    "thermal_conductivity_elastic",
    "shear_viscosity_free_cooling",
    "thermal_conductivity_free_cooling",
    "heat_flux_density_coefficient_free_cooling",
    "free_cooling_poles",
    "beyond_pole",
]


# --- Navier-Stokes coefficients in the steady state, Eqs. (5.14)-(5.19) ----

def shear_viscosity(alpha, d, xi, gamma=None, n02=None):
    r"""Reduced shear viscosity :math:`\eta^*_s = \eta_s/\eta_0`, Eq. (5.14).

    .. math:: \eta^*_s = \frac{2}{d+2}\frac{1}{\nu^*_{0|2}+2\gamma^*_s}

    with :math:`\eta_0 = (d+2)p/2\nu` (Eq. 5.3). Independent of ``q``. ``gamma``
    (:func:`drag_steady`) and ``n02`` (:func:`nu_0_2`) are computed if not given.
    """
    d = _f(d)
    n02 = nu_0_2(alpha, d) if n02 is None else _f(n02)
    gamma = drag_steady(alpha, d, xi) if gamma is None else _f(gamma)
    return 2 / (d + 2) / (n02 + 2 * gamma)


def thermal_conductivity(alpha, d, q, xi, a2=None, delta=None, zeta=None, n21=None, at_threshold=False):
    r"""Reduced thermal conductivity :math:`\kappa^*_s = \kappa_s/\kappa_0`, Eq. (5.15).

    .. math:: \kappa^*_s = \frac{2(d-1)}{d(d+2)}\frac{1+2a_{2,s}-(1+q)\xi^*_s\Delta}
              {\nu^*_{2|1}+\frac12\xi^*_s-(q+\frac32)\zeta^*_s}

    ``a2`` and ``delta`` default to :func:`kurtosis_steady` and
    :func:`kurtosis_xi_derivative`; pass others to compare variants. Pole where
    :math:`\xi^*_s = (2q+3)\zeta^*_s - 2\nu^*_{2|1}`, in the domain only if
    :math:`(1+q)\zeta^*_s \ge \nu^*_{2|1}` (q >= 0.75 at small alpha). ``zeta``
    (:func:`cooling_rate`) and ``n21`` (:func:`nu_2_1`) are computed if not given;
    ``at_threshold`` as in :func:`kurtosis_xi_derivative` (the denominator is re-evaluated in
    double-double near its zero).
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    zeta = cooling_rate(a, d) if zeta is None else _f(zeta)
    if delta is None:
        delta = kurtosis_xi_derivative(a, d, q, xi, a2, zeta, at_threshold=at_threshold)
    delta = _f(delta)
    n21 = nu_2_1(a, d) if n21 is None else _f(n21)
    num = 2 * (d - 1) / (d * (d + 2)) * (1 + 2 * a2 - (1 + q) * xi * delta)
    return divide(num, n21, xi / 2, -(q + 1.5) * zeta, label="Eq. (5.15)",
                  exact=_exact(_den_5_15_dd, d, a, q, xi, at_threshold=at_threshold))


def heat_flux_density_coefficient(alpha, d, q, xi, a2=None, delta=None, kappa=None, theta_t=None, zeta=None,
                                  gamma=None, n21=None):
    r"""Reduced coefficient :math:`\mu^*_s = n\mu_s/\kappa_0 T`, Eq. (5.16).

    .. math:: \mu^*_s = \frac{\zeta^*_s\kappa^*_s+\frac{2(d-1)}{d(d+2)}
        \left[a_{2,s}-\frac{\theta_s}{1+q}\left(\frac{\partial a_2}{\partial\theta}\right)_s
        -\xi^*_s\Delta\right]}{\nu^*_{2|1}+3\gamma^*_s}

    ``theta_t`` is the combination of :func:`theta_term` (default). Every other optional argument
    (``a2`` (3.13), ``delta`` (4.17), ``kappa`` (5.15), ``zeta``, ``gamma``, ``n21``) is computed
    if not given.
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    a2 = kurtosis_steady(a, d, xi) if a2 is None else _f(a2)
    zeta = cooling_rate(a, d) if zeta is None else _f(zeta)
    gamma = drag_steady(a, d, xi, zeta) if gamma is None else _f(gamma)
    n21 = nu_2_1(a, d) if n21 is None else _f(n21)
    delta = kurtosis_xi_derivative(a, d, q, xi, a2, zeta, gamma) if delta is None else _f(delta)
    kappa = thermal_conductivity(a, d, q, xi, a2, delta, zeta, n21) if kappa is None else _f(kappa)
    theta_t = theta_term(a, d, q, xi, delta, zeta, gamma) if theta_t is None else _f(theta_t)
    num = zeta * kappa + 2 * (d - 1) / (d * (d + 2)) * (a2 - theta_t - xi * delta)
    return num / (n21 + 3 * gamma)


def fourth_moment_coefficient(alpha, d, q, xi, delta=None, theta_t=None, gamma=None, n40=None):
    r"""Reduced first-order fourth moment :math:`e^*_D`, Eq. (5.17).

    .. math:: e^*_D = -\frac{\frac{2(1+q)+d}{2d}\xi^*_s\Delta
        +\frac12\frac{\theta_s}{1+q}\left(\frac{\partial a_2}{\partial\theta}\right)_s}
        {\nu^*_{4|0}+4\gamma^*_s}

    ``delta`` (4.17), ``theta_t`` (:func:`theta_term`), ``gamma`` and ``n40`` are computed if not
    given.
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    gamma = drag_steady(a, d, xi) if gamma is None else _f(gamma)
    n40 = nu_4_0(a, d) if n40 is None else _f(n40)
    delta = kurtosis_xi_derivative(a, d, q, xi, gamma=gamma, n40=n40) if delta is None else _f(delta)
    theta_t = theta_term(a, d, q, xi, delta, gamma=gamma, n40=n40) if theta_t is None else _f(theta_t)
    num = (2 * (1 + q) + d) / (2 * d) * xi * delta + theta_t / 2
    return -num / (n40 + 4 * gamma)


def shear_viscosity_elastic(d, xi):
    r"""Elastic reference :math:`\eta^*_{s,0} = [1+\frac{d+2}{2}\xi^*_s]^{-1}`, Eq. (5.19)."""
    d, xi = _f(d), _f(xi)
    return 1 / (1 + (d + 2) / 2 * xi)


def thermal_conductivity_elastic(d, xi):
    r"""Elastic reference :math:`\kappa^*_{s,0} = [1+\frac{d(d+2)}{4(d-1)}\xi^*_s]^{-1}`, Eq. (5.19)."""
    d, xi = _f(d), _f(xi)
    return 1 / (1 + d * (d + 2) / (4 * (d - 1)) * xi)


# --- free cooling, Eqs. (5.11)-(5.13) ----------------------------------------

def shear_viscosity_free_cooling(alpha, d, q):
    r"""Free-cooling shear viscosity, Eq. (5.11).

    .. math:: \eta^* = \frac{2}{d+2}\frac{1}{\nu^*_{0|2}-(1-q)\zeta^*}
    """
    d, q = _f(d), _f(q)
    return 2 / (d + 2) / (nu_0_2(alpha, d) - (1 - q) * cooling_rate(alpha, d))


def thermal_conductivity_free_cooling(alpha, d):
    r"""Free-cooling thermal conductivity, Eq. (5.12).

    .. math:: \kappa^* = \frac{2(d-1)}{d(d+2)}\frac{1+2a_2}{\nu^*_{2|1}-2\zeta^*}

    with the free-cooling :math:`a_2` (:func:`kurtosis_free_cooling`).
    Diverges where :math:`\nu^*_{2|1} = 2\zeta^*`, i.e. at
    :math:`\alpha = (4-d)/3d` (1/3 for d = 2, 1/9 for d = 3, none in [0, 1] for d > 4);
    returns +-inf there.
    """
    d = _f(d)
    a2 = kurtosis_free_cooling(alpha, d)
    return divide(2 * (d - 1) / (d * (d + 2)) * (1 + 2 * a2), nu_2_1(alpha, d), -2 * cooling_rate(alpha, d),
                  label="Eq. (5.12)", exact=_exact(_den_5_12_dd, d, alpha))


def heat_flux_density_coefficient_free_cooling(alpha, d, q):
    r"""Free-cooling :math:`\mu^*`, Eq. (5.13).

    .. math:: \mu^* = \frac{\kappa^*}{1+2a_2}\frac{\zeta^*+\nu^*_{2|1}a_2}
              {\nu^*_{2|1}-(2-q)\zeta^*}

    Poles: that of (5.12), and :math:`\nu^*_{2|1} = (2-q)\zeta^*` at
    :math:`\alpha = [2(2-q)(d+2)-5d-4]/[2(2-q)(d+2)-d-8]` (:func:`free_cooling_poles`).
    """
    d, q = _f(d), _f(q)
    a2 = kurtosis_free_cooling(alpha, d)
    z, n21 = cooling_rate(alpha, d), nu_2_1(alpha, d)
    kappa = thermal_conductivity_free_cooling(alpha, d)
    return divide(kappa / (1 + 2 * a2) * (z + n21 * a2), n21, -(2 - q) * z, label="Eq. (5.13)",
                  exact=_exact(_den_5_13_dd, d, alpha, q))


def free_cooling_poles(d, q):
    r"""Coefficients of restitution in [0, 1] where (5.12) or (5.13) diverge.

    (5.12): :math:`\nu^*_{2|1} = 2\zeta^*` at :math:`\alpha = (4-d)/3d`;
    (5.13): also :math:`\nu^*_{2|1} = (2-q)\zeta^*` at
    :math:`\alpha = [2(2-q)(d+2)-5d-4]/[2(2-q)(d+2)-d-8]`.
    Returns a dict ``{'kappa': [...], 'mu': [...]}`` of the poles inside [0, 1].
    """
    d, q = float(d), float(q)
    kap = (4 - d) / (3 * d)
    out = {"kappa": [kap] if 0 <= kap <= 1 else [], "mu": []}
    den = 2 * (2 - q) * (d + 2) - d - 8
    cands = [kap] + ([(2 * (2 - q) * (d + 2) - 5 * d - 4) / den] if den != 0 else [])
    out["mu"] = sorted({c for c in cands if 0 <= c <= 1})
    return out


def beyond_pole(alpha, d, q, xi, zeta=None, gamma=None, n40=None, n21=None):
    r"""True where a steady state lies past a pole of (4.17) or (5.15).

    At :math:`\alpha = 1` the denominator of (4.17) is negative and that of (5.15) positive;
    for q large enough (``docs/stability.md``) they change sign inside the domain, and past that
    point :math:`\Delta` and :math:`\kappa^*_s` change sign too (e.g. a negative thermal
    conductivity): finite numbers that the first-order Chapman-Enskog steady state cannot support.
    ``zeta``, ``gamma``, ``n40`` and ``n21`` are computed if not given.
    """
    a, d, q, xi = _f(alpha), _f(d), _f(q), _f(xi)
    z = cooling_rate(a, d) if zeta is None else _f(zeta)
    gamma = drag_steady(a, d, xi, z) if gamma is None else _f(gamma)
    n40 = nu_4_0(a, d) if n40 is None else _f(n40)
    n21 = nu_2_1(a, d) if n21 is None else _f(n21)
    d417 = z - n40 / 2 - q * gamma - (1 - q) * xi / 2
    d515 = n21 + xi / 2 - (q + 1.5) * z
    return (d417 > 0) | (d515 < 0)
