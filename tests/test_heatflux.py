"""DSMC heat-flux coefficients (imm_ns.dsmc.heatflux, docs/dsmc_heatflux.md) against the exact IMM
moment results, independent of the DSMC: the heat-flux moments of the prepared sources A (4.26) and
B (4.27) follow from (4.14), (4.29.1) and the exact a2 derivatives (4.17), (4.19) (re-derived without
access to this code in docs/heatflux_independent.md, item 3), and kappa*, mu* from (5.15), (5.16)."""
import math

import numpy as np
import pytest

from imm_ns.dsmc import driver
from imm_ns.dsmc.estimate import z_rule
from imm_ns.dsmc.gas import particle_state
from imm_ns.dsmc.measurements import Heat
from imm_ns.dsmc.measurements import heat_states as hf
from imm_ns.dsmc.measurements.heat import validation_points
from imm_ns.dsmc.measurements.heat_theory import theory_values
from imm_ns.dsmc.params import SimParams
from imm_ns.dsmc.store import Store
from imm_ns.models.transport import coefficients


def _heat(p, R):
    """R replicas of the heat-flux measurement stepped in memory: their arrays and the estimate."""
    m = Heat(p, {"replicas": max(R, 16)})
    m.start()
    for _ in range(R):
        m.step()
    (k, mu, eD), err, _ = m.estimate()
    th = theory_values(p)
    out = {"PA": np.array(m.PA), "PB": np.array(m.PB), "PD": np.array(m.PD), "t": 0.05 * np.arange(51), "replicas": R}
    for q, v, e, t in zip(("kappa", "mu", "eD"), (k, mu, eD), err, th):
        out.update({q: v, q + "_err": e, q + "_theory": t})
    return out


@pytest.fixture(scope="module")
def run():
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=20_000, seed=3)
    return p, _heat(p, 12)


