"""The measured Sonine input of the heat-flux estimator (issue 19 item 2): d ln zeta*/d ln xi* of IHS by
DSMC (kind zeta_slope) and the change it makes to kappa*, mu* (studies.lambda_dsmc)."""
import math

import numpy as np
import pytest

from imm_ns.dsmc.driver import measure
from imm_ns.dsmc.measurements.heat import Heat, coefficients_from
from imm_ns.dsmc.measurements.heat_theory import rates
from imm_ns.dsmc.measurements.zeta_slope import (SteadySlope, ZetaSlope, pair_cube_means, slope_theory,
                                                 steady_slope_theory)
from imm_ns.dsmc.params import SimParams
from imm_ns.errors import InputError


def test_elastic_slope_is_zero():
    """alpha = 1: the normal solution is the Maxwellian at every xi*, so the slope is 0 exactly; the DSMC's
    is 0 within 4 of its error bars (and the error bar is not absurdly large)."""
    r = measure(ZetaSlope(SimParams("ihs", 2, 1.0, 1.0, 0.5, 0.5, particles=20000, seed=3), {"replicas": 16}))
    v = r["values"]["zeta_slope"]
    assert v["theory"] == 0.0
    assert abs(v["value"]) < 4 * v["error"] and v["error"] < 0.02, v


def test_elastic_steady_slope_is_zero():
    """alpha = 1: every steady state is the Maxwellian, so the slope along them (kind zeta_slope_steady) is 0."""
    r = measure(SteadySlope(SimParams("ihs", 2, 1.0, 1.0, 0.5, 0.5, particles=20000, seed=3), {"replicas": 16}))
    v = r["values"]["zeta_slope_steady"]
    assert v["theory"] == 0.0
    assert abs(v["value"]) < 4 * v["error"] and v["error"] < 0.02, v


def test_steady_slope_refuses_the_threshold():
    with pytest.raises(InputError, match="needs a drag"):
        SteadySlope(SimParams("ihs", 2, 0.5, "threshold", 0.0, 0.5))


def test_cb_from_the_two_slopes_is_the_estimators():
    """c_B = nu zeta* [1 - (1 - b) s - b S_Y] (docs/sonine.md; docs/cb_slopes_independent.md) with the first
    Sonine slopes is the c_B of heat_theory.rates, within 1 % of its theta part: Appendix B's Delta (b8,
    linearized) and d a2/d theta (b9) are not the derivatives of one a2 whose steady curve is (b7) (0.35 %
    apart at d = 2, alpha = 0.3: docs/cb_slopes_independent.md), and S_Y here differences (b7) itself."""
    from imm_ns.dsmc.measurements.heat import DELTA, DELTA_S
    from imm_ns.dsmc.measurements.heat_theory import _coefficients, shape_weights
    from imm_ns.dsmc.measurements.heat_inputs import theta_part
    for p in (SimParams("ihs", 2, 0.2, 1.0, 0.5, 0.5), SimParams("ihs", 3, 0.5, 1.0, 0.5, 0.5),
              SimParams("ihs", 2, 0.6, 2.0, 0.5, 0.5)):
        nu, _, cb = rates(p)
        zeta = float(_coefficients(p)["zeta"][0])
        b = shape_weights(p, DELTA, DELTA_S)[0]
        s, sy = slope_theory(p), steady_slope_theory(p)
        assert 0 < b < 1 and sy != s
        assert nu * zeta * (1 - (1 - b) * s - b * sy) == pytest.approx(cb, abs=0.01 * abs(theta_part(p)))


def test_pair_estimator_of_the_maxwellian_cube_mean():
    """<|v1 - v2|^3> of a Maxwellian at T = 1 (m = 1): |v1 - v2| is Maxwell-distributed with temperature 2, so
    <g^3> = 2^(3/2) <c^3>, <c^3> = 16/sqrt(2 pi) (d = 3) and 3 sqrt(pi/2) (d = 2)."""
    rng = np.random.default_rng(5)
    for d, c3 in ((2, 3 * math.sqrt(math.pi / 2)), (3, 16 / math.sqrt(2 * math.pi))):
        v = rng.standard_normal((200_000, d))
        m = pair_cube_means([v], rng, pairings=4)[0]
        assert m == pytest.approx(2 ** 1.5 * c3, rel=0.01)


