"""Piecewise Chebyshev collocation for linear first-order ODEs dz/ds = R(s) z - F(s), marched panel by panel.

Used by :mod:`imm_ns.unsteady.solver`. On each panel the solution is the polynomial of degree ``n`` through
the n + 1 Chebyshev-Lobatto points that takes the given value at the panel's first point and
satisfies the ODE at the other n points. The collocation includes the panel's last point, so a
fast-decaying mode (R -> -inf) is damped to zero, not carried along (R(inf) = 0, like Radau IIA):
a crude starting value is forgotten at the rate of the equation, whatever the step.
"""
from __future__ import annotations

import numpy as np

_CACHE: dict = {}


def lobatto(n):
    """Chebyshev-Lobatto points t_j = -cos(pi j / n) on [-1, 1] (increasing), D (d/dt), barycentric weights."""
    if n in _CACHE:
        return _CACHE[n]
    j = np.arange(n + 1)
    t = -np.cos(np.pi * j / n)
    c = np.where((j == 0) | (j == n), 2.0, 1.0) * (-1.0) ** j
    dt = t[:, None] - t[None, :]
    D = np.outer(c, 1 / c) / (dt + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    w = (-1.0) ** j * np.where((j == 0) | (j == n), 0.5, 1.0)
    _CACHE[n] = (t, D, w)
    return _CACHE[n]


def panel_nodes(s_a, s_b, n):
    """Nodes of the panel that starts at s_a and ends at s_b (s_b < s_a allowed: marching backwards), both ends
    exactly (s_a + (s_b - s_a)(t+1)/2 put the end of the panel [-3e20, -52] at 0)."""
    t, _, _ = lobatto(n)
    return (s_a * (1 - t) + s_b * (1 + t)) / 2


def solve_panel(s_a, s_b, n, R, F, z0, W=None):
    """Values at the panel's nodes of the solution of W dz/ds = R z - F with z(s_a) = z0.

    ``R``, ``F`` and the row weights ``W`` (default 1) are the coefficient values at :func:`panel_nodes` (arrays
    of n + 1). A weight W -> 0 makes the row algebraic (z = F/R), so an equation whose rate is too large for
    float64 (R/W overflows) is still solved: pass W dz/ds = R z - F with R, F already multiplied by W.
    """
    _, D, _ = lobatto(n)
    Ds = D * (2.0 / (s_b - s_a))
    if W is None:
        A = Ds[1:, 1:] - np.diag(R[1:])
        rhs = -F[1:] - Ds[1:, 0] * z0
    else:
        A = W[1:, None] * Ds[1:, 1:] - np.diag(R[1:])
        rhs = -F[1:] - W[1:] * Ds[1:, 0] * z0
    z = np.empty(n + 1)
    z[0] = z0
    z[1:] = np.linalg.solve(A, rhs)
    return z


def interpolate(s_a, s_b, n, values, s):
    """Barycentric interpolation of node ``values`` (last axis n + 1) of one panel at the points ``s``."""
    t, _, w = lobatto(n)
    ts = 2 * (np.asarray(s, dtype=float) - s_a) / (s_b - s_a) - 1
    diff = ts[:, None] - t[None, :]
    exact = diff == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        k = w / diff
        out = (values[..., None, :] * k).sum(-1) / k.sum(-1)
    hit = exact.any(axis=1)
    if np.any(hit):
        idx = exact.argmax(axis=1)
        out[..., hit] = values[..., idx[hit]]
    return out
