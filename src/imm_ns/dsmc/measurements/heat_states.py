"""The prepared states of the heat-flux measurement (docs/dsmc_heatflux.md): populations of the same gas at
T = 1 (the steady sample, the normal solution captured on its way down through T = e^delta, e^2delta,
steady states at xi*_s e^(+-delta_s)), coupled site by site and mixed into f0 + eps X (X = A, B, D),
and the relaxation of +eps and -eps states with common random numbers. One :func:`replica` gives the
relaxation functions P_A(s), P_B(s) and the <v^4> relaxation of D of one replica.

Every gas here is a :class:`~imm_ns.dsmc.gas.Gas` with ``crn`` (the same random numbers on every attempt,
accepted or not); long loops look at the stop flag (:func:`~imm_ns.dsmc.stop.check_stop`), so a stop
abandons the replica, which is rerun whole (it is deterministic) on resume.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from imm_ns.dsmc.params import collision_frequency, theory, thermostat
from imm_ns.dsmc.stop import check_stop
from imm_ns.dsmc.measurements.heat_theory import shape_weights, theta_q


class Relaxing:
    """A crn gas measured after every advance: T, <v^4> and the heat flux qx (``Gas.flux``: the mean of
    the stored velocities removed, then the conditional moments at t), in O(1) from the event loop's
    running sums (``tally`` "flux", "q" or "m4": T and both or one of the two, or "T": T alone, m4 and qx NaN;
    with drag only: the same numbers as the pass over N, to rounding), or by that pass (``tally`` None, and
    without drag: cheaper where measurements are rare)."""

    def __init__(self, p, v, seed, bath_of=None, tally=None, flux=True, state=None):
        from imm_ns.dsmc.gas import Gas      # numba: imported where a gas is made, not by a cache lookup
        self.g = Gas(p, seed, v=v, crn=True, bath_of=bath_of, tally=tally, state=state)
        self.flux = flux
        self.measure()

    def measure(self):
        """T, <v^4> and qx now (``flux`` False: T alone, by the cheaper Gas.temperature; m4, qx NaN)."""
        if self.flux:
            self.T, self.m4, self.qx = self.g.flux()
        else:
            self.T, self.m4, self.qx = self.g.temperature(), math.nan, math.nan

    @property
    def t(self):
        return self.g.t

    @property
    def collisions(self):
        return self.g.collisions

    def schedule(self, T):
        """The attempt rate at temperature T (units of nu_s = 1 time)."""
        return self.g.schedule(T)[0]

    def advance(self, duration, T=None, rate=None):
        """Advance by about ``duration`` (units 1/nu_s) at the attempt rate of temperature T (default:
        the last measured one) or the given ``rate``; then measure. Returns the new time."""
        rate = self.schedule(self.T if T is None else T) if rate is None else rate
        self.g.chunk(rate, max(1, int(round(rate * duration))))
        self.measure()
        return self.g.t

    def velocities(self):
        return self.g.velocities()


def advance_pair(a, b, duration, rate):
    """``a.advance(duration, rate=rate)`` and ``b.advance(duration, rate=rate)`` in one pass of the event
    loop (:func:`~imm_ns.dsmc.gas.chunk_pair`: the same numbers), then both measured."""
    from imm_ns.dsmc.gas import chunk_pair
    chunk_pair(a.g, b.g, rate, max(1, int(round(rate * duration))))
    a.measure()
    b.measure()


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
    g = Relaxing(p, v * math.sqrt(T0 / float(np.mean(v * v))), seed, tally="T", flux=False)
    nu_T = collision_frequency(p.model, p.d, p.q, T_target)
    while (g.T - T_target) * gap > 0:
        check_stop()
        if g.t > t_max:
            raise RuntimeError(f"capture: T = {g.T:.5g} did not cross {T_target:g} within t = {t_max:g}")
        g.advance(dt * nu_T / collision_frequency(p.model, p.d, p.q, max(g.T, 1e-12)))
    w = g.velocities()
    return w * math.sqrt(T_target / float(np.mean(_sq(w)) / p.d)), g.t, g.collisions


GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _sq(v):
    """|v_i|^2 per row, summed over the components in order (the numbers of np.sum(v * v, axis=1), without
    its (n, d) temporary and slow short-axis reduction)."""
    out = v[:, 0] * v[:, 0]
    for c in range(1, v.shape[1]):
        out += v[:, c] * v[:, c]
    return out


class Coupling:
    """:func:`couple` with the reference ``ref`` fixed: its speed ranks are computed once for all the
    populations coupled to it (the same numbers as ``couple``). The sorts are kernel.radix_argsort and
    radix_sort: NumPy's stable argsort and sort, about twice as fast."""

    def __init__(self, ref):
        from imm_ns.dsmc import kernel
        r_ref = np.sqrt(_sq(ref))
        self.order = kernel.radix_argsort(r_ref)
        self.ref = np.ascontiguousarray(ref[self.order])
        rr = r_ref[self.order]
        self.r = np.where(rr > 0, rr, 1.0)

    def __call__(self, other, out=None):
        from imm_ns.dsmc import kernel
        r_o = kernel.radix_sort(np.sqrt(_sq(other)))
        out = np.empty_like(self.ref) if out is None else out
        kernel.couple_scatter(out, self.order, self.ref, self.r, r_o)     # out[order] = ref * (r_o / r)
        return out


