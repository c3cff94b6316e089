"""Local analysis at xi*_s and the measured accuracy of the unsteady solver: the exponents k_y of
``docs/unsteady.md``, the leading powers and one-sided slopes at xi*_s, and the accuracy against the
mpmath reference (:func:`accuracy_points`, used by ``imm-ns accuracy``)."""
from __future__ import annotations

import math
import time

import numpy as np

from imm_ns.unsteady import equations as eq
from imm_ns.unsteady.solver import NAMES, _check, _model, normal_solution, steady_point


def exponents(d, q, alpha, theta):
    """k_y = P_y(xi*_s)/lambda_T for each equation (``docs/unsteady.md``, local analysis)."""
    d, q, alpha, theta = _check(d, q, alpha, theta)
    return eq.exponents(_model(d, q, alpha, theta))


def local_exponents(d, q, alpha, theta):
    r"""Leading power e_y of :math:`|y - y_s| \propto |\xi^*-\xi^*_s|^{e_y}` on the normal solution (generic C != 0).

    e = min(1, k_y, and the powers y inherits through its source): a2' carries :math:`|x|^{k_{a2}-1}` into
    da2/dtheta, kappa*, mu*, e*_D, and kappa* its own :math:`|x|^{k_\kappa}` into mu*. The slope at
    xi*_s is finite where e = 1 and infinite where e < 1.
    """
    k = exponents(d, q, alpha, theta)
    ka = k["a2"] - 1
    e = {"a2": min(1, k["a2"]), "a2_theta": min(1, ka), "eta": min(1, k["eta"])}
    e["kappa"] = min(1, k["kappa"], ka)
    e["mu"] = min(1, k["mu"], e["kappa"], ka)
    e["eD"] = min(1, k["eD"], ka)
    return e


def one_sided_slopes(d, q, alpha, theta, h=1e-8):
    """(left, right) slope dy/dxi* at xi*_s of each quantity: +-inf where :func:`local_exponents` < 1 (sign from the
    solution at |x| = h), else the difference quotient at |x| = h (its error is O(h) plus the next power of
    ``docs/unsteady.md``; near a resonance k(a2) ~ 2 that power is |x|^(k-2) and converges slowly)."""
    e = local_exponents(d, q, alpha, theta)
    xs = steady_point(d, q, alpha, theta)
    pts = xs * np.array([1 - h, 1 + h])
    r = normal_solution(np.append(pts, xs), d, q, alpha, theta)
    out = {}
    for k in NAMES:
        quot = (r[k][:2] - r[k][2]) / (pts - xs)
        out[k] = tuple(float(np.copysign(np.inf, v)) if e[k] < 1 else float(v) for v in quot)
    return out


REFERENCE_CASE = (3, 0.5, 0.5, 1.0)          # d, q, alpha, xi*_s of Figs. 3-6
REFERENCE_POINTS = ((0.05, 0.5, 0.9), (1.1, 2.0, 20.0))


def accuracy_points(tolerances=(1e-4, 1e-6, 1e-8, 1e-10, 1e-12), reference=None, repeats=5):
    """(tolerance, error, seconds) rows: the solver against the mpmath.odefun reference
    (:mod:`imm_ns.unsteady.reference`, 20 digits) at :data:`REFERENCE_CASE`, both sides.

    ``error`` is the largest relative error of the six quantities at :data:`REFERENCE_POINTS` (x xi*_s);
    ``seconds`` the best of ``repeats`` solver calls. ``reference`` may pass precomputed reference values
    (list of 6-tuples, points in order); computing them takes about a minute.
    """
    from imm_ns.models import imm
    d, q, alpha, xi_s = REFERENCE_CASE
    theta = float(imm.theta_steady(alpha, d, q, xi_s))
    xs = steady_point(d, q, alpha, theta)
    pts = [[r * xs for r in side] for side in REFERENCE_POINTS]
    if reference is None:
        from imm_ns.unsteady.reference import reference as ref_fn
        reference = [tuple(float(v) for v in row) for side in pts for row in ref_fn(side, d, q, alpha, theta, dps=20,
                                                                                     U=30)[0]]
    ref = np.array(reference)
    flat = np.concatenate(pts)
    rows = []
    for tol in tolerances:
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = normal_solution(flat, d, q, alpha, theta, tol=tol)
            best = min(best, time.perf_counter() - t0)
        got = np.array([r[k] for k in NAMES]).T
        err = float(np.max(np.abs(got - ref) / np.abs(ref)))
        rows.append((tol, err, best))
    return rows
