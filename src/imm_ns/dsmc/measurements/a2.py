"""a2 (and T) of the driven steady state: the DSMC behind Fig. 1 (docs/dsmc.md).

Measurement: after every chunk of about two collisions per particle, at a random instant t between
attempts, the moments <|v|^2> and <|v|^4> at t are taken as their expectation given each particle's
stored velocity and the exact OU transition since its last event (no particle is moved and no random
number is drawn: an unbiased, lower-variance estimate); the mean velocity is removed first (the
thermostat's noise would otherwise let the total momentum random-walk). T = <v^2>/d and
a2 = <v^4>/(d(d+2)T^2) - 1 are recorded; the relaxation is cut by MSER-5 and the error is the batch
mean's (:mod:`imm_ns.dsmc.estimate`).

Stopping rules: ``{"samples": S}`` (at least S samples, relaxation included, and then 100 more at a
time until the tail after the relaxation cut has the 1000 samples an error bar needs) or
``{"accuracy": E}`` (until the standard error of a2 is <= E, checked every 10 samples, counted in
samples so that a resumed run checks at the same points as an uninterrupted one).
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.dsmc.driver import Measurement
from imm_ns.dsmc.estimate import MIN_TAIL, estimate
from imm_ns.dsmc.forecast import seconds_per_collision, predict
from imm_ns.dsmc.params import check_sim_params, collision_frequency, theory
from imm_ns.errors import CorruptEntry

MAX_SAMPLES = 10**8


class A2(Measurement):
    kind = "a2"
    version = "1"

    def __init__(self, params, rule=None):
        super().__init__(check_sim_params(params), rule or {"samples": 2000})
        if set(self.rule) not in ({"samples"}, {"accuracy"}):
            raise ValueError(f"a2 stopping rule: samples or accuracy, got {self.rule}")
        self.xi_target, self.zeta_theory, self.a2_theory = theory(self.params)

    # --- state -------------------------------------------------------------------------------
    def start(self):
        from imm_ns.dsmc.gas import Gas      # numba: imported where a gas is made, not by a cache lookup
        self.gas = Gas(self.params, self.params.seed)
        self.a2s, self.Ts = [], []

    @property
    def gamma(self):
        return self.gas.gamma

    @property
    def xi2(self):
        return self.gas.xi2

    def warmup(self):
        g = self.gas
        if self.params.scheme == "split":
            from imm_ns.dsmc import kernel
            e = np.zeros(0, dtype=np.int64)
            s = g.s[:4, : g.d].copy()
            kernel.split_step(s, 0.1, 0, e, e, np.zeros((0, g.d)), np.zeros((4, g.d)), self.params.alpha,
                              g.gamma, g.xi2)
            kernel.conditional_moments(g.s[:4].copy(), g.dims, 0.0, 1.0, 0.0, 0.0)
        else:
            g.warmup()

    def step(self, attempts=None):
        """One chunk, then one sample at a random instant after the last attempt (an extra exponential
        gap: it lowers the attempt rate by a factor k/(k+1), 1e-5 for k = N attempts per chunk).

        IMM ``attempts``: that many attempts instead, for transients whose collision rate, nu ~ T^q, must
        follow a changing temperature; the sample is then taken at the last attempt (no extra gap, so
        the Poisson process of attempts is continued exactly; measuring right after a collision of two
        of the N particles biases the moments by O(1/N))."""
        g, p = self.gas, self.params
        T = self.Ts[-1] if self.Ts else 1.0
        if p.scheme == "split":
            g.split_steps(T, p.dt)
            self.record(*g.moments(sync=False))
            return
        rate, k = g.schedule(T, attempts)
        g.chunk(rate, k)
        if attempts is None:
            g.gap(rate)
        self.record(*g.moments())

    def record(self, T, m4):
        d = self.params.d
        self.Ts.append(T)
        self.a2s.append(m4 / (d * (d + 2) * T * T) - 1)
        self.collisions = self.gas.collisions

    def done(self):
        n = len(self.a2s)
        if "accuracy" in self.rule:
            if n == 0 or n % 10:
                return False
            return estimate(self.a2s, self.Ts)["a2_err"] <= self.rule["accuracy"] or n >= MAX_SAMPLES
        target = self.rule["samples"]
        if n < target or (n - target) % 100:
            return False
        return estimate(self.a2s, self.Ts)["samples"] >= MIN_TAIL or n >= MAX_SAMPLES

    # --- checkpoint --------------------------------------------------------------------------
    def state(self):
        return {**self.gas.arrays(), "a2s": np.array(self.a2s, dtype=float), "Ts": np.array(self.Ts, dtype=float),
                "wall": np.array([self.wall])}

    def restore(self, arrays):
        from imm_ns.dsmc.gas import Gas      # numba: imported where a gas is made, not by a cache lookup
        self.gas = Gas(self.params, self.params.seed)
        self.gas.restore(arrays)
        a2s, Ts = arrays["a2s"], arrays["Ts"]
        if a2s.dtype != np.float64 or Ts.dtype != np.float64 or a2s.ndim != 1 or a2s.shape != Ts.shape:
            raise CorruptEntry("sample series of different lengths or types")
        if not (np.all(np.isfinite(a2s)) and np.all(np.isfinite(Ts)) and np.all(Ts > 0) and np.all(a2s > -1)):
            raise CorruptEntry("non-finite or out-of-range samples")
        wall = arrays["wall"]
        if wall.shape != (1,) or not (np.isfinite(wall[0]) and wall[0] >= 0):
            raise CorruptEntry("bad wall time")
        self.a2s, self.Ts, self.wall = list(a2s), list(Ts), float(wall[0])
        self.collisions = self.gas.collisions

    def resume_info(self):
        return f"sample {len(self.a2s)} ({self.gas.collisions:.3e} collisions, {self.wall:.3g} s in earlier runs)"

    def checkpoint_limit(self):
        p = self.params
        return 2 * p.particles * (p.d + 1) * 8 + 32 * (MAX_SAMPLES // 1000) + (1 << 24)

    # --- estimate ----------------------------------------------------------------------------
    def progress(self):
        n = len(self.a2s)
        est = estimate(self.a2s, self.Ts)
        if math.isfinite(est["a2_err"]):
            text = f"a2 = {est['a2']:.5f} +- {est['a2_err']:.1e} after {n} samples"
        else:
            text = f"a2 = {est['a2']:.5f} (no error bar yet: {est['samples']} of {MIN_TAIL} samples after the relaxation)"
        if "samples" in self.rule:
            f = min(1.0, n / self.rule["samples"])
        elif math.isfinite(est["a2_err"]) and n:
            f = min(1.0, (self.rule["accuracy"] / est["a2_err"]) ** 2)
        else:
            f = None
        return text, f

    def result(self):
        est = estimate(self.a2s, self.Ts)
        p = self.params
        T = est["T"]
        reached = (self.gas.xi2 / (T * collision_frequency(p.model, p.d, p.q, T))
                   if T == T and T > 0 else float("nan"))
        reason = None if math.isfinite(est["a2_err"]) else (
            f"{est['samples']} samples after a relaxation of {est['relaxation_samples']}, {MIN_TAIL} needed")
        return {
            "params": p.as_json(), "rule": self.rule,
            "values": {"a2": {"value": est["a2"], "error": est["a2_err"], "theory": self.a2_theory, "reason": reason},
                       "T": {"value": T, "error": est["T_err"], "theory": 1.0 if p.model == "imm" else None}},
            "samples": est["samples"], "total_samples": len(self.a2s),
            "relaxation_samples": est["relaxation_samples"], "tau_int": est["tau_int"],
            "batch_samples": est.get("batch_samples"), "xi_target": self.xi_target, "xi_reached": reached,
            "zeta_theory": self.zeta_theory, "gamma_b": self.gas.gamma, "xi_b2": self.gas.xi2, "time": self.gas.t,
            "collisions": int(self.gas.collisions), "attempts": int(self.gas.attempts),
            "majorant_exceedances": int(self.gas.exceed),
        }

    @classmethod
    def check_body(cls, body):
        if set(body["values"]) != {"a2", "T"}:
            raise CorruptEntry("values other than a2 and T")
        if not body["values"]["T"]["value"] > 0 or not body["values"]["a2"]["value"] > -1:
            raise CorruptEntry("implausible values (T must be positive, a2 > -1)")
        n, tot = body["samples"], body["total_samples"]
        if not (isinstance(n, int) and isinstance(tot, int) and MIN_TAIL <= n <= tot):
            raise CorruptEntry("sample counts inconsistent")
        if body["attempts"] < body["collisions"]:
            raise CorruptEntry("fewer attempts than collisions")

    def forecast(self):
        p = self.params
        spc = seconds_per_collision(p.model, p.particles)
        if "accuracy" in self.rule:
            pred = predict(p.model, p.particles, self.rule["accuracy"]) if p.scheme == "exact" else None
            if pred is None:
                return {"seconds": float("nan"), "collisions": 0, "memory": self.memory(), "basis": "no fit"}
            coll, secs, basis = pred
            return {"seconds": secs, "collisions": coll, "memory": self.memory(), "basis": basis}
        n = self.rule["samples"] + 100                       # the relaxation's extension, typically
        coll = n * p.particles
        if spc and p.scheme == "split":          # every step moves all N particles: about 1/dt steps per sample
            spc *= 1 + 1 / p.dt
        return {"seconds": coll * spc if spc else float("nan"), "collisions": coll, "memory": self.memory(),
                "basis": "the measured speed of the a2 kernel on this machine (accuracy study)"}

    def memory(self):
        p = self.params
        return 3 * p.particles * (p.d + 1) * 8