def couple(ref, other):
    """``other``'s speeds given, rank for rank, to the directions of ``ref``'s particles: particle i of
    the result has the direction of ref[i] and the speed of ``other`` of the same rank as |ref[i]|.
    Both are isotropic samples, so the result is a sample of ``other``'s distribution (its speeds,
    with directions independent of them), now paired with ``ref`` particle by particle: reflections
    drawn with common uniforms for a pair then cost noise only through the pair's speed difference.
    (:class:`Coupling`; version 6 computed the same numbers with np.argsort and np.sort.)"""
    return Coupling(ref)(other)


def spread_uniforms(vx, rng):
    """One uniform per particle, each uniform on [0, 1) (one random offset), but spread evenly among
    particles of similar v_x: the k-th particle in v_x order gets frac(U + k g), g the golden ratio
    conjugate. The reflections drawn with them then realize the density g (1 + s) with far less noise
    in every v_x window than independent uniforms would (the expectation is the same)."""
    from imm_ns.dsmc import kernel
    order = kernel.radix_argsort(np.ascontiguousarray(vx, dtype=np.float64))     # np.argsort(vx, kind="stable")
    u = np.empty(len(vx))
    u[order] = np.mod(rng.random() + GOLDEN * np.arange(len(vx)), 1.0)
    return u


def relax_pair(p, v_pos, v_neg, seed, t_end, dt, tally="flux"):
    """P(s) = (q+(s) - q-(s)) / 2 at s = 0, dt, ..., t_end (units 1/nu_s) of the two states relaxing
    under the ordinary dynamics with common random numbers (the same streams; the attempt rate of
    both follows their mean temperature). Divided by eps by the caller. ``v_pos``, ``v_neg``: velocities,
    or (n, d+1) particle states (gas.particle_state) whose velocity columns hold them, taken over. ``tally``:
    the gases' running sums (Gas): "flux" both P and the <v^4> differences, "q" P alone, "m4" the <v^4>
    differences alone (the other NaN; the same numbers, fewer sums kept per attempt)."""
    own = v_pos.shape[1] == p.d + 1
    a, b = (Relaxing(p, None if own else v, seed, tally=tally, state=v if own else None) for v in (v_pos, v_neg))
    out = [(a.qx - b.qx) / 2]
    m4 = [(a.m4 - b.m4) / 2]
    times = [0.0]
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    n_steps = int(round(t_end / dt))
    for _ in range(n_steps):
        check_stop()
        T = (a.T + b.T) / 2
        ra, rb = a.schedule(T), b.schedule(T)
        rate = max(ra, rb)                             # IHS: the larger majorant serves both
        a.g.gmax = b.g.gmax = max(a.g.gmax, b.g.gmax)
        advance_pair(a, b, dt / nu, rate)                # a.advance(dt / nu, rate=rate), then b's
        out.append((a.qx - b.qx) / 2)
        m4.append((a.m4 - b.m4) / 2)
        times.append(nu * (a.t + b.t) / 2)
    coll = a.collisions + b.collisions
    return np.array(times), np.array(out), coll, np.array(m4)


