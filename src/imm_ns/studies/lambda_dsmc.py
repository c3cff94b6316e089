r"""The Sonine part of the heat-flux estimator's theory inputs, measured by DSMC (issue 19 item 2).

For IHS the estimator (:mod:`imm_ns.dsmc.measurements.heat_theory`) takes from the first Sonine theory
the a2-dependent parts of lam (the temperature mode's relaxation rate) and c_B:

.. math::
    \lambda = \nu(\xi^* + q\zeta^*) - (1+q)\,\nu\zeta^*\,s, \qquad
    c_B = \nu\zeta^* - \nu\zeta^* s - \nu\zeta^{*\prime}(a_2)\,\frac{\theta}{1+q}\,\partial_\theta a_2, \qquad
    s = \frac{d\ln\zeta^*}{d\ln\xi^*}

(q = 1/2; the first Sonine theory gives s = xi* Delta d ln zeta*/d a2, Eqs. (b6), (b8)). The kind
``zeta_slope`` (:mod:`imm_ns.dsmc.measurements.zeta_slope`) measures s on the heat-flux replicas' own
captured populations, without the Sonine expansion. With the measured s in place of the theory's, the
estimator is rerun on the stored mean relaxation functions of each shipped heat-flux result: the change
of kappa* and mu* is the error the Sonine s makes, in units of the result's error bar. Away from the
threshold c_B has a second Sonine part, -nu zeta*'(a2) theta/(1+q) d a2/d theta, not measured: its effect
is bounded by the change of mu* with that part dropped altogether (:func:`theta_part_shift`).

``python -m imm_ns.studies.lambda_dsmc [--cache DIR] [--workers N] [--replicas R] [--run]`` prints the
table of docs/sonine.md ("Theory inputs of the estimator"); without ``--run`` only stored slopes are used.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

REPLICAS = 128


def _rerun(entry, p, inputs):
    """(kappa*, mu*) of the estimator on the stored mean relaxation functions of ``entry``, with the theory
    inputs (nu, lam, c_B) = ``inputs`` (None: the cache key's own)."""
    from imm_ns.dsmc.measurements.heat import coefficients_from
    t = np.asarray(entry["t"], float)
    PA, PB = (np.repeat(np.asarray(entry[k], float)[None, :], 2, 0) for k in ("P_A", "P_B"))
    k, m, _ = coefficients_from(t, PA, PB, p) if inputs is None else coefficients_from(t, PA, PB, p, inputs=inputs)
    return k, m


def shifts(entry, p, slope, steady=None):
    """(d kappa*, d mu*) of the stored heat-flux result ``entry`` at ``p`` if its estimator used the
    measured d ln zeta*/d ln xi* = ``slope`` instead of the theory's, and (drag) the measured slope along the
    steady states S_Y = ``steady``: lam and c_B = nu zeta* [1 - (1 - b) s - b S_Y] (docs/sonine.md) moved by
    the differences from their first Sonine values. ``steady`` None: c_B's theta part kept at its Sonine value
    (S_Y moved with s; at the threshold b = 0 and c_B = nu zeta* (1 - s) either way)."""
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
    k0, m0 = _rerun(entry, p, None)
    k1, m1 = _rerun(entry, p, (nu, lam + d_lam, cb + d_cb))
    return k1 - k0, m1 - m0


def theta_part(p):
    """c_B's second Sonine part, -nu zeta*'(a2) theta/(1+q) d a2/d theta (IHS; 0 at the threshold, theta = 0)."""
    from imm_ns.dsmc.measurements.heat_theory import _coefficients, at_threshold, rates, theta_q
    from imm_ns.models import ihs
    if at_threshold(p):
        return 0.0
    nu = rates(p)[0]
    c = _coefficients(p)
    a2, h = float(c["a2"][0]), 1e-6
    dz = float((ihs.cooling_rate(p.alpha, p.d, a2 + h) - ihs.cooling_rate(p.alpha, p.d, a2 - h)) / (2 * h))
    return -nu * dz * float(c["theta"][0]) / (1 + theta_q(p)) * float(c["a2_theta"][0])


def theta_part_shift(entry, p):
    """d mu* of the stored result ``entry`` with c_B's theta part (:func:`theta_part`) dropped altogether: a
    bound on what any error of that unmeasured Sonine input can do (kappa* does not depend on c_B)."""
    from imm_ns.dsmc.measurements.heat_theory import rates
    part = theta_part(p)
    if part == 0.0:
        return 0.0
    nu, lam, cb = rates(p)
    return _rerun(entry, p, (nu, lam, cb - part))[1] - _rerun(entry, p, None)[1]


def heat_points(points=None):
    """The IHS heat-flux measurements of fig9 (all, or those at ``points``: (condition, d, alpha))."""
    from imm_ns.dsmc.measurements import Heat
    from imm_ns.figures.kinds import load_builtin
    from imm_ns.figures.simulated import points as scene_points
    out = []
    for m in scene_points(load_builtin("fig9")):
        p = m.params
        if isinstance(m, Heat) and p.model == "ihs":
            cond = "threshold" if p.xi == "threshold" else f"xi*_s = {p.xi:g}"
            if (points is None or (cond, p.d, p.alpha) in points) and not any(m.key() == o.key() for _, o in out):
                out.append((cond, m))
    return out


def slope_points(heats, replicas=REPLICAS, kind=None):
    """One ZetaSlope (or ``kind``: SteadySlope, drag points only) per physical point of ``heats``, with the
    seed and N of the first heat point there (its replicas' own populations); returns (measurements, index of
    each heat point's measurement; None where the kind does not apply)."""
    from imm_ns.dsmc.measurements.heat_theory import at_threshold
    from imm_ns.dsmc.measurements.zeta_slope import ZetaSlope
    kind = ZetaSlope if kind is None else kind
    first, which = {}, []
    for _, m in heats:
        if kind is not ZetaSlope and at_threshold(m.params):
            which.append(None)
            continue
        first.setdefault(m.params.physical, len(first))
        which.append(first[m.params.physical])
    ms = [None] * len(first)
    for (_, m), k in zip(heats, which):
        if k is not None and ms[k] is None:
            ms[k] = kind(m.params, {"replicas": replicas})
    return ms, which


def table(cache=None, workers=None, replicas=REPLICAS, run=False, points=None, report=None):
    """Markdown rows: condition, d, alpha, measured and theory slope, d lam / lam, and the shifts of kappa*
    (with the part of it the slope's own error bar makes) and mu* in units of the stored result's error bars."""
    from imm_ns.dsmc.sweep import run_points
    from imm_ns.dsmc.measurements.heat_theory import _coefficients, rates, theta_q
    from imm_ns.dsmc.measurements.zeta_slope import SteadySlope
    heats = heat_points(points)
    slopes, which = slope_points(heats, replicas)
    steadies, which_s = slope_points(heats, replicas, SteadySlope)
    got = run_points([m for _, m in heats], cache, only_cached=True)
    done = run_points(slopes + steadies, cache, workers=workers, only_cached=not run, report=report)
    meas = [done[k] for k in which]
    meas_s = [None if k is None else done[len(slopes) + k] for k in which_s]
    rows = ["| condition | d | α | replicas (κ*) | d ln ζ*/d ln ξ* (DSMC) | first Sonine | Δλ/λ | Δκ*/σ(κ*) | Δμ*/σ(μ*) "
            "| d ln ζ*/d ln ξ*ₛ, steady states (DSMC) | first Sonine | Δμ*/σ(μ*), both slopes |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (cond, m), h, z, zs, ks in zip(heats, got, meas, meas_s, which_s):
        p = m.params
        if h is None or z is None:
            rows.append(f"| {cond} | {p.d} | {p.alpha:g} | {m.rule['replicas']} | not run | | | | | | | |")
            continue
        v = z.entry["values"]["zeta_slope"]
        dk, dm = shifts(h.entry, p, v["value"])
        dk_e = abs(shifts(h.entry, p, v["value"] + v["error"])[0] - shifts(h.entry, p, v["value"] - v["error"])[0]) / 2
        nu, lam, _ = rates(p)
        zeta = float(_coefficients(p)["zeta"][0])
        dl = -(1 + theta_q(p)) * nu * zeta * (v["value"] - v["theory"]) / lam
        he = h.entry["values"]
        if ks is None:
            steady = "— (θ = 0) | | —"
        elif zs is None:
            steady = "not run | |"
        else:
            w = zs.entry["values"]["zeta_slope_steady"]
            both = shifts(h.entry, p, v["value"], w["value"])[1]
            steady = f"{w['value']:.4f} ± {w['error']:.4f} | {w['theory']:.4f} | {both / he['mu']['error']:+.2f}"
        rows.append(f"| {cond} | {p.d} | {p.alpha:g} | {m.rule['replicas']} | {v['value']:.4f} ± {v['error']:.4f} | {v['theory']:.4f} | "
                    f"{dl:+.2e} | {dk / he['kappa']['error']:+.2f} ± {dk_e / he['kappa']['error']:.2f} | "
                    f"{dm / he['mu']['error']:+.2f} | {steady} |")
    return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m imm_ns.studies.lambda_dsmc", description=__doc__.split("\n")[0])
    ap.add_argument("--cache", default=None)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--replicas", type=int, default=REPLICAS)
    ap.add_argument("--run", action="store_true", help="run the slopes not stored yet (a resumable DSMC sweep)")
    a = ap.parse_args(argv)
    print(table(a.cache, a.workers, a.replicas, a.run, report=lambda line: print(line, file=sys.stderr)))


if __name__ == "__main__":
    main()
