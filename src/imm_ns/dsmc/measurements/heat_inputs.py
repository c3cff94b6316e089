"""The heat-flux estimator's Sonine inputs replaced by measured ones (issue 19 item 2; docs/sonine.md,
"Theory inputs of the estimator").

For IHS the estimator (:mod:`.heat`) takes lam and c_B from :func:`.heat_theory.rates`, whose a2-dependent
parts are first Sonine. Beyond the expansion both are fixed by two slopes of the cooling rate,

.. math::
    \\lambda = \\nu(\\xi^* + q\\zeta^*) - (1+q)\\nu\\zeta^* s, \\qquad
    c_B = \\nu\\zeta^*\\,[1 - (1-b)\\,s - b\\,S_Y],

s = d ln zeta*/d ln xi* at fixed theta (kind ``zeta_slope``) and S_Y = d ln zeta*/d ln xi*_s along the steady
states (kind ``zeta_slope_steady``, drag only; at the threshold b = 0), both measured by DSMC on the heat
replicas' own populations (:mod:`.zeta_slope`; the c_B formula re-derived independently in
docs/cb_slopes_independent.md). :func:`input_shifts` reruns the estimator on a stored result's mean
relaxation functions with the measured slopes in place of the theory's; :func:`measured_input_values`
adds the change to the stored values, with the slopes' own errors in quadrature.

The estimator reruns cost ~15 ms per heat point and import scipy.optimize (its tail fit): the values of the
shipped results are kept in ``imm_ns/data/heat_inputs.json``, keyed by a digest of what they are computed from
(:func:`derived_key`), and computed afresh for any other (:func:`measured_values`). The file is written deliberately
(``python -m imm_ns.studies.lambda_dsmc --write-inputs``); tests/test_zeta_slope.py recomputes every entry.
"""
from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np

SLOPE_REPLICAS = 128             # replicas of each slope measurement (the 28 shipped ones)
DERIVED = Path(__file__).resolve().parents[2] / "data" / "heat_inputs.json"


def slope_measurements(heats, replicas=SLOPE_REPLICAS):
    """The slope measurements of the IHS heat-flux measurements ``heats``: one ZetaSlope per physical point
    and one SteadySlope per physical point with drag, each with the seed and N of the first heat measurement
    there (its replicas' own populations). Returns (slopes, steadies, which, which_steady): the index of each
    heat measurement's slope in ``slopes`` and in ``steadies`` (None at the threshold)."""
    from imm_ns.dsmc.measurements.heat_theory import at_threshold
    from imm_ns.dsmc.measurements.zeta_slope import SteadySlope, ZetaSlope
    out = []
    for kind in (ZetaSlope, SteadySlope):
        first, which, ms = {}, [], []
        for m in heats:
            if kind is SteadySlope and at_threshold(m.params):
                which.append(None)
                continue
            if m.params.physical not in first:
                first[m.params.physical] = len(ms)
                ms.append(kind(m.params, {"replicas": replicas}))
            which.append(first[m.params.physical])
        out.append((ms, which))
    (slopes, which), (steadies, which_s) = out
    return slopes, steadies, which, which_s


def rerun_estimator(entry, p, inputs=None):
    """(kappa*, mu*) of the estimator on the stored mean relaxation functions of ``entry`` (a heat result), with
    the theory inputs (nu, lam, c_B) = ``inputs`` (None: those of :func:`.heat_theory.rates`, the cache key's)."""
    from imm_ns.dsmc.measurements.heat import coefficients_from
    t = np.asarray(entry["t"], float)
    PA, PB = (np.repeat(np.asarray(entry[k], float)[None, :], 2, 0) for k in ("P_A", "P_B"))
    k, m, _ = coefficients_from(t, PA, PB, p) if inputs is None else coefficients_from(t, PA, PB, p, inputs=inputs)
    return k, m


def _moved(entry, p, slope, steady=None):
    """(kappa*, mu*) of the estimator on ``entry``'s mean relaxation functions with lam and c_B moved by the
    differences of the measured s = ``slope`` and (drag) S_Y = ``steady`` from their first Sonine values
    (``steady`` None: S_Y moved with s, i.e. c_B's theta part kept)."""
    from imm_ns.dsmc.measurements.heat import DELTA, DELTA_S
    from imm_ns.dsmc.measurements.heat_theory import _coefficients, rates, shape_weights, theta_q
    from imm_ns.dsmc.measurements.zeta_slope import slope_theory, steady_slope_theory
    nu, lam, cb = rates(p)
    zeta = float(_coefficients(p)["zeta"][0])
    ds = slope - slope_theory(p)
    dsy = ds if steady is None else steady - steady_slope_theory(p)
    b = shape_weights(p, DELTA, DELTA_S)[0]
    d_lam = -(1 + theta_q(p)) * nu * zeta * ds
    d_cb = -nu * zeta * ((1 - b) * ds + b * dsy)
    return rerun_estimator(entry, p, (nu, lam + d_lam, cb + d_cb))


def input_shifts(entry, p, slope, steady=None):
    """(d kappa*, d mu*) of the stored heat result ``entry`` at ``p`` if its estimator used the measured
    s = ``slope`` and (drag) S_Y = ``steady`` instead of the first Sonine ones: lam and c_B moved by the
    differences. ``steady`` None: c_B's theta part kept at its Sonine value (S_Y moved with s; at the threshold
    b = 0 and c_B = nu zeta* (1 - s) either way)."""
    return tuple(np.subtract(_moved(entry, p, slope, steady), rerun_estimator(entry, p)))


