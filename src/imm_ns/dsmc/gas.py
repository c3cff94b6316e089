"""A homogeneous driven gas of N particles advanced by the one event loop (:func:`kernel.exact_chunk`).

Every measurement kind steps a :class:`Gas`: the a2 runs and transients plainly, the shear-flow runs
with the compile-time option ``shear`` (the shear rate), the heat-flux relaxation runs with ``crn``
(common random numbers). The gas owns the particle state, the two random streams, the clock, the
collision bookkeeping and the IHS majorant; it knows nothing about files or stopping rules.

Particle state: ``s[p, :d]`` the velocity at the particle's own last event, ``s[p, d]`` its clock
(drag: G_p, see kernel.py; else t_p); with shear ``s[p, d + 1]`` = t_p and padding to a cache line.
"""
from __future__ import annotations

import json
import math

import numpy as np

from imm_ns.dsmc import kernel
from imm_ns.dsmc.params import collision_frequency, solid_angle, thermostat
from imm_ns.dsmc.rng import seed_state
from imm_ns.errors import CorruptEntry


def particle_state(n, d):
    """An (n, d+1) float array (velocity, clock per row) whose rows start on 64-byte boundaries
    when d = 3 (one cache line per particle)."""
    buf = np.empty(n * (d + 1) + 8)
    off = (-buf.ctypes.data % 64) // 8
    return buf[off: off + n * (d + 1)].reshape(n, d + 1)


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


TALLIES = (None, "T", "flux", "q", "m4")
SCALARS = ("t", "F", "gmax", "p_acc", "collisions", "attempts", "exceed")
TALLY_REBASE = 1e-3     # tally: the clocks rebased (and the sums recomputed) once F falls below


