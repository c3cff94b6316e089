"""What the heat-flux estimator takes from theory (docs/dsmc_heatflux.md), in one place, so that each
input can be measured or bounded (and every one is part of the cache key): the relaxation rate lam of
the temperature mode and the coefficient c_B of calA in the calB equation (:func:`rates`), and the
weights of the shape derivatives in the prepared sources (:func:`shape_weights`)."""
from __future__ import annotations

import functools

from imm_ns.dsmc.params import SimParams, collision_frequency, theory


def _per_point(fn):
    """``fn(p, *args)`` computed once per physical point (``SimParams.physical``): a figure's sweep builds
    each measurement's key, then its runs, from the same few points (``plot all`` evaluated these 348 times for 60 points). The values are tuples of floats."""
    @functools.lru_cache(maxsize=4096)
    def cached(point, *args):
        return fn(SimParams(*point), *args)       # SimParams.physical: its first six fields, in order

    @functools.wraps(fn)
    def wrapper(p, *args):
        return cached(p.physical, *args)
    return wrapper


def _coefficients(p, xi=None):
    """The model's steady coefficients at the point ``p`` (the threshold, no drag, as 'threshold')."""
    from imm_ns.models.transport import coefficients
    if p.xi == "threshold" and xi is None:
        return coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=0.0, xi="threshold")
    return coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=theory(p)[0] if xi is None else xi)


def at_threshold(p):
    """Whether the bath of ``p`` has no drag (beta = 0 or xi: threshold): theta = 0, the stochastic thermostat."""
    return p.xi == "threshold" or p.beta == 0


@_per_point
def rates(p):
    """(nu_s, lam, c_B) of docs/dsmc_heatflux.md: the collision frequency at T_s = 1, the relaxation rate
    of the temperature mode and the coefficient of calA in the calB equation, from the model's own
    steady-state formulas. IMM: lam = nu (xi* + q zeta*), c_B = nu zeta* (exact). IHS (nu ~ T^1/2):
    zeta* depends on a2(xi*, theta), whose derivatives (Appendix B) add
    lam += -nu (3/2) xi* zeta*'(a2) Delta and c_B += nu zeta*'(a2) n d a2/dn (a few 1e-3 relative)."""
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    xi = theory(p)[0]
    c = _coefficients(p)
    zeta = float(c["zeta"][0])
    q = p.q if p.model == "imm" else 0.5
    lam, cb = nu * (xi + q * zeta), nu * zeta
    if p.model == "ihs":
        dz = zeta_a2_slope(p, float(c["a2"][0]))
        delta, a2t, theta = float(c["Delta"][0]), float(c["a2_theta"][0]), float(c["theta"][0])
        lam += -nu * (1 + q) * xi * dz * delta
        cb += nu * dz * (-xi * delta - theta / (1 + q) * a2t)
    return nu, lam, cb


def zeta_a2_slope(p, a2):
    """zeta*'(a2) of IHS, Eq. (b6), by a central difference (step 1e-6): the Sonine part of lam and c_B."""
    from imm_ns.models import ihs
    h = 1e-6
    return float((ihs.cooling_rate(p.alpha, p.d, a2 + h) - ihs.cooling_rate(p.alpha, p.d, a2 - h)) / (2 * h))


def theta_q(p):
    """The q of theta (4.12): p.q for IMM; 1/2 for IHS, whose nu ~ T^(1/2)."""
    return p.q if p.model == "imm" else 0.5


@_per_point
def shape_weights(p, delta, delta_s):
    """(b, h): ln xi* offset h = -(1+q) delta of the captured population h1 (the normal solution at
    T = e^delta rescaled to T = 1), and b of n dg/dn - g = -(1 - b) X - b Y (from (4.29.1) with
    d/dxi*_s = d/dxi* + theta_s'(xi*_s) d/dtheta along the steady states): b = theta_s / ((1+q) xi*_s theta_s').
    X = xi* dg/dxi* (fixed theta) ~ (h1 - g0) / h (first order, one-sided: bias O(delta), measured in
    docs/dsmc_heatflux.md); Y = xi*_s dg/dxi*_s ~ (s+ - s-) / (2 delta_s) (steady states).

    At the threshold (no drag: beta = 0, theta = 0 for every T) b = 0: the density derivative is X alone,
    so the sources need no steady states at other xi*_s (there are none without drag: docs/dsmc_heatflux.md,
    "At the threshold")."""
    from imm_ns.models.transport import coefficients
    q1 = 1 + theta_q(p)
    if at_threshold(p):
        return 0.0, -q1 * delta
    xi = theory(p)[0]
    e = 1e-4 * xi

    def th(x):
        return float(coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=x)["theta"][0])
    dth = (th(xi + e) - th(xi - e)) / (2 * e)
    return th(xi) / (q1 * xi * dth), -q1 * delta


@_per_point
def theory_values(p):
    """(kappa*_s, mu*_s, e_D*) of the package's formulas at the parameters (IHS: the derived variant)."""
    c = _coefficients(p)
    return float(c["kappa"][0]), float(c["mu"][0]), float(c["eD"][0])


@_per_point
def heat_flux_rate(p):
    """(r, lam) in units of nu_s: r the relaxation rate of the heat flux (IMM: nu*_{2|1} + 3 gamma*, exact, Eq.
    2.18; IHS: nu*_kappa (b5) + 3 gamma*, first Sonine) and lam that of the temperature mode (:func:`rates`).
    The method needs r - lam well above 0 (the weighted integral of e^{lam s} P_A converges at rate r - lam)
    and r not much above 10 (P_A is sampled every 0.05/nu_s): :data:`HEAT_DOMAIN`."""
    from imm_ns.models import ihs, imm
    nu, lam, _ = rates(p)
    c = _coefficients(p)
    gamma = float(c["gamma"][0])
    base = (float(imm.nu_2_1(p.alpha, p.d)) if p.model == "imm"
            else float(ihs.nu_kappa(p.alpha, p.d, float(c["a2"][0]))))
    return base + 3 * gamma, lam / nu


# Measured (IMM, d = 3, alpha = 1/2, N = 2e4, 16 replicas; benchmarks in docs/stability.md): correct within the
# error bars up to r = 10.6 (xi*_s = 7, q = 2: kappa* 20 % error) and down to r - lam = 0.15 (q = 4: 30 %
# error); NaN at r = 15 (xi*_s = 10). Outside, the run is refused.
HEAT_DOMAIN = {"max_rate": 12.0, "min_margin": 0.1}