def measured_input_values(entry, p, slope, steady=None):
    """{"kappa": (value, error), "mu": (value, error)}: the stored values of the heat result ``entry`` moved by
    :func:`input_shifts` with the measured slopes ``slope`` (and ``steady``), each a (value, error) pair; the
    slopes' errors (the estimator at value +- error, half the difference) added in quadrature to the stored
    errors."""
    s, se = slope
    sy, sye = steady if steady is not None else (None, None)
    dk, dm = input_shifts(entry, p, s, sy)
    spread = [np.subtract(_moved(entry, p, s + se, sy), _moved(entry, p, s - se, sy)) / 2]
    if steady is not None:
        spread.append(np.subtract(_moved(entry, p, s, sy + sye), _moved(entry, p, s, sy - sye)) / 2)
    var = np.sum(np.square(spread), axis=0)
    v = entry["values"]
    return {q: (v[q]["value"] + d, math.sqrt(v[q]["error"] ** 2 + float(e2)))
            for q, d, e2 in (("kappa", dk, var[0]), ("mu", dm, var[1]))}


def stored_inputs(heats, load, replicas=SLOPE_REPLICAS):
    """[(heat entry, slope entry, steady-slope entry or None)] for each heat measurement of ``heats``: its
    stored result and those of its slope measurements (:func:`slope_measurements`), loaded by ``load``
    (measurements -> outcomes, each measurement once; it says what a missing result is)."""
    slopes, steadies, which, which_s = slope_measurements(heats, replicas)
    unique = {m.key(): m for m in heats}                 # kappa* and mu* of a point: one heat result
    outs = load(list(unique.values()) + slopes + steadies)
    n, k = len(unique), len(slopes)
    heat = dict(zip(unique, outs[:n]))
    return [(heat[m.key()].entry, outs[n + i].entry, None if j is None else outs[n + k + j].entry)
            for m, i, j in zip(heats, which, which_s)]


def theta_part(p):
    """c_B's second Sonine part, -nu zeta*'(a2) theta/(1+q) d a2/d theta (IHS; 0 at the threshold, theta = 0)."""
    from imm_ns.dsmc.measurements.heat_theory import _coefficients, at_threshold, rates, theta_q, zeta_a2_slope
    if p.model != "ihs" or at_threshold(p):
        return 0.0
    nu = rates(p)[0]
    c = _coefficients(p)
    dz = zeta_a2_slope(p, float(c["a2"][0]))
    return -nu * dz * float(c["theta"][0]) / (1 + theta_q(p)) * float(c["a2_theta"][0])


def theta_part_shift(entry, p):
    """d mu* of the stored result ``entry`` with c_B's theta part (:func:`theta_part`) dropped altogether: the
    effect of a 100 % error of that Sonine input (mu* is linear in c_B, so a fraction f of it moves mu* by f times
    this; kappa* does not depend on c_B)."""
    from imm_ns.dsmc.measurements.heat_theory import rates
    part = theta_part(p)
    if part == 0.0:
        return 0.0
    nu, lam, cb = rates(p)
    return rerun_estimator(entry, p, (nu, lam, cb - part))[1] - rerun_estimator(entry, p)[1]


def derived_key(heat, slope, steady=None):
    """The key of one heat result's measured-input values: a digest of exactly what they are computed from
    (the heat entry's parameters, relaxation functions and values; the slopes' parameters and values), so that a
    rerun of the same measurement (the same numbers, another wall time and checksum) finds them."""
    import hashlib
    parts = [{k: heat[k] for k in ("params", "t", "P_A", "P_B", "values")}]
    parts += [None if e is None else {k: e[k] for k in ("params", "values")} for e in (slope, steady)]
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:32]


@functools.lru_cache(maxsize=1)
def _shipped():
    try:
        return json.loads(DERIVED.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}


def measured_values(heat, p, slope, steady=None):
    """:func:`measured_input_values` of the heat entry ``heat`` at ``p`` with the slope entries ``slope`` and
    (drag) ``steady`` (stored results of kinds zeta_slope, zeta_slope_steady): from the shipped file where it
    holds these three results (:func:`derived_key`), else computed."""
    got = _shipped().get(derived_key(heat, slope, steady))
    if got is not None:
        return {q: tuple(v) for q, v in got.items()}
    z = slope["values"]["zeta_slope"]
    y = None if steady is None else steady["values"]["zeta_slope_steady"]
    return measured_input_values(heat, p, (z["value"], z["error"]), None if y is None else (y["value"], y["error"]))


def write_derived(rows, path=DERIVED):
    """Write the measured-input values of ``rows`` [(heat entry, params, slope entry, steady entry or None)]
    (computed afresh) to ``path``, atomically. Returns the number of entries."""
    from imm_ns.files import atomic_write
    out = {}
    for heat, p, slope, steady in rows:
        z = slope["values"]["zeta_slope"]
        y = None if steady is None else steady["values"]["zeta_slope_steady"]
        vals = measured_input_values(heat, p, (z["value"], z["error"]), None if y is None else (y["value"], y["error"]))
        out[derived_key(heat, slope, steady)] = {q: [float(v), float(e)] for q, (v, e) in vals.items()}
    atomic_write(path, json.dumps(out, indent=1, sort_keys=True) + "\n")
    _shipped.cache_clear()
    return len(out)
