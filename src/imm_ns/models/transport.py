"""All steady-state coefficients of one model at once: the single entry point
used by the figures, the table and the tests.

>>> from imm_ns.models.transport import coefficients
>>> c = coefficients("imm", [0.5, 1.0], d=3, q=0.5, beta=0.5, xi=1.0)
>>> float(c["eta_ratio"][1])
1.0
"""
from __future__ import annotations

import numpy as np

from imm_ns.models import ihs, imm
from imm_ns.errors import NoSteadyStateError
from imm_ns.models.numerics import warn_once
from imm_ns.models.state import THRESHOLD, check_alpha, check_model, check_params
from imm_ns.models.variants import parse_variant

QUANTITIES = {
    "xi": r"$\xi^*_\mathrm{s}$",
    "zeta": r"$\zeta^*_\mathrm{s}$",
    "gamma": r"$\gamma^*_\mathrm{s}$",
    "theta": r"$\theta_\mathrm{s}$",
    "a2": r"$a_{2,\mathrm{s}}$",
    "Delta": r"$\Delta$",
    "Delta_quadratic": r"$\Delta$",
    "a2_theta": r"$(\partial a_2/\partial\theta)_\mathrm{s}$",
    "theta_term": r"$\frac{\theta_\mathrm{s}}{1+q}(\partial a_2/\partial\theta)_\mathrm{s}$",
    "eta": r"$\eta^*_\mathrm{s}$",
    "eta0": r"$\eta^*_{\mathrm{s},0}$",
    "eta_ratio": r"$\eta^*_\mathrm{s}/\eta^*_{\mathrm{s},0}$",
    "kappa": r"$\kappa^*_\mathrm{s}$",
    "kappa0": r"$\kappa^*_{\mathrm{s},0}$",
    "kappa_ratio": r"$\kappa^*_\mathrm{s}/\kappa^*_{\mathrm{s},0}$",
    "mu": r"$\mu^*_\mathrm{s}$",
    "eD": r"$e^*_D$",
    "a2_free_cooling": r"$a_2$ (free cooling)",
    "eta_free_cooling": r"$\eta^*$ (free cooling)",
    "kappa_free_cooling": r"$\kappa^*$ (free cooling)",
    "mu_free_cooling": r"$\mu^*$ (free cooling)",
}
"""Every quantity :func:`coefficients` returns, with its mathtext label."""

ONLY = {"Delta_quadratic": "ihs", "a2_free_cooling": "imm", "eta_free_cooling": "imm",
        "kappa_free_cooling": "imm", "mu_free_cooling": "imm"}
"""Quantities that exist for one model only."""


def resolve_xi(model, alpha, d, xi):
    """The xi*_s actually used: the number given, or the threshold zeta*_s(alpha)."""
    alpha = np.asarray(alpha, dtype=float)
    if xi == THRESHOLD:
        return imm.cooling_rate(alpha, d) if model == "imm" else ihs.threshold_noise(alpha, d)
    return np.full(alpha.shape, float(xi))


FREE_COOLING = ("a2_free_cooling", "eta_free_cooling", "kappa_free_cooling", "mu_free_cooling")


