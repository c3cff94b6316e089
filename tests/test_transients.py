"""DSMC transients (issue 12): replicas from Maxwellians at T0 = 0.05 T_s (heating, T/T_s crosses a
decade) and 20 T_s (cooling) follow the exact moment equations of IMM, and with them approach the
unsteady normal solution a2(xi*) of (4.16)."""
from __future__ import annotations

import numpy as np
import pytest

from helpers import measure
from imm_ns.dsmc.measurements import Transient
from imm_ns.dsmc.measurements.transient import sample_times, transient_run
from imm_ns.dsmc.params import SimParams
from imm_ns.models import imm
from imm_ns.unsteady import solver as unsteady
from imm_ns.unsteady.moments import moment_trajectory

D, Q, ALPHA, XI_S = 3, 0.5, 0.5, 1.0
THETA = float(imm.theta_steady(ALPHA, D, Q, XI_S))
TIMES = sample_times(20.0)


@pytest.fixture(scope="module", params=[0.05, 20.0])
def run(request):
    T0 = request.param
    t = measure(Transient(SimParams("imm", D, ALPHA, XI_S, 0.5, Q, particles=10_000, seed=500), T0, {"replicas": 20}))
    r = t.result()
    m = {"T_runs": np.array(t.T), "a2_runs": np.array(t.a2), "replicas": 20, "T": np.array(r["T"]),
         "a2": np.array(r["a2"]), "a2_err": np.array(r["a2_err"]), "xi": XI_S * np.array(r["xi_ratio"])}
    tm, xi, a2 = moment_trajectory(D, Q, ALPHA, XI_S, T0, 0.0, t_end=21.0, num=20000)
    return T0, m, tm, xi, a2


def test_replicas_follow_the_exact_moment_equations(run):
    T0, m, tm, xi, a2 = run
    Tm = (XI_S / xi) ** (1 / (1 + Q))
    n = np.sqrt(m["replicas"])
    dT = m["T_runs"] / np.interp(TIMES, tm, Tm) - 1
    dA = m["a2_runs"] - np.interp(TIMES, tm, a2)
    zT = dT.mean(0) / (dT.std(0, ddof=1) / n)
    zA = dA.mean(0) / (dA.std(0, ddof=1) / n)
    assert np.all(np.abs(zT) < 4.5) and np.all(np.abs(zA) < 4.5), (T0, zT, zA)
    assert np.all(np.abs(dT.mean(0)) < 5e-3)          # < 0.5 % in T at N = 10^4 (the O(1/N) effects)
    if T0 < 1:                                         # the heating transient crosses a decade of T/T_s
        assert m["T"][0] < 0.1 < 1 / 1.01 < m["T"][-1] * 1.02


def test_transients_approach_the_normal_solution(run):
    """The replica mean's distance from a2_N(xi*) falls as xi* -> xi*_s: below 1/3 of |a2_N - a2_s|
    once |xi*/xi*_s - 1| < 0.3, while the Maxwellian start (a2 = 0) was far from it."""
    T0, m, *_ = run
    ratio = m["xi"] / XI_S
    normal = unsteady.normal_solution(m["xi"], D, Q, ALPHA, THETA)["a2"]
    a2_s = float(imm.kurtosis_steady(ALPHA, D, XI_S))
    near = (np.abs(ratio - 1) < 0.3) & (np.abs(ratio - 1) > 0.02)
    assert near.sum() >= 3
    assert np.all(np.abs(m["a2"][near] - normal[near]) < np.abs(normal[near] - a2_s) / 3 + 3 * m["a2_err"][near])


def test_a_transient_run_is_reproducible_and_starts_maxwellian():
    t1, T1, a1, _ = transient_run(D, Q, ALPHA, XI_S, 0.05, particles=2000, seed=3, t_end=1.0)
    t2, T2, a2, _ = transient_run(D, Q, ALPHA, XI_S, 0.05, particles=2000, seed=3, t_end=1.0)
    assert np.array_equal(T1, T2) and np.array_equal(a1, a2)
    assert t1[0] == 0 and T1[0] == pytest.approx(0.05, rel=0.05) and abs(a1[0]) < 0.05
    assert np.all(np.diff(T1[:20]) > -0.01)          # heating from a cold start
