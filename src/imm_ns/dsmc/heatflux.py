"""kappa*_s, mu*_s and e_D* by DSMC: relaxation of a prepared first-order Chapman-Enskog perturbation.

Method (derivation and bias study: docs/dsmc_heatflux.md). At the steady state the heat-flux parts
of f^(1) = calA . grad ln T + calB . grad ln n solve (units m = n = T_s = 1)

    (M - lam) calA = A,      M calB = B + c_B calA,

with M the linearized collision + bath operator of the homogeneous gas, A and B the sources (4.26),
(4.27), lam = -T d/dT (d ln T/dt)^(0) > 0 the relaxation rate of the temperature mode (IMM:
nu (xi* + q zeta*)) and c_B = -n d/dn (d ln T/dt)^(0) (IMM: nu zeta*). With the heat-flux relaxation
functions P_X(s) = <V^2 V_x / 2, exp(-M s) X> (X = A, B):

    -kappa = K_A = int_0^inf e^{lam s} P_A(s) ds,
    -mu    = int_0^inf P_B(s) ds + c_B (K_A - int_0^inf P_A ds) / lam.

P_X(s) is measured as the heat flux of a homogeneous population prepared in the state f0 + eps X
and left to relax under the ordinary dynamics (no force, no gradient: only the initial state is
special). The state is built (``replica``) from populations at T = 1: the steady sample, the normal
solution of the same gas captured on its way down through T = e^delta, e^(2 delta) and rescaled, and
steady states at xi*_s e^(+-delta_s); coupled site by site (``couple``) and mixed by type choices,
exact reflections, a stretch and a shift (``typed_state``). The +eps and -eps states are run with
common random numbers and differenced, which removes the even-order amplitude bias and most of the
noise. e_D* comes from the same populations: the divergence source D is a pure shape change.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, replace

import numpy as np
from numba import njit

from imm_ns.dsmc import kernel
from imm_ns.dsmc.kernel import _remove_mean, load, normal, store
from imm_ns.dsmc.rng import seed_state
from imm_ns.dsmc.simulate import SimParams, attempt_schedule, check_sim_params, collision_frequency, count_chunk, particle_state, theory, thermostat

HEAT_VERSION = 5


@njit(cache=True)
def sync_state(s, dims, t, F, gamma, xi2, st):
    """Move every particle to time t with the exact OU transition (noise from stream 0 of ``st``),
    then remove the mean velocity. Clocks: G_p = 1 (drag; the caller sets F = 1) or t_p = t."""
    n = s.shape[0]
    d = len(dims)
    S = load(st, 0)
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    for p in range(n):
        if gamma > 0.0:
            e = F * s[p, d]
            sd = math.sqrt(cvar * max(0.0, (1.0 - e) * (1.0 + e))) if xi2 > 0.0 else 0.0
            s[p, d] = 1.0
        else:
            e = 1.0
            sd = math.sqrt(cvar * max(0.0, t - s[p, d]))
            s[p, d] = t
        for c in range(d):
            x, S = normal(S)
            s[p, c] = s[p, c] * e + sd * x
    store(st, 0, S)
    _remove_mean(s, dims)


class Gas:
    """A homogeneous gas of N = len(v) particles with the parameters ``p`` and the bath of their steady
    state at T_s = 1 (or of ``bath_of``'s), run by the one event loop with common random numbers
    (``crn``); ``attempt_schedule`` and ``count_chunk`` read and book it like a :class:`Simulation`."""

    def __init__(self, p, v, seed, bath_of=None):
        n, d = v.shape
        self.p = replace(p, particles=n)
        self.gamma, self.xi2 = thermostat(p if bath_of is None else bath_of)
        self.d = d
        self.s = particle_state(n, d)
        self.s[:, :d] = v
        self.s[:, d] = 1.0 if self.gamma > 0 else 0.0
        self.st = seed_state(seed, 8)
        self.t, self.F = 0.0, 1.0
        self.gmax, self.p_acc = 5.0 * math.sqrt(2.0 * max(1.0, float(np.mean(v * v)))), 0.3
        self.collisions = self.attempts = self.exceed = 0
        self.dims = kernel.dims(d)
        self.T, self.m4, self.qx = self.measure()

    def schedule(self, T):
        """The attempt rate at temperature T (units of nu_s = 1 time)."""
        return attempt_schedule(self, T)[0]

    def advance(self, duration, T=None, rate=None):
        """Advance by about ``duration`` (units 1/nu_s) at the attempt rate of temperature T (default:
        the last measured one) or the given ``rate``; then measure. Returns the new time."""
        rate = self.schedule(self.T if T is None else T) if rate is None else rate
        k = max(1, int(round(rate * duration)))
        t, self.F, coll, exc, gseen = kernel.exact_chunk(self.s, self.dims, self.t, self.F, rate, k, self.st,
                                                         self.p.alpha, self.gamma, self.xi2, self.p.model == "ihs",
                                                         self.gmax, None, True)
        count_chunk(self, k, coll, exc, gseen)
        self.t = t
        self.T, self.m4, self.qx = self.measure()
        return self.t

    def measure(self):
        T, m4, qx = kernel.conditional_flux(self.s, self.dims, self.t, self.F, self.gamma, self.xi2)
        self.F = 1.0
        return T, m4, qx

    def velocities(self):
        """A copy of the velocities of all particles at the current time (the state is synchronized)."""
        sync_state(self.s, self.dims, self.t, self.F, self.gamma, self.xi2, self.st)
        self.F = 1.0
        return self.s[:, : self.d].copy()


def rates(p):
    """(nu_s, lam, c_B) of docs/dsmc_heatflux.md: the collision frequency at T_s = 1, the relaxation rate
    of the temperature mode and the coefficient of calA in the calB equation, from the model's own
    steady-state formulas. IMM: lam = nu (xi* + q zeta*), c_B = nu zeta* (exact). IHS (nu ~ T^1/2):
    zeta* depends on a2(xi*, theta), whose derivatives (Appendix B) add
    lam += -nu (3/2) xi* zeta*'(a2) Delta and c_B += nu zeta*'(a2) n d a2/dn (a few 1e-3 relative)."""
    from imm_ns.models.transport import coefficients
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    xi = theory(p)[0]
    c = coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=xi)
    zeta = float(c["zeta"][0])
    q = p.q if p.model == "imm" else 0.5
    lam, cb = nu * (xi + q * zeta), nu * zeta
    if p.model == "ihs":
        from imm_ns.models import ihs
        a2 = float(c["a2"][0])
        h = 1e-6
        dz = float((ihs.cooling_rate(p.alpha, p.d, a2 + h) - ihs.cooling_rate(p.alpha, p.d, a2 - h)) / (2 * h))
        delta, a2t, theta = float(c["Delta"][0]), float(c["a2_theta"][0]), float(c["theta"][0])
        lam += -nu * (1 + q) * xi * dz * delta
        cb += nu * dz * (-xi * delta - theta / (1 + q) * a2t)
    return nu, lam, cb


def theta_q(p):
    """The q of theta (4.12): p.q for IMM; 1/2 for IHS, whose nu ~ T^(1/2)."""
    return p.q if p.model == "imm" else 0.5


def steady_temperature(p):
    """T at which d T/dt = xi_b^2 - 2 gamma_b T - zeta* nu(T) T vanishes (the model's zeta*_s): where
    the gas settles. Only used to choose where a transient starts."""
    from scipy.optimize import brentq
    gamma, xi2 = thermostat(p)
    zeta = theory(p)[1]

    def f(T):
        return xi2 - 2 * gamma * T - zeta * collision_frequency(p.model, p.d, p.q, T) * T
    return brentq(f, 1e-6, 1e6)


def capture(p, v, seed, T_target, start=6.0, dt=0.02, t_max=60.0):
    """Velocities of N particles on the normal solution of the gas at temperature ``T_target``: the
    steady sample ``v`` is rescaled to a temperature on the far side of T_target from the gas's steady
    temperature T_c (distance ``start`` times
    |T_target - T_c|, at least 0.05 T_target, at most down to 0.1 T_target), relaxed until its temperature
    crosses T_target, and rescaled (by a factor within a chunk's change) to T_target exactly.
    Returns (velocities, time taken to cross)."""
    Tc = steady_temperature(p)
    gap = T_target - Tc
    if gap == 0:
        raise ValueError("target equals the steady temperature")
    T0 = T_target + math.copysign(max(abs(gap) * start, 0.05 * T_target), gap)
    T0 = max(T0, 0.1 * T_target)
    g = Gas(p, v * math.sqrt(T0 / float(np.mean(v * v))), seed)
    nu_T = collision_frequency(p.model, p.d, p.q, T_target)
    while (g.T - T_target) * gap > 0:
        if g.t > t_max:
            raise RuntimeError(f"capture: T = {g.T:.5g} did not cross {T_target:g} within t = {t_max:g}")
        g.advance(dt * nu_T / collision_frequency(p.model, p.d, p.q, max(g.T, 1e-12)))
    w = g.velocities()
    return w * math.sqrt(T_target / float(np.mean(np.sum(w * w, axis=1)) / p.d)), g.t, g.collisions


GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def couple(ref, other):
    """``other``'s speeds given, rank for rank, to the directions of ``ref``'s particles: particle i of
    the result has the direction of ref[i] and the speed of ``other`` of the same rank as |ref[i]|.
    Both are isotropic samples, so the result is a sample of ``other``'s distribution (its speeds,
    with directions independent of them), now paired with ``ref`` particle by particle: reflections
    drawn with common uniforms for a pair then cost noise only through the pair's speed difference."""
    r_ref = np.sqrt(np.sum(ref * ref, axis=1))
    r_o = np.sort(np.sqrt(np.sum(other * other, axis=1)))
    order = np.argsort(r_ref, kind="stable")
    out = np.empty_like(ref)
    out[order] = ref[order] * (r_o / np.where(r_ref[order] > 0, r_ref[order], 1.0))[:, None]
    return out


def spread_uniforms(vx, rng):
    """One uniform per particle, each uniform on [0, 1) (one random offset), but spread evenly among
    particles of similar v_x: the k-th particle in v_x order gets frac(U + k g), g the golden ratio
    conjugate. The reflections drawn with them then realize the density g (1 + s) with far less noise
    in every v_x window than independent uniforms would (the expectation is the same)."""
    order = np.argsort(vx, kind="stable")
    u = np.empty(len(vx))
    u[order] = np.mod(rng.random() + GOLDEN * np.arange(len(vx)), 1.0)
    return u


def relax_pair(p, v_pos, v_neg, seed, t_end, dt):
    """P(s) = (q+(s) - q-(s)) / 2 at s = 0, dt, ..., t_end (units 1/nu_s) of the two states relaxing
    under the ordinary dynamics with common random numbers (the same streams; the attempt rate of
    both follows their mean temperature). Divided by eps by the caller."""
    a, b = Gas(p, v_pos, seed), Gas(p, v_neg, seed)
    out = [(a.qx - b.qx) / 2]
    m4 = [(a.m4 - b.m4) / 2]
    times = [0.0]
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    n_steps = int(round(t_end / dt))
    for _ in range(n_steps):
        T = (a.T + b.T) / 2
        ra, rb = a.schedule(T), b.schedule(T)
        rate = max(ra, rb)                             # IHS: the larger majorant serves both
        a.gmax = b.gmax = max(a.gmax, b.gmax)
        a.advance(dt / nu, rate=rate)
        b.advance(dt / nu, rate=rate)
        out.append((a.qx - b.qx) / 2)
        m4.append((a.m4 - b.m4) / 2)
        times.append(nu * (a.t + b.t) / 2)
    coll = a.collisions + b.collisions
    return np.array(times), np.array(out), coll, np.array(m4)


def steady_samples(p, replicas, seed, t_warm=8.0, t_gap=3.0):
    """Velocities of ``replicas`` steady-state samples of N particles: one run from a Maxwellian,
    warmed for t_warm, then sampled every t_gap (units 1/nu_s; the slowest even mode, the temperature,
    decays at rate lam ~ 1, so successive samples are nearly independent). Returns (list, collisions)."""
    rng = np.random.Generator(np.random.PCG64([seed, 7]))
    v = rng.standard_normal((p.particles, p.d))
    g = Gas(p, v - v.mean(axis=0), seed)
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    out = []
    t_next = t_warm
    while len(out) < replicas:
        while g.t * nu < t_next:
            g.advance(0.5 / nu, T=g.T)
        out.append(g.velocities())
        t_next += t_gap
    return out, g.collisions


def steady_shape(p, v, seed, xi, t_relax=5.0):
    """Velocities of a steady state of the parameters ``p`` but xi*_s = ``xi`` (its own bath, T_s = 1),
    relaxed for t_relax from the sample ``v``, rescaled to T = 1 exactly. Returns (velocities, collisions)."""
    g = Gas(p, v, seed, bath_of=replace(p, xi=float(xi)))
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    while g.t * nu < t_relax:
        g.advance(0.5 / nu)
    w = g.velocities()
    return w / math.sqrt(float(np.mean(np.sum(w * w, axis=1)) / p.d)), g.collisions


def shape_weights(p, delta, delta_s):
    """(b, h): ln xi* offset h = -(1+q) delta of the captured population h1 (the normal solution at
    T = e^delta rescaled to T = 1), and b of n dg/dn - g = -(1 - b) X - b Y (from (4.29.1) with
    d/dxi*_s = d/dxi* + theta_s'(xi*_s) d/dtheta along the steady states): b = theta_s / ((1+q) xi*_s theta_s').
    X = xi* dg/dxi* (fixed theta) ~ (h1 - g0) / h (first order, one-sided: bias O(delta), measured in
    docs/dsmc_heatflux.md); Y = xi*_s dg/dxi*_s ~ (s+ - s-) / (2 delta_s) (steady states)."""
    from imm_ns.models.transport import coefficients
    q1 = 1 + theta_q(p)
    xi = theory(p)[0]
    e = 1e-4 * xi

    def th(x):
        return float(coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=x)["theta"][0])
    dth = (th(xi + e) - th(xi - e)) / (2 * e)
    return th(xi) / (q1 * xi * dth), -q1 * delta


def typed_state(types, w, c, eps, reflect, u, u2, stretch=0.0, iso=False):
    """A state f0 + eps X from coupled populations ("types"): types[k][i] is site i's particle of
    population g_k, all with the same direction (``couple``). Site i takes type k with probability
    w_k (1 + c_k eps v_x(i, 0)) (type 0 the reference; sum_k w_k c_k = 0, so these add up to 1), and
    the chosen particle is reflected (v -> -v) with probability max(0, -e), e = c_k eps
    (v_x(i, k) - v_x(i, 0)) - reflect eps v_x(i, k) (reflection at rate max(0, -e(v)) changes an even
    density by e(v) g, exactly). Density: sum_k w_k g_k (1 + c_k eps v_x) - reflect eps v_x g.
    ``iso``: probabilities w_k (1 + c_k eps), no reflection, no shift (an isotropic shape change).
    Then v -> v - stretch eps v_x v (density change +stretch eps d(v_x v g)/dv) and v_x += eps (density
    change -eps dg/dv_x). With several types, the reflections act on an odd density already; their
    cross term, -(1/2) w_k c_k eps v_x |e|, is odd in eps and of relative size ~ c_k eps |e| / eps: keep
    reflections out of the typed states with large c (they are used with one type, where they are exact). ``u``, ``u2``: uniforms per site, common to the +eps
    and -eps states, so that the two differ only where a site's type differs (by a small speed
    difference) or where a reflection differs."""
    K, m = len(types), len(types[0])
    vx0 = np.ones(m) if iso else types[0][:, 0]
    P = np.array([w[k] * (1 + c[k] * eps * vx0) for k in range(K)])
    if P.min() < 0:
        raise ValueError(f"type probabilities below 0: eps {eps:g} too large for coefficients {c}")
    cum = np.cumsum(P, axis=0)
    k = np.minimum(np.sum(u[None, :] >= cum[:-1], axis=0), K - 1) if K > 1 else np.zeros(m, int)
    stack = np.stack(types)
    v = stack[k, np.arange(m)].copy()
    if iso:                             # constant probabilities: density sum_k w_k (1 + c_k eps) g_k exactly
        return v
    e = c[k] * eps * (v[:, 0] - vx0) - reflect * eps * v[:, 0]
    flip = u2 < np.maximum(0.0, -e)
    v[flip] *= -1.0
    if stretch:
        v -= stretch * eps * v[:, :1] * v
    v[:, 0] += eps
    return v


def replica(p, base, seed, delta=0.1, delta_s=0.1, eps_types=0.004, eps_direct=0.04, t_end=2.5, dt=0.05,
            start=60.0, v_max=6.0):
    """One replica from the steady sample ``base`` (N particles at T = 1).

    Populations at T = 1, coupled site by site to g0 = base (``couple``): h_k (k = 1, 2) = the normal
    solution of the same gas captured on its way down at T = e^{k delta} (from T0 = 1 + start (T - 1);
    fast modes decay ~2.3x faster than the temperature mode: the residual is ~ start^-1.3), rescaled
    to T = 1 (its shape is that at ln xi* = k h, h = -(1+q) delta); s+- = steady states at xi*_s e^+-delta_s.
    X g = xi* dg/dxi* (fixed theta) ~ (-3 g0 + 4 h1 - h2) / (2 h) (one-sided, second order: the first-order
    (h1 - g0)/h was measured to bias kappa* by +2.6 % per 0.1 of delta at d = 2, alpha = 0.2);
    Y g = xi*_s dg/dxi*_s ~ (s+ - s-) / (2 delta_s).

    A = -v_x T dg/dT - dg/dv_x, T dg/dT = -(1/2) d(v g)/dv - (1+q) X g (4.14):
        A_D = (1/2) d(v_x v g)/dv - (1/2) v_x g - dg/dv_x: on g0 alone, reflections, stretch and shift
        (exact, eps_direct); A_S = (1+q) v_x X g: types (g0, h1, h2).
    B = -v_x (g + n dg/dn) - dg/dv_x, n dg/dn - g = -(1 - b) X g - b Y g (4.29.1):
        B_D = -v_x g - dg/dv_x (reflections and shift on g0), B_S = v_x ((1-b) X + b Y) g (types).
    D (4.29) = (1/d) d(v g)/dv + (2/d) T dg/dT + n dg/dn - g = -[(2(1+q)/d + 1 - b) X + b Y] g: the scaling
        parts cancel, an isotropic shape change of zero energy (types with constant probabilities); its
        relaxation is measured through <v^4> (e_D, (5.8)).
    The typed states use eps = min(eps_types, 0.9 / (v_max max|c_k|)): probabilities in [0, 1] for
    |v_x| < v_max. Returns (times, P_A, P_B, collisions), P per unit eps, times in units 1/nu_s."""
    rng = np.random.Generator(np.random.PCG64([seed, 11]))
    n = p.particles
    xi = theory(p)[0]
    g0 = base / math.sqrt(float(np.mean(np.sum(base * base, axis=1))) / p.d)   # exactly T = 1, as every type
    hs, coll = [], 0
    for k in (1, 2):
        w, _, c = capture(p, base, seed * 16 + k, T_target=math.exp(k * delta), start=start)
        hs.append(couple(g0, w * math.exp(-k * delta / 2)))
        coll += c
    sp, c1 = steady_shape(p, base, seed * 16 + 3, xi * math.exp(delta_s))
    sm, c2 = steady_shape(p, base, seed * 16 + 4, xi * math.exp(-delta_s))
    coll += c1 + c2
    sp, sm = couple(g0, sp), couple(g0, sm)
    b, h = shape_weights(p, delta, delta_s)
    q1 = 1 + theta_q(p)
    X3 = np.array([-3.0, 4.0, -1.0]) / (2 * h)
    u = spread_uniforms(g0[:, 0], rng)
    u2 = rng.random(n)
    one = (np.ones(1), np.zeros(1))
    def typed(coef):
        """Weights w_k = |coef_k| / sum |coef| and c_k = coef_k / w_k = sign(coef_k) sum |coef|: the largest
        |c_k| (which bounds eps) is then the smallest possible, sum |coef|."""
        tot = float(np.sum(np.abs(coef)))
        return np.abs(coef) / tot, np.sign(coef) * tot, min(eps_types, 0.9 / (v_max * tot))
    wA, cA, eA = typed(q1 * X3)
    wB, cB, eB = typed(np.concatenate([(1 - b) * X3, b * np.array([1.0, -1.0]) / (2 * delta_s)]))
    wD, cD, _ = typed(-np.concatenate([(2 * q1 / p.d + 1 - b) * X3, b * np.array([1.0, -1.0]) / (2 * delta_s)]))
    eD = min(eps_direct, 0.9 / float(np.max(np.abs(cD))))
    runs = {
        "A_D": ([g0], *one, eps_direct, 0.5, 0.5),
        "A_S": ([g0, *hs], wA, cA, eA, 0.0, 0.0),
        "B_D": ([g0], *one, eps_direct, 1.0, 0.0),
        "B_S": ([g0, *hs, sp, sm], wB, cB, eB, 0.0, 0.0),
        "D": ([g0, *hs, sp, sm], wD, cD, eD, 0.0, 0.0),
    }
    P = {}
    grid = dt * np.arange(int(round(t_end / dt)) + 1)
    for k, (name, (types, ww, c, eps, refl, stretch)) in enumerate(runs.items()):
        pair = [typed_state(types, ww, c, e, refl, u, u2, stretch, iso=(name == "D")) for e in (eps, -eps)]
        t, Pk, cc, M4 = relax_pair(p, *pair, seed * 16 + 9 + k, t_end, dt)
        # each pair's measurement times are its own (a chunk of attempts lasts a random time): interpolate
        # onto the common grid (found: using one pair's times for every pair and replica shifted late
        # samples by up to 0.035/nu, a run-wide error of ~3 % in kappa* that the jackknife cannot see)
        P[name] = np.interp(grid, t, (M4 if name == "D" else Pk) / eps)
        coll += cc
    return grid, P["A_D"] + P["A_S"], P["B_D"] + P["B_S"], coll, P["D"]


def response_integrals(t, P, P_err, lam, s_head, s_fit, p0=None):
    """(int_0^inf e^{lam s} P ds, int_0^inf P ds, rate, amplitude): the trapezoid of the measured P on
    [0, s_head], beyond it the exponential a e^{-r (s - s_head)} fitted (weighted least squares, errors
    ``P_err``) on [s_head, s_fit]. NaN if r <= lam (the weighted integral would not converge)."""
    from scipy.optimize import curve_fit
    i = int(np.searchsorted(t, s_head - 1e-9))
    w = (t >= t[i] - 1e-12) & (t <= s_fit + 1e-9)
    x = t[w] - t[i]
    (a, r), _ = curve_fit(lambda x, a, r: a * np.exp(-r * x), x, P[w], p0=p0 or (P[i], 1.5 * lam + 0.5),
                          sigma=P_err[w] + 1e-12 * np.max(np.abs(P)), maxfev=20000)
    head_w = np.trapezoid(np.exp(lam * t[: i + 1]) * P[: i + 1], t[: i + 1])
    head = np.trapezoid(P[: i + 1], t[: i + 1])
    tail_w = a * math.exp(lam * t[i]) / (r - lam) if r > lam else math.nan
    return float(head_w + tail_w), float(head + a / r), float(r), float(a)


def coefficients_from(t, PA, PB, p, s_head=0.5, s_fit=2.5, start=None, PD=None):
    """(kappa*, mu*, details) from the replica arrays PA, PB (R, len(t)), t in units 1/nu_s:
    -kappa = K_A, -mu = K_B0 + c_B (K_A - K_A0) / lam (docs/dsmc_heatflux.md), reduced by
    kappa_0 = d (d+2)^2 / (4 (d-1) nu_s) (m = n = T = 1).

    A: trapezoid on [0, s_head], then the exponential a e^{-r (s - s_head)} fitted on [s_head, s_fit].
    B: only the plain integral is needed: trapezoid on [0, s_fit], then a tail with the rate of A (the
    slowest odd mode dominates both late) and the amplitude fitted on [s_head, s_fit] (a free rate for
    P_B, which can be small and noisy, made the leave-one-out fits unstable)."""
    nu, lam, cb = rates(p)
    R = len(PA)
    s = t / nu
    det = {}
    errs = {}
    for name, P in (("A", PA), ("B", PB)):
        if start is not None:                           # the full sample's weights: a smooth leave-one-out
            errs[name] = np.asarray(start[name]["weights"])
        else:
            errs[name] = P.std(0, ddof=1) / math.sqrt(R) if R > 1 else np.ones(P.shape[1])
    m = PA.mean(0)
    hint = None if start is None else (start["A"]["amplitude"], start["A"]["rate"] * nu)
    K, K0, r, a = response_integrals(s, m, errs["A"], lam, s_head / nu, s_fit / nu, hint)
    det["A"] = dict(K=K, K0=K0, rate=r / nu, amplitude=a, P0=float(m[0]), weights=errs["A"])
    mB = PB.mean(0)
    i = int(np.searchsorted(s, s_head / nu - 1e-9))
    j = int(np.searchsorted(s, s_fit / nu + 1e-9))
    e = np.exp(-r * (s[i:j] - s[i]))
    wts = 1.0 / (errs["B"][i:j] ** 2 + 1e-30)
    aB = float(np.sum(wts * e * mB[i:j]) / np.sum(wts * e * e))
    KB0 = float(np.trapezoid(mB[:j], s[:j]) + aB * math.exp(-r * (s[j - 1] - s[i])) / r)
    det["B"] = dict(K0=KB0, rate=r / nu, amplitude=aB, P0=float(mB[0]), weights=errs["B"])
    d = p.d
    kappa0 = d * (d + 2) ** 2 / (4 * (d - 1) * nu)
    out = [-K / kappa0, -(KB0 + cb * (K - K0) / lam) / kappa0]
    if PD is not None:        # e_D* = nu / (2 d (d+2)) int_0^inf <v^4, e^{-M s} D> ds ((5.8), (5.9); m = n = T = 1)
        eD_err = np.asarray(start["D"]["weights"]) if start is not None else (
            PD.std(0, ddof=1) / math.sqrt(R) if R > 1 else np.ones(PD.shape[1]))
        mD = PD.mean(0)
        hintD = None if start is None else (start["D"]["amplitude"], start["D"]["rate"] * nu)
        try:
            _, KD0, rD, aD = response_integrals(s, mD, eD_err, 0.0, s_head / nu, s_fit / nu, hintD)
        except RuntimeError:                            # no exponential fits: the trapezoid alone
            KD0, rD, aD = float(np.trapezoid(mD, s)), math.nan, math.nan
        det["D"] = dict(K0=KD0, rate=rD / nu, amplitude=aD, P0=float(mD[0]), weights=eD_err)
        out.append(nu * KD0 / (2 * d * (d + 2)))
    return (*out, det)


def theory_values(p):
    """(kappa*_s, mu*_s, e_D*) of the package's formulas at the parameters (IHS: the derived variant)."""
    from imm_ns.models.transport import coefficients
    xi = theory(p)[0]
    c = coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=xi)
    return float(c["kappa"][0]), float(c["mu"][0]), float(c["eD"][0])