class Gas:
    """N particles, the bath of ``bath_of`` (default ``p``: the steady state of ``p`` at T_s = 1), and the
    streams seeded ``seed``. ``shear``: a shear rate a (uniform shear flow), else None. ``crn``: draw the
    same random numbers on every attempt, accepted or not (runs differenced with common random numbers).
    ``v``: initial velocities (copied; default: a Maxwellian at T = 1 from PCG64(seed), mean removed).
    ``state``: instead of ``v``, an (n, d+1) array from :func:`particle_state` whose velocity columns hold
    the initial velocities: used as the gas's own state (no copy; its clocks are set).
    ``tally``: None, "flux" or "T": keep the running moment sums of the kernel's ``sums`` option (drag
    required, no shear; ignored without drag), so that :meth:`flux` costs O(1): the same measurement as
    without, the mean of the stored velocities removed from every particle (lazily, through an offset)
    and the conditional moments at t (kernel.tally_measure); "T": the sums of T alone (a cheaper loop;
    <v^4> and the flux NaN); "q" / "m4": T and the flux / T and <v^4> (the other NaN): the same as "flux"
    except that a pair of gases (:func:`chunk_pair`) does not keep the unused quantity's sums (cheaper). Without
    drag (the threshold) there are no sums: every tally measures by the pass over N, both quantities."""

    def __init__(self, p, seed, v=None, shear=None, crn=False, bath_of=None, tally=None, state=None):
        self.p = p
        self.d = d = p.d
        self.gamma, self.xi2 = thermostat(p if bath_of is None else bath_of)
        self.shear = None if shear is None else float(shear)
        self.crn = bool(crn)
        self.dims = kernel.dims(d)
        self.rng = np.random.Generator(np.random.PCG64(seed))     # initial state; the split scheme's numbers
        self.st = seed_state(seed, 8)                                # the event loop's two streams
        own = state is not None                   # a prepared particle state (rows v, clock), taken over
        if own:
            if state.shape != (len(state), d + 1) or state.dtype != np.float64 or v is not None or shear is not None:
                raise ValueError("state: a particle_state array of the gas's d, without v or shear")
            v = state[:, :d]
        fresh = v is None
        if fresh:
            v = self.rng.standard_normal((p.particles, d))           # Maxwellian at T = 1
        n = len(v)
        self.n = n
        self.s = state if own else (particle_state(n, d) if self.shear is None else shear_state(n, d))
        clock = 1.0 if self.gamma > 0 else 0.0                       # every clock at t = 0
        if tally not in TALLIES:
            raise ValueError(f"tally: None, 'T', 'flux', 'q' or 'm4'; got {tally!r}")
        self.tally = tally
        self.sums = None
        self.stale = False                       # tally: the sums recomputed before their next use
        loaded = False
        if fresh or self.shear is not None or v.dtype != np.float64 or v.ndim != 2:
            self.s[:, :d] = v - v.mean(axis=0) if fresh else v
            self.s[:, d] = clock
        else:                                                        # the same copy in one compiled pass
            if tally is not None and self.gamma > 0:                 # with the running sums
                self.sums = np.zeros(kernel.tally_size(d))
                kernel.load_state(self.s, self.dims, v, clock, self.sums, tally != "T")
                loaded = True
            else:
                kernel.load_state(self.s, self.dims, v, clock)
        if self.shear is not None:
            self.s[:, d + 1] = 0.0
        self.t, self.F = 0.0, 1.0
        # IMM never uses g_max: the heat-flux (crn) gases skip the mean of v^2 there (its pass over N)
        skip = fresh or (self.crn and p.model != "ihs")
        self.gmax = 5.0 * math.sqrt(2.0 if skip else 2.0 * max(1.0, float(np.mean(v * v))))
        self.p_acc = 0.3
        self.collisions = self.attempts = self.exceed = 0
        if tally is not None and self.gamma > 0 and self.shear is None and not loaded:
            self.sums = np.zeros(kernel.tally_size(d))
            kernel.tally_rebase(self.s, self.dims, 1.0, self.sums)

    @property
    def thermo(self):
        return self.gamma > 0 or self.xi2 > 0

    @property
    def v(self):
        """Velocities at each particle's last event (a view of the state)."""
        return self.s[:, : self.d]

    # --- the chunk --------------------------------------------------------------------------
    def schedule(self, T, attempts=None):
        """(attempt rate, attempts) of the next chunk at temperature T. IMM: rate n nu(T)/2, n attempts (or
        ``attempts``); IHS: the majorant rate n/2 Omega_d h g_max with g_max raised to 5 sqrt(2T) (kept
        higher once exceeded), n/p_acc attempts."""
        p, n, d = self.p, self.n, self.d
        if p.model == "imm":
            return n * collision_frequency("imm", d, p.q, T) / 2, (n if attempts is None else int(attempts))
        self.gmax = max(5.0 * math.sqrt(2.0 * T), self.gmax if self.exceed else 0.0)
        h = math.gamma(d / 2) / (2 * math.sqrt(math.pi) * math.gamma((d + 1) / 2))
        return n / 2 * solid_angle(d) * h * self.gmax, max(1, int(n / self.p_acc))

    def chunk(self, rate, k):
        """k attempts of the event loop at the attempt rate ``rate``, booked (IHS: the acceptance estimate,
        and g_max raised past the largest |g| seen if it was exceeded)."""
        p = self.p
        ihs = p.model == "ihs"
        if self.sums is not None:
            if self.F < TALLY_REBASE or self.stale:
                self.rebase()
            out = kernel.exact_chunk(self.s, self.dims, self.t, self.F, rate, k, self.st, p.alpha, self.gamma,
                                     self.xi2, ihs, self.gmax, None, True if self.crn else None, self.sums,
                                     True if self.tally == "T" else None)
        elif self.crn:
            out = kernel.exact_chunk(self.s, self.dims, self.t, self.F, rate, k, self.st, p.alpha, self.gamma,
                                     self.xi2, ihs, self.gmax, None, True)
        elif self.shear is not None:
            out = kernel.exact_chunk(self.s, self.dims, self.t, self.F, rate, k, self.st, p.alpha, self.gamma,
                                     self.xi2, ihs, self.gmax, self.shear)
        else:
            out = kernel.exact_chunk(self.s, self.dims, self.t, self.F, rate, k, self.st, p.alpha, self.gamma,
                                     self.xi2, ihs, self.gmax)
        self.t, self.F, coll, exc, gseen = out
        self._count(k, coll, exc, gseen, ihs)

    def _count(self, k, coll, exc, gseen, ihs):
        """The bookkeeping of ``k`` attempts: counters, and for IHS the acceptance and the majorant g_max
        raised past the largest |g| seen if it was exceeded."""
        self.collisions += coll
        self.attempts += k
        self.exceed += exc
        if ihs:
            self.p_acc = max(0.05, coll / k)
            if exc:
                self.gmax = max(self.gmax, 1.1 * gseen)

    def gap(self, rate):
        """Move on to a random instant after the last attempt (one more exponential waiting time)."""
        dt = kernel.exponentials(self.st, 1)[0] / rate
        self.t = self.t + dt
        self.F *= math.exp(-self.gamma * dt)

    def split_steps(self, T, dt):
        """The naive split scheme (IMM baseline): about 1/nu(T) of time in steps dt (units 1/nu_s)."""
        p, rng, n, d = self.p, self.rng, self.n, self.d
        nu = collision_frequency(p.model, d, p.q, T)
        steps = max(1, int(round(1.0 / (nu * dt))))
        for _ in range(steps):
            m = rng.poisson(n * nu * dt / 2)
            kernel.split_step(self.v, dt, m, rng.integers(0, n, m), rng.integers(0, n - 1, m),
                              rng.standard_normal((m, d)), rng.standard_normal((n, d)), p.alpha, self.gamma, self.xi2)
            self.collisions += m
            self.attempts += m
        self.t += steps * dt

    # --- measurements (expectations given the stored state: no particle moved, no number drawn) -----
    def moments(self, sync=None):
        """(T, <v^4>) at the current time (``sync`` False: the velocities as stored, split scheme)."""
        if self.thermo if sync is None else sync:
            T, m4 = kernel.conditional_moments(self.s, self.dims, self.t, self.F, self.gamma, self.xi2)
            self.F = 1.0                                              # the clocks were rebased to t
        else:
            T, m4 = kernel.conditional_moments(self.s, self.dims, 0.0, 1.0, 0.0, 0.0)
        return T, m4

    def stress(self):
        """(T, P_xy, P_xx, P_yy) at the current time, shear flow (n = 1)."""
        out = kernel.conditional_stress(self.s, self.dims, self.t, self.F, self.gamma, self.xi2, self.shear)
        self.F = 1.0
        return out

    def flux(self):
        """(T, <v^4>, heat flux <|v|^2 v_x / 2>) at the current time (the mean of the stored velocities
        removed first). With ``tally``: in O(1) from the running sums (the clocks are not rebased)."""
        if self.sums is not None:
            if self.stale:
                self.rebase()
            T, m4, qx = kernel.tally_measure(self.sums, self.dims, self.n, self.F, self.gamma, self.xi2, self.tally != "T")
            return T, (math.nan if self.tally == "q" else m4), (math.nan if self.tally == "m4" else qx)
        out = kernel.conditional_flux(self.s, self.dims, self.t, self.F, self.gamma, self.xi2)
        self.F = 1.0
        return out

    def temperature(self):
        """The T of :meth:`flux` alone (the same number and the same changes to the state; cheaper)."""
        if self.sums is not None:
            if self.stale:
                self.rebase()
            return kernel.tally_measure(self.sums, self.dims, self.n, self.F, self.gamma, self.xi2, False)[0] \
                if self.tally == "T" else self.flux()[0]
        T = kernel.conditional_T(self.s, self.dims, self.t, self.F, self.gamma, self.xi2)
        self.F = 1.0
        return T

    def velocities(self):
        """A copy of the velocities of all particles at the current time (every particle moved there with
        the exact OU transition, noise from the first stream; the mean removed)."""
        if self.sums is not None:
            self.rebase()                                             # the offset applied, F = 1
        kernel.sync_state(self.s, self.dims, self.t, self.F, self.gamma, self.xi2, self.st)
        self.F = 1.0
        self.stale = self.sums is not None                           # the sums recomputed if the gas goes on
        return self.s[:, : self.d].copy()

    def rebase(self):
        """Move the clocks' reference to now (G_p *= F, F = 1); with ``tally`` the offset is applied to the
        state and the sums recomputed from scratch (one pass over N)."""
        if self.sums is not None:
            kernel.tally_rebase(self.s, self.dims, self.F, self.sums)
            self.stale = False
        elif self.gamma > 0:
            kernel.rebase_clocks(self.s, self.F)
        self.F = 1.0

    def warmup(self):
        """Compile (or load from numba's cache) the kernels this gas calls, on a 4-particle copy."""
        g = object.__new__(Gas)
        g.__dict__.update(self.__dict__)
        g.s = self.s[:4].copy()
        g.st = self.st.copy()
        g.n = 4
        if self.sums is not None:
            g.sums = self.sums.copy()
            kernel.tally_rebase(g.s, g.dims, 1.0, g.sums)
        g.rng = np.random.Generator(np.random.PCG64(0))
        g.chunk(1.0, 1)
        kernel.exponentials(g.st, 1)
        if self.shear is not None:
            g.stress()
        elif self.crn:
            g.flux()
            g.velocities()
        else:
            g.moments()

    # --- checkpoint --------------------------------------------------------------------------
    def arrays(self, prefix=""):
        out = {prefix + "s": np.ascontiguousarray(self.s), prefix + "st": np.asarray(self.st, dtype=np.uint64),
               prefix + "gas": np.array([float(getattr(self, k)) for k in SCALARS]),
               prefix + "rng": np.array(json.dumps(self.rng.bit_generator.state))}
        if self.sums is not None:
            if self.stale:
                self.rebase()
            out[prefix + "sums"] = self.sums.copy()
            out[prefix + "tally"] = np.array(str(self.tally))     # "q", "m4": some sums not kept (stale)
        return out

    def restore(self, arrays, prefix=""):
        """Load the state saved by :meth:`arrays`, checking shapes, types and ranges (CorruptEntry)."""
        s, st, sc = arrays[prefix + "s"], arrays[prefix + "st"], arrays[prefix + "gas"]
        if s.shape != self.s.shape or s.dtype != np.float64 or st.shape != (8,) or st.dtype != np.uint64:
            raise CorruptEntry(f"particle state of shape {s.shape}, {s.dtype}; expected {self.s.shape}")
        if sc.shape != (len(SCALARS),) or sc.dtype != np.float64 or not np.all(np.isfinite(sc)):
            raise CorruptEntry("gas scalars of the wrong shape or not finite")
        if not np.all(np.isfinite(s)):
            raise CorruptEntry("non-finite particle state")
        t, F, gmax, p_acc, coll, att, exc = sc
        if not (t >= 0 and F > 0 and gmax > 0 and 0 < p_acc <= 1 and 0 <= coll <= att and exc >= 0):
            raise CorruptEntry("counters or clocks out of range")
        try:
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = json.loads(str(arrays[prefix + "rng"]))
        except (ValueError, TypeError, KeyError) as exc_:
            raise CorruptEntry(f"bad generator state ({exc_})") from None
        self.s[...] = s
        self.st = st.copy()
        self.t, self.F, self.gmax, self.p_acc = float(t), float(F), float(gmax), float(p_acc)
        self.collisions, self.attempts, self.exceed = int(coll), int(att), int(exc)
        self.rng = rng
        if self.sums is not None:                                     # the running sums as saved (exact resume)
            sums = arrays.get(prefix + "sums")
            if sums is None or sums.shape != self.sums.shape or sums.dtype != np.float64 or not np.all(np.isfinite(sums)):
                raise CorruptEntry("running moment sums missing or malformed")
            tally = arrays.get(prefix + "tally")
            if tally is not None and str(tally) != str(self.tally):
                raise CorruptEntry(f"running sums of tally {str(tally)!r}, not {self.tally!r}")
            self.sums[...] = sums
            self.stale = False