def test_divergence_source_has_the_exact_fourth_moment(run):
    """<v^4, D> of the prepared isotropic state: -d(d+2)[(2(1+q)/d + 1) xi* Delta + theta/(1+q) da2/dtheta]
    (from (4.29), (4.14), (4.29.1); 2 d (d+2) e_D* (nu_4|0* + 4 gamma*) by (5.17))."""
    p, r = run
    c = coefficients("imm", [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=float(p.xi))
    xd, tt = float(p.xi) * float(c["Delta"][0]), float(c["theta_term"][0])
    exact = -p.d * (p.d + 2) * ((2 * (1 + p.q) / p.d + 1) * xd + tt)
    P = r["PD"][:, 0]
    err = P.std(ddof=1) / math.sqrt(len(P))
    assert abs(P.mean() - exact) < 4 * err + 1e-12, (P.mean(), exact, err)


def _exact_sources(p):
    c = coefficients("imm", [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=float(p.xi))
    a2, xd, tt = float(c["a2"][0]), float(p.xi) * float(c["Delta"][0]), float(c["theta_term"][0])
    k = (p.d + 2) / 2
    return -k * (1 + 2 * a2 - (1 + p.q) * xd), -k * (a2 - xd - tt)


def test_prepared_sources_have_the_exact_heat_flux(run):
    p, r = run
    PA0, PB0 = _exact_sources(p)
    R = r["replicas"]
    for P, exact in ((r["PA"][:, 0], PA0), (r["PB"][:, 0], PB0)):
        err = P.std(ddof=1) / math.sqrt(R)
        assert abs(P.mean() - exact) < 4 * err + 1e-12, (P.mean(), exact, err)


def test_heat_flux_relaxes_at_nu21_plus_3gamma(run):
    """IMM: the heat-flux moment is closed, P_A(s) = P_A(0) exp(-(nu_2|1 + 3 gamma_b) s)."""
    p, r = run
    c = coefficients("imm", [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=float(p.xi))
    from imm_ns.models import imm
    rate = float(imm.nu_2_1(p.alpha, p.d)) + 3 * float(c["gamma"][0])          # (2.18), gamma*_s
    t, m = r["t"], r["PA"].mean(0)
    i = np.searchsorted(t, 1.0)
    measured = -math.log(m[i] / m[0]) / t[i]
    assert abs(measured - rate) < 0.08 * rate, (measured, rate)


def test_kappa_mu_eD_agree_with_5_15_to_5_17(run):
    p, r = run
    for q in ("kappa", "mu", "eD"):
        assert r[q + "_err"] > 0
        assert abs(r[q] - r[q + "_theory"]) < 4 * r[q + "_err"], (q, r[q], r[q + "_theory"], r[q + "_err"])


def test_typed_state_reflections_and_shift():
    """typed_state() on one type: the reflections leave the speed of every particle unchanged and the
    +eps and -eps states differ only by the sign of eps in the shift (the reflections drawn with common
    uniforms are the same for both when no coefficient asks for any)."""
    rng = np.random.default_rng(1)
    pop = rng.standard_normal((5000, 3))
    u, u2 = rng.random(5000), rng.random(5000)
    one, zero = np.ones(1), np.zeros(1)
    a = hf.typed_state([pop], one, zero, 0.0, 1.0, u, u2)
    assert np.allclose(np.abs(a), np.abs(pop))
    plus = hf.typed_state([pop], one, zero, 0.01, 0.0, u, u2)
    minus = hf.typed_state([pop], one, zero, -0.01, 0.0, u, u2)
    assert np.allclose((plus - minus)[:, 0], 0.02) and np.allclose((plus - minus)[:, 1:], 0.0)
    refl = hf.typed_state([pop], one, zero, 0.05, 1.0, u, u2) - 0.05 * np.array([1.0, 0.0, 0.0])
    flipped = np.all(np.isclose(refl, -pop), axis=1)
    assert np.array_equal(flipped, u2 < np.maximum(0.0, 0.05 * pop[:, 0]))   # reflect w.p. max(0, eps v_x)


def test_validation_points_are_the_issue_set():
    pts = validation_points()
    assert len(pts) == 14
    assert {(p.d, p.alpha, p.xi) for p in pts if p.q == 0.5} == {(d, a, x) for d in (2, 3) for a in (0.2, 0.5, 0.8)
                                                               for x in (0.62, 1.0)}
    assert sum(p.q == 0.0 for p in pts) == 2 and all(p.beta == 0.5 and p.model == "imm" for p in pts)


def test_shipped_validation_agrees_with_5_15_5_16_by_the_z_rule():
    """The 14 shipped validation results (python benchmarks/dsmc_heat.py --validate --cache src/imm_ns/data/dsmc)
    against the package's (5.15), (5.16) recomputed here; the z rule of the a2 validation (claims C13)."""
    from imm_ns.models.transport import coefficients
    z = []
    store = Store()
    for p in validation_points():
        o = store.load(Heat(p))
        assert o is not None, f"validation point {p} not shipped"
        c = coefficients("imm", [p.alpha], d=p.d, q=p.q, beta=p.beta, xi=float(p.xi))
        for q in ("kappa", "mu", "eD"):
            v = o.entry["values"][q]
            assert v["error"] > 0
            z.append((v["value"] - float(c[q][0])) / v["error"])
    assert len(z) == 42 and z_rule(z), z


def test_crn_leaves_imm_draws_unchanged():
    """The kernel option crn changes only IHS (IMM draws a state-independent count of numbers anyway)."""
    from imm_ns.dsmc import kernel
    from imm_ns.dsmc.rng import seed_state
    rng = np.random.default_rng(0)
    out = []
    for crn in (None, True):
        s = particle_state(500, 3)
        s[:, :3] = rng.standard_normal((500, 3)) if not out else out[0][1]
        s[:, 3] = 1.0
        v0 = s[:, :3].copy()
        st = seed_state(5, 8)
        r = kernel.exact_chunk(s, kernel.dims(3), 0.0, 1.0, 250.0, 2000, st, 0.5, 0.4, 1.0, False, 10.0, None, crn)
        out.append((s.copy(), v0, r))
    assert np.array_equal(out[0][0], out[1][0]) and out[0][2] == out[1][2]


def test_cli_kappa_json_from_the_shipped_result(tmp_path):
    import json

    from click.testing import CliRunner

    from imm_ns.cli import main
    p = validation_points()[9]                         # d = 3, alpha = 0.5, xi = 1, q = 1/2
    env = {"IMM_NS_CACHE": str(tmp_path)}
    res = CliRunner().invoke(main, ["simulate", "--quantity", "kappa", "--model", "imm", "--d", "3", "--alpha", "0.5",
                                    "--xi", "1", "--seed", str(p.seed), "--format", "json"], env=env)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    for k in ("quantity", "value", "error", "theory", "xi_reached", "collisions", "wall_s"):
        assert k in out
    assert out["quantity"] == "kappa" and out["cached"] is True
    assert abs(out["theory"] - 0.482557774278081) < 1e-12          # (5.15) at this point (test_imm checks it)
    assert abs(out["value"] - out["theory"]) < 3 * out["error"]


@pytest.mark.parametrize("args, msg", [
    (["--quantity", "kappa", "--beta", "0"], "allowed: --xi threshold with --beta 0, or beta > 0"),
    (["--quantity", "kappa", "--xi", "0"], "--xi"),
    (["--quantity", "a2", "--replicas", "20"], "--replicas: used with --quantity kappa, mu or eD only"),
    (["--quantity", "mu", "--samples", "2000"], "--samples: not used with --quantity mu"),
    (["--quantity", "kappa", "--replicas", "3"], "--replicas: expected an integer in [16, 4096]"),
    (["--quantity", "e_D"], "allowed: a2, eta, kappa, mu, eD"),
])
def test_cli_heat_bad_input(args, msg, tmp_path):
    from click.testing import CliRunner

    from imm_ns.cli import main
    res = CliRunner().invoke(main, ["simulate", *args], env={"IMM_NS_CACHE": str(tmp_path)})
    assert res.exit_code != 0 and msg in res.output, res.output


def test_interrupted_run_resumes_with_the_same_numbers(tmp_path):
    """A checkpoint after each replica: a run stopped after 1 of 16 replicas resumes without rerunning it
    and gives the numbers of an uninterrupted run; the store folder may not exist yet."""
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=2000, seed=9)
    full = driver.run(Heat(p, {"replicas": 16}), tmp_path / "full").entry
    folder = tmp_path / "not-yet"
    assert driver.run(Heat(p, {"replicas": 16}), folder, stop_after_steps=1) is None
    ck = [f.name for f in folder.iterdir()]
    assert len(ck) == 1 and ck[0].endswith(".ckpt.npz")                 # no temporaries, no lock left
    o = driver.run(Heat(p, {"replicas": 16}), folder)
    assert o.resumed_from.startswith("1 of 16 replicas done")
    assert o.entry["values"] == full["values"] and o.entry["P_A"] == full["P_A"]


def test_accuracy_rule_continues_its_pilot():
    """--accuracy: 16 replicas first, then as many as the error says; the pilot's replicas are kept (the
    run continues, it never starts again), and the replicas are those of a fixed-count run."""
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=2000, seed=9)
    m = Heat(p, {"accuracy": 0.03, "quantity": "kappa"})
    m.start()
    for _ in range(16):
        m.step()
    first = [x.copy() for x in m.PA]
    assert not m.done() and m.next_check > 16
    m.step()
    assert all(np.array_equal(a, b) for a, b in zip(m.PA, first)) and len(m.PA) == 17
    fixed = Heat(p, {"replicas": 17})
    fixed.start()
    for _ in range(17):
        fixed.step()
    assert np.array_equal(np.array(fixed.PA), np.array(m.PA))


@pytest.mark.parametrize("gamma", [0.0, 0.4])
def test_conditional_flux_is_the_mean_over_the_ou_transition(gamma):
    """kernel.conditional_flux (no random numbers) against the average over many propagations of the
    same stored state by the Ornstein-Uhlenbeck transition written out here (v e + sqrt(var) N,
    e = exp(-gamma tau), var = xi2 (1 - e^2) / (2 gamma), or xi2 tau without drag): T, <v^4> and the heat
    flux. The particles' clocks lag by amounts correlated with v_x, so that the (d + 2) var term of the
    flux matters (a wrong factor there, d + 1 for d + 2, moves the flux by 0.024-0.07, beyond 10 standard
    errors of the average)."""
    from imm_ns.dsmc import kernel
    rng = np.random.default_rng(4)
    n, d, t, xi2 = 4000, 3, 1.0, 1.0
    v = rng.standard_normal((n, d))
    v -= v.mean(axis=0)
    tp = np.where(v[:, 0] > 0, 0.2, 0.9) * rng.random(n)           # earlier last events for v_x > 0
    s0 = particle_state(n, d)
    s0[:, :d] = v
    s0[:, d] = np.exp(gamma * tp) if gamma > 0 else tp
    F = math.exp(-gamma * t) if gamma > 0 else 1.0
    T, m4, q = kernel.conditional_flux(s0.copy(), kernel.dims(d), t, F, gamma, xi2)
    e = np.exp(-gamma * (t - tp))
    var = xi2 * (1 - e * e) / (2 * gamma) if gamma > 0 else xi2 * (t - tp)
    M = 1000
    rows = []
    for _ in range(M):
        w = v * e[:, None] + np.sqrt(var)[:, None] * rng.standard_normal((n, d))
        ww = np.sum(w * w, axis=1)
        rows.append([ww.mean() / d, (ww * ww).mean(), 0.5 * (ww * w[:, 0]).mean()])
    rows = np.array(rows)
    mean, se = rows.mean(0), rows.std(0, ddof=1) / math.sqrt(M)      # se of the flux: ~0.002
    for got, m_, e_ in zip((T, m4, q), mean, se):
        assert abs(got - m_) < 4 * e_, (T, m4, q, mean, se)


@pytest.mark.parametrize("model,d,tally", [("imm", 3, "flux"), ("imm", 2, "T"), ("ihs", 3, "flux"), ("ihs", 2, "T")])
def test_running_sums_give_the_pass_over_n(model, d, tally):
    """Gas ``tally``: the O(1) measurement from the event loop's running sums is the v6 pass over N (the mean of
    the stored velocities removed lazily through an offset, then the conditional moments at t), to rounding;
    the particles, clocks, streams and counters stay those of the gas without sums."""
    from imm_ns.dsmc.gas import Gas
    p = SimParams(model, d, 0.5, 1.0, 0.5, 0.5, particles=4000, seed=3)
    rng = np.random.default_rng(1)
    v = rng.standard_normal((p.particles, d))
    v[:, 0] += 0.04
    a, b = Gas(p, 5, v=v, crn=True), Gas(p, 5, v=v, crn=True, tally=tally)
    ra, rb = np.array(a.flux()), np.array(b.flux() if tally == "flux" else (b.temperature(), 0, 0))
    for _ in range(40):
        rate = a.schedule(ra[0])[0]
        a.gmax = b.gmax = max(a.gmax, b.gmax)
        a.chunk(rate, 100)
        b.chunk(rate, 100)
        ra = np.array(a.flux())
        rb = np.array(b.flux() if tally == "flux" else (b.temperature(), 0, 0))
        k = 3 if tally == "flux" else 1
        np.testing.assert_allclose(rb[:k], ra[:k], rtol=1e-9, atol=1e-13)
    off = b.sums[-d:]
    np.testing.assert_allclose(b.s[:, :d] - off, a.s[:, :d], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.F * b.s[:, d], a.F * a.s[:, d], rtol=1e-13)
    assert (a.collisions, a.attempts, a.t) == (b.collisions, b.attempts, b.t) and np.array_equal(a.st, b.st)


@pytest.mark.parametrize("model,d", [("imm", 3), ("ihs", 2)])
def test_pair_chunk_is_two_chunks(model, d):
    """kernel.pair_chunk (each draw once for the +eps and -eps states) gives exactly the states of two chunks."""
    from imm_ns.dsmc.gas import Gas, chunk_pair
    p = SimParams(model, d, 0.5, 1.0, 0.5, 0.5, particles=3000, seed=3)
    rng = np.random.default_rng(2)
    v = rng.standard_normal((p.particles, d))
    w = v * (1 + 0.05 * (rng.random(len(v)) < 0.3))[:, None]
    gs = [Gas(p, 9, v=x, crn=True, tally="flux") for x in (v, w, v, w)]
    for _ in range(10):
        rate = gs[0].schedule(1.0)[0]
        for g in gs:
            g.gmax = max(h.gmax for h in gs)
        chunk_pair(gs[0], gs[1], rate, 300)
        gs[2].chunk(rate, 300)
        gs[3].chunk(rate, 300)
        for a, b in ((gs[0], gs[2]), (gs[1], gs[3])):
            assert np.array_equal(a.s, b.s) and np.array_equal(a.sums, b.sums) and np.array_equal(a.st, b.st)
            assert (a.t, a.F, a.collisions, a.exceed, a.gmax) == (b.t, b.F, b.collisions, b.exceed, b.gmax)
            assert a.flux() == b.flux()


@pytest.mark.parametrize("tally", ["q", "m4"])
def test_pair_tallies_keep_their_quantity_bit_for_bit(tally):
    """Gas tally "q" (T and the flux: the A, B pairs) and "m4" (T and <v^4>: the D pair) drop the other
    quantity's running sums in kernel.pair_chunk: every kept sum, the states, streams and counters are bit for bit
    those of tally "flux", and the dropped quantity reads NaN (also after single chunks, a rebase, a checkpoint
    round trip, which refuses a checkpoint of another tally)."""
    from imm_ns.dsmc import kernel
    from imm_ns.dsmc.gas import Gas, chunk_pair
    from imm_ns.errors import CorruptEntry
    d = 3
    p = SimParams("imm", d, 0.5, 1.0, 0.5, 0.5, particles=3000, seed=3)
    rng = np.random.default_rng(4)
    v = rng.standard_normal((p.particles, d))
    w = v * (1 + 0.05 * (rng.random(len(v)) < 0.3))[:, None]
    ref = [Gas(p, 9, v=x, crn=True, tally="flux") for x in (v, w)]
    got = [Gas(p, 9, v=x, crn=True, tally=tally) for x in (v, w)]
    T = d * (d + 1) // 2
    q_idx = [d, d + 1, 2 * d + 4, 4 * d + 5, 4 * d + 6] + list(range(2 * d + 5, 4 * d + 5))
    m4_idx = [4 * d + 7, 6 * d + 8 + T] + list(range(4 * d + 8, 5 * d + 8)) + list(range(5 * d + 8, 6 * d + 8 + T))
    dropped = m4_idx if tally == "q" else q_idx
    kept = [k for k in range(kernel.tally_size(d)) if k not in dropped]
    rate = ref[0].schedule(1.0)[0]
    for step in range(12):
        if step == 6:                                  # a single chunk each (all sums), then pairs again
            for g in ref + got:
                g.chunk(rate, 200)
        else:
            chunk_pair(*ref, rate, 300)
            chunk_pair(*got, rate, 300)
        for a, b in zip(ref, got):
            assert np.array_equal(a.s, b.s) and np.array_equal(a.st, b.st) and (a.t, a.F) == (b.t, b.F)
            assert np.array_equal(a.sums[kept], b.sums[kept])
            (Ta, m4a, qa), (Tb, m4b, qb) = a.flux(), b.flux()
            assert Ta == Tb
            assert (qb == qa and math.isnan(m4b)) if tally == "q" else (m4b == m4a and math.isnan(qb))
    saved = got[0].arrays()
    other = Gas(p, 9, v=v, crn=True, tally="flux")
    with pytest.raises(CorruptEntry, match="tally"):
        other.restore(saved)
    again = Gas(p, 9, v=v, crn=True, tally=tally)
    again.restore(saved)
    assert np.array_equal(again.sums, got[0].sums)