def test_theory_slope_is_the_estimators():
    """slope_theory is the Sonine part heat_theory.rates puts into lam: lam - nu (xi* + q zeta*) =
    -(1+q) nu zeta* slope."""
    from imm_ns.dsmc.measurements.heat_theory import _coefficients
    from imm_ns.dsmc.params import theory
    for p in (SimParams("ihs", 2, 0.2, "threshold", 0.0, 0.5), SimParams("ihs", 3, 0.5, 1.0, 0.5, 0.5)):
        nu, lam, _ = rates(p)
        zeta = float(_coefficients(p)["zeta"][0])
        assert lam - nu * (theory(p)[0] + 0.5 * zeta) == pytest.approx(-1.5 * nu * zeta * slope_theory(p), rel=1e-6)


def test_imm_is_refused():
    with pytest.raises(InputError, match="IHS only"):
        ZetaSlope(SimParams("imm", 2, 0.5, 1.0))


def test_shift_of_kappa_follows_the_weighted_integral():
    """studies.lambda_dsmc.shifts reruns the estimator with lam moved: for small moves the change of kappa*
    is -(dK_A/dlam) dlam / kappa_0, dK_A/dlam = int s e^{lam s} P_A ds (trapezoid + the fitted tail)."""
    from imm_ns.dsmc.measurements.heat_inputs import input_shifts as shifts
    p = SimParams("ihs", 2, 0.2, "threshold", 0.0, 0.5, particles=100_000, seed=92)
    nu, lam, cb = rates(p)
    t = 0.05 * np.arange(51)
    s = t / nu
    r1, r2 = lam + 1.5 * nu, lam + 5 * nu
    PA = -1.3 * np.exp(-r1 * s) - 0.2 * np.exp(-r2 * s)                 # a smooth two-mode relaxation
    PB = 0.1 * np.exp(-r1 * s)
    entry = {"t": list(t), "P_A": list(PA), "P_B": list(PB)}
    dslope = 1e-3
    dk, dm = shifts(entry, p, slope_theory(p) + dslope)
    from imm_ns.dsmc.measurements.heat_theory import _coefficients
    zeta = float(_coefficients(p)["zeta"][0])
    dlam = -1.5 * nu * zeta * dslope
    P2 = np.repeat(PA[None, :], 2, 0)
    kp = coefficients_from(t, P2, np.repeat(PB[None, :], 2, 0), p, inputs=(nu, lam + dlam, cb))[0]
    km = coefficients_from(t, P2, np.repeat(PB[None, :], 2, 0), p, inputs=(nu, lam - dlam, cb))[0]
    assert dk == pytest.approx((kp - km) / 2, rel=0.05)
    # dK_A/dlam = int s e^{lam s} P_A ds = -1.3 / (r1 - lam)^2 - 0.2 / (r2 - lam)^2, kappa* = -K_A / kappa_0
    d = p.d
    kappa0 = d * (d + 2) ** 2 / (4 * (d - 1) * nu)
    approx = (1.3 / (r1 - lam) ** 2 + 0.2 / (r2 - lam) ** 2) * dlam / kappa0
    assert dk == pytest.approx(approx, rel=0.1)
    assert math.isfinite(dm)


def test_study_table_from_the_shipped_results():
    """python -m imm_ns.studies.lambda_dsmc reads every slope from the shipped results (no run): one row per
    IHS heat point of fig9, each measured, every shift of kappa* within half an error bar (docs/sonine.md)."""
    from imm_ns.studies.lambda_dsmc import heat_points, table
    rows = table().splitlines()[2:]
    assert len(rows) == len(heat_points()) == 23
    assert not any("not run" in r for r in rows)
    shifts = [float(r.split("|")[8].split("±")[0]) for r in rows]
    assert max(abs(x) for x in shifts) < 0.5 and min(shifts) < -0.2          # d = 2, alpha = 0.2: -0.24
    mu = [float(r.split("|")[9]) for r in rows]                               # every point, the threshold's too
    assert max(abs(x) for x in mu) < 0.5 and min(mu) < -0.2
    steady = [r.split("|")[10].strip() for r in rows]
    assert all((t == "— (θ = 0)") == r.startswith("| threshold") for t, r in zip(steady, rows))
    both = [float(r.split("|")[12]) for r in rows if not r.startswith("| threshold")]
    assert len(both) == 11 and max(abs(x) for x in both) < 0.105            # both slopes measured: at most 0.10 sigma
    sy = [(float(t.split("±")[0]), float(t.split("±")[1]), float(r.split("|")[11])) for t, r in zip(steady, rows)
          if "±" in t]
    assert all(abs(v - th) < 5 * e for v, e, th in sy)                         # S_Y: the Sonine value is close