def _load_checkpoint(path, want):
    """Finished replicas (list of (t, PA, PB, coll, PD)) and their wall times from ``path``, if it is a
    checkpoint of the same run (key); else nothing (a bad file is ignored and overwritten)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != want:
                return [], []
            k = int(z["done"])
            runs = [(z["t"], z["PA"][i], z["PB"][i], int(z["coll"][i]), z["PD"][i]) for i in range(k)]
            return runs, [float(w) for w in z["walls"][:k]]
    except (OSError, KeyError, ValueError):
        return [], []


def _save_checkpoint(path, key, runs, walls):
    """Write the finished replicas atomically (the project's unique temporaries, ``records.temp_for``,
    as ``Simulation._save``), creating the cache folder if it does not exist yet."""
    import os

    from imm_ns.figures.records import temp_for
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temp_for(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, key=np.array(key), done=np.array(len(runs)), t=runs[0][0], PA=np.array([r[1] for r in runs]),
                     PB=np.array([r[2] for r in runs]), PD=np.array([r[4] for r in runs]),
                     coll=np.array([r[3] for r in runs]), walls=np.array(walls))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def measure_heat(p, replicas=32, seed=0, s_head=0.5, s_fit=2.5, checkpoint=None, progress=None, **kw):
    """kappa*_s, mu*_s, e_D* with 1-sigma errors from ``replicas`` replicas (jackknife over replicas of
    the whole nonlinear estimator). ``checkpoint``: a path where the finished replicas are saved after
    each one (an interrupted run resumes from it with the same numbers: the steady samples are
    regenerated from the seed, the finished replicas are not rerun). ``progress``: called with one line
    per finished replica."""
    from pathlib import Path
    p = check_sim_params(p)
    t0 = time.perf_counter()
    bases, coll = steady_samples(p, replicas, seed)
    t_base = time.perf_counter() - t0
    key = heat_key(p, replicas) + f"-seed{seed}"
    runs, walls = _load_checkpoint(Path(checkpoint), key) if checkpoint and Path(checkpoint).is_file() else ([], [])
    if runs and progress:
        progress(f"resumed from {checkpoint}: {len(runs)} of {replicas} replicas done")
    for r, b in enumerate(bases):
        if r < len(runs):
            continue
        t1 = time.perf_counter()
        runs.append(replica(p, b, seed + 1000 * r + 1, **kw))
        walls.append(time.perf_counter() - t1)
        if checkpoint:
            _save_checkpoint(Path(checkpoint), key, runs, walls)
        if progress:
            progress(f"replica {r + 1}/{replicas} done ({walls[-1]:.1f} s)")
    t = runs[0][0]
    PA = np.array([r[1] for r in runs])
    PB = np.array([r[2] for r in runs])
    PD = np.array([r[4] for r in runs])
    coll += sum(r[3] for r in runs)
    k, m, eD, det = coefficients_from(t, PA, PB, p, s_head, s_fit, PD=PD)
    R = replicas
    jk = np.array([coefficients_from(t, np.delete(PA, i, 0), np.delete(PB, i, 0), p, s_head, s_fit, det,
                                     np.delete(PD, i, 0))[:3]
                   for i in range(R)])          # each leave-one-out fit starts from the full fit
    err = np.sqrt((R - 1) / R * np.sum((jk - jk.mean(0)) ** 2, axis=0))
    kth, mth, eth = theory_values(p)
    T = float(np.mean([np.mean(np.sum(b * b, axis=1)) / p.d for b in bases]))
    xi_reached = theory(p)[0] * T ** -(1 + theta_q(p))
    return {"xi_reached": xi_reached, "T_s": T, "kappa": k, "kappa_err": float(err[0]), "mu": m, "mu_err": float(err[1]),
            "eD": eD, "eD_err": float(err[2]), "kappa_theory": kth, "mu_theory": mth, "eD_theory": eth,
            "details": det, "t": t, "PA": PA, "PB": PB, "PD": PD, "collisions": int(coll),
            "wall_s": time.perf_counter() - t0, "replicas": R, "steady_wall_s": t_base, "replica_wall_s": walls}


DEFAULT_REPLICAS = 32


def heat_key(params, replicas):
    return "heat-" + params.key(quantity="heat", heat_version=HEAT_VERSION, replicas=int(replicas))


def cached_heat(params, replicas=DEFAULT_REPLICAS, folder=None, resim=False, only_cached=False, report=None):
    """:func:`measure_heat` of one point from the writable cache or the shipped results (checksummed
    JSON ``heat-<key>.json``), else measured and stored. ``only_cached``: None instead of measuring.
    Returns a dict with kappa, kappa_err, mu, mu_err, their theory values and z, xi_reached, collisions,
    wall_s and ``cached`` (read, not measured; not stored)."""
    import json

    from imm_ns.dsmc import cache
    from imm_ns.dsmc.simulate import SIM_VERSION
    key = heat_key(params, replicas)
    mine = cache.cache_dir(folder) / f"{key}.json"
    pj = json.loads(json.dumps(asdict(params), default=str))
    hit = cache.read_checked(mine.name, {"params": pj, "replicas": int(replicas)}, folder, resim,
                             what="DSMC heat-flux entry")
    if hit is not None:
        return {**hit, "cached": True}
    if only_cached:
        return None
    if report:
        report(f"DSMC heat flux: {params.model.upper()} d={params.d} alpha={params.alpha:g} ({replicas} replicas of "
               f"N = {params.particles})")
    part = mine.with_name(mine.stem + ".partial.npz")
    r = measure_heat(params, replicas=replicas, seed=params.seed, checkpoint=part, progress=report)
    det = {k: {kk: float(vv) for kk, vv in v.items() if kk != "weights"} for k, v in r["details"].items()}
    body = {"sim_version": SIM_VERSION, "heat_version": HEAT_VERSION, "params": pj, "replicas": int(replicas),
            "kappa": r["kappa"], "kappa_err": r["kappa_err"], "kappa_theory": r["kappa_theory"],
            "mu": r["mu"], "mu_err": r["mu_err"], "mu_theory": r["mu_theory"],
            "z_kappa": (r["kappa"] - r["kappa_theory"]) / r["kappa_err"],
            "z_mu": (r["mu"] - r["mu_theory"]) / r["mu_err"], "eD": r["eD"], "eD_err": r["eD_err"],
            "eD_theory": r["eD_theory"], "z_eD": (r["eD"] - r["eD_theory"]) / r["eD_err"], "xi_reached": r["xi_reached"],
            "collisions": r["collisions"], "wall_s": r["wall_s"], "details": det,
            "t": [float(x) for x in r["t"]], "P_A": [float(x) for x in r["PA"].mean(0)],
            "P_B": [float(x) for x in r["PB"].mean(0)], "P_D": [float(x) for x in r["PD"].mean(0)]}
    entry = cache.write_entry(mine, body)
    part.unlink(missing_ok=True)
    return {**entry, "cached": False}


def validation_points():
    """The issue-11 IMM validation set: d = 2, 3; alpha = 0.2, 0.5, 0.8; xi*_s = 0.62, 1; beta = q = 1/2
    (12 points), plus q = 0 at (d = 3, alpha = 0.5, xi*_s = 1) and (d = 2, alpha = 0.2, xi*_s = 0.62);
    N = 10^5, seeds 31, 32, ... (one per point)."""
    pts = [(d, a, xi, 0.5) for d in (2, 3) for a in (0.2, 0.5, 0.8) for xi in (0.62, 1.0)]
    pts += [(3, 0.5, 1.0, 0.0), (2, 0.2, 0.62, 0.0)]
    return [SimParams("imm", d, a, xi, 0.5, q, particles=100_000, seed=31 + i) for i, (d, a, xi, q) in enumerate(pts)]


def z_rule(z):
    """The calibrated rule of the a2 validation (claims C13): every |z| < 3 and mean z^2 < 2.2."""
    z = np.asarray(z, float)
    return bool(np.all(np.abs(z) < 3) and np.mean(z**2) < 2.2)


def _heat_worker(args):
    p, folder, resim = args
    return cached_heat(p, folder=folder, resim=resim)["cached"]


def cached_heat_many(points, folder=None, resim=False, workers=None, report=None):
    """:func:`cached_heat` for every point not yet cached (each point once, however many scenes ask),
    ``workers`` processes at a time (default: 1; at most the number of cores and of points)."""
    import os
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context
    todo, seen = [], set()
    for p in points:
        k = heat_key(p, DEFAULT_REPLICAS)
        if k in seen:
            continue
        seen.add(k)
        if resim or cached_heat(p, folder=folder, only_cached=True) is None:
            todo.append(p)
    if not todo:
        return 0
    w = max(1, min(int(workers or 1), len(todo), os.cpu_count() or 1))
    if report:
        report(f"DSMC heat flux: {len(todo)} points to run ({DEFAULT_REPLICAS} replicas each, about 45 s per point "
               f"at N = 1e5), {w} at a time")
    if w == 1:
        for p in todo:
            cached_heat(p, folder=folder, resim=resim, report=report)
        return len(todo)
    with ProcessPoolExecutor(w, mp_context=get_context("fork")) as ex:
        list(ex.map(_heat_worker, [(p, folder, resim) for p in todo]))
    return len(todo)
