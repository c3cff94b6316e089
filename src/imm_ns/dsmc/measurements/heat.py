"""kappa*_s, mu*_s and e_D* by DSMC: relaxation of prepared first-order Chapman-Enskog perturbations.

Method (derivation and bias study: docs/dsmc_heatflux.md; independent re-derivation:
docs/heatflux_independent.md). At the steady state the heat-flux parts of
f^(1) = calA . grad ln T + calB . grad ln n solve (units m = n = T_s = 1)

    (M - lam) calA = A,      M calB = B + c_B calA,

with M the linearized collision + bath operator of the homogeneous gas, A and B the sources (4.26),
(4.27), lam = -T d/dT (d ln T/dt)^(0) > 0 the relaxation rate of the temperature mode (IMM:
nu (xi* + q zeta*)) and c_B = -n d/dn (d ln T/dt)^(0) (IMM: nu zeta*). With the heat-flux relaxation
functions P_X(s) = <V^2 V_x / 2, exp(-M s) X> (X = A, B):

    -kappa = K_A = int_0^inf e^{lam s} P_A(s) ds,
    -mu    = int_0^inf P_B(s) ds + c_B (K_A - int_0^inf P_A ds) / lam.

P_X(s) is measured as the heat flux of a homogeneous population prepared in f0 + eps X and left to relax
under the ordinary dynamics (:mod:`.heat_states`); e_D* from the <v^4> relaxation of the source D.

One step of the measurement is one replica: its own steady sample (an independent run from a
Maxwellian), its prepared states and their relaxation, each with streams of its own (``child_seed``).
Errors: jackknife over the replicas of the whole nonlinear estimator. Stopping rules: ``{"replicas": R}``
or ``{"accuracy": E, "quantity": Q}`` (at least 16 replicas, then as many as the error of Q says are
needed, checked as they come; at most 4096): a pilot is continued, never recomputed.
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.dsmc.driver import Measurement
from imm_ns.dsmc.estimate import jackknife
from imm_ns.dsmc.forecast import seconds_per_collision
from imm_ns.dsmc.measurements.heat_states import _sq, replica, steady_base
from imm_ns.dsmc.measurements.heat_theory import (HEAT_DOMAIN, heat_flux_rate, rates, shape_weights, theory_values,
                                                  theta_q)
from imm_ns.dsmc.params import SimParams, check_sim_params, theory
from imm_ns.dsmc.rng import child_seed
from imm_ns.dsmc.forecast import MAX_SECONDS, duration
from imm_ns.errors import CorruptEntry, InputError, RunFailed

QUANTITIES = ("kappa", "mu", "eD")
DEFAULT_REPLICAS = 32
MIN_REPLICAS = 16                 # below, the jackknife error is itself unreliable (2 replicas: 1.5 % quoted, 3.5 % real)
MAX_REPLICAS = 4096
GRID = 51                         # relaxation samples per replica: s = 0, 0.05, ..., 2.5 (units 1/nu_s)
REPLICA_COST = 51.0               # seconds per replica / (N x the a2 loop's seconds per IMM collision), measured
                                  # (benchmarks/dsmc_heat.py, running sums; 450 with the pass over N per measurement)
DELTA, DELTA_S = 0.1, 0.1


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


def coefficients_from(t, PA, PB, p, s_head=0.5, s_fit=2.5, start=None, PD=None, inputs=None):
    """(kappa*, mu*, details) from the replica arrays PA, PB (R, len(t)), t in units 1/nu_s:
    -kappa = K_A, -mu = K_B0 + c_B (K_A - K_A0) / lam (docs/dsmc_heatflux.md), reduced by
    kappa_0 = d (d+2)^2 / (4 (d-1) nu_s) (m = n = T = 1).

    A: trapezoid on [0, s_head], then the exponential a e^{-r (s - s_head)} fitted on [s_head, s_fit].
    B: only the plain integral is needed: trapezoid on [0, s_fit], then a tail with the rate of A (the
    slowest odd mode dominates both late) and the amplitude fitted on [s_head, s_fit] (a free rate for
    P_B, which can be small and noisy, made the leave-one-out fits unstable).
    ``inputs``: (nu_s, lam, c_B) instead of :func:`~.heat_theory.rates` (to study their effect:
    :mod:`imm_ns.studies.lambda_dsmc`)."""
    nu, lam, cb = rates(p) if inputs is None else inputs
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


def _rounded(x):
    """A theory input as it enters the key: 10 significant digits (keys must not depend on the last bit)."""
    return float(f"{float(x):.10g}")


class Heat(Measurement):
    kind = "heat"
    version = "6"                    # 6: independent replica bases and child seeds (5: one chain, seed + 1000 r + 1)
    checkpoint_every = 1

    def __init__(self, params, rule=None):
        params = check_sim_params(params)
        if params.scheme != "exact":
            raise InputError("--quantity kappa, mu, eD: the heat-flux runs use the exact scheme only; allowed: "
                             "--scheme exact")
        r, lam = heat_flux_rate(params)
        if r > HEAT_DOMAIN["max_rate"] or r - lam < HEAT_DOMAIN["min_margin"]:
            raise InputError(f"--quantity kappa, mu, eD: outside the domain of the heat-flux method at these parameters: "
                             f"the heat flux relaxes at {r:.3g} nu_s and the temperature mode at {lam:.3g} nu_s; "
                             f"allowed: rate <= {HEAT_DOMAIN['max_rate']:g} (smaller xi*_s) and rate - temperature "
                             f"rate >= {HEAT_DOMAIN['min_margin']:g} (smaller q) (imm-ns docs stability)")
        super().__init__(params, rule or {"replicas": DEFAULT_REPLICAS})
        r = self.rule
        if set(r) == {"replicas"}:
            if not MIN_REPLICAS <= r["replicas"] <= MAX_REPLICAS:
                raise ValueError(f"replicas must lie in [{MIN_REPLICAS}, {MAX_REPLICAS}]")
        elif set(r) != {"accuracy", "quantity"} or r["quantity"] not in QUANTITIES:
            raise ValueError(f"heat stopping rule: replicas, or accuracy and quantity; got {r}")

    def theory_inputs(self):
        nu, lam, cb = rates(self.params)
        b, h = shape_weights(self.params, DELTA, DELTA_S)
        return {"lam": _rounded(lam), "c_B": _rounded(cb), "b": _rounded(b), "h": _rounded(h)}

    # --- state -------------------------------------------------------------------------------
    def start(self):
        self.PA, self.PB, self.PD, self.coll, self.walls, self.Tb = [], [], [], [], [], []
        self.next_check = MIN_REPLICAS

    def warmup(self):
        from imm_ns.dsmc.gas import Gas
        from imm_ns.dsmc.measurements.heat_states import couple, spread_uniforms, typed_state
        p = self.params
        small = SimParams(p.model, p.d, p.alpha, p.xi, p.beta, p.q, particles=1000, seed=0)
        from imm_ns.dsmc.gas import chunk_pair
        w = np.random.default_rng(0).standard_normal((1000, p.d))
        for tally in (None, "T"):                   # every kernel of the heat runs (numba compiles on first use)
            g = Gas(small, 0, v=w, crn=True, tally=tally)
            g.warmup()
            g.temperature()
            g.flux()
        for tally in ("q", "m4"):                   # the pairs of replica() (not exact_chunk with all the sums:
            pair = [Gas(small, 0, v=w, crn=True, tally=tally) for _ in range(2)]      # nothing runs it, ~14 s)
            chunk_pair(*pair, 1.0, 1)
            pair[0].flux()
        from imm_ns.dsmc.gas import particle_state
        st = particle_state(1000, p.d)
        typed_state(w[None], np.ones(1), np.zeros(1), 0.0, 0.0, np.zeros(1000), np.ones(1000), out=st[:, : p.d])
        Gas(small, 0, crn=True, tally="flux", state=st).flux()
        v = np.ones((1, 4, p.d))
        typed_state(v, np.ones(1), np.zeros(1), 0.0, 0.0, np.zeros(4), np.ones(4))
        couple(v[0], v[0])
        spread_uniforms(v[0][:, 0], np.random.default_rng(0))

    def step(self):
        import time
        r = len(self.PA)
        t0 = time.perf_counter()
        base, c0 = steady_base(self.params, child_seed(self.params.seed, "steady", r))
        t, PA, PB, c, PD = replica(self.params, base, child_seed(self.params.seed, "replica", r), DELTA, DELTA_S,
                                   weights=shape_weights(self.params, DELTA, DELTA_S))
        self.PA.append(PA)
        self.PB.append(PB)
        self.PD.append(PD)
        self.coll.append(int(c0 + c))
        self.Tb.append(float(np.mean(_sq(base))) / self.params.d)   # the steady sample's T
        self.walls.append(time.perf_counter() - t0)
        self.collisions = int(sum(self.coll))

    def done(self):
        R = len(self.PA)
        if "replicas" in self.rule:
            return R >= self.rule["replicas"]
        if R < self.next_check:
            return False
        if R >= MAX_REPLICAS:
            return True
        q = QUANTITIES.index(self.rule["quantity"])
        err = self.estimate()[1][q]
        if err <= self.rule["accuracy"]:
            return True
        need = math.ceil(R * (err / self.rule["accuracy"]) ** 2 * 1.05)
        more = (need - R) * float(np.mean(self.walls))
        if need > MAX_REPLICAS or more > MAX_SECONDS:
            raise RunFailed(f"--accuracy {self.rule['accuracy']:g} for {self.rule['quantity']}: the error after {R} "
                            f"replicas is {err:.2g}, so about {need} replicas are needed (~{duration(more)} more); "
                            f"allowed: at most {MAX_REPLICAS} replicas and a day; a larger target or more particles")
        self.next_check = max(R + 1, need)
        return False

    def state(self):
        G = GRID
        return {"PA": np.array(self.PA, float).reshape(-1, G), "PB": np.array(self.PB, float).reshape(-1, G),
                "PD": np.array(self.PD, float).reshape(-1, G), "coll": np.array(self.coll, dtype=np.int64),
                "walls": np.array(self.walls, float), "Tb": np.array(self.Tb, float), "wall": np.array([self.wall]),
                "next_check": np.array([self.next_check], dtype=np.int64)}

    def restore(self, a):
        self.start()
        R = len(a["coll"])
        for k in ("PA", "PB", "PD"):
            if a[k].shape != (R, GRID) or a[k].dtype != np.float64 or not np.all(np.isfinite(a[k])):
                raise CorruptEntry(f"array {k} of shape {a[k].shape}, expected ({R}, {GRID}) finite")
        if not (R <= MAX_REPLICAS and a["coll"].dtype == np.int64 and np.all(a["coll"] > 0)
                and a["walls"].shape == (R,) and np.all(np.isfinite(a["walls"])) and np.all(a["walls"] >= 0)
                and a["Tb"].shape == (R,) and np.all(np.isfinite(a["Tb"])) and np.all(a["Tb"] > 0)):
            raise CorruptEntry("replica counts or times out of range")
        if "replicas" in self.rule and R > self.rule["replicas"]:
            raise CorruptEntry(f"{R} replicas done of {self.rule['replicas']}")
        wall, nc = a["wall"], a["next_check"]
        if wall.shape != (1,) or not (np.isfinite(wall[0]) and wall[0] >= 0) or nc.shape != (1,) or \
                not MIN_REPLICAS <= int(nc[0]) <= MAX_REPLICAS:
            raise CorruptEntry("bad wall time or next check")
        self.PA, self.PB, self.PD = list(a["PA"]), list(a["PB"]), list(a["PD"])
        self.coll, self.walls, self.Tb = [int(c) for c in a["coll"]], list(a["walls"]), list(a["Tb"])
        self.wall, self.next_check = float(wall[0]), int(nc[0])
        self.collisions = int(sum(self.coll))

    def resume_info(self):
        want = self.rule.get("replicas", "the needed")
        return f"{len(self.PA)} of {want} replicas done ({self.wall:.3g} s in earlier runs)"

    def checkpoint_limit(self):
        return MAX_REPLICAS * (3 * GRID + 4) * 8 + (1 << 20)

    # --- estimate ----------------------------------------------------------------------------
    def estimate(self, R=None):
        """((kappa*, mu*, e_D*), their jackknife errors, the full fit's details) of the first R replicas
        (default: all done so far)."""
        p = self.params
        t = 0.05 * np.arange(GRID)
        PA, PB, PD = (np.array(x[:R], float) for x in (self.PA, self.PB, self.PD))
        k, m, eD, det = coefficients_from(t, PA, PB, p, PD=PD)
        full, err = jackknife(lambda keep: coefficients_from(t, PA[keep], PB[keep], p, 0.5, 2.5, det, PD[keep])[:3],
                              len(PA), (k, m, eD))
        return full, err, det

    def progress(self):
        R = len(self.PA)
        if R < 3:
            text = f"{R} replicas done"
        else:
            (k, m, e), err, _ = self.estimate()
            text = f"kappa* = {k:.4f} +- {err[0]:.1e}, mu* = {m:.4f} +- {err[1]:.1e} after {R} replicas"
        want = self.rule.get("replicas", self.next_check)
        return text, min(1.0, R / want)

    def result(self):
        p = self.params
        (k, m, eD), err, det = self.estimate()
        kth, mth, eth = theory_values(p)
        R = len(self.PA)
        xi_reached = theory(p)[0] * float(np.mean(self.Tb)) ** -(1 + theta_q(p))
        values = {name: {"value": float(v), "error": float(e), "theory": float(th)}
                  for name, v, e, th in zip(QUANTITIES, (k, m, eD), err, (kth, mth, eth))}
        return {"params": p.as_json(), "rule": self.rule, "replicas": R, "values": values,
                "xi_reached": xi_reached, "T_s": float(np.mean(self.Tb)),
                "collisions": int(self.collisions),
                "details": {n: {kk: float(vv) for kk, vv in v.items() if kk != "weights"} for n, v in det.items()},
                "t": [float(x) for x in 0.05 * np.arange(GRID)],
                "P_A": [float(x) for x in np.mean(self.PA, 0)], "P_B": [float(x) for x in np.mean(self.PB, 0)],
                "P_D": [float(x) for x in np.mean(self.PD, 0)], "replica_wall_s": [float(w) for w in self.walls]}

    @classmethod
    def check_body(cls, body):
        if set(body["values"]) != set(QUANTITIES):
            raise CorruptEntry("values other than kappa, mu, eD")
        R = body["replicas"]
        rule = body["rule"]
        if not (isinstance(R, int) and MIN_REPLICAS <= R <= MAX_REPLICAS) or ("replicas" in rule and R != rule["replicas"]):
            raise CorruptEntry("replica count inconsistent with the stopping rule")
        if not (len(body["t"]) == len(body["P_A"]) == len(body["P_B"]) == len(body["P_D"]) == GRID
                and all(math.isfinite(x) for x in body["P_A"] + body["P_B"] + body["P_D"])):
            raise CorruptEntry("relaxation functions malformed")

    def forecast(self):
        p = self.params
        spc = seconds_per_collision("imm", p.particles)
        R = self.rule.get("replicas", MIN_REPLICAS)
        per = REPLICA_COST * p.particles * spc if spc else float("nan")
        return {"seconds": R * per, "collisions": int(R * 26 * p.particles), "memory": 40 * p.particles * p.d * 8,
                "basis": f"{R} replicas at ~{per:.2g} s each (this machine's measured speed)"
                         + ("" if "replicas" in self.rule else "; the accuracy rule may need more")}


def validation_points():
    """The issue-11 IMM validation set: d = 2, 3; alpha = 0.2, 0.5, 0.8; xi*_s = 0.62, 1; beta = q = 1/2
    (12 points), plus q = 0 at (d = 3, alpha = 0.5, xi*_s = 1) and (d = 2, alpha = 0.2, xi*_s = 0.62);
    N = 10^5, seeds 31, 32, ... (one per point)."""
    pts = [(d, a, xi, 0.5) for d in (2, 3) for a in (0.2, 0.5, 0.8) for xi in (0.62, 1.0)]
    pts += [(3, 0.5, 1.0, 0.0), (2, 0.2, 0.62, 0.0)]
    return [SimParams("imm", d, a, xi, 0.5, q, particles=100_000, seed=31 + i) for i, (d, a, xi, q) in enumerate(pts)]