def test_theta_part_is_cbs_sonine_remainder():
    """lambda_dsmc.theta_part is c_B minus its s part nu zeta* (1 - s_Sonine): what rates() adds beyond the
    slope; zero at the threshold, and dropping it moves mu* only (kappa* depends on lam alone)."""
    from imm_ns.dsmc.measurements.heat_theory import _coefficients
    from imm_ns.dsmc.measurements.heat_inputs import theta_part, theta_part_shift
    p = SimParams("ihs", 2, 0.3, 1.0, 0.5, 0.5, particles=100_000, seed=1)
    nu, lam, cb = rates(p)
    zeta = float(_coefficients(p)["zeta"][0])
    assert cb == pytest.approx(nu * zeta * (1 - slope_theory(p)) + theta_part(p), rel=1e-9)
    assert 1e-4 < abs(theta_part(p) / cb) < 1e-2
    assert theta_part(SimParams("ihs", 2, 0.3, "threshold", 0.0, 0.5)) == 0.0
    t = 0.05 * np.arange(51)
    entry = {"t": list(t), "P_A": list(-np.exp(-2 * t / nu)), "P_B": list(0.1 * np.exp(-2 * t / nu))}
    assert theta_part_shift(entry, p) != 0.0


def test_shipped_measured_input_values_are_recomputed(tmp_path):
    """imm_ns/data/heat_inputs.json (what fig9 reads) holds, for every IHS heat point of fig9, the values a fresh
    computation from the shipped heat and slope results gives (python -m imm_ns.studies.lambda_dsmc
    --write-inputs), keyed by those results' checksums."""
    import json
    from imm_ns.dsmc.measurements.heat_inputs import DERIVED
    from imm_ns.studies.lambda_dsmc import heat_points, write_inputs
    shipped = json.loads(DERIVED.read_text())
    assert write_inputs(path=tmp_path / "fresh.json") == len(heat_points()) == len(shipped) == 23
    fresh = json.loads((tmp_path / "fresh.json").read_text())
    assert set(fresh) == set(shipped)
    for k, v in fresh.items():
        for q in ("kappa", "mu"):
            assert shipped[k][q] == pytest.approx(v[q], rel=1e-10)


def test_fig9_uses_the_measured_inputs():
    """fig9's IHS kappa*, mu* are the stored values moved by input_shifts with the measured slopes (the stored
    ones kept in *_sonine_inputs_*): at the threshold, d = 2, alpha = 0.2 the move is the study's -0.24 sigma
    (kappa*), and the error bars grow by the slopes' errors only (under 1 %)."""
    from imm_ns.dsmc.measurements.heat_inputs import input_shifts, slope_measurements
    from imm_ns.dsmc.params import theory
    from imm_ns.dsmc.sweep import run_points
    from imm_ns.figures.kinds import evaluate, load_builtin
    from imm_ns.models.imm import thermal_conductivity_elastic
    from imm_ns.studies.lambda_dsmc import heat_points
    cols, meta = evaluate(load_builtin("fig9"), sim="cache")
    i = int(np.argmin(np.abs(cols["alpha"] - 0.2)))
    new, old = cols["threshold_kappa_ratio_dsmc_ihs_d2"], cols["threshold_kappa_ratio_dsmc_ihs_sonine_inputs_d2"]
    enew, eold = cols["threshold_kappa_ratio_dsmc_ihs_d2_err"], cols["threshold_kappa_ratio_dsmc_ihs_sonine_inputs_d2_err"]
    (cond, m), = [(c, m) for c, m in heat_points([("threshold", 2, 0.2)])]
    slopes, _, which, _ = slope_measurements([m])
    h, z = run_points([m, slopes[0]], None, only_cached=True)
    dk = input_shifts(h.entry, m.params, z.entry["values"]["zeta_slope"]["value"])[0]
    ref = float(thermal_conductivity_elastic(2, theory(m.params)[0]))
    assert old[i] == pytest.approx(h.entry["values"]["kappa"]["value"] / ref, rel=1e-12)
    assert new[i] - old[i] == pytest.approx(dk / ref, rel=1e-6)
    assert -0.3 < (new[i] - old[i]) / eold[i] < -0.2
    ok = np.isfinite(enew)
    assert np.all(enew[ok] >= eold[ok]) and np.all(enew[ok] < 1.01 * eold[ok])
    assert meta["columns"]["threshold_kappa_ratio_dsmc_ihs_d2"]["estimator_inputs"].startswith("measured")
