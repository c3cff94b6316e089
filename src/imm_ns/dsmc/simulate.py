"""DSMC of the homogeneous driven Boltzmann equation (3.1) for IMM and IHS: setup, run, estimate.

Units: m = 1, and the steady temperature is targeted at T_s = 1. IMM: nu(T) = T^q (A n = 1).
IHS: n sigma^{d-1} = 1, so nu(T) = (d+2) nu_0 / 2 = 2 Omega_d sqrt(T) / sqrt(pi) (Eqs. 2.12.2-2.12.3),
the frequency that reduces xi*_s, gamma*_s and zeta*_s. The thermostat is chosen so that the
theory's steady state at T_s = 1 has the requested xi*_s and gamma*_s = (xi*_s - zeta*_s)/2:
xi_b^2 = xi*_s nu_s, gamma_b = gamma*_s nu_s. For IMM this is exact; for IHS zeta*_s is only known
approximately (b6), T_s settles slightly away from 1, and the xi*_s reached, xi_b^2/(T_s nu(T_s)),
is measured and reported.

Measurement: after every chunk of about two collisions per particle, at a random instant t between
attempts, the moments <|v|^2> and <|v|^4> at t are taken as their expectation given each
particle's stored velocity and the exact OU transition since its last event (no particle is
moved and no random number is drawn: an unbiased, lower-variance estimate); the mean velocity is
removed first (the thermostat's noise would otherwise let the total momentum random-walk).
T = <v^2>/d and a2 = <v^4>/(d(d+2)T^2) - 1 are recorded.
The relaxation is cut by MSER-5 (not guessed); the standard error comes from batch means over
20 batches of at least 50 samples each, which accounts for time correlation once the batches are
longer than it. Measured (benchmarks/dsmc_replicas.py): besides a lag-1 correlation of ~0.05, the
a2 series has a weak tail of correlations that brings the effective correlation time to ~1.3
samples; batches of 10-20 samples underestimated the error by 5-10 %, batches of 100 do not.
Below 1000 post-relaxation samples a run reports its mean but no error (inf).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from imm_ns.models import ihs, imm
from imm_ns.errors import InputError
from imm_ns.models.state import THRESHOLD, check_model
from imm_ns.dsmc.rng import seed_state

SIM_VERSION = "5"
SCHEMES = ("exact", "split")
BATCHES = 20
MIN_BATCH = 50                   # samples per batch at least: shorter batches miss a weak, long correlation tail
MIN_TAIL = BATCHES * MIN_BATCH

_STOP = threading.Event()


class Interrupted(KeyboardInterrupt):
    """A run stopped on request (Ctrl-C, SIGTERM) after saving its checkpoint."""


def request_stop(*_):
    """Ask every running :class:`Simulation` of this process to checkpoint and stop after its
    current chunk (a few milliseconds): usable as a signal handler."""
    _STOP.set()


def clear_stop():
    _STOP.clear()


def stop_requested():
    return _STOP.is_set()


@dataclass(frozen=True)
class SimParams:
    model: str
    d: int
    alpha: float
    xi: object = 0.62            # number or 'threshold'
    beta: float = 0.5
    q: float = 0.5
    particles: int = 20_000
    seed: int = 0
    scheme: str = "exact"
    dt: float | None = None      # split scheme only, in units of 1/nu_s

    def key(self, **stopping):
        blob = json.dumps({"v": SIM_VERSION, **asdict(self), **stopping}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


MIN_PARTICLES = 1000             # the O(1/N) bias of a2 (about -0.2/N) is then below 2e-4
MAX_PARTICLES = 20_000_000       # about 2 GB at its peak (d = 3): several fit a 24 GB machine
MAX_Q = 4.0                      # nu ~ T^q: beyond, T^q of the fluctuating temperature overflows
DT_RANGE = (1e-4, 1.0)           # split scheme, units of 1/nu_s: below 1e-4 a run needs 1e4 steps per chunk
MAX_SEED = 2**63 - 1


def check_sim_params(p, where=None):
    """Validate one DSMC point; errors name ``--option`` (command line) or ``<where>.key`` (a config)."""
    def at(key):
        return f"--{key}" if where is None else f"{where}.{key}"
    check_model(p.model, at("model"))
    if p.d < 2:
        raise InputError(f"{at('d')}: expected an integer >= 2, got {p.d}")
    if not 0 <= p.alpha <= 1:
        raise InputError(f"{at('alpha')}: alpha must lie in [0, 1], got {p.alpha:g}")
    if not MIN_PARTICLES <= p.particles <= MAX_PARTICLES:
        raise InputError(f"{at('particles')}: expected an integer in [{MIN_PARTICLES}, {MAX_PARTICLES:.0e}] (fewer "
                         f"particles bias a2 by about -0.2/N; more do not fit in memory), got {p.particles:g}")
    if not 0 <= p.seed <= MAX_SEED:
        raise InputError(f"{at('seed')}: expected an integer in [0, 2**63 - 1], got {p.seed}")
    if p.scheme not in SCHEMES:
        raise InputError(f"{at('scheme')}: unknown scheme {p.scheme!r}; allowed: {', '.join(SCHEMES)}")
    if p.scheme == "split":
        if p.model != "imm" or p.dt is None:
            raise InputError(f"{at('scheme')} split: IMM only, and needs --dt (allowed: {DT_RANGE[0]:g} to "
                             f"{DT_RANGE[1]:g}, units of 1/nu_s)")
        if not DT_RANGE[0] <= p.dt <= DT_RANGE[1]:
            raise InputError(f"{at('dt')}: expected a time step in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] (units of "
                             f"1/nu_s), got {p.dt:g}")
    elif p.dt is not None:
        raise InputError(f"{at('dt')}: a time step is used by the split scheme only; allowed: --dt with "
                         f"--scheme split, or no --dt")
    if p.beta < 0:
        raise InputError(f"{at('beta')}: expected a number >= 0, got {p.beta:g}")
    if not 0 <= p.q <= MAX_Q:
        raise InputError(f"{at('q')}: expected a number in [0, {MAX_Q:g}] for the DSMC, got {p.q:g}")
    if p.model == "ihs" and p.q != 0.5:
        raise InputError(f"{at('q')}: inelastic hard spheres have q = 1/2 fixed, got {p.q:g}")
    if p.xi != THRESHOLD and p.beta == 0:
        raise InputError(f"{at('xi')}: beta = 0 (stochastic thermostat) fixes xi*_s = zeta*_s; use --xi threshold")
    return p


def particle_state(n, d):
    """An (n, d+1) float array (velocity, clock per row) whose rows start on 64-byte boundaries
    when d = 3 (one cache line per particle)."""
    buf = np.empty(n * (d + 1) + 8)
    off = (-buf.ctypes.data % 64) // 8
    return buf[off: off + n * (d + 1)].reshape(n, d + 1)


def solid_angle(d):
    """Omega_d = 2 pi^{d/2} / Gamma(d/2), the total solid angle in d dimensions (below Eq. 2.2)."""
    return 2 * math.pi ** (d / 2) / math.gamma(d / 2)


def collision_frequency(model, d, q, T):
    """nu(T) in simulation units: IMM T^q; IHS 2 Omega_d sqrt(T)/sqrt(pi) (Eq. 2.12.2)."""
    if model == "imm":
        return T**q
    return 2 * solid_angle(d) * math.sqrt(T) / math.sqrt(math.pi)


def theory(p):
    """(xi*_s target, zeta*_s, a2 theory) for the parameters."""
    if p.model == "imm":
        z = float(imm.cooling_rate(p.alpha, p.d))
        xi = z if p.xi == THRESHOLD else float(p.xi)
        return xi, z, float(imm.kurtosis_steady(p.alpha, p.d, xi))
    if p.xi == THRESHOLD:
        xi = float(ihs.threshold_noise(p.alpha, p.d))
        return xi, xi, float(ihs.kurtosis_threshold(p.alpha, p.d))
    xi = float(p.xi)
    a2 = float(ihs.kurtosis_steady(p.alpha, p.d, xi))
    return xi, float(ihs.cooling_rate(p.alpha, p.d, a2)), a2


def thermostat(p):
    """(gamma_b, xi_b^2) giving the theory's steady state at T_s = 1."""
    xi, z, _ = theory(p)
    if xi < z * (1 - 1e-12):
        raise InputError(f"--xi: no steady state: xi*_s = {xi:g} is below the threshold zeta*_s = {z:g}; "
                         f"allowed: xi*_s >= {z:g}, or 'threshold'")
    nu_s = collision_frequency(p.model, p.d, p.q, 1.0)
    gamma_star = 0.0 if (p.xi == THRESHOLD or p.beta == 0) else (xi - z) / 2
    return gamma_star * nu_s, xi * nu_s