def coefficients(model, alpha, d=3, q=0.5, beta=0.5, xi=1.0, variant="derived", free_cooling=False):
    """Every steady-state quantity of ``model`` ('imm' or 'ihs') on the grid ``alpha``.

    Parameters
    ----------
    model : {'imm', 'ihs'}
    alpha : array_like
        Coefficients of restitution in [0, 1].
    d : int
        Dimension, >= 2.
    q : float
        IMM collision-frequency exponent (Eq. 2.4), >= 0. IHS always uses 1/2.
    beta : float
        Thermostat parameter of Eq. (4.10), >= 0. The steady-state coefficients depend
        on it only through the steady condition: beta = 0 (no drag) forces
        ``xi = 'threshold'``; beta > 0 leaves xi free, and ``xi = 'threshold'`` with
        beta > 0 is the limit gamma*_s -> 0 (bath temperature T_b -> infinity).
    xi : float or 'threshold'
        Reduced noise strength xi*_s, or 'threshold' for xi*_s = zeta*_s.
    variant : str
        'derived' (default), 'printed', or errata ids such as 'E1,E3'.
    free_cooling : bool
        Also return the IMM homogeneous-cooling-state quantities of (5.11)-(5.13)
        (``*_free_cooling``, independent of xi; IMM only). Off by default: they have poles
        that the steady state does not.

    Returns
    -------
    dict of str -> ndarray
        Keys of :data:`QUANTITIES` (those of :data:`ONLY` for one model; the
        ``*_free_cooling`` ones only if asked).

    Raises
    ------
    NoSteadyStateError
        If xi*_s is below the threshold zeta*_s at some alpha.
    """
    model = check_model(model)
    p = check_params(d, q, beta, xi)
    a = check_alpha(alpha)
    printed = parse_variant(variant)
    xi_s = resolve_xi(model, a, p.d, p.xi)
    # a given xi*_s enters the models as a 0-d array (the same ufunc loops as an array, bit for bit,
    # but the terms that depend on xi alone, such as its powers, are computed once, not per alpha)
    xi_in = xi_s if p.xi == THRESHOLD else np.asarray(float(p.xi))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if model == "imm":      # at the threshold xi_s is zeta*_s itself (resolve_xi): not computed twice
            at_threshold = p.xi == THRESHOLD
            out = _imm(a, p.d, p.q, xi_in, printed, xi_s if at_threshold else None, at_threshold)
        else:
            out = _ihs(a, p.d, p.q, xi_in, printed)
    out = {k: v if np.shape(v) == a.shape else np.full(a.shape, v) for k, v in out.items()}
    if p.xi == THRESHOLD:       # gamma*_s = 0 by construction; remove the rounding residue of IHS
        out["gamma"] = np.zeros_like(a)
        out["theta"] = np.zeros_like(a)
    # xi*_s equal to the threshold to rounding (a few ulps) is the threshold: gamma*_s = 0
    rounding = (out["gamma"] < 0) & (out["gamma"] >= -8 * np.finfo(float).eps * xi_s)
    out["gamma"] = np.where(rounding, 0.0, out["gamma"])
    bad = out["gamma"] < 0
    if np.any(bad):
        ab = a[bad]
        raise NoSteadyStateError(
            f"no steady state for {model.upper()} at xi*_s = {xi_s[bad][0]:g} and alpha in "
            f"[{ab.min():g}, {ab.max():g}]: xi*_s is below the threshold zeta*_s = {out['zeta'][bad][0]:.6g} "
            f"(gamma*_s < 0); allowed: xi*_s >= zeta*_s(alpha), or the value threshold")
    if model == "imm" and np.any(beyond := imm.beyond_pole(a, p.d, p.q, xi_s, out["zeta"], out["gamma"],
                                                            out["_n40"], out["_n21"])):
        warn_once("beyond-pole", f"IMM, q = {p.q:g}, d = {p.d}: alpha in [{a[beyond].min():g}, {a[beyond].max():g}] "
                  "lies past a pole of Eq. (4.17) or (5.15) (Delta, kappa* change sign there; see imm-ns docs stability)")
    out["xi"] = xi_s
    out["eta0"] = imm.shear_viscosity_elastic(p.d, xi_s)
    out["kappa0"] = imm.thermal_conductivity_elastic(p.d, xi_s)
    out["eta_ratio"] = out["eta"] / out["eta0"]
    out["kappa_ratio"] = out["kappa"] / out["kappa0"]
    if free_cooling and model == "imm":
        out.update(a2_free_cooling=imm.kurtosis_free_cooling(a, p.d),
                   eta_free_cooling=imm.shear_viscosity_free_cooling(a, p.d, p.q),
                   kappa_free_cooling=imm.thermal_conductivity_free_cooling(a, p.d),
                   mu_free_cooling=imm.heat_flux_density_coefficient_free_cooling(a, p.d, p.q))
    return {k: np.asarray(out[k], dtype=float) for k in QUANTITIES if k in out}


