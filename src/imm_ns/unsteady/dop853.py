"""DOP853, the explicit Runge-Kutta 8(5,3) pair of Dormand and Prince with its 7th-degree dense output,
for the moment equations of :mod:`imm_ns.unsteady.moments`, without importing ``scipy.integrate``.

It is the algorithm of ``scipy.integrate.solve_ivp(fun, (t0, t_end), y0, method="DOP853", t_eval=...)``
step for step (SciPy's ``_ivp/rk.py`` and ``_ivp/common.py``): the same initial step, the same error norm
(the 5th- and 3rd-order estimates combined), the same step-size controller (safety 0.9, step factors
0.2 to 10, exponent -1/8) and the same interpolant at the requested times, on the same tableau
(:mod:`._dop853_tableau`). ``tests/test_unsteady.py`` holds it to solve_ivp's numbers bit for bit.

Why not solve_ivp itself: importing ``scipy.integrate`` brings in scipy.special, scipy.sparse and
scipy.linalg: ~0.5 s (``benchmarks/plot_parts.py``), about a tenth of ``imm-ns plot all``'s CPU, all of it
in Fig. 7's process, for ~0.07 s of solving.

References
----------
E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential Equations I: Nonstiff Problems*,
2nd ed., Springer (1993), Secs. II.4 (initial step) and II.5 (DOP853).
"""
from __future__ import annotations

import numpy as np

from imm_ns.unsteady import _dop853_tableau as tableau

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
EXPONENT = -1 / 8                               # the error estimator's order is 7
_N = tableau.N_STAGES                           # 12 stages; the 13th is f at the new point (FSAL)
_A, _B, _C = tableau.A[:_N, :_N], tableau.B, tableau.C[:_N]
_A_EXTRA, _C_EXTRA = tableau.A[_N + 1:], tableau.C[_N + 1:]


def _rms(x):
    return np.linalg.norm(x) / x.size ** 0.5


def _initial_step(fun, t0, y0, f0, t_end, rtol, atol):
    """Hairer's empirical first step (Sec. II.4), as SciPy's ``select_initial_step`` (order 7)."""
    interval = abs(t_end - t0)
    if interval == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    f1 = fun(t0 + h0, y0 + h0 * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    h1 = max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15 else (0.01 / max(d1, d2)) ** (1 / 8)
    return min(100 * h0, h1, interval)


def _error_norm(K, h, scale):
    err5 = np.dot(K.T, tableau.E5) / scale
    err3 = np.dot(K.T, tableau.E3) / scale
    e5, e3 = np.linalg.norm(err5) ** 2, np.linalg.norm(err3) ** 2
    if e5 == 0 and e3 == 0:
        return 0.0
    return np.abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * len(scale))


def _dense(fun, K, t_old, h, y_old, y, f, times):
    """y at ``times`` inside the step (t_old, t_old + h]: the three extra stages, then the interpolant."""
    for s, (a, c) in enumerate(zip(_A_EXTRA, _C_EXTRA), start=_N + 1):
        K[s] = fun(t_old + c * h, y_old + np.dot(K[:s].T, a[:s]) * h)
    F = np.empty((tableau.INTERPOLATOR_POWER, len(y)))
    delta = y - y_old
    F[0] = delta
    F[1] = h * K[0] - delta
    F[2] = 2 * delta - h * (f + K[0])
    F[3:] = h * np.dot(tableau.D, K)
    x = ((times - t_old) / h)[:, None]
    out = np.zeros((len(x), len(y)))
    for i, row in enumerate(reversed(F)):
        out += row
        out *= x if i % 2 == 0 else 1 - x
    out += y_old
    return out.T


def solve(fun, t_span, y0, t_eval, rtol=1e-3, atol=1e-6):
    """y(t) of dy/dt = fun(t, y) at the sorted times ``t_eval`` in ``t_span`` (forward), by DOP853.

    Parameters
    ----------
    fun : callable
        ``fun(t, y)`` -> array of the shape of ``y`` (a 1-d state).
    t_span : (float, float)
        (t0, t_end), t_end > t0.
    y0 : array_like
        The state at t0.
    t_eval : array_like
        Increasing times within ``t_span`` at which the solution is returned.
    rtol, atol : float
        Relative and absolute tolerances of the local error (per component: atol + rtol |y|); rtol is
        raised to 100 machine epsilons (2.2e-14) if smaller, as solve_ivp raises it.

    Returns
    -------
    ndarray, shape (len(y0), len(t_eval))
        As ``solve_ivp(...).y``. A step size falling below ten floating-point spacings of t raises
        RuntimeError (solve_ivp's failure status).
    """
    t0, t_end = map(float, t_span)
    t_eval = np.asarray(t_eval, dtype=float)
    if not t_end > t0 or t_eval.ndim != 1 or np.any(np.diff(t_eval) <= 0) or (
            t_eval.size and (t_eval[0] < t0 or t_eval[-1] > t_end)):
        raise ValueError("dop853.solve: t_end > t0 and increasing t_eval within t_span are required")
    y = np.asarray(y0, dtype=float).copy()
    rtol = max(float(rtol), 100 * np.finfo(float).eps)        # solve_ivp's floor (it warns; this is silent)

    def f_of(t, state):
        return np.asarray(fun(t, state), dtype=float)

    f = f_of(t0, y)
    h_abs = _initial_step(f_of, t0, y, f, t_end, rtol, atol)
    K = np.empty((tableau.N_STAGES_EXTENDED, len(y)))
    out = np.empty((len(y), len(t_eval)))
    done = 0
    t = t0
    while t < t_end:
        min_step = 10 * np.abs(np.nextafter(t, np.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                raise RuntimeError(f"dop853.solve: required step size below {min_step:.3g} at t = {t:.17g}")
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            h_abs = abs(h)
            K[0] = f
            for s in range(1, _N):
                K[s] = f_of(t + _C[s] * h, y + np.dot(K[:s].T, _A[s, :s]) * h)
            y_new = y + h * np.dot(K[:_N].T, _B)
            f_new = f_of(t + h, y_new)
            K[_N] = f_new
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            err = _error_norm(K[:_N + 1], h, scale)
            if err < 1:
                factor = MAX_FACTOR if err == 0 else min(MAX_FACTOR, SAFETY * err ** EXPONENT)
                h_abs *= min(1, factor) if rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * err ** EXPONENT)
            rejected = True
        upto = int(np.searchsorted(t_eval, t_new, side="right"))
        if upto > done:
            out[:, done:upto] = _dense(f_of, K, t, h, y, y_new, f_new, t_eval[done:upto])
            done = upto
        t, y, f = t_new, y_new, f_new
    return out
