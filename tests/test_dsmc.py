"""DSMC: exactness against (3.13), conservation, reproducibility, cache, resume, --no-sim, parallel."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from helpers import a2_run, flat, measure
from imm_ns.dsmc import driver, kernel
from imm_ns.dsmc.estimate import MIN_TAIL, estimate
from imm_ns.dsmc.measurements import A2
from imm_ns.dsmc.params import SimParams, thermostat
from imm_ns.dsmc.sweep import run_points
from imm_ns.models import ihs, imm


def run_point(p, samples, folder, **kw):
    return flat(driver.run(A2(p, {"samples": samples}), folder, **kw).entry)

IMM_POINTS = [(a, d, xi) for a in (0.2, 0.5, 0.8) for d in (2, 3) for xi in (0.62, 1.0)]


@pytest.fixture(scope="module")
def imm_runs():
    out = []
    for k, (a, d, xi) in enumerate(IMM_POINTS):
        out.append(a2_run(SimParams("imm", d, a, xi, 0.5, 0.5, particles=10_000, seed=100 + k)))
    return out


def test_imm_agrees_with_eq_3_13(imm_runs):
    """(3.13) is exact for IMM: z = (a2_DSMC - a2_theory)/sigma. Each |z| < 3, and the 12 z's are
    consistent with N(0,1) (mean z^2 < 2.2, p ~ 0.01). (Per point |z| < 2 would fail ~43 % of the time
    for a perfect simulator with 12 points; the long runs check 2 sigma: benchmarks/dsmc_validation.py.)"""
    z = []
    for (a, d, xi), r in zip(IMM_POINTS, imm_runs):
        assert r["a2_theory"] == pytest.approx(float(imm.kurtosis_steady(a, d, xi)), rel=1e-15)
        assert 0 < r["a2_err"] < 1e-3, r["a2_err"]
        z.append((r["a2"] - r["a2_theory"]) / r["a2_err"])
        assert r["xi_reached"] == pytest.approx(xi, rel=5e-3)
    z = np.array(z)
    assert np.all(np.abs(z) < 3), z
    assert np.mean(z**2) < 2.2, z


def test_ihs_against_b7():
    """No exact result for IHS: the difference from the first-Sonine (b7) is reported, and is small."""
    r = a2_run(SimParams("ihs", 3, 0.5, 0.62, 0.5, particles=10_000, seed=7))
    assert abs(r["a2"] - float(ihs.kurtosis_steady(0.5, 3, 0.62))) < 5 * r["a2_err"] + 2e-3
    assert r["collisions"] / r["attempts"] > 0.15           # the majorant is not wastefully large
    assert r["xi_reached"] == pytest.approx(0.62, rel=2e-2)


def test_collisions_conserve_momentum_and_dissipate_energy():
    """Few particles, so pairs repeat within a chunk: events are sequential, never on stale velocities."""
    from imm_ns.dsmc.rng import seed_state
    rng = np.random.default_rng(3)
    for alpha in (1.0, 0.6):
        for ihs_kernel in (False, True):
            s = np.zeros((3, 4))
            s[:, :3] = rng.standard_normal((3, 3))
            v = s[:, :3]
            p0, e0 = v.sum(axis=0), (v**2).sum()
            ref = s.copy()
            st = seed_state(17, 8)
            k = 200
            _, _, coll, _, _ = kernel.exact_chunk(s, kernel.dims(3), 0.0, 1.0, 1.0, k, st.copy(), alpha, 0.0, 0.0,
                                                  ihs_kernel, 10.0)
            assert coll > 0
            np.testing.assert_allclose(v.sum(axis=0), p0, atol=1e-12)
            if alpha == 1.0:
                assert (v**2).sum() == pytest.approx(e0, rel=1e-12)
            else:
                assert (v**2).sum() < e0
            # the same attempts one at a time (same random streams, although the pair indices are drawn
            # ahead within a chunk) give the same velocities
            w, st1, t = ref.copy(), st.copy(), 0.0
            for _ in range(k):
                t = kernel.exact_chunk(w, kernel.dims(3), t, 1.0, 1.0, 1, st1, alpha, 0.0, 0.0, ihs_kernel, 10.0)[0]
            np.testing.assert_allclose(w, s, rtol=1e-12, atol=1e-12)


def test_thermostat_chunking_and_clock_rebase_do_not_change_the_dynamics():
    """With drag and noise, one chunk of k attempts equals k chunks of one attempt, and rebasing the
    drag clocks (G *= F, F = 1) between attempts changes nothing beyond rounding. The long chunk runs
    to gamma t ~ 340, so F passes 1e-100 and the kernel rebases inside the loop too."""
    from imm_ns.dsmc.rng import seed_state
    rng = np.random.default_rng(5)
    for d in (2, 3):
        s = np.ones((7, d + 1))
        s[:, :d] = rng.standard_normal((7, d))
        ref = s.copy()
        st = seed_state(23, 8)
        k = 3000
        t, F, *_ = kernel.exact_chunk(s, kernel.dims(d), 0.0, 1.0, 3.5, k, st.copy(), 0.7, 0.4, 0.9, False, 1.0)
        w, st1, t1, F1 = ref.copy(), st.copy(), 0.0, 1.0
        for i in range(k):
            t1, F1, *_ = kernel.exact_chunk(w, kernel.dims(d), t1, F1, 3.5, 1, st1, 0.7, 0.4, 0.9, False, 1.0)
            if i % 7 == 0:
                kernel.rebase_clocks(w, F1)
                F1 = 1.0
        assert t1 == pytest.approx(t, rel=1e-12) and 0.4 * t > 300
        assert F > 1e-100                                 # rebased inside the chunk
        np.testing.assert_allclose(w[:, :d], s[:, :d], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(w[:, d] * F1, s[:, d] * F, rtol=1e-10)      # the same OU factors
        # the clock is the exact OU factor: G_p F = exp(-gamma (t - t_p)) <= 1
        assert np.all(s[:, d] * F <= 1 + 1e-12)


def test_random_numbers():
    """The compiled generator: normals with the right moments and tails, directions uniform on the sphere."""
    from math import erfc, sqrt

    from imm_ns.dsmc.rng import seed_state
    n = 4_000_000
    x = kernel.normals(seed_state(1), n)
    assert abs(x.mean()) < 4 / sqrt(n) and abs(x.var() - 1) < 4 * sqrt(2 / n)
    assert abs((x**4).mean() - 3) < 4 * sqrt(96 / n)
    for c in (1.0, 2.0, 3.0, 4.0):
        p = erfc(c / sqrt(2))
        assert abs((np.abs(x) > c).mean() - p) < 4 * sqrt(p * (1 - p) / n), c
    assert not np.array_equal(kernel.normals(seed_state(1), 10), kernel.normals(seed_state(2), 10))
    np.testing.assert_array_equal(kernel.normals(seed_state(3), 10), kernel.normals(seed_state(3), 10))
    for d in (2, 3, 4):
        m = 100_000
        acc = kernel.unit_vectors(seed_state(4), m, d)
        np.testing.assert_allclose(np.linalg.norm(acc, axis=1), 1.0, rtol=1e-12)
        np.testing.assert_allclose((acc**2).mean(axis=0), 1 / d, atol=4 / sqrt(m))
        assert np.abs(acc.mean(axis=0)).max() < 4 / sqrt(m)
    # exponentials (ziggurat): mean, variance and tails, including beyond the base strip at 7.697
    e = kernel.exponentials(seed_state(5), n)
    assert abs(e.mean() - 1) < 4 / sqrt(n) and abs(e.var() - 1) < 4 * sqrt(8 / n)
    assert e.min() >= 0
    for c in (0.5, 1.0, 3.0, 7.0, 7.697117470131487, 9.0):
        p = np.exp(-c)
        assert abs((e > c).mean() - p) < 4 * sqrt(p * (1 - p) / n) + 1 / n, c


def test_index_stays_in_range_when_the_uniform_is_exactly_one():
    """The largest 64-bit word gives U = 1.0 exactly (half-ulp rounding; found in review): the index
    must still be below n (the compiled loop has no bounds check)."""
    m = (1 << 64) - 1
    r = (m * pow(9, -1, 1 << 64)) & m                 # xoshiro256** output = rotl(s1 * 5, 7) * 9
    s1 = ((((r >> 7) | (r << 57)) & m) * pow(5, -1, 1 << 64)) & m
    state = (np.uint64(1), np.uint64(s1), np.uint64(2), np.uint64(3))
    assert int(kernel.next_u64(state)[0]) == m and kernel.uniform(state)[0] == 1.0
    for n in (2, 3, 10, 10_000):
        assert kernel.index(state, n)[0] == n - 1


def test_kernel_against_a_plain_reference():
    """One compiled chunk with drag and noise against a plain-Python replay of the same random
    streams that advances each particle with exp(-gamma (t - t_p)) and expm1 from its own last event
    time (the scheme of the previous version): the drag clocks, the lookahead of the pair indices
    and the stack vectors change nothing but rounding. IMM and IHS, d = 2 and 3."""
    from imm_ns.dsmc.rng import seed_state

    def w(S):
        return tuple(np.uint64(x) for x in S)

    rng = np.random.default_rng(8)
    # rate 2.5: gamma dt ~ 0.1, F advanced by math.exp; rate 2000: gamma dt ~ 1e-4, by the Taylor series
    for d, ihs_kernel, rate in ((2, False, 2.5), (3, False, 2.5), (2, True, 2.5), (3, True, 2.5), (3, False, 2000.0),
                                (3, True, 2000.0)):
        n, k, alpha, gamma, xi2, gmax = 6, 400, 0.6, 0.3, 0.8, 6.0
        s = np.ones((n, d + 1))
        s[:, :d] = rng.standard_normal((n, d))
        v, tl, t = s[:, :d].copy(), np.zeros(n), 0.0
        st = seed_state(31, 8)
        S, Si = w(st[:4]), w(st[4:])
        t_end, F, coll, *_ = kernel.exact_chunk(s, kernel.dims(d), 0.0, 1.0, rate, k, st, alpha, gamma, xi2,
                                                ihs_kernel, gmax)
        u = np.empty(d)
        done = 0
        for _ in range(k):
            x, S = kernel.exponential(w(S))
            t += x / rate
            i, j, Si = kernel._pair(w(Si), n)
            z = np.empty(2 * d)
            for c in range(2 * d):
                z[c], S = kernel.normal(w(S))
            for p, zz in ((i, z[:d]), (j, z[d:])):
                e = np.exp(-gamma * (t - tl[p]))
                v[p] = v[p] * e + np.sqrt(-xi2 * np.expm1(-2 * gamma * (t - tl[p])) / (2 * gamma)) * zz
                tl[p] = t
            g = v[i] - v[j]
            if ihs_kernel:
                gn = np.sqrt(g @ g)
                acc, S = kernel.uniform(w(S))
                if acc * gmax >= gn:
                    continue
                uu, S = kernel.uniform(w(S))
                x = np.sqrt(1 - uu ** (2 / (d - 1)))
                S = kernel.unit_vector(w(S), u, d)
                perp = u - (u @ g) * g / (g @ g)
                sig = x * g / gn + np.sqrt(max(0.0, 1 - x * x)) * perp / np.sqrt(perp @ perp)
            else:
                S = kernel.unit_vector(w(S), u, d)
                sig = u.copy()
            dv = 0.5 * (1 + alpha) * (sig @ g) * sig
            v[i] -= dv
            v[j] += dv
            done += 1
        assert done == coll > 0 and t == pytest.approx(t_end, rel=1e-13)
        np.testing.assert_allclose(s[:, :d], v, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(s[:, d] * F, np.exp(-gamma * (t - tl)), rtol=1e-12)


def test_momentum_does_not_drift():
    sim = A2(SimParams("imm", 3, 0.5, 1.0, 0.5, particles=2000, seed=5))
    sim.start()
    for _ in range(300):
        sim.step()
    assert np.abs(sim.gas.v.mean(axis=0)).max() < 0.05     # removed at every measurement


def test_only_the_physics_needed():
    g, x2 = thermostat(SimParams("imm", 3, 0.5, "threshold", 0.0))
    assert g == 0.0 and x2 > 0                          # no drag term for the stochastic thermostat
    g, x2 = thermostat(SimParams("imm", 3, 0.5, 1.0, 0.5))
    assert g == pytest.approx((1.0 - (1 - 0.25) / 6) / 2)


def test_same_seed_same_numbers():
    a = a2_run(SimParams("ihs", 2, 0.7, 1.0, particles=1000, seed=11))
    b = a2_run(SimParams("ihs", 2, 0.7, 1.0, particles=1000, seed=11))
    c = a2_run(SimParams("ihs", 2, 0.7, 1.0, particles=1000, seed=12))
    assert a["a2"] == b["a2"] and a["collisions"] == b["collisions"]
    assert a["a2"] != c["a2"]


def test_relaxation_is_detected():
    """MSER cuts a deliberate transient (a series that starts far off)."""
    rng = np.random.default_rng(0)
    y = 0.02 + 1e-3 * rng.standard_normal(2000)
    y[:100] += 0.05 * np.exp(-np.arange(100) / 10)
    est = estimate(y, np.ones(2000) + 1e-3 * rng.standard_normal(2000))
    assert 20 <= est["relaxation_samples"] <= 150
    assert 0 < est["a2_err"] < 1e-4
    assert est["a2"] == pytest.approx(0.02, abs=3 * est["a2_err"])


def test_no_error_bar_from_short_batches():
    """Batches shorter than MIN_BATCH samples underestimate the error (measured, docs/dsmc.md):
    below MIN_TAIL post-relaxation samples a run has a mean but no error."""
    y = 0.02 + 1e-3 * np.random.default_rng(1).standard_normal(MIN_TAIL)
    short = estimate(y, np.ones(MIN_TAIL))
    assert short["samples"] < MIN_TAIL and short["a2_err"] == float("inf") and abs(short["a2"] - 0.02) < 1e-3
    full = estimate(np.concatenate([y, y[:100]]), np.ones(MIN_TAIL + 100))
    assert full["samples"] >= MIN_TAIL and np.isfinite(full["a2_err"]) and full["batch_samples"] >= 50


def test_error_bars_are_calibrated_across_replicas():
    """80 independent runs: the spread of a2 between them matches the mean reported error within
    3.5 sigma of the ratio's own scatter (~0.08): a gross miscalibration fails; the 5 % level needs
    the replica benchmark (benchmarks/dsmc_replicas.py: 0.98 over 200 runs of this setting)."""
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(2) as ex:
        res = list(ex.map(_replica, range(80)))
    a2, err = np.array([r[0] for r in res]), np.array([r[1] for r in res])
    ratio = a2.std(ddof=1) / err.mean()
    assert 0.72 < ratio < 1.28, ratio


def _replica(seed):
    r = a2_run(SimParams("imm", 3, 0.5, 0.62, 0.5, particles=2000, seed=900 + seed))
    return r["a2"], r["a2_err"]


def test_killed_run_resumes_as_if_never_stopped(tmp_path):
    """A subprocess is killed mid-run (SIGKILL after its first checkpoint); rerun, it resumes from the
    checkpoint and reports exactly the numbers of an uninterrupted run."""
    args = ["--model", "imm", "--d", "3", "--alpha", "0.5", "--xi", "1", "--particles", "10000", "--samples", "4000",
            "--seed", "4", "--format", "json"]
    env = {**os.environ, "IMM_NS_CHECKPOINT_EVERY": "20"}
    cmd = [sys.executable, "-m", "imm_ns.cli", "simulate", *args, "--cache", str(tmp_path / "c")]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while time.time() < deadline and not list((tmp_path / "c").glob("*.ckpt.npz")):
        time.sleep(0.05)
    assert list((tmp_path / "c").glob("*.ckpt.npz")), "no checkpoint written"
    time.sleep(0.3)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not list((tmp_path / "c").glob("*.json")), "killed too late: the run had finished"
    resumed = json.loads(subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout)
    fresh_cmd = [sys.executable, "-m", "imm_ns.cli", "simulate", *args, "--cache", str(tmp_path / "fresh")]
    fresh = json.loads(subprocess.run(fresh_cmd, capture_output=True, text=True, check=True).stdout)
    for key in ("value", "error", "T", "collisions", "samples", "relaxation_samples", "tau_int"):
        assert resumed[key] == fresh[key], key
    assert resumed["wall_s"] > 0


def test_cache_makes_replotting_free(tmp_path, monkeypatch):
    p = SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=1)
    r1 = run_point(p, 1100, tmp_path)
    monkeypatch.setattr(A2, "step", None)               # a second call must not simulate
    r2 = run_points([A2(p, {"samples": 1100})], tmp_path)[0]
    assert r2.cached and flat(r2.entry)["a2"] == r1["a2"]
    # a different parameter is a different key
    assert run_points([A2(SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=2), {"samples": 1100})],
                      tmp_path, only_cached=True) == [None]


def test_parallel_sweep_matches_serial(tmp_path):
    pts = [SimParams("imm", 2, a, 1.0, particles=1000, seed=3) for a in (0.3, 0.7)]
    par = run_points([A2(p, {"samples": 1100}) for p in pts], tmp_path / "par", workers=2)
    ser = [run_point(p, 1100, tmp_path / "ser") for p in pts]
    assert [flat(o.entry)["a2"] for o in par] == [r["a2"] for r in ser]


def test_identical_points_run_once(tmp_path):
    """Figs. 4-6 ask for the same heat-flux points: a sweep runs each key once and returns it for each."""
    p = SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=3)
    out = run_points([A2(p, {"samples": 1100}), A2(p, {"samples": 1100})], tmp_path)
    assert out[0] is out[1] and not out[0].cached


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    p = SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=9)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        r = run_points([A2(p, {"samples": 1100})], tmp_path / "dask", scheduler=cl.scheduler_address)
    assert flat(r[0].entry)["a2"] == run_point(p, 1100, tmp_path / "local")["a2"]


@pytest.mark.parametrize("stop", [215, 217, 233])
def test_resume_with_accuracy_stop_is_exact(tmp_path, stop):
    """Stopped at a sample count that is not a multiple of the check interval and resumed, an
    --accuracy run stops where the uninterrupted one does, with the same numbers (found in review)."""
    p = SimParams("imm", 3, 0.5, 0.62, particles=2000, seed=3)
    ref = flat(driver.run(A2(p, {"accuracy": 1.2e-3}), tmp_path / "ref").entry)
    out = driver.run(A2(p, {"accuracy": 1.2e-3}), tmp_path / "c", stop_after_steps=stop)
    assert out is None or stop > ref["total_samples"]
    res = flat(driver.run(A2(p, {"accuracy": 1.2e-3}), tmp_path / "c").entry)
    assert (res["a2"], res["total_samples"]) == (ref["a2"], ref["total_samples"])


def test_a_short_run_is_extended_until_it_has_an_error_bar():
    """A sample-count run whose relaxation cut leaves fewer than MIN_TAIL samples is extended, 100 samples at
    a time, until it has them: an a2 result always has an error bar (a result without one is never stored)."""
    m = A2(SimParams("imm", 3, 0.5, 0.62, particles=1000, seed=2), {"samples": 1100})
    m.start()
    for _ in range(1100):
        m.step()
    m.a2s[:300] = [x + 0.5 for x in m.a2s[:300]]       # a long transient: the cut leaves < MIN_TAIL
    assert estimate(m.a2s, m.Ts)["samples"] < MIN_TAIL and not m.done()
    while not m.done():
        m.step()
    assert estimate(m.a2s, m.Ts)["samples"] >= MIN_TAIL and (len(m.a2s) - 1100) % 100 == 0


def test_simulate_rejects_bad_samples_and_marks_cached_results(tmp_path):
    from click.testing import CliRunner

    from imm_ns.cli import main
    for bad in ("0", "-3", "2.5"):
        r = CliRunner().invoke(main, ["simulate", "--samples", bad, "--cache", str(tmp_path)])
        assert r.exit_code == 2 and "--samples" in r.stderr and "\n" not in r.stderr.strip(), (bad, r.stderr)
    args = ["simulate", "--particles", "1000", "--samples", "1100", "--cache", str(tmp_path), "--format", "json"]
    first = CliRunner().invoke(main, args)
    again = CliRunner().invoke(main, args)
    assert json.loads(first.stdout)["cached"] is False and "read from" not in first.stderr
    assert json.loads(again.stdout)["cached"] is True and f"read from the cache at {tmp_path}" in again.stderr
    r = CliRunner().invoke(main, ["simulate", "--xi", "0.01", "--cache", str(tmp_path)])
    assert r.exit_code == 2 and "allowed: xi*_s >=" in r.stderr


def test_the_z_rule_has_a_one_percent_false_alarm_at_any_size():
    """The validations' rule scales with the number of values (a fixed |z| < 3 fails 11 % of the time for
    42 values of a perfect simulator): about 1 % false alarms at n = 9 and 42, and it does fail a 3-sigma
    bias of one value in nine or a 30 % miscalibration of 42 error bars most of the time."""
    from imm_ns.dsmc.estimate import z_rule
    rng = np.random.default_rng(2)
    for n in (9, 42):
        alarms = np.mean([not z_rule(rng.standard_normal(n)) for _ in range(3000)])
        assert 0.004 < alarms < 0.02, (n, alarms)
    biased = np.mean([not z_rule(rng.standard_normal(9) + np.r_[4.5, np.zeros(8)]) for _ in range(1000)])
    wide = np.mean([not z_rule(1.3 * rng.standard_normal(42)) for _ in range(1000)])
    assert biased > 0.5 and wide > 0.5, (biased, wide)
