"""DSMC heat-flux coefficients (imm_ns.dsmc.heatflux, docs/dsmc_heatflux.md) against the exact IMM
moment results, independent of the DSMC: the heat-flux moments of the prepared sources A (4.26) and
B (4.27) follow from (4.14), (4.29.1) and the exact a2 derivatives (4.17), (4.19) (re-derived without
access to this code in docs/heatflux_independent.md, item 3), and kappa*, mu* from (5.15), (5.16)."""
import math

import numpy as np
import pytest

from imm_ns.dsmc import heatflux as hf
from imm_ns.dsmc.simulate import SimParams
from imm_ns.transport import coefficients


@pytest.fixture(scope="module")
def run():
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=20_000, seed=3)
    return p, hf.measure_heat(p, replicas=12, seed=3)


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
    from imm_ns import imm
    rate = float(imm.nu_2_1(p.alpha, p.d)) + 3 * float(c["gamma"][0])          # (2.18), gamma*_s
    t, m = r["t"], r["PA"].mean(0)
    i = np.searchsorted(t, 1.0)
    measured = -math.log(m[i] / m[0]) / t[i]
    assert abs(measured - rate) < 0.08 * rate, (measured, rate)


def test_kappa_mu_agree_with_5_15_5_16(run):
    p, r = run
    for q in ("kappa", "mu"):
        assert r[q + "_err"] > 0
        assert abs(r[q] - r[q + "_theory"]) < 4 * r[q + "_err"], (q, r[q], r[q + "_theory"], r[q + "_err"])


def test_prepared_state_is_exact_density_change():
    """prepared(): with coefficients 0 the reflections leave the speed of every particle unchanged and
    the +eps and -eps states differ only by the sign of eps in the deterministic part."""
    rng = np.random.default_rng(1)
    pops = [rng.standard_normal((1000, 3)) for _ in range(5)]
    u = rng.random(5000)
    a = hf.prepared(pops, u, 0.0, np.zeros(5), 0.0, 0.0)
    assert np.allclose(np.abs(a), np.abs(np.concatenate(pops)))
    plus = hf.prepared(pops, u, 0.01, np.zeros(5), 0.0, 0.0)
    minus = hf.prepared(pops, u, -0.01, np.zeros(5), 0.0, 0.0)
    assert np.allclose((plus - minus)[:, 0], 0.02) and np.allclose((plus - minus)[:, 1:], 0.0)
