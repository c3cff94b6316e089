"""DSMC in uniform shear flow: the exact shear-OU propagator, the shear-off kernel bit for bit, eta* vs (5.14)."""
import hashlib
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from helpers import measure
from imm_ns.dsmc import kernel
from imm_ns.dsmc.estimate import fit_quadratic
from imm_ns.dsmc.gas import shear_state
from imm_ns.dsmc.kernel import conditional_stress
from imm_ns.dsmc.measurements import A2, Eta
from imm_ns.dsmc.measurements.shear import ShearSeries
from imm_ns.dsmc.measurements.usf import imm_usf_exact, propagator
from imm_ns.dsmc.params import SimParams
from imm_ns.dsmc.rng import seed_state
from imm_ns.models.transport import coefficients

# (tau, a, gamma, xi2): drag with x = 2 gamma tau above 0.1 (closed forms) and below (series), no drag,
# a strong shear, and a long interval
CASES = [(0.7, 0.3, 0.44, 1.0), (0.05, 0.3, 0.44, 1.0), (0.001, 2.0, 0.3, 0.9), (1.3, 0.4, 0.0, 0.8),
         (2.5, 1.5, 0.2, 0.7), (0.11, 0.25, 0.5, 1.0), (0.09, 0.25, 0.5, 1.0)]


def _ode_moments(tau, a, gamma, xi2, d, v0):
    """Mean and covariance of dV = B V dt + sqrt(xi2) dW, B = -gamma I - a e_x e_y^T, integrated numerically:
    dm/dt = B m, dC/dt = B C + C B^T + xi2 I."""
    B = -gamma * np.eye(d)
    B[0, 1] -= a

    def rhs(_, y):
        m, C = y[:d], y[d:].reshape(d, d)
        return np.concatenate([B @ m, (B @ C + C @ B.T + xi2 * np.eye(d)).ravel()])

    sol = solve_ivp(rhs, (0, tau), np.concatenate([v0, np.zeros(d * d)]), rtol=1e-12, atol=1e-15, method="DOP853")
    y = sol.y[:, -1]
    return y[:d], y[d:].reshape(d, d)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("tau,a,gamma,xi2", CASES)
