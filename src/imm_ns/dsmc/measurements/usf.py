"""Closed forms of uniform shear flow used to check the shear-flow DSMC (NumPy; tests and docs):
the exact shear + Ornstein-Uhlenbeck propagator between collisions, and the exact steady state of the
driven IMM at finite shear rate (docs/dsmc_transport.md)."""
from __future__ import annotations

import math

import numpy as np

from imm_ns.models import imm


def propagator(tau, a, gamma, xi2, d):
    """Mean matrix M and noise covariance C of the exact transition V(tau) = M V(0) + N(0, C) of
    dV = -(A + gamma) V dt + xi_b dW, A = a e_x e_y^T:

        M = exp(-gamma tau) (I - A tau),
        C = xi2 int_0^tau exp(-2 gamma u) (I - A u)(I - A u)^T du
          = xi2 [I_0 I - a I_1 (e_x e_y^T + e_y e_x^T) + a^2 I_2 e_x e_x^T],
        I_k = int_0^tau u^k exp(-2 gamma u) du   (closed forms below; tau^{k+1}/(k+1) without drag).
    """
    M = np.eye(d) * math.exp(-gamma * tau)
    M[0, 1] = -a * tau * math.exp(-gamma * tau)
    b = 2 * gamma
    if b * tau < 1e-3:
        I = [tau ** (k + 1) * sum((-b * tau) ** j / (math.factorial(j) * (j + k + 1)) for j in range(12))
             for k in range(3)]
    else:
        E = math.exp(-b * tau)
        I = [(1 - E) / b, (1 - E * (1 + b * tau)) / b**2, (2 - E * (2 + 2 * b * tau + (b * tau) ** 2)) / b**3]
    C = np.eye(d) * I[0]
    C[0, 1] = C[1, 0] = -a * I[1]
    C[0, 0] += a * a * I[2]
    return M, xi2 * C


def imm_usf_exact(a_star, d, alpha, xi, q, beta=0.5):
    """Exact steady uniform shear flow of the driven IMM in the simulator's units (m = n = 1, nu = T^q,
    xi_b^2 = xi*_s, gamma_b = gamma*_s, so T = 1 at a = 0): the pressure-tensor equations close,

        0 = -a P_yy - (nu nu*_02 + 2 gamma_b) P_xy,
        0 = xi_b^2 - 2 gamma_b P_yy - nu nu*_02 (P_yy - T) - nu zeta* T,
        0 = -2 a P_xy / d - (2 gamma_b + nu zeta*) T + xi_b^2,

    solved for T (bisection). Returns dict T, Pxy, Pyy, Pxx and eta (reduced with T_0 = 1: -P_xy/(a eta_0(1)))."""
    from scipy.optimize import brentq
    a = float(a_star)
    z = float(imm.cooling_rate(alpha, d))
    n02 = float(imm.nu_0_2(alpha, d))
    g = 0.0 if beta == 0 else (xi - z) / 2
    xi2 = xi

    def parts(T):
        nu = T**q
        lam = nu * n02 + 2 * g
        pyy = (xi2 + nu * (n02 - z) * T) / lam
        return pyy, -a * pyy / lam

    def f(T):
        pyy, pxy = parts(T)
        return -2 * a * pxy / d - (2 * g + T**q * z) * T + xi2

    T = brentq(f, 1e-3, 1e3, xtol=1e-15, rtol=1e-15) if a else 1.0
    pyy, pxy = parts(T)
    eta = 2 / (d + 2) * pyy / (n02 + 2 * g) if a == 0 else -pxy / a * 2 / (d + 2)
    return {"T": T, "Pxy": pxy, "Pyy": pyy, "Pxx": d * T - (d - 1) * pyy, "eta": eta}