def chunk_pair(a, b, rate, k):
    """``a.chunk(rate, k)`` and ``b.chunk(rate, k)`` for two gases that draw the same random numbers (the
    +eps and -eps states of a heat-flux pair: crn, the same ``tally`` "flux", "q" or "m4", the same streams, clock, F and
    g_max): one pass of kernel.pair_chunk, each number drawn once for both -- the same states, clocks,
    streams and counters as the two calls (which are made instead when the gases do not qualify)."""
    same = (a.sums is not None and b.sums is not None and a.tally == b.tally and a.tally in ("flux", "q", "m4")
            and a.crn and b.crn
            and a.n == b.n and a.t == b.t and a.F == b.F and a.gmax == b.gmax and a.p == b.p
            and a.gamma == b.gamma and a.xi2 == b.xi2 and np.array_equal(a.st, b.st))
    if not same:
        a.chunk(rate, k)
        b.chunk(rate, k)
        return
    for g in (a, b):
        if g.F < TALLY_REBASE or g.stale:
            g.rebase()
    p = a.p
    ihs = p.model == "ihs"
    t, F, ca, cb, ea, eb, ga, gb = kernel.pair_chunk(a.s, b.s, a.dims, a.t, a.F, rate, k, a.st, p.alpha, a.gamma,
                                                     a.xi2, ihs, a.gmax, a.sums, b.sums,
                                                     True if a.tally == "m4" else None, True if a.tally == "q" else None)
    b.st[:] = a.st
    for g, coll, exc, gseen in ((a, ca, ea, ga), (b, cb, eb, gb)):
        g.t, g.F = t, F
        g._count(k, coll, exc, gseen, ihs)