def test_propagator_against_numerical_integration_and_van_loan(d, tau, a, gamma, xi2):
    v0 = np.arange(1.0, d + 1) * 0.7 - 1.0
    M, C = propagator(tau, a, gamma, xi2, d)
    m_ode, C_ode = _ode_moments(tau, a, gamma, xi2, d, v0)
    np.testing.assert_allclose(M @ v0, m_ode, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(C, C_ode, rtol=1e-8, atol=1e-13)
    # Van Loan (1978): expm of [[-B, Q], [0, B^T]] tau gives the covariance as F2^T G2
    B = -gamma * np.eye(d)
    B[0, 1] -= a
    big = np.zeros((2 * d, 2 * d))
    big[:d, :d], big[:d, d:], big[d:, d:] = -B, xi2 * np.eye(d), B.T
    E = expm(big * tau)
    np.testing.assert_allclose(E[d:, d:].T @ E[:d, d:], C, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(E[d:, d:].T, M, rtol=1e-12, atol=1e-14)


def _kernel_transition(tau, a, gamma, xi2, d, v0):
    """(mean, noise factor L) of kernel._ou_shear read off exactly: V' = mean + L Z, Z the 2d normals' first d."""
    F = math.exp(-gamma * tau) if gamma > 0 else 1.0          # clock G_p = 1 set at t_ref = t_p = 0
    cvar = xi2 / (2 * gamma) if gamma > 0 else xi2
    cols = []
    for k in range(d + 1):
        s = np.zeros((1, d + 2))
        s[0, :d] = v0 if k == 0 else 0.0
        s[0, d] = 1.0 if gamma > 0 else 0.0
        z = np.zeros(2 * d)
        if k:
            z[k - 1] = 1.0
        kernel._ou_shear(s, 0, tau, F, 1 / F, gamma, xi2, cvar, z, 0, d, a)
        assert s[0, d + 1] == tau and s[0, d] == (1 / F if gamma > 0 else tau)
        cols.append(s[0, :d].copy())
    return cols[0], np.stack(cols[1:], axis=1)


@pytest.mark.parametrize("d", [2, 3, 4])
@pytest.mark.parametrize("tau,a,gamma,xi2", CASES)
def test_kernel_update_is_the_propagator(d, tau, a, gamma, xi2):
    """The compiled update is linear in (V, Z): its mean is M V and its noise factor L satisfies L L^T = C,
    to rounding (not statistically), on both branches of the truncated-exponential moments."""
    v0 = np.linspace(-1.2, 0.9, d)
    M, C = propagator(tau, a, gamma, xi2, d)
    mean, L = _kernel_transition(tau, a, gamma, xi2, d, v0)
    np.testing.assert_allclose(mean, M @ v0, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(L @ L.T, C, rtol=1e-11, atol=1e-15 * xi2)


def test_truncated_exponential_moments_are_continuous_and_exact():
    import mpmath as mp
    for x in (1e-9, 1e-3, 0.05, 0.0999999, 0.1, 0.1000001, 0.7, 3.0, 30.0):
        m, v = kernel.trunc_exp_moments(x, math.exp(-x / 2))
        with mp.workdps(40):
            X = mp.mpf(x)
            g = [mp.quad(lambda s: s**k * mp.exp(-X * s), [0, 1]) for k in range(3)]
            mm, vv = g[1] / g[0], g[2] / g[0] - (g[1] / g[0]) ** 2
        assert m == pytest.approx(float(mm), rel=1e-13) and v == pytest.approx(float(vv), rel=1e-12)


def test_conditional_stress_is_the_conditional_expectation():
    """conditional_stress = (1/n) sum_p [M_p V_p (M_p V_p)^T + C_p] with the propagator of each particle's tau_p."""
    rng = np.random.default_rng(4)
    d, n, a, gamma, xi2 = 3, 40, 0.35, 0.4, 0.9
    s = shear_state(n, d)
    s[:, :d] = rng.standard_normal((n, d))
    s[:, :d] -= s[:, :d].mean(axis=0)
    t = 5.0
    tp = t - rng.exponential(1.0, n) * np.where(rng.random(n) < 0.3, 0.05, 1.0)    # both moment branches
    s[:, d + 1] = tp
    s[:, d] = np.exp(gamma * (tp - t))                    # clocks G_p with t_ref = t: F = 1
    v = s[:, :d].copy()
    T, pxy, pxx, pyy = conditional_stress(s, kernel.dims(d), t, 1.0, gamma, xi2, a)
    P = np.zeros((d, d))
    for p in range(n):
        M, C = propagator(t - tp[p], a, gamma, xi2, d)
        w = M @ v[p]
        P += np.outer(w, w) + C
    P /= n
    np.testing.assert_allclose([pxy, pxx, pyy, T], [P[0, 1], P[0, 0], P[1, 1], np.trace(P) / d], rtol=1e-12)


def _plain_shear_replay(s0, d, rate, k, st, alpha, a, gamma, xi2):
    """The IMM chunk with shear replayed in Python from the same streams: each particle advanced by the
    propagator (M, C) of its own tau, the noise the Cholesky factor of C in the order (y, x, rest) applied
    to the normals (the factor with positive diagonal is unique, so this is the kernel's if it is right)."""
    def w(S):
        return tuple(np.uint64(x) for x in S)
    S, Si = w(st[:4]), w(st[4:])
    v, tl, t, n = s0[:, :d].copy(), np.zeros(len(s0)), 0.0, len(s0)
    order = [1, 0] + list(range(2, d))
    u = np.empty(d)
    for _ in range(k):
        x, S = kernel.exponential(w(S))
        t += x / rate
        i, j, Si = kernel._pair(w(Si), n)
        z = np.empty(2 * d)
        for c in range(2 * d):
            z[c], S = kernel.normal(w(S))
        for p, zz in ((i, z[:d]), (j, z[d:])):
            M, C = propagator(t - tl[p], a, gamma, xi2, d)
            L = np.linalg.cholesky(C[np.ix_(order, order)])
            noise = np.empty(d)
            noise[order] = L @ zz[order]
            v[p] = M @ v[p] + noise
            tl[p] = t
        g = v[i] - v[j]
        S = kernel.unit_vector(w(S), u, d)
        dv = 0.5 * (1 + alpha) * (u @ g) * u
        v[i] -= dv
        v[j] += dv
    return v, tl, t


@pytest.mark.parametrize("d", [2, 3])
def test_shear_chunk_against_a_plain_replay(d):
    rng = np.random.default_rng(9)
    n, k, alpha, a, gamma, xi2 = 6, 300, 0.6, 0.8, 0.3, 0.8
    for rate in (2.5, 400.0):                       # tau ~ 1 (closed-form moments) and ~ 0.01 (series)
        s = shear_state(n, d)
        s[:, :d] = rng.standard_normal((n, d))
        s[:, d], s[:, d + 1] = 1.0, 0.0
        s0 = s.copy()
        st = seed_state(77, 8)
        v, tl, t = _plain_shear_replay(s0, d, rate, k, st.copy(), alpha, a, gamma, xi2)
        t_end, F, coll, *_ = kernel.exact_chunk(s, kernel.dims(d), 0.0, 1.0, rate, k, st, alpha, gamma, xi2, False,
                                                6.0, a)
        assert coll == k and t_end == pytest.approx(t, rel=1e-13)
        np.testing.assert_allclose(s[:, :d], v, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(s[:, d + 1], tl, rtol=1e-13)    # t: x / rate in the replay, x * (1/rate) in the loop
        np.testing.assert_allclose(s[:, d] * F, np.exp(-gamma * (t - tl)), rtol=1e-12)


@pytest.mark.parametrize("ihs", [False, True])
@pytest.mark.parametrize("gamma,xi2", [(0.3, 0.8), (0.0, 0.8), (0.0, 0.0)])
def test_zero_shear_is_the_a2_kernel_bit_for_bit(ihs, gamma, xi2):
    """shear = 0.0 (the shear compilation) gives the very same velocities, clocks, counters and streams
    as the a2 kernel (shear omitted)."""
    rng = np.random.default_rng(2)
    d, n, k = 3, 50, 3000
    s = np.zeros((n, d + 1))
    s[:, :d] = rng.standard_normal((n, d))
    s[:, d] = 1.0 if gamma > 0 else 0.0
    s2 = shear_state(n, d)
    s2[:, :d + 1], s2[:, d + 1] = s, 0.0
    st, st2 = seed_state(3, 8), seed_state(3, 8)
    r1 = kernel.exact_chunk(s, kernel.dims(d), 0.0, 1.0, 20.0, k, st, 0.6, gamma, xi2, ihs, 6.0)
    r2 = kernel.exact_chunk(s2, kernel.dims(d), 0.0, 1.0, 20.0, k, st2, 0.6, gamma, xi2, ihs, 6.0, 0.0)
    assert r1 == r2
    np.testing.assert_array_equal(st, st2)
    np.testing.assert_array_equal(s[:, :d], s2[:, :d])
    if gamma > 0 or xi2 > 0:
        np.testing.assert_array_equal(s[:, d], s2[:, d])


# hashes of (state, a2 series, streams) after 30 samples, N = 2000, seed 7, recorded with the kernel of
# commit 2a0892a (before the shear option existed)
A2_HASHES = {
    ("imm", 3, 1.0, 0.5): "6480a48f8c4b86717c4d1cd5f0f7e8dcef5ac7a5da8b2bb34d7eb8e22423e32d",
    ("ihs", 3, 0.62, 0.5): "d2f0434d3ff0d4e2cb8e23f5f21d300e13c75c6b038be53206fd0c7e9ee34a3a",
    ("imm", 3, "threshold", 0.0): "90bb43a959098cd05b768352ec899a174006841649c8190ae0f540e1a034602b",
}


@pytest.mark.parametrize("point", list(A2_HASHES))
def test_a2_runs_unchanged_by_the_shear_option(point):
    m, d, xi, beta = point
    sim = A2(SimParams(m, d, 0.5, xi, beta, 0.5, particles=2000, seed=7), {"samples": 30})
    sim.start()
    for _ in range(30):
        sim.step()
    h = hashlib.sha256(sim.gas.s.tobytes() + np.array(sim.a2s).tobytes() + sim.gas.st.tobytes()).hexdigest()
    assert h == A2_HASHES[point]


def test_imm_usf_exact_limits():
    """The exact finite-shear IMM state tends to (5.14) as a -> 0, and its energy balance holds."""
    for d, al, xi, q in ((3, 0.5, 1.0, 0.5), (2, 0.2, 0.62, 0.0), (3, 0.8, 1.0, 1.0)):
        th = float(coefficients("imm", [al], d=d, q=q, beta=0.5, xi=xi)["eta"][0])
        assert imm_usf_exact(1e-5, d, al, xi, q)["eta"] == pytest.approx(th, rel=1e-9)
        assert imm_usf_exact(0.0, d, al, xi, q)["eta"] == pytest.approx(th, rel=1e-13)
        r = imm_usf_exact(0.4, d, al, xi, q)
        assert r["T"] > 1 and r["Pxy"] < 0


def test_fit_quadratic_recovers_a_known_curve():
    x = np.array([0.1, 0.2, 0.3])
    f = fit_quadratic(x, 0.5 - 0.2 * x**2, np.full(3, 1e-3))
    assert f["eta"] == pytest.approx(0.5, abs=1e-12) and f["c"] == pytest.approx(-0.2, abs=1e-9)
    assert f["eta_err"] == pytest.approx(1e-3 * math.sqrt(np.sum(x**4) / (3 * np.sum(x**4) - np.sum(x**2) ** 2)))


def test_imm_eta_agrees_with_5_14():
    """IMM, d = 3, alpha = 0.5, xi*_s = 1, beta = q = 1/2: eta*_s extrapolated from a* = 0.1, 0.15, 0.2 within
    4 sigma of (5.14), and every finite-a* point within 4 sigma of the exact finite-shear state."""
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=5000, seed=11)
    r = measure(Eta(p, {"samples": 1100})).result()
    v = r["values"]["eta"]
    assert abs(v["value"] - v["theory"]) < 4 * v["error"], r
    assert all(abs(z) < 4 for z in r["z_finite_a"]), r["z_finite_a"]
    assert v["error"] < 0.01 * v["theory"]
    # the shear heats: T above 1 by the exact O(a^2) amount, within 4 sigma
    for run in r["runs"]:
        ex = imm_usf_exact(run["a_star"], 3, 0.5, 1.0, 0.5)
        assert abs(run["T"] - ex["T"]) < 4 * run["T_err"] + 2e-4, (run["T"], run["T_err"], ex["T"])


def test_shear_run_validates_input():
    with pytest.raises(ValueError):
        ShearSeries(SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=1000), 0.0, 1)


def test_simulate_quantity_eta_command():
    """imm-ns simulate --quantity eta (issue 11): JSON with quantity, value, error, theory, xi_reached,
    collisions, wall_s; IMM value within 4 sigma of (5.14); an unknown quantity is refused in one line."""
    import json

    from click.testing import CliRunner

    from imm_ns.cli import main
    r = CliRunner().invoke(main, ["simulate", "--quantity", "eta", "--particles", "2000", "--xi", "1",
                                  "--samples", "1200", "--format", "json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert {"quantity", "value", "error", "theory", "xi_reached", "collisions", "wall_s"} <= set(out)
    assert out["quantity"] == "eta" and abs(out["value"] - out["theory"]) < 4 * out["error"]
    r = CliRunner().invoke(main, ["simulate", "--quantity", "kappa_star"])
    assert r.exit_code == 2 and "--quantity" in r.stderr
    again = CliRunner().invoke(main, ["simulate", "--quantity", "eta", "--particles", "2000", "--xi", "1",
                                      "--samples", "1200", "--format", "json"])
    assert json.loads(again.stdout)["cached"] is True and json.loads(again.stdout)["value"] == out["value"]
    assert out["cached"] is False and "read from the cache at" in again.stderr


def test_fig3_dsmc_symbols_are_shipped_and_agree_with_the_theory(monkeypatch):
    """Fig. 3 (issue 11): eta*_s/eta*_s0 measured by shear-flow DSMC at alpha = 0.2 ... 0.8, d = 2, 3, read
    from the shipped results (never simulated by check); IMM within 3 sigma of (5.14) at every point
    (exact), and its z's calibrated (mean z^2 < 2.2); IHS reported against (b1)."""
    import numpy as np

    from imm_ns.figures.kinds import evaluate
    from imm_ns.figures.kinds import load_builtin
    monkeypatch.setattr(Eta, "step", lambda *a, **k: pytest.fail("simulated"))
    cols, meta = evaluate(load_builtin("fig3"), sim="cache")
    zs = []
    for d in (2, 3):
        for model in ("imm", "ihs"):
            y, e = cols[f"eta_ratio_dsmc_{model}_d{d}"], cols[f"eta_ratio_dsmc_{model}_d{d}_err"]
            th = cols[f"eta_ratio_{model}_d{d}"]
            k = np.isfinite(y)
            assert k.sum() == 4 and np.all(e[k] > 0) and np.all(e[k] < 0.01 * y[k])
            z = (y[k] - th[k]) / e[k]
            if model == "imm":
                zs += list(z)
                assert np.all(np.abs(z) < 3), (d, z)
    assert np.mean(np.square(zs)) < 2.2, zs
