"""DSMC transients of the homogeneous driven gas from a Maxwellian at T0 != T_s: the time evolution
that the unsteady normal solution (:mod:`imm_ns.unsteady.solver`) is to describe.

The bath is the steady one of :class:`~imm_ns.dsmc.simulate.Simulation` (T_s = 1); only the initial
velocities are scaled by sqrt(T0). The collision rate n nu(T)/2, nu = T^q, is held for one chunk, so
chunks are kept short: at most ``fraction`` of the usual two collisions per particle, and at most a
duration ``eps`` T/|dT/dt| (dT/dt of the exact temperature equation (3.2)), so that T changes by
less than a fraction eps within a chunk. Each chunk records t, T and a2 as the steady runs do
(conditional moments at a random instant). IMM only: its moment
equations (:mod:`imm_ns.unsteady.moments`) are exact, so each replica must follow them up to
fluctuations and the O(1/N) bias; R replicas (seeds seed + r) give means with error bars.
"""
from __future__ import annotations

import math

import numpy as np

from imm_ns.dsmc.simulate import SimParams, Simulation


def transient_run(d, q, alpha, xi_s, T0, particles=10_000, seed=0, t_end=20.0, fraction=0.05, eps=0.005,
                  beta=0.5):
    """(t, T, a2) per sample, the first at t = 0, of one run from a Maxwellian at T0 until t_end
    (units T_s = 1, 1/nu_s)."""
    sim = Simulation(SimParams("imm", d, alpha, xi_s, beta, q, particles=particles, seed=seed))
    sim.s[:, :d] *= math.sqrt(T0)
    times = [0.0]
    sim._measure(sync=sim.gamma > 0 or sim.xi2 > 0)          # the state at t = 0
    n = particles
    while sim.t < t_end:
        T = sim.Ts[-1]
        rate = n * T**q / 2
        dTdt = abs(sim.xi2 - 2 * sim.gamma * T - sim.zeta_theory * T ** (1 + q))
        k = max(1, min(int(fraction * n), int(rate * eps * T / dTdt) if dTdt > 0 else n))
        sim._chunk(k)
        times.append(sim.t)
    return np.array(times), np.array(sim.Ts), np.array(sim.a2s)


def transient_replicas(d, q, alpha, xi_s, T0, replicas=20, particles=10_000, seed=0, times=None, t_end=20.0):
    """R runs resampled at common ``times`` (default 60 log-spaced from 1e-3 t_end): dict of arrays
    (R, len(times)) T, a2 and their replica means with standard errors. Resampling interpolates each
    run linearly between its own samples (they are dense: T moves by < 0.5 % between two)."""
    times = np.geomspace(1e-3 * t_end, t_end, 60) if times is None else np.asarray(times, float)
    runs = [transient_run(d, q, alpha, xi_s, T0, particles, seed + r, t_end) for r in range(replicas)]
    T = np.array([np.interp(times, t, Tr) for t, Tr, _ in runs])
    a2 = np.array([np.interp(times, t, ar) for t, _, ar in runs])
    t = np.broadcast_to(times, T.shape)
    n = math.sqrt(replicas)
    Tm = T.mean(axis=0)
    return {"t": t, "T_runs": T, "a2_runs": a2, "T": Tm, "T_err": T.std(axis=0, ddof=1) / n,
            "a2": a2.mean(axis=0), "a2_err": a2.std(axis=0, ddof=1) / n, "xi": xi_s * Tm ** -(1 + q),
            "replicas": replicas, "particles": particles}


def _key(d, q, alpha, xi_s, T0, replicas, particles, seed, t_end):
    import hashlib
    import json

    from imm_ns.dsmc.simulate import SIM_VERSION
    blob = json.dumps({"v": SIM_VERSION, "kind": "transient", "d": d, "q": q, "alpha": alpha, "xi_s": xi_s, "T0": T0,
                       "replicas": replicas, "particles": particles, "seed": seed, "t_end": t_end}, sort_keys=True)
    return "transient-" + hashlib.sha256(blob.encode()).hexdigest()[:20]


def cached_replicas(d, q, alpha, xi_s, T0, replicas, particles, seed, t_end=20.0, folder=None, resim=False,
                    only_cached=False, report=None):
    """Replica means at 60 log-spaced times (xi_ratio = xi*/xi*_s, a2, a2_err, T, T_err, t), from the
    writable cache or the shipped results (validated by checksum), else simulated and stored.
    ``only_cached``: None instead of simulating."""
    import time

    from imm_ns.dsmc import cache
    from imm_ns.dsmc.simulate import SIM_VERSION
    name = _key(d, q, alpha, xi_s, T0, replicas, particles, seed, t_end) + ".json"
    mine = cache.cache_dir(folder) / name
    hit = cache.read_checked(name, {"d": d, "q": q, "alpha": alpha, "xi_s": xi_s, "T0": T0, "replicas": replicas,
                                    "particles": particles, "seed": seed, "t_end": t_end},
                             folder, resim, what="DSMC transient")
    if hit is not None:
        return hit
    if only_cached:
        return None
    if report:
        report(f"DSMC transient: d={d} alpha={alpha:g} T0/T_s={T0:g}, {replicas} replicas of N = {particles}")
    t0 = time.perf_counter()
    m = transient_replicas(d, q, alpha, xi_s, T0, replicas, particles, seed, t_end=t_end)
    body = {"sim_version": SIM_VERSION, "d": d, "q": q, "alpha": alpha, "xi_s": xi_s, "T0": T0, "replicas": replicas,
            "particles": particles, "seed": seed, "t_end": t_end, "t": m["t"][0].tolist(),
            "xi_ratio": (m["xi"] / xi_s).tolist(), "a2": m["a2"].tolist(), "a2_err": m["a2_err"].tolist(),
            "T": m["T"].tolist(), "T_err": m["T_err"].tolist(), "wall_s": time.perf_counter() - t0}
    entry = cache.write_entry(mine, body)
    return entry