def _imm(a, d, q, xi, printed, zeta=None, at_threshold=False):
    # every intermediate once (issue 9 item 12); the _n40, _n21 entries are for beyond_pole
    zeta = imm.cooling_rate(a, d) if zeta is None else zeta
    gamma = imm.drag_steady(a, d, xi, zeta)
    n40, n21 = imm.nu_4_0(a, d), imm.nu_2_1(a, d)
    a2 = imm.kurtosis_steady_printed(a, d, xi) if "E1" in printed else imm.kurtosis_steady(a, d, xi)
    delta = imm.kurtosis_xi_derivative(a, d, q, xi, a2, zeta, gamma, n40, at_threshold)
    a2_theta = imm.kurtosis_theta_derivative(a, d, q, xi, delta, zeta, n40)
    if "E2" in printed:
        theta = imm.theta_steady_printed(a, d, q, xi, gamma)
        theta_t = imm.theta_term_printed(a, d, q, xi, delta, theta, a2_theta)
    else:
        theta, theta_t = imm.theta_steady(a, d, q, xi, gamma), imm.theta_term(a, d, q, xi, delta, zeta, gamma, n40)
    kappa = imm.thermal_conductivity(a, d, q, xi, a2, delta, zeta, n21, at_threshold)
    return dict(
        zeta=zeta, gamma=gamma, theta=theta, a2=a2, Delta=delta, a2_theta=a2_theta, theta_term=theta_t,
        eta=imm.shear_viscosity(a, d, xi, gamma), kappa=kappa,
        mu=imm.heat_flux_density_coefficient(a, d, q, xi, a2, delta, kappa, theta_t, zeta, gamma, n21),
        eD=imm.fourth_moment_coefficient(a, d, q, xi, delta, theta_t, gamma, n40),
        _n40=n40, _n21=n21,
    )


def _ihs(a, d, q, xi, printed):
    # every intermediate once (issue 9 item 12): (b7), (b6), (3.9.1), the (b8) bracket, (b8), (b9)
    a2 = ihs.kurtosis_steady(a, d, xi)
    zeta = ihs.cooling_rate(a, d, a2)
    gamma = ihs.drag_steady(a, d, xi, zeta)
    slope = ihs._mu4_half_slope(a, d)
    e3 = "E3" in printed
    if e3:
        theta = ihs.theta_steady_printed(a, d, xi, gamma)
        delta = ihs.kurtosis_xi_derivative_printed(a, d, xi, a2, theta, slope)
    else:
        theta = ihs.theta_steady(a, d, xi, gamma)
        delta = ihs.kurtosis_xi_derivative(a, d, xi, a2, gamma, slope)
    d_theta = ihs.theta_denominator(a, d, xi, delta, a2, zeta, slope)
    if e3:
        theta_t = ihs.theta_term_printed(a, d, xi, delta, theta, d_theta)
    else:
        theta_t = ihs.theta_term(a, d, xi, delta, gamma, d_theta)
    nu_g = ihs.nu_gamma_printed(a, d) if "E4" in printed else ihs.nu_gamma(a, d)
    standard = "standard" in printed           # the standard first Sonine form (docs/sonine.md), not Appendix B's
    nu_k = (ihs.nu_kappa_standard if standard else ihs.nu_kappa)(a, d, a2)
    nu_e = (ihs.nu_eta_standard if standard else ihs.nu_eta)(a, d, a2)
    kappa = ihs.thermal_conductivity(a, d, xi, delta, a2, zeta, nu_k)
    return dict(
        zeta=zeta, gamma=gamma, theta=theta, a2=a2,
        Delta=delta, Delta_quadratic=ihs.kurtosis_xi_derivative_quadratic(a, d, xi, a2, gamma, slope),
        a2_theta=ihs.kurtosis_theta_derivative(a, d, xi, delta, d_theta),
        theta_term=theta_t, eta=ihs.shear_viscosity(a, d, xi, a2, gamma, nu_e), kappa=kappa,
        mu=ihs.heat_flux_density_coefficient(a, d, xi, delta, theta_t, kappa, a2, zeta, gamma, nu_k),
        eD=ihs.fourth_moment_coefficient(a, d, xi, delta, theta_t, nu_g, gamma),
    )
