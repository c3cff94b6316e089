"""DSMC transients of the homogeneous driven gas from a Maxwellian at T0 != T_s: the time evolution that
the unsteady normal solution (:mod:`imm_ns.unsteady`) is to describe (Fig. 7).

The bath is the steady one of the a2 runs (T_s = 1); only the initial velocities are scaled by
sqrt(T0). The collision rate n nu(T)/2, nu = T^q, is held for one chunk, so chunks are kept short: at
most ``fraction`` of the usual two collisions per particle, and at most a duration eps T/|dT/dt|
(dT/dt of the exact temperature equation (3.2)), so that T changes by less than a fraction eps within
a chunk. Each chunk records t, T and a2 (conditional moments at the last attempt). IMM only: its
moment equations (:mod:`imm_ns.unsteady.moments`) are exact, so each replica must follow them up to
fluctuations and the O(1/N) bias; R replicas (each with its own streams) give means with error bars.

One step of the measurement is one replica; rule ``{"replicas": R}``.
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.dsmc.driver import Measurement
from imm_ns.dsmc.forecast import seconds_per_collision
from imm_ns.dsmc.params import SimParams, check_sim_params, theory
from imm_ns.dsmc.rng import child_seed
from imm_ns.dsmc.stop import check_stop
from imm_ns.errors import CorruptEntry

TIMES = 60                        # samples of the stored means: log-spaced from 1e-3 t_end to t_end


def transient_run(d, q, alpha, xi_s, T0, particles=10_000, seed=0, t_end=20.0, fraction=0.05, eps=0.005,
                  beta=0.5):
    """(t, T, a2) per sample, the first at t = 0, of one run from a Maxwellian at T0 until t_end
    (units T_s = 1, 1/nu_s)."""
    p = SimParams("imm", d, alpha, xi_s, beta, q, particles=particles, seed=seed)
    from imm_ns.dsmc.gas import Gas      # numba: imported where a gas is made, not by a cache lookup
    g = Gas(p, seed)
    zeta = theory(p)[1]
    g.s[:, :d] *= math.sqrt(T0)
    times, Ts, a2s = [], [], []

    def record():
        T, m4 = g.moments()
        times.append(g.t)
        Ts.append(T)
        a2s.append(m4 / (d * (d + 2) * T * T) - 1)
    record()                                                   # the state at t = 0
    n = particles
    while g.t < t_end:
        check_stop()
        T = Ts[-1]
        rate = n * T**q / 2
        dTdt = abs(g.xi2 - 2 * g.gamma * T - zeta * T ** (1 + q))
        k = max(1, min(int(fraction * n), int(rate * eps * T / dTdt) if dTdt > 0 else n))
        rate, k = g.schedule(T, k)
        g.chunk(rate, k)
        record()
    return np.array(times), np.array(Ts), np.array(a2s), g.collisions


def sample_times(t_end):
    return np.geomspace(1e-3 * t_end, t_end, TIMES)


class Transient(Measurement):
    kind = "transient"
    version = "2"                    # 2: replicas seeded by child_seed (1: seed + r)
    checkpoint_every = 1

    def __init__(self, params, T0, rule=None, t_end=20.0):
        params = check_sim_params(params)
        if params.model != "imm" or params.xi == "threshold" or params.beta == 0:
            raise ValueError("transients: IMM with a drag (beta > 0, a number for xi)")
        super().__init__(params, rule or {"replicas": 20})
        if set(self.rule) != {"replicas"} or not 2 <= self.rule["replicas"] <= 1000:
            raise ValueError(f"transient stopping rule: 2 to 1000 replicas, got {self.rule}")
        self.T0, self.t_end = float(T0), float(t_end)

    def identity(self):
        return {**super().identity(), "T0": self.T0, "t_end": self.t_end}

    def label(self):
        return f"{self.params.label()} T0/T_s={self.T0:g} [transient]"

    def start(self):
        self.T, self.a2, self.coll, self.walls = [], [], [], []

    def warmup(self):
        p = self.params
        from imm_ns.dsmc.gas import Gas      # numba: imported where a gas is made, not by a cache lookup
        Gas(SimParams("imm", p.d, p.alpha, p.xi, p.beta, p.q, particles=1000, seed=0), 0).warmup()

    def step(self):
        import time
        p = self.params
        t0 = time.perf_counter()
        t, T, a2, coll = transient_run(p.d, p.q, p.alpha, float(p.xi), self.T0, p.particles,
                                       child_seed(p.seed, "transient replica", len(self.T)), self.t_end,
                                       beta=p.beta)
        times = sample_times(self.t_end)
        self.T.append(np.interp(times, t, T))       # dense samples: T moves by < 0.5 % between two
        self.a2.append(np.interp(times, t, a2))
        self.coll.append(int(coll))
        self.walls.append(time.perf_counter() - t0)
        self.collisions = int(sum(self.coll))

    def done(self):
        return len(self.T) >= self.rule["replicas"]

    def state(self):
        return {"T": np.array(self.T, float).reshape(-1, TIMES), "a2": np.array(self.a2, float).reshape(-1, TIMES),
                "coll": np.array(self.coll, dtype=np.int64), "walls": np.array(self.walls, float),
                "wall": np.array([self.wall])}

    def restore(self, a):
        R = len(a["coll"])
        if not (R <= self.rule["replicas"] and a["T"].shape == a["a2"].shape == (R, TIMES)
                and a["T"].dtype == a["a2"].dtype == np.float64 and np.all(np.isfinite(a["T"]))
                and np.all(a["T"] > 0) and np.all(np.isfinite(a["a2"])) and np.all(a["coll"] > 0)
                and a["walls"].shape == (R,) and a["wall"].shape == (1,) and np.isfinite(a["wall"][0])):
            raise CorruptEntry("transient replicas malformed or out of range")
        self.T, self.a2 = list(a["T"]), list(a["a2"])
        self.coll, self.walls, self.wall = [int(c) for c in a["coll"]], list(a["walls"]), float(a["wall"][0])
        self.collisions = int(sum(self.coll))

    def resume_info(self):
        return f"{len(self.T)} of {self.rule['replicas']} replicas done ({self.wall:.3g} s in earlier runs)"

    def checkpoint_limit(self):
        return 1000 * (2 * TIMES + 2) * 8 + (1 << 20)

    def progress(self):
        return f"{len(self.T)} replicas done", len(self.T) / self.rule["replicas"]

    def result(self):
        p = self.params
        T, a2 = np.array(self.T), np.array(self.a2)
        R = len(T)
        n = math.sqrt(R)
        Tm, Te = T.mean(0), T.std(0, ddof=1) / n
        am, ae = a2.mean(0), a2.std(0, ddof=1) / n
        xi_s = float(p.xi)
        a2_s = theory(p)[2]
        return {"params": p.as_json(), "rule": self.rule, "replicas": R, "T0": self.T0, "t_end": self.t_end,
                "values": {"a2": {"value": float(am[-1]), "error": float(ae[-1]), "theory": a2_s},
                           "T": {"value": float(Tm[-1]), "error": float(Te[-1]), "theory": 1.0}},
                "xi_reached": xi_s * float(Tm[-1]) ** -(1 + p.q), "collisions": int(self.collisions),
                "t": sample_times(self.t_end).tolist(), "xi_ratio": (Tm ** -(1 + p.q)).tolist(),
                "a2": am.tolist(), "a2_err": ae.tolist(), "T": Tm.tolist(), "T_err": Te.tolist()}

    @classmethod
    def check_body(cls, body):
        cols = [body[k] for k in ("t", "xi_ratio", "a2", "a2_err", "T", "T_err")]
        if any(len(c) != TIMES for c in cols) or not all(math.isfinite(x) for c in cols for x in c):
            raise CorruptEntry("series of the wrong length or not finite")
        if min(body["T"]) <= 0 or min(body["a2_err"]) <= 0 or min(body["T_err"]) <= 0:
            raise CorruptEntry("non-positive temperatures or errors")
        if body["replicas"] != body["rule"]["replicas"]:
            raise CorruptEntry("replica count inconsistent with the stopping rule")

    def forecast(self):
        p = self.params
        spc = seconds_per_collision("imm", p.particles)
        # collisions per replica: n nu/2 per unit time at T ~ 1 over t_end, plus the hot or cold start's
        coll = self.rule["replicas"] * p.particles * self.t_end * max(1.0, self.T0 ** p.q) / 2
        return {"seconds": 3 * coll * spc if spc else float("nan"), "collisions": int(coll),
                "memory": 3 * p.particles * (p.d + 1) * 8,
                "basis": "the a2 loop's measured speed, times 3 for the short chunks of a transient"}
