r"""The closed homogeneous moment equations of driven IMM in time: the physical arbiter of the
unsteady normal solution (:mod:`imm_ns.unsteady.solver`).

Units m = n = A = 1 and the bath chosen so that T_s = 1 (then nu_s = 1, xi_b^2 = xi*_s and
gamma_b = gamma*_s = (xi*_s - zeta*)/2, Eqs. (3.8), (3.9.1)):

.. math::
    \frac{dT}{dt} = -2\gamma_b T + \xi_b^2 - \zeta^* T^{1+q} \quad (3.2),\qquad
    \frac{dM_4}{dt} = -\nu^*_{4|0}T^q M_4 + \lambda^*_1 T^q d^2T^2 - 4\gamma_b M_4 + 2d(d+2)\xi_b^2 T

(the collisional moment (2.15) plus the drag's and the noise's), with :math:`M_4 = \langle V^4\rangle =
d(d+2)T^2(1+a_2)`. Along a trajectory :math:`\xi^* = \xi^*_s T^{-(1+q)}` and :math:`\theta = \theta_s`
(Eq. 4.12) are those of the unsteady equations: every solution of (4.16) is one of these curves.
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.models import imm
from imm_ns.unsteady import dop853


def moment_trajectory(d, q, alpha, xi_s, T0, a20, t_end=400.0, num=3000):
    """(t, xi*(t), a2(t)) of the exact moment equations from T(0) = T0 (units of T_s), a2(0) = a20.

    Parameters
    ----------
    d : int
    q : float
        Collision-frequency exponent (Eq. 2.4).
    alpha : float
        Coefficient of restitution.
    xi_s : float
        The steady reduced noise strength xi*_s the bath is set for (beta > 0 thermostat).
    T0, a20 : float
        Initial temperature (T_s = 1) and fourth cumulant.
    t_end : float
        Final time, units of 1/nu_s.
    """
    return moment_trajectories(d, q, alpha, xi_s, [(T0, a20)], t_end, num)[0]


def moment_trajectories(d, q, alpha, xi_s, starts, t_end=400.0, num=3000):
    """[(t, xi*(t), a2(t)) for (T0, a20) in ``starts``]: :func:`moment_trajectory` of several starts as one
    system of 2 K equations (one DOP853 integration: the same time grid, the step size of the most demanding
    start; DOP853's error norm is then the RMS over the K starts, so each start's local error is held to
    within sqrt(2 K) of rtol 1e-12). K starts cost about what the slowest one costs alone. The integrator is
    :func:`imm_ns.unsteady.dop853.solve`, solve_ivp's DOP853 step for step (the same numbers, tested)
    without the ~0.5 s import of scipy.integrate."""
    z, n40, l1 = (float(f(alpha, d)) for f in (imm.cooling_rate, imm.nu_4_0, imm.lambda_1))
    g = (xi_s - z) / 2
    T0 = np.array([float(s[0]) for s in starts])
    a20 = np.array([float(s[1]) for s in starts])
    k = len(T0)

    def rhs(t, y):
        T, M4 = y[:k], y[k:]
        nu = T**q
        return np.concatenate([-2 * g * T + xi_s - z * T * nu,
                               -n40 * nu * M4 + l1 * nu * d**2 * T**2 - 4 * g * M4 + 2 * d * (d + 2) * xi_s * T])
    t = np.concatenate([[0], np.geomspace(1e-4, t_end, num)])
    y = dop853.solve(rhs, (0, t_end), np.concatenate([T0, d * (d + 2) * T0**2 * (1 + a20)]), t,
                     rtol=1e-12, atol=1e-14)
    out = []
    for i in range(k):
        T, M4 = y[i], y[k + i]
        out.append((t, xi_s * T ** -(1 + q), M4 / (d * (d + 2) * T**2) - 1))
    return out


def evaluations_estimate(d, q, alpha, xi_s, T0, t_end=60.0):
    """A priori number of right-hand-side evaluations of :func:`moment_trajectory` (DOP853, rtol 1e-12).

    The explicit integrator is held to steps h <~ 5/lambda by the stiffest rate lambda: the drag and noise
    6 gamma_b (constant) and the collisions (nu*_40 + (1+q) zeta*) T^q. While a hot start cools, T^q
    integrates to at most ln(T0)/zeta* (dT/dt <= -zeta* T^(1+q)), never more than T0^q t_end. Calibrated
    (``tests/test_unsteady_scene.py``) to lie above the measured count: 1250 to 6.4e5 evaluations for
    theta = 0.5 to 100, T0 = 0.01 to 1000.
    """
    z, n40 = float(imm.cooling_rate(alpha, d)), float(imm.nu_4_0(alpha, d))
    g = (xi_s - z) / 2
    coll = n40 + (1 + q) * z
    hot = 0.0
    if T0 > 1:
        cap = t_end * T0**q if q * math.log(T0) < 700 else math.inf
        hot = min(cap, math.log(T0) / z) if z > 0 else cap
    return 1.3 * ((6 * g + coll) * t_end + coll * hot) + 5000