def steady_base(p, seed, t_warm=8.0):
    """Velocities of one steady-state sample of N particles: a run from a Maxwellian (PCG64([seed, 7])),
    warmed for t_warm (units 1/nu_s; the slowest even mode, the temperature, decays at rate lam ~ 1).
    Returns (velocities, collisions). Each replica has its own (independent) base."""
    rng = np.random.Generator(np.random.PCG64([seed, 7]))
    v = rng.standard_normal((p.particles, p.d))
    g = Relaxing(p, v - v.mean(axis=0), seed, flux=False)
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    while g.t * nu < t_warm:
        check_stop()
        g.advance(0.5 / nu, T=g.T)
    return g.velocities(), g.collisions


def steady_shape(p, v, seed, xi, t_relax=5.0):
    """Velocities of a steady state of the parameters ``p`` but xi*_s = ``xi`` (its own bath, T_s = 1),
    relaxed for t_relax from the sample ``v``, rescaled to T = 1 exactly. Returns (velocities, collisions)."""
    g = Relaxing(p, v, seed, bath_of=replace(p, xi=float(xi)), flux=False)
    nu = collision_frequency(p.model, p.d, p.q, 1.0)
    while g.t * nu < t_relax:
        check_stop()
        g.advance(0.5 / nu)
    w = g.velocities()
    return w / math.sqrt(float(np.mean(_sq(w)) / p.d)), g.collisions


