"""Shear viscosity eta*_s by DSMC: uniform shear flow of the driven homogeneous state, measured at a few
reduced shear rates and extrapolated (docs/dsmc_transport.md).

The homogeneous (Lees-Edwards, velocity-space) description of uniform shear flow u_x = a y: the
peculiar velocities V obey, between collisions, dV = -A V dt - gamma_b V dt + xi_b dW with
A = a e_x e_y^T (dV_x/dt = -a V_y), integrated exactly by the event loop with its compile-time
``shear`` option (:class:`~imm_ns.dsmc.gas.Gas` with ``shear=a``).

Measurement: after every chunk (about two collisions per particle), at a random instant between
attempts, P_ij = n <V_i V_j> as its expectation given each particle's stored velocity and the exact
transition since its last event (``kernel.conditional_stress``). Each sample gives

    eta*_k(a) = -P_xy,k / (a eta_0(T_0)),   eta_0(T_0) = (d+2) n T_0 / (2 nu(T_0))   (Eq. 5.3),

and a run's estimate is the batch mean after an MSER-5 cut (on the eta and T series). Viscous heating
raises T by O(a^2): eta*(a) = eta*_s + c a*^2 + O(a*^4); the runs at a* = 0.1, 0.15, 0.2 (a* = a/nu_s)
are fitted with that form by weighted least squares. T_0, the unsheared steady temperature, is 1 for
IMM; for IHS it is the a* -> 0 extrapolation of the runs' T, and eta* is rescaled to eta_s/eta_0(T_0).
For IMM the exact finite-a steady state is known (:func:`.usf.imm_usf_exact`) and each run is compared
with it too.

Stopping rules: ``{"samples": S}`` (every run at least S samples, extended 100 at a time until its tail
after the relaxation cut has the 1000 samples an error bar needs) or ``{"accuracy": E}`` (all runs
advanced together until the extrapolated eta* has a standard error <= E, absolute).
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.dsmc.driver import Measurement
from imm_ns.dsmc.estimate import MIN_TAIL, batch_estimate, fit_quadratic
from imm_ns.dsmc.forecast import seconds_per_collision
from imm_ns.dsmc.params import check_sim_params, collision_frequency, theory
from imm_ns.dsmc.rng import child_seed
from imm_ns.errors import CorruptEntry, InputError
from imm_ns.models.transport import coefficients

DEFAULT_A_STARS = (0.1, 0.15, 0.2)
# Chosen on the exact IMM curves: a quadratic fit over a* = 0.1-0.3 misses the a* -> 0 limit by up to 1.1 of
# its error (d = 2, alpha = 0.2, xi*_s = 0.62: the a*^4 term), over 0.1-0.2 by at most 0.22 of it.
THRESHOLD_A_STARS = (0.03, 0.05, 0.07)
# At the threshold (no drag) viscous heating is absorbed by collisions alone: T rises 38 % at a* = 0.2 (IMM, d = 3,
# alpha = 1/2) and the quadratic fit over 0.1-0.2 misses eta*_s by -0.7 % (a -5 sigma DSMC result, found); over
# 0.03-0.07 by at most 3.7e-4 relative (exact IMM curves, d = 2, 3, alpha = 0.2-0.8).
MAX_XI = 1e4                      # measured: eta* within 1 sigma of (5.14) at xi*_s = 1e4; at 1e8 the error is 1e-25
SPEED = 0.85                      # collisions per second relative to the a2 loop (benchmarks/dsmc_shear.py: 0.83-0.88)
MAX_SAMPLES = 10**7


class ShearSeries:
    """One run in uniform shear flow at reduced shear rate a* = a/nu_s (nu_s = nu(T = 1)): a sheared gas and
    its recorded series T, P_xy, P_xx, P_yy."""

    def __init__(self, params, a_star, seed):
        if not a_star > 0:
            raise ValueError(f"a_star must be > 0, got {a_star}")
        self.p = params
        self.a_star = float(a_star)
        self.nu_s = collision_frequency(params.model, params.d, params.q, 1.0)
        self.a = self.a_star * self.nu_s
        from imm_ns.dsmc.gas import Gas      # numba: imported where a gas is made, not by a cache lookup
        self.gas = Gas(params, seed, shear=self.a)
        self.Ts, self.Pxy, self.Pxx, self.Pyy = [], [], [], []

    def chunk(self):
        g = self.gas
        rate, k = g.schedule(self.Ts[-1] if self.Ts else 1.0)      # the same schedule as the a2 runs
        g.chunk(rate, k)
        g.gap(rate)                                                # a random instant between attempts
        T, pxy, pxx, pyy = g.stress()
        self.Ts.append(T)
        self.Pxy.append(pxy)
        self.Pxx.append(pxx)
        self.Pyy.append(pyy)

    def eta_series(self, T0=1.0):
        """eta*_k = -P_xy,k / (a eta_0(T_0)), eta_0 = (d+2) T_0 / (2 nu(T_0))."""
        d = self.p.d
        nu0 = collision_frequency(self.p.model, d, self.p.q, T0)
        return -np.asarray(self.Pxy) * 2 * nu0 / ((d + 2) * T0 * self.a)

    def estimate(self):
        est = batch_estimate({"eta": self.eta_series(), "T": self.Ts, "Pxx": self.Pxx, "Pyy": self.Pyy},
                             cut_on=("eta", "T"))
        return {"a_star": self.a_star, "a": self.a, **est, "collisions": int(self.gas.collisions),
                "total_samples": len(self.Ts)}

    def arrays(self, k):
        return {**self.gas.arrays(f"r{k}_"), f"r{k}_series": np.array([self.Ts, self.Pxy, self.Pxx, self.Pyy], float)}

    def restore(self, arrays, k):
        self.gas.restore(arrays, f"r{k}_")
        ser = arrays[f"r{k}_series"]
        if ser.dtype != np.float64 or ser.ndim != 2 or ser.shape[0] != 4 or not np.all(np.isfinite(ser)) \
                or not np.all(ser[0] > 0):
            raise CorruptEntry(f"series of run {k} malformed or out of range")
        self.Ts, self.Pxy, self.Pxx, self.Pyy = (list(r) for r in ser)


def eta_theory(p, xi=None):
    """eta*_s of the package: coefficients(model, ...)['eta'] (IHS: Appendix B, derived variant)."""
    xi = (p.xi if p.xi == "threshold" else theory(p)[0]) if xi is None else xi
    beta = 0.0 if xi == "threshold" else p.beta
    return float(coefficients(p.model, [p.alpha], d=p.d, q=p.q, beta=beta, xi=xi)["eta"][0])


class Eta(Measurement):
    kind = "eta"
    version = "2"                    # 2: runs seeded by child_seed (version 1: seed + k, shared with other points)
    checkpoint_every = 150

    def __init__(self, params, rule=None, a_stars=None):
        params = check_sim_params(params)
        if params.scheme != "exact":
            raise InputError("--quantity eta: uniform shear flow runs the exact scheme only; allowed: --scheme exact")
        if params.xi != "threshold" and float(params.xi) > MAX_XI:
            raise InputError(f"--xi: the shear-flow estimator is measured correct up to xi*_s = {MAX_XI:g} (at 1e8 its "
                             f"error bar collapses to rounding); got {float(params.xi):g}; allowed: xi*_s <= {MAX_XI:g}")
        super().__init__(params, rule or {"samples": 3000})
        if set(self.rule) not in ({"samples"}, {"accuracy"}):
            raise ValueError(f"eta stopping rule: samples or accuracy, got {self.rule}")
        if a_stars is None:
            a_stars = THRESHOLD_A_STARS if (params.xi == "threshold" or params.beta == 0) else DEFAULT_A_STARS
        self.a_stars = tuple(float(a) for a in a_stars)

    def identity(self):
        return {**super().identity(), "a_stars": list(self.a_stars)}

    def start(self):
        self.runs = [ShearSeries(self.params, a, child_seed(self.params.seed, "shear run", k))
                     for k, a in enumerate(self.a_stars)]

    def warmup(self):
        for r in self.runs:
            r.gas.warmup()

    def _target(self):
        return self.rule.get("samples", MIN_TAIL + 100)

    def step(self):
        r = min(self.runs, key=lambda r: len(r.Ts))         # the runs advance together, one chunk at a time
        r.chunk()
        self.collisions = sum(x.gas.collisions for x in self.runs)

    def done(self):
        n = [len(r.Ts) for r in self.runs]
        if min(n) != max(n) or n[0] == 0:
            return False
        n = n[0]
        if n >= MAX_SAMPLES:
            return True
        target = self._target()
        if n < target or (n - target) % 100:
            return False
        ests = [r.estimate() for r in self.runs]
        if any(e["samples"] < MIN_TAIL for e in ests):
            return False
        if "samples" in self.rule:
            return True
        return self._fit(ests)["eta_err"] <= self.rule["accuracy"]

    def _fit(self, ests):
        return fit_quadratic([e["a_star"] for e in ests], [e["eta"] for e in ests], [e["eta_err"] for e in ests])

    def state(self):
        out = {"wall": np.array([self.wall])}
        for k, r in enumerate(self.runs):
            out.update(r.arrays(k))
        return out

    def restore(self, arrays):
        self.start()
        for k, r in enumerate(self.runs):
            r.restore(arrays, k)
        wall = arrays["wall"]
        if wall.shape != (1,) or not (np.isfinite(wall[0]) and wall[0] >= 0):
            raise CorruptEntry("bad wall time")
        self.wall = float(wall[0])
        self.collisions = sum(x.gas.collisions for x in self.runs)

    def resume_info(self):
        return f"sample {min(len(r.Ts) for r in self.runs)} of each run ({self.wall:.3g} s in earlier runs)"

    def checkpoint_limit(self):
        p = self.params
        return 2 * len(self.a_stars) * p.particles * 8 * 8 + 64 * MAX_SAMPLES // 100 + (1 << 24)

    def progress(self):
        ests = [r.estimate() for r in self.runs]
        n = min(e["total_samples"] for e in ests)
        if all(math.isfinite(e["eta_err"]) for e in ests):
            f = self._fit(ests)
            text = f"eta* (a* -> 0) = {f['eta']:.5f} +- {f['eta_err']:.1e} after {n} samples per run"
            frac = (min(1.0, n / self._target()) if "samples" in self.rule
                    else min(1.0, (self.rule["accuracy"] / f["eta_err"]) ** 2))
        else:
            text = f"{n} samples per run (no error bar yet)"
            frac = min(1.0, n / self._target()) if "samples" in self.rule else None
        return text, frac

    def result(self):
        from imm_ns.dsmc.measurements.usf import imm_usf_exact
        p = self.params
        runs = [r.estimate() for r in self.runs]
        x = np.array([r["a_star"] for r in runs])
        fit = self._fit(runs)
        fitT = fit_quadratic(x, [r["T"] for r in runs], [r["T_err"] for r in runs])
        g = self.runs[0].gas
        d = p.d
        T0, T0_err = (1.0, 0.0) if p.model == "imm" else (fitT["eta"], fitT["eta_err"])
        nu1 = collision_frequency(p.model, d, p.q, 1.0)
        nu0 = collision_frequency(p.model, d, p.q, T0)
        scale = nu0 / (T0 * nu1)                                   # eta_0(1) / eta_0(T0)
        dlog = (1.0 - (p.q if p.model == "imm" else 0.5)) * T0_err / T0
        eta = fit["eta"] * scale
        eta_err = math.hypot(fit["eta_err"] * scale, eta * dlog)
        xi_reached = g.xi2 / (T0 * nu0)
        th = eta_theory(p)
        out = {"params": p.as_json(), "rule": self.rule, "a_stars": list(map(float, x)),
               "values": {"eta": {"value": eta, "error": eta_err, "theory": th}},
               "samples": int(min(r["samples"] for r in runs)), "fit": fit,
               "T_fit": {"T0": fitT["eta"], "T0_err": fitT["eta_err"], "c": fitT["c"], "c_err": fitT["c_err"]},
               "T0": T0, "T0_err": T0_err,
               "bias": [float(fit["c"] * scale * a * a) for a in x],
               "bias_err": [float(fit["c_err"] * scale * a * a) for a in x],
               "xi_reached": xi_reached, "collisions": int(self.collisions),
               "runs": [{k: v for k, v in r.items() if isinstance(v, (int, float, str))} for r in runs]}
        if p.model == "imm":
            ex = [imm_usf_exact(a, d, p.alpha, theory(p)[0], p.q, p.beta) for a in x]
            out["exact_finite_a"] = [e["eta"] for e in ex]
            out["z_finite_a"] = [(r["eta"] - e["eta"]) / r["eta_err"] for r, e in zip(runs, ex)]
            # the extrapolation's own (truncation) bias: the same fit, with the same weights, to the exact curve
            out["truncation_bias"] = fit_quadratic(x, out["exact_finite_a"], [r["eta_err"] for r in runs])["eta"] - th
        else:
            # at the threshold (no drag) every temperature is a threshold state: the theory is the same
            out["theory_at_xi_reached"] = th if p.xi == "threshold" else eta_theory(p, xi=xi_reached)
        return out

    @classmethod
    def check_body(cls, body):
        if set(body["values"]) != {"eta"} or not body["values"]["eta"]["value"] > 0:
            raise CorruptEntry("eta missing or not positive")
        runs = body["runs"]
        if len(runs) != len(body["a_stars"]) or any(not r["samples"] >= MIN_TAIL for r in runs):
            raise CorruptEntry("runs inconsistent with the shear rates, or without error bars")
        if not (body["T0"] > 0 and all(math.isfinite(b) for b in body["bias"])):
            raise CorruptEntry("T0 or the extrapolation bias out of range")

    def forecast(self):
        p = self.params
        n = self._target() + 100
        coll = len(self.a_stars) * n * p.particles
        spc = seconds_per_collision(p.model, p.particles)
        return {"seconds": coll * spc / SPEED if spc else float("nan"), "collisions": coll,
                "memory": 3 * len(self.a_stars) * p.particles * 8 * 8,
                "basis": "the a2 loop's measured speed on this machine, times 1/0.85 for the sheared loop"
                         + ("" if "samples" in self.rule else " (accuracy rule: the minimum run)")}
