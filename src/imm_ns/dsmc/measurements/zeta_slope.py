"""d ln zeta* / d ln xi* of IHS on the normal solution, measured (issue 19 item 2; study:
:mod:`imm_ns.studies.lambda_dsmc`, derivation: docs/sonine.md, "Theory inputs of the estimator").

The heat-flux estimator's lam and c_B contain, for IHS, S = d zeta*/d ln xi* along the normal solution at
fixed theta; :mod:`.heat_theory` takes it from the first Sonine theory (xi* zeta*'(a2) Delta). Here it is
measured without the Sonine expansion, on the populations the heat-flux replicas themselves prepare: the
steady sample g0 and the normal solution captured at T = e^delta, e^2delta (h1, h2, rescaled to T = 1:
the shapes at ln xi* = h, 2h, h = -(3/2) delta), coupled site by site. For hard spheres zeta* is
proportional to <|v1 - v2|^3> over independent pairs at T = 1 (the Boltzmann collision integral), so

    d ln zeta*/d ln xi* ~ (-3 + 4 R1 - R2) / (2h),   R_k = <|v1 - v2|^3>_{h_k} / <|v1 - v2|^3>_{g0},

with the same random pairs in the three populations. At alpha = 1 the normal solution is the Maxwellian
at every xi*: the slope is 0 exactly (tested). One step is one replica, with the streams of the heat-flux
measurement's replica of the same number (the same g0, h1, h2 when the point and seed are a heat point's);
rule ``{"replicas": R}``; error: the standard error over replicas.

Kind ``zeta_slope_steady`` (:class:`SteadySlope`, drag only) measures the other slope c_B needs beyond the
Sonine expansion, S_Y = d ln zeta*/d ln xi*_s along the steady states (docs/sonine.md, "c_B in measurable
slopes": c_B = nu zeta* [1 - (1 - b) s - b S_Y]), on the replicas' own steady populations s+- at
xi*_s e^(+-delta_s) (the Y source's, coupled to g0): S_Y ~ ln(<|v1 - v2|^3>_+ / <|v1 - v2|^3>_-) / (2 delta_s).
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.dsmc.driver import Measurement
from imm_ns.dsmc.params import check_sim_params
from imm_ns.errors import CorruptEntry, InputError

DELTA = 0.1                      # the heat-flux replicas' capture step (heat.DELTA)
DELTA_S = 0.1                    # and their steady states' ln xi*_s step (heat.DELTA_S)
PAIRINGS = 8                     # random pairings of the N particles per replica
MAX_REPLICAS = 4096
SLOPE_COST = 80.0                # seconds per replica / (N x the IHS loop's seconds per collision), measured (d = 2,
                                 # alpha = 0.2, threshold, N = 2e4: 0.33 s per replica, 6-9 collisions per particle)


def pair_cube_means(populations, rng, pairings=PAIRINGS):
    """<|v_i - v_j|^3> of each population over the same ``pairings`` x N/2 random disjoint pairs (i, j)."""
    n = len(populations[0])
    out = np.zeros(len(populations))
    for _ in range(pairings):
        perm = rng.permutation(n)
        i, j = perm[: n // 2], perm[n // 2: 2 * (n // 2)]
        for k, v in enumerate(populations):
            g = v[i] - v[j]
            out[k] += float(np.mean(np.sum(g * g, axis=1) ** 1.5))
    return out / pairings


def slope_replica(p, r, delta=DELTA, start=60.0):
    """(d ln zeta*/d ln xi*, R1, R2, collisions) of replica ``r`` at ``p``: its steady base and captured
    populations those of :meth:`imm_ns.dsmc.measurements.heat.Heat.step` (``child_seed`` 'steady' and
    'replica' of the point's seed; :func:`~.heat_states.normal_populations`)."""
    from imm_ns.dsmc.measurements.heat_states import normal_populations, steady_base
    from imm_ns.dsmc.measurements.heat_theory import theta_q
    from imm_ns.dsmc.rng import child_seed
    base, coll = steady_base(p, child_seed(p.seed, "steady", r))
    seed = child_seed(p.seed, "replica", r)
    pops = np.empty((3, p.particles, p.d))
    coll += normal_populations(p, base, seed, delta, start, out=pops)[1]
    m = pair_cube_means(pops, np.random.default_rng([seed, 23]))
    h = -(1 + theta_q(p)) * delta
    R1, R2 = m[1] / m[0], m[2] / m[0]
    return (-3.0 + 4.0 * R1 - R2) / (2 * h), float(R1), float(R2), int(coll)


def slope_theory(p):
    """d ln zeta*/d ln xi* of the first Sonine theory at ``p``, as the heat-flux estimator uses it
    (:func:`~.heat_theory.rates`): xi* Delta d ln zeta*(a2)/d a2 with zeta*(a2) of Eq. (b6); 0 at alpha = 1
    (Delta = 0 there)."""
    from imm_ns.dsmc.measurements.heat_theory import _coefficients
    from imm_ns.dsmc.params import theory
    from imm_ns.models import ihs
    c = _coefficients(p)
    a2, delta = float(c["a2"][0]), float(c["Delta"][0])
    if p.alpha == 1:
        return 0.0
    e = 1e-6
    dlnz = float((ihs.cooling_rate(p.alpha, p.d, a2 + e) - ihs.cooling_rate(p.alpha, p.d, a2 - e))
                 / (2 * e * ihs.cooling_rate(p.alpha, p.d, a2)))
    return theory(p)[0] * delta * dlnz


def steady_slope_replica(p, r, delta_s=DELTA_S):
    """(d ln zeta*/d ln xi*_s along the steady states, R+, R-, collisions) of replica ``r`` at ``p`` (drag):
    the steady base of :meth:`imm_ns.dsmc.measurements.heat.Heat.step` and the steady populations s+- of
    its :func:`~.heat_states.replica` (seeds 16 seed + 3, + 4), coupled to g0 as there; R+- = <|v1 - v2|^3>
    of s+- over that of g0, the same pairs in the three."""
    from imm_ns.dsmc.measurements.heat_states import Coupling, _sq, steady_base, steady_shape
    from imm_ns.dsmc.params import theory
    from imm_ns.dsmc.rng import child_seed
    base, coll = steady_base(p, child_seed(p.seed, "steady", r))
    seed = child_seed(p.seed, "replica", r)
    xi = theory(p)[0]
    pops = np.empty((3, p.particles, p.d))
    pops[0] = base / math.sqrt(float(np.mean(_sq(base))) / p.d)
    cp = Coupling(pops[0])
    for k, sign in ((1, 1), (2, -1)):
        w, c = steady_shape(p, base, seed * 16 + 2 + k, xi * math.exp(sign * delta_s))
        cp(w, out=pops[k])
        coll += c
    m = pair_cube_means(pops, np.random.default_rng([seed, 29]))
    Rp, Rm = m[1] / m[0], m[2] / m[0]
    return math.log(Rp / Rm) / (2 * delta_s), float(Rp), float(Rm), int(coll)


def steady_slope_theory(p):
    """d ln zeta*/d ln xi*_s along the steady states in the first Sonine theory at ``p``: zeta*(a2) of Eq. (b6)
    at the steady a2 of Eq. (b7), differenced in ln xi*_s; 0 at alpha = 1 (no cooling, a2 = 0 at every xi*_s)."""
    from imm_ns.dsmc.params import theory
    from imm_ns.models import ihs
    if p.alpha == 1:
        return 0.0
    xi, e = theory(p)[0], 1e-4

    def lnz(x):
        return math.log(float(ihs.cooling_rate(p.alpha, p.d, float(ihs.kurtosis_steady(p.alpha, p.d, x)))))
    return (lnz(xi * math.exp(e)) - lnz(xi * math.exp(-e))) / (2 * e)


class ZetaSlope(Measurement):
    kind = "zeta_slope"
    version = "1"
    checkpoint_every = 4
    quantity = "zeta_slope"                     # the key of its value in the stored result
    slope_name = "d ln zeta*/d ln xi*"

    replica = staticmethod(slope_replica)
    theory = staticmethod(slope_theory)

    def __init__(self, params, rule=None):
        params = check_sim_params(params)
        if params.model != "ihs":
            raise InputError("zeta_slope: IHS only (the IMM cooling rate does not depend on the shape of the "
                             "distribution); allowed: model ihs")
        super().__init__(params, rule or {"replicas": 32})
        if set(self.rule) != {"replicas"} or not 2 <= self.rule["replicas"] <= MAX_REPLICAS:
            raise ValueError(f"zeta_slope stopping rule: {{'replicas': R}}, 2 <= R <= {MAX_REPLICAS}")

    def start(self):
        self.S, self.R1, self.R2, self.coll, self.walls = [], [], [], [], []

    def warmup(self):
        from imm_ns.dsmc.gas import Gas      # numba: compiled (or loaded) on a tiny gas
        p = self.params
        Gas(type(p)(p.model, p.d, p.alpha, p.xi, p.beta, p.q, particles=1000, seed=0), 0, crn=True).warmup()

    def step(self):
        import time
        t0 = time.perf_counter()
        s, r1, r2, c = self.replica(self.params, len(self.S))
        self.S.append(s)
        self.R1.append(r1)
        self.R2.append(r2)
        self.coll.append(c)
        self.walls.append(time.perf_counter() - t0)
        self.collisions = int(sum(self.coll))

    def done(self):
        return len(self.S) >= self.rule["replicas"]

    def state(self):
        return {"S": np.array(self.S, float), "R1": np.array(self.R1, float), "R2": np.array(self.R2, float),
                "coll": np.array(self.coll, dtype=np.int64), "walls": np.array(self.walls, float),
                "wall": np.array([self.wall])}

    def restore(self, a):
        n = len(a["S"])
        floats = ("S", "R1", "R2", "walls", "wall")
        if not all(a[k].dtype == np.float64 for k in floats) or a["coll"].dtype != np.int64:
            raise CorruptEntry("replica arrays of the wrong type")
        if not (n <= self.rule["replicas"] and all(a[k].shape == (n,) for k in ("R1", "R2", "coll", "walls"))
                and all(np.all(np.isfinite(a[k])) for k in ("S", "R1", "R2", "walls"))
                and a["coll"].dtype == np.int64 and np.all(a["coll"] > 0) and a["wall"].shape == (1,)
                and np.isfinite(a["wall"][0]) and a["wall"][0] >= 0):
            raise CorruptEntry("replica arrays inconsistent")
        self.S, self.R1, self.R2 = list(a["S"]), list(a["R1"]), list(a["R2"])
        self.coll, self.walls = [int(c) for c in a["coll"]], list(a["walls"])
        self.wall = float(a["wall"][0])
        self.collisions = int(sum(self.coll))

    def resume_info(self):
        return f"{len(self.S)} of {self.rule['replicas']} replicas done ({self.wall:.3g} s in earlier runs)"

    def estimate(self):
        s = np.array(self.S, float)
        return float(s.mean()), (float(s.std(ddof=1) / math.sqrt(len(s))) if len(s) > 1 else math.inf)

    def progress(self):
        n = len(self.S)
        text = f"{self.slope_name} = {self.estimate()[0]:.4f} +- {self.estimate()[1]:.1e} after {n} replicas" \
            if n > 1 else f"{n} replicas done"
        return text, n / self.rule["replicas"]

    def result(self):
        v, e = self.estimate()
        return {"params": self.params.as_json(), "rule": self.rule, "replicas": len(self.S),
                "values": {self.quantity: {"value": v, "error": e, "theory": self.theory(self.params)}},
                "collisions": int(self.collisions), "S": [float(x) for x in self.S],
                "R1": [float(x) for x in self.R1], "R2": [float(x) for x in self.R2],
                "replica_wall_s": [float(w) for w in self.walls]}

    @classmethod
    def check_body(cls, body):
        R = body["replicas"]
        if set(body["values"]) != {cls.quantity} or R != body["rule"]["replicas"] or \
                not (len(body["S"]) == len(body["R1"]) == len(body["R2"]) == R) or \
                not all(math.isfinite(x) for x in body["S"] + body["R1"] + body["R2"]):
            raise CorruptEntry(f"{cls.kind}: replica values malformed")

    def forecast(self):
        from imm_ns.dsmc.forecast import seconds_per_collision
        spc = seconds_per_collision("ihs", self.params.particles)
        R = self.rule["replicas"]
        per = SLOPE_COST * self.params.particles * spc if spc else float("nan")
        return {"seconds": R * per, "collisions": int(R * 10 * self.params.particles),
                "memory": 12 * self.params.particles * self.params.d * 8,
                "basis": f"{R} replicas at ~{per:.2g} s each (this machine's measured speed)"}


class SteadySlope(ZetaSlope):
    """S_Y = d ln zeta*/d ln xi*_s along the steady states (:func:`steady_slope_replica`): c_B's theta part
    measured. Drag only: without drag (the threshold) there are no steady states at other xi*_s, and theta = 0."""
    kind = "zeta_slope_steady"
    version = "1"
    quantity = "zeta_slope_steady"
    slope_name = "d ln zeta*/d ln xi*_s (steady states)"
    replica = staticmethod(steady_slope_replica)
    theory = staticmethod(steady_slope_theory)

    def __init__(self, params, rule=None):
        super().__init__(params, rule)
        from imm_ns.dsmc.measurements.heat_theory import at_threshold
        if at_threshold(self.params):
            raise InputError("zeta_slope_steady: needs a drag (beta > 0, xi*_s above the threshold): without one "
                             "there are no steady states at other xi*_s; allowed: beta > 0 and a number for xi")
