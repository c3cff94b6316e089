"""Shear viscosity by DSMC: uniform shear flow of the driven homogeneous state, measured and extrapolated.

The homogeneous (Lees-Edwards, velocity-space) description of uniform shear flow u_x = a y: the
peculiar velocities V obey, between collisions, dV = -A V dt - gamma_b V dt + xi_b dW with
A = a e_x e_y^T (dV_x/dt = -a V_y). That linear SDE is integrated exactly by the event loop of
``kernel.exact_chunk`` with its compile-time ``shear`` option (``kernel._ou_shear``; derivation and
covariance in docs/dsmc_transport.md). The state has one more column than the a2 runs: t_p.

Measurement: after every chunk (about two collisions per particle), at a random instant t between
attempts, P_ij = n <V_i V_j> is taken as its expectation given each particle's stored velocity and the
exact transition since its last event (``conditional_stress``: no particle moved, no random number
drawn), the mean velocity removed first, as the a2 estimator does. Each sample gives

    eta*_k(a) = -P_xy,k / (a eta_0(T_0)),   eta_0(T_0) = (d+2) n T_0 / (2 nu(T_0))   (Eq. 5.3),

reduced with the unsheared steady state T_0 (T_0 = 1 for IMM by construction; for IHS the T_0 reached,
see ``measure_eta``), and the run estimate is the batch mean of the eta*_k after an MSER-5 cut (on the
eta and T series), 20 batches of >= 50 samples, as ``simulate.estimate``.

Viscous heating raises T by O(a^2) and the collision frequency follows it (the chunk's rate is
nu(T) of the last sample, as in the a2 runs; IHS through |g|): eta*(a) = eta*_s + c a*^2 + O(a*^4).
``measure_eta`` runs several a* = a/nu_s and fits that form by weighted least squares (errors
propagated), and reports the fitted bias c a*^2 at each a* next to its error. For IMM the moment
equations close and the exact finite-a steady state is known (``imm_usf_exact``): the measured
eta*(a) is compared with it point by point, not only in the limit.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, replace

import numpy as np
from numba import njit

from imm_ns.models import imm
from imm_ns.models.transport import coefficients
from imm_ns.dsmc import kernel
from imm_ns.dsmc.rng import seed_state
from imm_ns.dsmc.simulate import BATCHES, MIN_TAIL, attempt_schedule, check_sim_params, collision_frequency, count_chunk, mser5, tau_int, theory, thermostat

SHEAR_VERSION = "1"
DEFAULT_A_STARS = (0.1, 0.15, 0.2)
# Chosen on the exact IMM curves: a quadratic fit over a* = 0.1-0.3 misses the a* -> 0 limit by up to 1.1 of
# its error (d = 2, alpha = 0.2, xi*_s = 0.62: the a*^4 term), over 0.1-0.2 by at most 0.22 of it.


# --- the propagator in closed form (NumPy; tests and docs) ------------------------------------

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


# --- state and measurement --------------------------------------------------------------------

def shear_state(n, d):
    """(n, w) float array, one row per particle: velocity, drag clock (G_p, or t_p without drag), t_p, then
    padding: w = d + 2 rounded up to 4 or 8 doubles (d = 2: 32 bytes, d = 3: 64 bytes, one cache line;
    unpadded 40-byte rows straddle two lines and cost 40 % of the throughput at N = 10^5, measured),
    rows starting on 64-byte boundaries."""
    w = d + 2
    w = 4 if w <= 4 else (8 if w <= 8 else w)
    buf = np.empty(n * w + 8)
    off = (-buf.ctypes.data % 64) // 8
    s = buf[off: off + n * w].reshape(n, w)
    s[:, d + 2:] = 0.0
    return s


@njit(cache=True)
def conditional_stress(s, dims, t, F, gamma, xi2, a):
    """<V_x V_y>, <V_x^2>, <V_y^2> and T = <V^2>/d at time t, each the expectation given every particle's
    stored velocity and the exact shear-OU transition since t_p (``kernel._ou_shear``): no particle moved,
    no random number drawn. The mean of the stored velocities is removed first; with drag the clocks
    are rebased to t (G_p *= F, the caller continues with F = 1). Returns (T, Pxy, Pxx, Pyy) per particle."""
    n = s.shape[0]
    d = len(dims)
    kernel._remove_mean(s, dims)                 # the a2 estimator's own mean removal
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    sxy = 0.0
    sxx = 0.0
    syy = 0.0
    s2 = 0.0
    for p in range(n):
        tau = t - s[p, d + 1]
        if gamma > 0.0:
            e = F * s[p, d]
            s[p, d] = e
            var = cvar * max(0.0, (1.0 - e) * (1.0 + e))
            m, v = kernel.trunc_exp_moments(2.0 * gamma * tau, e)
        else:
            e = 1.0
            var = cvar * max(0.0, tau)
            m, v = 0.5, 1.0 / 12.0
        at = a * tau
        vy = e * s[p, 1]
        vx = e * (s[p, 0] - at * s[p, 1])
        rest = 0.0
        for c in range(2, d):
            rest += s[p, c] * s[p, c]
        cxx = var * (1.0 + at * at * (m * m + v))
        sxy += vx * vy - at * m * var
        sxx += vx * vx + cxx
        syy += vy * vy + var
        s2 += vx * vx + vy * vy + e * e * rest + cxx + (d - 1) * var
    return s2 / (n * d), sxy / n, sxx / n, syy / n


# --- exact IMM rheology at finite shear ---------------------------------------------------------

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


# --- one run at one shear rate ----------------------------------------------------------------

class ShearRun:
    """One DSMC run in uniform shear flow at reduced shear rate a* = a/nu_s (nu_s = nu(T = 1))."""

    def __init__(self, params, a_star, T0=1.0):
        self.p = check_sim_params(params)
        if self.p.scheme != "exact":
            raise ValueError("shear runs use the exact scheme only")
        if not a_star > 0:
            raise ValueError(f"a_star must be > 0, got {a_star}")
        self.a_star = float(a_star)
        self.gamma, self.xi2 = thermostat(self.p)
        self.nu_s = collision_frequency(self.p.model, self.p.d, self.p.q, 1.0)
        self.a = self.a_star * self.nu_s
        self.T0 = T0
        n, d = self.p.particles, self.p.d
        rng = np.random.Generator(np.random.PCG64(self.p.seed))        # as Simulation._fresh
        self.st = seed_state(self.p.seed, 8)
        v = rng.standard_normal((n, d))
        self.s = shear_state(n, d)
        self.s[:, :d] = v - v.mean(axis=0)
        self.s[:, d] = 1.0 if self.gamma > 0 else 0.0
        self.s[:, d + 1] = 0.0
        self.t, self.F = 0.0, 1.0
        self.gmax, self.p_acc = 5.0 * math.sqrt(2.0), 0.3
        self.Ts, self.Pxy, self.Pxx, self.Pyy = [], [], [], []
        self.collisions = self.attempts = self.exceed = 0
        self.wall = 0.0
        self.dims = kernel.dims(d)
        self._warmup()

    def _warmup(self):
        s = shear_state(4, self.p.d)
        s[...] = self.s[:4]
        st = self.st.copy()
        kernel.exact_chunk(s, self.dims, 0.0, 1.0, 1.0, 1, st, self.p.alpha, self.gamma, self.xi2,
                           self.p.model == "ihs", 10.0, self.a)
        conditional_stress(s, self.dims, 0.0, 1.0, self.gamma, self.xi2, self.a)

    def _chunk(self):
        p = self.p
        T = self.Ts[-1] if self.Ts else 1.0
        rate, k = attempt_schedule(self, T)                  # the same schedule as the a2 runs
        t, self.F, coll, exc, gseen = kernel.exact_chunk(self.s, self.dims, self.t, self.F, rate, k, self.st, p.alpha,
                                                         self.gamma, self.xi2, p.model == "ihs", self.gmax, self.a)
        count_chunk(self, k, coll, exc, gseen)
        dt = kernel.exponentials(self.st, 1)[0] / rate               # a random instant between attempts
        self.t = t + dt
        self.F *= math.exp(-self.gamma * dt)
        T, pxy, pxx, pyy = conditional_stress(self.s, self.dims, self.t, self.F, self.gamma, self.xi2, self.a)
        self.F = 1.0
        self.Ts.append(T)
        self.Pxy.append(pxy)
        self.Pxx.append(pxx)
        self.Pyy.append(pyy)

    def eta_series(self):
        """eta*_k = -P_xy,k / (a eta_0(T_0)), eta_0 = (d+2) T_0 / (2 nu(T_0))."""
        d = self.p.d
        nu0 = collision_frequency(self.p.model, d, self.p.q, self.T0)
        return -np.asarray(self.Pxy) * 2 * nu0 / ((d + 2) * self.T0 * self.a)

    def run(self, samples=2000, accuracy=None, max_seconds=None):
        """Run until ``samples`` samples (or relative error of eta <= accuracy, checked every 100 samples
        once MIN_TAIL post-relaxation samples exist, or max_seconds). A run that reaches ``samples`` with
        fewer than MIN_TAIL samples after the relaxation cut (no error bar) is extended, 100 samples at a
        time, until it has them (found: a cut of > 100 samples in 1100 left a point without error bar,
        silently dropped from the fit). Returns ``result()``."""
        start = time.perf_counter()
        while True:
            ns = len(self.Ts)
            if samples is not None and ns >= samples and (ns - samples) % 100 == 0:
                if self.result()["samples"] >= MIN_TAIL:      # MSER cuts at most half: ends by 2 MIN_TAIL
                    break
            if max_seconds is not None and time.perf_counter() - start >= max_seconds:
                break
            if accuracy is not None and ns % 100 == 0 and ns >= MIN_TAIL:
                r = self.result()
                if r["eta_err"] <= accuracy * abs(r["eta"]):
                    break
            self._chunk()
        self.wall += time.perf_counter() - start
        return self.result()

    def result(self):
        est = batch_estimate({"eta": self.eta_series(), "T": self.Ts, "Pxx": self.Pxx, "Pyy": self.Pyy},
                             cut_on=("eta", "T"))
        return {"params": asdict(self.p), "shear_version": SHEAR_VERSION, "a_star": self.a_star, "a": self.a,
                "T0": self.T0, **est, "collisions": int(self.collisions), "attempts": int(self.attempts),
                "majorant_exceedances": int(self.exceed), "time": self.t, "wall_s": self.wall,
                "total_samples": len(self.Ts)}


def batch_estimate(series, cut_on):
    """MSER-5 cut (the largest over the ``cut_on`` series, at least 5) and batch means over BATCHES
    batches of the tail (error inf below MIN_TAIL samples), as ``simulate.estimate``."""
    arrs = {k: np.asarray(v, float) for k, v in series.items()}
    cut = max([mser5(arrs[k]) for k in cut_on] + [5])
    n = len(arrs[cut_on[0]]) - cut
    out = {"relaxation_samples": int(cut), "samples": int(max(n, 0))}
    for k, y in arrs.items():
        tail = y[cut:]
        out[k] = float(tail.mean()) if len(tail) else float("nan")
        out[k + "_err"] = float("inf")
        if n >= MIN_TAIL:
            size = n // BATCHES
            b = tail[n - size * BATCHES:].reshape(BATCHES, size).mean(axis=1)
            out[k + "_err"] = float(b.std(ddof=1) / math.sqrt(BATCHES))
            out["batch_samples"] = int(size)
    if n >= MIN_TAIL:
        out["eta_tau_int"] = tau_int(arrs[cut_on[0]][cut:])
    return out


# --- several shear rates, extrapolation -------------------------------------------------------

def fit_quadratic(x, y, err):
    """Weighted least squares y = e0 + c x^2; returns e0, c, their errors and covariance, chi^2, dof.
    With one point: e0 = y, c = 0 (no extrapolation)."""
    x, y, err = (np.asarray(v, float) for v in (x, y, err))
    if len(x) == 1:
        return {"eta": float(y[0]), "eta_err": float(err[0]), "c": 0.0, "c_err": float("nan"), "cov": 0.0,
                "chi2": 0.0, "dof": 0}
    X = np.stack([np.ones_like(x), x * x], axis=1)
    W = 1 / err**2
    cov = np.linalg.inv(X.T @ (X * W[:, None]))
    beta = cov @ (X.T @ (W * y))
    r = (y - X @ beta) / err
    return {"eta": float(beta[0]), "eta_err": float(math.sqrt(cov[0, 0])), "c": float(beta[1]),
            "c_err": float(math.sqrt(cov[1, 1])), "cov": float(cov[0, 1]), "chi2": float(r @ r),
            "dof": len(x) - 2}


def eta_theory(p, xi=None):
    """eta*_s of the package: coefficients(model, ...)['eta'] (IHS: the derived variant)."""
    xi = theory(p)[0] if xi is None else xi
    return float(coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=xi)["eta"][0])


def measure_eta(params, a_stars=DEFAULT_A_STARS, samples=2000, accuracy=None, max_seconds=None, T0=None):
    """eta*_s by DSMC: runs at each a* (seed params.seed + k for the k-th), fit eta*(a*) = eta* + c a*^2.

    Each run reduces P_xy with eta_0(T = 1). T0, the unsheared steady temperature, is exactly 1 for IMM;
    for IHS (where T_s settles slightly away from 1) it is, by default, the a* -> 0 extrapolation of the
    runs' T (fit T = T_0 + c_T a*^2), and the fitted eta* is rescaled to eta_s/eta_0(T_0)
    (factor nu(T_0)/(T_0 nu(1)), its error propagated); the theory is then given both at the target
    xi*_s and at the xi*_s reached, xi_b^2/(T_0 nu(T_0)). Returns the per-a* runs, the fit, the fitted
    extrapolation bias c a*^2 at each a* (with its error), the theory and z."""
    runs = []
    for k, a in enumerate(a_stars):
        r = ShearRun(replace(params, seed=params.seed + k), a, T0=1.0)
        runs.append(r.run(samples=samples, accuracy=accuracy, max_seconds=max_seconds))
    x = np.array([r["a_star"] for r in runs])
    fit = fit_quadratic(x, [r["eta"] for r in runs], [r["eta_err"] for r in runs])
    fitT = fit_quadratic(x, [r["T"] for r in runs], [r["T_err"] for r in runs])
    gamma, xi2 = thermostat(params)
    d = params.d
    if T0 is None:
        T0, T0_err = (1.0, 0.0) if params.model == "imm" else (fitT["eta"], fitT["eta_err"])
    else:
        T0, T0_err = float(T0), 0.0
    nu1 = collision_frequency(params.model, d, params.q, 1.0)
    nu0 = collision_frequency(params.model, d, params.q, T0)
    scale = nu0 / (T0 * nu1)                                   # eta_0(1) / eta_0(T0)
    dlog = (1.0 - (params.q if params.model == "imm" else 0.5)) * T0_err / T0
    eta = fit["eta"] * scale
    eta_err = math.hypot(fit["eta_err"] * scale, eta * dlog)
    xi_reached = xi2 / (T0 * nu0)
    th = eta_theory(params)
    out = {"params": asdict(params), "a_stars": list(map(float, x)), "runs": runs, "fit": fit,
           "T_fit": {"T0": fitT["eta"], "T0_err": fitT["eta_err"], "c": fitT["c"], "c_err": fitT["c_err"]},
           "T0": T0, "T0_err": T0_err, "eta": eta, "eta_err": eta_err,
           "bias": [float(fit["c"] * scale * a * a) for a in x],
           "bias_err": [float(fit["c_err"] * scale * a * a) for a in x],
           "theory": th, "z": (eta - th) / eta_err, "xi_reached": xi_reached,
           "collisions": int(sum(r["collisions"] for r in runs)), "wall_s": float(sum(r["wall_s"] for r in runs))}
    if params.model == "imm":
        ex = [imm_usf_exact(a, d, params.alpha, theory(params)[0], params.q, params.beta) for a in x]
        out["exact_finite_a"] = [e["eta"] for e in ex]
        out["z_finite_a"] = [(r["eta"] - e["eta"]) / r["eta_err"] for r, e in zip(runs, ex)]
        # the extrapolation's own (truncation) bias: the same fit, with the same weights, to the exact curve
        out["truncation_bias"] = fit_quadratic(x, out["exact_finite_a"], [r["eta_err"] for r in runs])["eta"] - th
    else:
        th_r = eta_theory(params, xi=xi_reached)
        out["theory_at_xi_reached"] = th_r
        out["z_at_xi_reached"] = (eta - th_r) / eta_err
    return out


def steady_temperature(params, samples=1500):
    """T_s of the unsheared state (the a2 simulator, unchanged) and its error."""
    from imm_ns.dsmc.simulate import Simulation
    r = Simulation(params).run(max_samples=samples)
    return r["T"], r["T_err"]


def eta_to_accuracy(params, rel=0.01, a_stars=DEFAULT_A_STARS, step=200, max_seconds=600.0):
    """Run the a* points side by side, adding ``step`` samples to each in turn, until the extrapolated
    eta* has a standard error <= rel * eta* (checked once every run has MIN_TAIL post-relaxation
    samples). Returns (the ``measure_eta``-like dict of the final state, wall seconds of simulation)."""
    sims = [ShearRun(replace(params, seed=params.seed + k), a) for k, a in enumerate(a_stars)]
    start = time.perf_counter()
    target = MIN_TAIL + 100
    while True:
        for s in sims:
            s.run(samples=target)
        res = [s.result() for s in sims]
        if all(r["samples"] >= MIN_TAIL for r in res):
            fit = fit_quadratic([r["a_star"] for r in res], [r["eta"] for r in res], [r["eta_err"] for r in res])
            if fit["eta_err"] <= rel * abs(fit["eta"]) or time.perf_counter() - start > max_seconds:
                break
        target += step
    wall = time.perf_counter() - start
    th = eta_theory(params)
    return {"eta": fit["eta"], "eta_err": fit["eta_err"], "theory": th, "z": (fit["eta"] - th) / fit["eta_err"],
            "fit": fit, "samples_per_run": target, "collisions": int(sum(s.collisions for s in sims)),
            "wall_s": wall}


def cached_eta(params, samples=3000, a_stars=DEFAULT_A_STARS, folder=None, resim=False, only_cached=False,
               report=None):
    """:func:`measure_eta` of one point from the writable cache or the shipped results (checksummed
    JSON ``eta-<key>.json``), else measured and stored. ``only_cached``: None instead of measuring.
    Returns a dict with eta, eta_err, theory, z, xi_reached, T0, bias, collisions, wall_s, sim_version and
    ``cached`` (whether it was read, not measured; not stored)."""
    import json

    from imm_ns.dsmc import cache
    from imm_ns.dsmc.simulate import SIM_VERSION
    key = "eta-" + params.key(quantity="eta", samples=int(samples), a_stars=[float(a) for a in a_stars])
    mine = cache.cache_dir(folder) / f"{key}.json"
    hit = cache.read_checked(mine.name, {"params": json.loads(json.dumps(asdict(params), default=str)),
                                         "samples": int(samples)}, folder, resim, what="DSMC shear-flow entry")
    if hit is not None:
        return {**hit, "cached": True}
    if only_cached:
        return None
    if report:
        report(f"DSMC shear: {params.model.upper()} d={params.d} alpha={params.alpha:g} (a* = "
               f"{', '.join(f'{a:g}' for a in a_stars)}, N = {params.particles})")
    r = measure_eta(params, a_stars=a_stars, samples=samples)
    body = {"sim_version": SIM_VERSION, "params": json.loads(json.dumps(asdict(params), default=str)),
            "samples": int(samples), "a_stars": r["a_stars"], "eta": r["eta"], "eta_err": r["eta_err"],
            "theory": r["theory"], "z": r["z"], "xi_reached": r["xi_reached"], "T0": r["T0"], "bias": r["bias"],
            "bias_err": r["bias_err"], "collisions": r["collisions"], "wall_s": r["wall_s"],
            "runs": [{k: v for k, v in run.items() if isinstance(v, (int, float, str))} for run in r["runs"]]}
    entry = cache.write_entry(mine, body)
    return {**entry, "cached": False}