def mser5(y):
    """MSER-5 truncation point (in samples) of the series y: the cut k (over batch means of 5) that
    minimizes the squared standard error of the remaining tail, searched over the first half."""
    y = np.asarray(y, float)
    b = len(y) // 5
    if b < 10:
        return len(y)
    m = y[: 5 * b].reshape(b, 5).mean(axis=1)
    s1 = np.cumsum(m[::-1])[::-1]                 # tail sums from k to the end
    s2 = np.cumsum((m * m)[::-1])[::-1]
    cnt = np.arange(b, 0, -1, dtype=float)
    var = s2 / cnt - (s1 / cnt) ** 2
    crit = var / cnt
    return 5 * int(np.argmin(crit[: b // 2]))


def tau_int(y):
    """Integrated autocorrelation time (in samples) with Sokal's automatic window (c = 5)."""
    y = np.asarray(y, float) - np.mean(y)
    n = len(y)
    if n < 20 or not np.any(y):
        return float("nan")
    f = np.fft.rfft(y, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf /= acf[0]
    tau = 1.0
    for w in range(1, n):
        tau = 1 + 2 * acf[1: w + 1].sum()
        if w >= 5 * tau:
            break
    return float(tau)


def estimate(a2, T):
    """Relaxation cut and batch-mean estimate of a2 and T: dict (err = inf when too short)."""
    a2, T = np.asarray(a2, float), np.asarray(T, float)
    cut = max(mser5(a2), mser5(T), 5)
    tail_a, tail_t = a2[cut:], T[cut:]
    n = len(tail_a)
    out = {"relaxation_samples": int(cut), "samples": int(n), "a2": float("nan"), "a2_err": float("inf"),
           "T": float("nan"), "T_err": float("inf"), "tau_int": float("nan")}
    if n:
        out.update(a2=float(tail_a.mean()), T=float(tail_t.mean()))
    if n < MIN_TAIL:
        return out                                # a mean, but no error estimate yet
    size = n // BATCHES
    ba = tail_a[n - size * BATCHES:].reshape(BATCHES, size).mean(axis=1)
    bt = tail_t[n - size * BATCHES:].reshape(BATCHES, size).mean(axis=1)
    out.update(a2=float(tail_a.mean()), a2_err=float(ba.std(ddof=1) / math.sqrt(BATCHES)),
               T=float(tail_t.mean()), T_err=float(bt.std(ddof=1) / math.sqrt(BATCHES)),
               tau_int=tau_int(tail_a), batch_samples=int(size))
    return out


def attempt_schedule(run, T, attempts=None):
    """(attempt rate, attempts) of the next exact-scheme chunk of ``run`` (a :class:`Simulation` or a
    shear run: ``p``, ``gmax``, ``exceed``, ``p_acc``) at temperature T. IMM: rate n nu(T)/2, n attempts
    (or ``attempts``); IHS: the majorant rate n/2 Omega_d h g_max with g_max raised to 5 sqrt(2T)
    (kept higher once exceeded), n/p_acc attempts."""
    p, n, d = run.p, run.p.particles, run.p.d
    if p.model == "imm":
        return n * collision_frequency("imm", d, p.q, T) / 2, (n if attempts is None else int(attempts))
    run.gmax = max(5.0 * math.sqrt(2.0 * T), run.gmax if run.exceed else 0.0)
    h = math.gamma(d / 2) / (2 * math.sqrt(math.pi) * math.gamma((d + 1) / 2))
    return n / 2 * solid_angle(d) * h * run.gmax, max(1, int(n / run.p_acc))


def count_chunk(run, k, coll, exc, gseen):
    """Book one chunk's k attempts, coll collisions and exc majorant exceedances (IHS: update the
    acceptance estimate and raise g_max past the largest |g| seen if it was exceeded)."""
    run.collisions += coll
    run.attempts += k
    run.exceed += exc
    if run.p.model == "ihs":
        run.p_acc = max(0.05, coll / k)
        if exc:
            run.gmax = max(run.gmax, 1.1 * gseen)


class Simulation:
    """One DSMC run; ``run()`` advances it until a stopping rule holds; resumable from a checkpoint."""

    def __init__(self, params, checkpoint=None, checkpoint_every=None):
        from imm_ns.dsmc import kernel  # compiles (or loads cached) numba kernels
        self.k = kernel
        self.p = check_sim_params(params)
        self.gamma, self.xi2 = thermostat(self.p)
        self.xi_target, self.zeta_theory, self.a2_theory = theory(self.p)
        self.checkpoint = Path(checkpoint) if checkpoint else None
        self.checkpoint_every = checkpoint_every or int(os.environ.get("IMM_NS_CHECKPOINT_EVERY", "50"))
        if self.checkpoint and self.checkpoint.exists():
            self._restore()                   # falls back to _fresh() if the checkpoint is not trustworthy
        else:
            self._fresh()
        self.resumed_from = ({"samples": len(self.a2s), "collisions": int(self.collisions), "wall_s": self.wall}
                             if self.a2s else None)
        self.compile_s = self._warmup()
        self.wall_run = 0.0

    def _restore(self):
        """Resume from the checkpoint, or (corrupt: warned about once, moved aside) start afresh."""
        import warnings

        from imm_ns.dsmc.cache import CorruptEntry
        try:
            self._load()
        except CorruptEntry as exc:
            self._fresh()
            aside = self.checkpoint.with_name(f"{self.checkpoint.name}.corrupt-{time.strftime('%Y%m%dT%H%M%S')}-"
                                              f"{os.getpid()}")
            try:
                os.replace(self.checkpoint, aside)
                what = f"moved aside to {aside.name}"
            except OSError:
                what = "left in place"
            warnings.warn(f"{self.checkpoint}: untrustworthy checkpoint ({exc}); {what}; starting afresh",
                          stacklevel=3)

    def _warmup(self):
        """Compile (or load from numba's cache) every kernel the run calls, on a 4-particle copy of
        the state, so that the run's wall time is simulation time only. Returns the seconds taken."""
        t0 = time.perf_counter()
        d = self.p.d
        s = particle_state(4, d)
        s[...] = self.s[:4] if self.p.particles >= 4 else 0.0
        st = self.st.copy()
        if self.p.scheme == "split":
            e = np.zeros(0, dtype=np.int64)
            self.k.split_step(s[:, :d], 0.1, 0, e, e, np.zeros((0, d)), np.zeros((4, d)), self.p.alpha,
                              self.gamma, self.xi2)
            self.k.conditional_moments(s, self.k.dims(d), 0.0, 1.0, 0.0, 0.0)
        else:
            self.k.exact_chunk(s, self.k.dims(d), 0.0, 1.0, 1.0, 1, st, self.p.alpha, self.gamma, self.xi2,
                               self.p.model == "ihs", 10.0)
            self.k.exponentials(st, 1)
            self.k.conditional_moments(s, self.k.dims(d), 0.0, 1.0, self.gamma, self.xi2)
        return time.perf_counter() - t0

    # --- state ------------------------------------------------------------
    @property
    def v(self):
        """Velocities at each particle's last event (a view of the state)."""
        return self.s[:, : self.p.d]

    def _fresh(self):
        n, d = self.p.particles, self.p.d
        self.rng = np.random.Generator(np.random.PCG64(self.p.seed))   # initial state, split scheme
        self.st = seed_state(self.p.seed, 8)                             # the exact scheme's two streams
        v = self.rng.standard_normal((n, d))                              # Maxwellian at T = 1
        self.s = particle_state(n, d)
        self.s[:, :d] = v - v.mean(axis=0)
        self.s[:, d] = 1.0 if self.gamma > 0 else 0.0                     # every clock at t = 0
        self.t = 0.0
        self.F = 1.0
        self.gmax = 5.0 * math.sqrt(2.0)
        self.p_acc = 0.3
        self.a2s, self.Ts = [], []
        self.collisions = 0
        self.attempts = 0
        self.exceed = 0
        self.wall = 0.0

    def _arrays(self):
        return dict(s=np.ascontiguousarray(self.s), a2s=np.array(self.a2s, dtype=float), Ts=np.array(self.Ts, dtype=float),
                    scalars=np.array([self.t, self.F, self.gmax, self.p_acc, self.collisions, self.attempts,
                                      self.exceed, self.wall], dtype=float),
                    rng=np.array(json.dumps(self.rng.bit_generator.state)), st=np.asarray(self.st, dtype=np.uint64),
                    key=np.array(self.p.key()))

    @staticmethod
    def _digest(arrays):
        h = hashlib.sha256()
        for name in sorted(arrays):
            a = np.ascontiguousarray(arrays[name])
            h.update(name.encode() + str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())
        return h.hexdigest()

    def _save(self):
        """Write the checkpoint atomically through a temporary file of a unique name (two runs of the
        same point never share one), with a SHA-256 digest of every array."""
        from imm_ns.figures.records import temp_for
        arrays = self._arrays()
        fd, tmp = temp_for(self.checkpoint)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, digest=np.array(self._digest(arrays)), **arrays)
            os.replace(tmp, self.checkpoint)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def _load(self):
        """Restore a checkpoint, checking everything before trusting it (raises CorruptEntry)."""
        from imm_ns.dsmc.cache import CorruptEntry
        n, d = self.p.particles, self.p.d
        try:
            with open(self.checkpoint, "rb") as fh, np.load(fh, allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("s", "a2s", "Ts", "scalars", "rng", "st", "key")}
                digest = str(z["digest"])
        except Exception as exc:            # truncated, empty, not a zip, a missing array, pickled data...
            raise CorruptEntry(f"unreadable ({type(exc).__name__}: {exc})") from None
        if digest != self._digest(arrays):
            raise CorruptEntry("digest mismatch (edited or damaged)")
        if str(arrays["key"]) != self.p.key():
            raise CorruptEntry("checkpoint of other parameters")
        shapes = {"s": (n, d + 1), "scalars": (8,), "st": (8,)}
        for k, shape in shapes.items():
            if arrays[k].shape != shape:
                raise CorruptEntry(f"array {k} has shape {arrays[k].shape}, expected {shape}")
        if arrays["st"].dtype != np.uint64 or arrays["s"].dtype != np.float64:
            raise CorruptEntry("wrong dtype")
        a2s, Ts = arrays["a2s"], arrays["Ts"]
        if a2s.dtype != np.float64 or Ts.dtype != np.float64 or arrays["scalars"].dtype != np.float64:
            raise CorruptEntry("wrong dtype of the sample series")
        if a2s.ndim != 1 or a2s.shape != Ts.shape:
            raise CorruptEntry("sample series of different lengths")
        if not (np.all(np.isfinite(arrays["s"])) and np.all(np.isfinite(a2s)) and np.all(np.isfinite(Ts))
                and np.all(np.isfinite(arrays["scalars"])) and np.all(Ts > 0)):
            raise CorruptEntry("non-finite or non-positive values")
        t, F, gmax, p_acc, coll, att, exc, wall = arrays["scalars"]
        if not (t >= 0 and F > 0 and gmax > 0 and 0 < p_acc <= 1 and coll >= 0 and att >= coll and exc >= 0
                and wall >= 0):
            raise CorruptEntry("counters or clocks out of range")
        try:
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = json.loads(str(arrays["rng"]))
        except (ValueError, TypeError, KeyError) as exc:
            raise CorruptEntry(f"bad generator state ({exc})") from None
        self.s = particle_state(n, d)
        self.s[...] = arrays["s"]
        self.a2s, self.Ts = list(a2s), list(Ts)
        t, self.F, self.gmax, self.p_acc, coll, att, exc, self.wall = arrays["scalars"]
        self.t, self.collisions, self.attempts, self.exceed = float(t), int(coll), int(att), int(exc)
        self.rng = rng
        self.st = arrays["st"].copy()

    # --- dynamics ---------------------------------------------------------
    def _chunk(self, attempts=None):
        """One chunk: about two collisions per particle, then one sample at a random instant after the
        last attempt (an extra exponential gap: it lowers the attempt rate by a factor k/(k+1), 1e-5 for
        k = N attempts per chunk).

        IMM ``attempts``: that many attempts instead, for transients whose collision rate, nu ~ T^q, must
        follow a changing temperature; the sample is then taken at the last attempt (no extra gap, so
        the Poisson process of attempts is continued exactly; measuring right after a collision of two
        of the N particles biases the moments by O(1/N))."""
        p, rng, n, d = self.p, self.rng, self.p.particles, self.p.d
        T = self.Ts[-1] if self.Ts else 1.0
        thermo = self.gamma > 0 or self.xi2 > 0
        if p.scheme == "split":
            nu = collision_frequency(p.model, d, p.q, T)
            steps = max(1, int(round(1.0 / (nu * p.dt))))
            for _ in range(steps):
                m = rng.poisson(n * nu * p.dt / 2)
                self.k.split_step(self.v, p.dt, m, rng.integers(0, n, m), rng.integers(0, n - 1, m),
                                  rng.standard_normal((m, d)), rng.standard_normal((n, d)), p.alpha,
                                  self.gamma, self.xi2)
                self.collisions += m
                self.attempts += m
            self.t += steps * p.dt
            return self._measure(sync=False)
        rate, k = attempt_schedule(self, T, attempts)
        t, self.F, coll, exc, gseen = self.k.exact_chunk(self.s, self.k.dims(d), self.t, self.F, rate, k, self.st,
                                                         p.alpha, self.gamma, self.xi2, p.model == "ihs", self.gmax)
        count_chunk(self, k, coll, exc, gseen)
        dt = self.k.exponentials(self.st, 1)[0] / rate if attempts is None else 0.0   # a random instant after
        self.t = t + dt
        self.F *= math.exp(-self.gamma * dt)
        return self._measure(sync=thermo)

    def _measure(self, sync):
        # moments at time t, conditional on the stored state (exact OU transition); for a state that
        # is already synchronized (split scheme) the same function with no elapsed time
        if sync:
            T, m4 = self.k.conditional_moments(self.s, self.k.dims(self.p.d), self.t, self.F, self.gamma, self.xi2)
            self.F = 1.0                                              # the clocks were rebased to t
        else:
            T, m4 = self.k.conditional_moments(self.s, self.k.dims(self.p.d), 0.0, 1.0, 0.0, 0.0)
        d = self.p.d
        self.Ts.append(T)
        self.a2s.append(m4 / (d * (d + 2) * T * T) - 1)
        return T

    # --- driver -----------------------------------------------------------
    def run(self, accuracy=None, max_samples=None, max_seconds=None, progress=None, stop_after_chunks=None):
        """Run chunks until the a2 standard error <= accuracy, or max_samples, or max_seconds.

        ``stop_after_chunks`` stops early (after a checkpoint) as if killed: used by the resume test.
        :func:`request_stop` (a signal handler) makes it save its checkpoint after the current chunk
        and raise :class:`Interrupted`.
        """
        if accuracy is None and max_samples is None and max_seconds is None:
            max_samples = 2000
        start = time.perf_counter()
        wall0 = self.wall
        chunks = 0
        m = 10 * (len(self.a2s) // 10)    # the estimate an uninterrupted run would hold at this point
        est = estimate(self.a2s[:m], self.Ts[:m])
        while True:
            if len(self.a2s) % 10 == 0:       # counted in samples, so a resumed run checks at the same points
                est = estimate(self.a2s, self.Ts) if accuracy is not None else est
            done = ((accuracy is not None and est["a2_err"] <= accuracy)
                    or (max_samples is not None and len(self.a2s) >= max_samples)
                    or (max_seconds is not None and time.perf_counter() - start >= max_seconds))
            if done:
                break
            self._chunk()
            chunks += 1
            self.wall = wall0 + time.perf_counter() - start
            if progress and chunks % 20 == 0:
                progress(self, est)
            if self.checkpoint and chunks % self.checkpoint_every == 0:
                self._save()
            if stop_after_chunks is not None and chunks >= stop_after_chunks:
                if self.checkpoint:
                    self._save()
                return None
            if _STOP.is_set():                # Ctrl-C / SIGTERM: the state is consistent between chunks
                self.wall_run = time.perf_counter() - start
                if self.checkpoint:
                    self._save()
                raise Interrupted(f"stopped after {len(self.a2s)} samples")
        self.wall = wall0 + time.perf_counter() - start
        self.wall_run = time.perf_counter() - start
        if self.checkpoint:
            self._save()
        return self.result()

    def result(self):
        est = estimate(self.a2s, self.Ts)
        p = self.p
        T = est["T"]
        reached = self.xi2 / (T * collision_frequency(p.model, p.d, p.q, T)) if T == T and T > 0 else float("nan")
        return {
            "params": asdict(p), "sim_version": SIM_VERSION, **est,
            "a2_theory": self.a2_theory, "zeta_theory": self.zeta_theory, "xi_target": self.xi_target, "xi_reached": reached,
            "gamma_b": self.gamma, "xi_b2": self.xi2, "time": self.t, "collisions": int(self.collisions),
            "attempts": int(self.attempts), "majorant_exceedances": int(self.exceed), "wall_s": self.wall,
            "total_samples": len(self.a2s),
        }