def typed_state(types, w, c, eps, reflect, u, u2, stretch=0.0, iso=False, out=None):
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
    difference) or where a reflection differs. ``types``: a list of (m, d) arrays or one (K, m, d) array.
    One compiled pass over the sites (kernel.typed_sites: the numbers of the NumPy form of version 6).
    ``out``: an (m, d) array (or view, e.g. the velocity columns of a particle state) to write into."""
    from imm_ns.dsmc import kernel
    pops = types if isinstance(types, np.ndarray) and types.ndim == 3 else np.stack(types)
    pops = np.ascontiguousarray(pops, dtype=np.float64)
    K, m, d = pops.shape
    out = np.empty((m, d)) if out is None else out
    pmin = kernel.typed_sites(pops, K, np.asarray(w, dtype=np.float64), np.asarray(c, dtype=np.float64), float(eps),
                              float(reflect), np.ascontiguousarray(u, dtype=np.float64),
                              np.ascontiguousarray(u2, dtype=np.float64), float(stretch), bool(iso), out)
    if pmin < 0:
        raise ValueError(f"type probabilities below 0: eps {eps:g} too large for coefficients {c}")
    return out


def normal_populations(p, base, seed, delta=0.1, start=60.0, out=None):
    """The populations of a replica on the normal solution, all at T = 1 and coupled site by site: out[0] = g0,
    the steady sample ``base`` rescaled to T = 1 exactly; out[k] = h_k (k = 1, 2), the normal solution captured
    on its way down at T = e^{k delta} (capture seeds 16 ``seed`` + k, from 1 + ``start`` (T - 1)), rescaled to
    T = 1 and coupled to g0. ``out``: an array (>= 3, N, d) to fill (default a new (3, N, d) one). Used by
    :func:`replica` and by the zeta_slope measurement (the same populations). Returns (g0's
    :class:`Coupling`, the captures' collisions)."""
    out = np.empty((3, len(base), p.d)) if out is None else out
    out[0] = base / math.sqrt(float(np.mean(_sq(base))) / p.d)     # exactly T = 1, as every type
    cp = Coupling(out[0])                                          # g0's speed ranks, once
    coll = 0
    for k in (1, 2):
        w, _, c = capture(p, base, seed * 16 + k, T_target=math.exp(k * delta), start=start)
        cp(w * math.exp(-k * delta / 2), out=out[k])
        coll += c
    return cp, coll


def replica(p, base, seed, delta=0.1, delta_s=0.1, eps_types=0.004, eps_direct=0.04, t_end=2.5, dt=0.05,
            start=60.0, v_max=6.0, weights=None):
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
    |v_x| < v_max, raised to the largest |v_x| of g0 where a particle lies beyond (the overpopulated tails
    of IHS at the threshold: found as "type probabilities below 0" in one replica of 1e5 particles; where
    no particle lies beyond, the numbers are those of before). ``weights``: (b, h) of :func:`~.heat_theory.shape_weights` (computed if None).
    Returns (times, P_A, P_B, collisions, P_D), P per unit eps, times in units 1/nu_s."""
    from imm_ns.dsmc.gas import particle_state
    rng = np.random.Generator(np.random.PCG64([seed, 11]))
    n = p.particles
    xi = theory(p)[0]
    pops = np.empty((5, n, p.d))                            # g0, h1, h2, s+, s-: the types of every run
    cp, coll = normal_populations(p, base, seed, delta, start, out=pops)
    g0 = pops[0]
    v_max = max(v_max, float(np.max(np.abs(g0[:, 0]))) * (1 + 1e-12))
    b, h = shape_weights(p, delta, delta_s) if weights is None else weights
    if b != 0:
        sp, c1 = steady_shape(p, base, seed * 16 + 3, xi * math.exp(delta_s))
        sm, c2 = steady_shape(p, base, seed * 16 + 4, xi * math.exp(-delta_s))
        coll += c1 + c2
        cp(sp, out=pops[3])
        cp(sm, out=pops[4])
    else:                     # the threshold (no drag): b = 0, no steady state at another xi*_s is needed (or exists)
        pops[3] = pops[4] = g0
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
        "A_D": (pops[:1], *one, eps_direct, 0.5, 0.5),
        "A_S": (pops[:3], wA, cA, eA, 0.0, 0.0),
        "B_D": (pops[:1], *one, eps_direct, 1.0, 0.0),
        "B_S": (pops, wB, cB, eB, 0.0, 0.0),
        "D": (pops, wD, cD, eD, 0.0, 0.0),
    }
    P = {}
    grid = dt * np.arange(int(round(t_end / dt)) + 1)
    # the two particle states of a pair, written in place and taken over by the pair's gases; every pair
    # reuses them (the previous pair's gases are done with them): no fresh pages to fault in
    pair = [particle_state(n, p.d) for _ in range(2)]
    for k, (name, (types, ww, c, eps, refl, stretch)) in enumerate(runs.items()):
        for st, e in zip(pair, (eps, -eps)):
            typed_state(types, ww, c, e, refl, u, u2, stretch, iso=(name == "D"), out=st[:, : p.d])
        t, Pk, cc, M4 = relax_pair(p, *pair, seed * 16 + 9 + k, t_end, dt, tally="m4" if name == "D" else "q")
        # each pair's measurement times are its own (a chunk of attempts lasts a random time): interpolate
        # onto the common grid (found: using one pair's times for every pair and replica shifted late
        # samples by up to 0.035/nu, a run-wide error of ~3 % in kappa* that the jackknife cannot see)
        P[name] = np.interp(grid, t, (M4 if name == "D" else Pk) / eps)
        coll += cc
    return grid, P["A_D"] + P["A_S"], P["B_D"] + P["B_S"], coll, P["D"]


