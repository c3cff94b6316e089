r"""The Sonine part of the heat-flux estimator's theory inputs, measured by DSMC (issue 19 item 2).

For IHS the estimator (:mod:`imm_ns.dsmc.measurements.heat_theory`) takes from the first Sonine theory
the a2-dependent parts of lam (the temperature mode's relaxation rate) and c_B:

.. math::
    \lambda = \nu(\xi^* + q\zeta^*) - (1+q)\,\nu\zeta^*\,s, \qquad
    c_B = \nu\zeta^* - \nu\zeta^* s - \nu\zeta^{*\prime}(a_2)\,\frac{\theta}{1+q}\,\partial_\theta a_2, \qquad
    s = \frac{d\ln\zeta^*}{d\ln\xi^*}

(q = 1/2; the first Sonine theory gives s = xi* Delta d ln zeta*/d a2, Eqs. (b6), (b8)). The kind
``zeta_slope`` (:mod:`imm_ns.dsmc.measurements.zeta_slope`) measures s on the heat-flux replicas' own
captured populations, without the Sonine expansion, and ``zeta_slope_steady`` the slope S_Y along the
steady states, which fixes c_B's theta part: c_B = nu zeta* [1 - (1 - b) s - b S_Y]
(:mod:`imm_ns.dsmc.measurements.heat_inputs`). With the measured slopes in place of the theory's, the
estimator is rerun on the stored mean relaxation functions of each shipped heat-flux result: the change
of kappa* and mu* is the error the Sonine inputs make, in units of the result's error bar (fig9 shows the
values with the measured inputs).

``python -m imm_ns.studies.lambda_dsmc [--cache DIR] [--workers N] [--replicas R] [--run]`` prints the
table of docs/sonine.md ("Theory inputs of the estimator"); without ``--run`` only stored slopes are used.
``--write-inputs`` regenerates the shipped values fig9 reads (imm_ns/data/heat_inputs.json; deliberate).
"""
from __future__ import annotations

import argparse
import sys

from imm_ns.dsmc.measurements.heat_inputs import SLOPE_REPLICAS as REPLICAS, input_shifts as shifts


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


def table(cache=None, workers=None, replicas=REPLICAS, run=False, points=None, report=None):
    """Markdown rows: condition, d, alpha, measured and theory slope, d lam / lam, and the shifts of kappa*
    (with the part of it the slope's own error bar makes) and mu* in units of the stored result's error bars."""
    from imm_ns.dsmc.sweep import run_points
    from imm_ns.dsmc.measurements.heat_inputs import slope_measurements
    from imm_ns.dsmc.measurements.heat_theory import _coefficients, rates, theta_q
    heats = heat_points(points)
    slopes, steadies, which, which_s = slope_measurements([m for _, m in heats], replicas)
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


def write_inputs(cache=None, path=None):
    """Write the measured-input values of fig9's IHS heat points (the shipped file
    :data:`imm_ns.dsmc.measurements.heat_inputs.DERIVED`, or ``path``) from the stored results."""
    from imm_ns.dsmc.measurements.heat_inputs import DERIVED, stored_inputs, write_derived
    from imm_ns.dsmc.sweep import run_points

    def load(ms):
        outs = run_points(ms, cache, only_cached=True)
        if any(o is None for o in outs):
            raise SystemExit("lambda_dsmc: a heat or slope result is not stored; run with --run first")
        return outs
    heats = [m for _, m in heat_points()]
    rows = [(h, m.params, z, y) for m, (h, z, y) in zip(heats, stored_inputs(heats, load))]
    return write_derived(rows, DERIVED if path is None else path)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m imm_ns.studies.lambda_dsmc", description=__doc__.split("\n")[0])
    ap.add_argument("--cache", default=None)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--replicas", type=int, default=REPLICAS)
    ap.add_argument("--run", action="store_true", help="run the slopes not stored yet (a resumable DSMC sweep)")
    ap.add_argument("--write-inputs", action="store_true", help="write the shipped measured-input values of fig9 "
                    "(imm_ns/data/heat_inputs.json) from the stored results, then stop")
    a = ap.parse_args(argv)
    if a.write_inputs:
        print(f"wrote {write_inputs(a.cache)} heat points' measured-input values", file=sys.stderr)
        return
    print(table(a.cache, a.workers, a.replicas, a.run, report=lambda line: print(line, file=sys.stderr)))


if __name__ == "__main__":
    main()
