"""Property tests (hypothesis) over random valid parameters."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imm_ns.models.transport import coefficients

params = st.fixed_dictionaries({
    "d": st.integers(2, 6),
    "q": st.floats(0.0, 2.0),
    "xi": st.floats(0.5, 50.0),     # above the largest threshold 1/(2d) <= 1/4
    "variant": st.sampled_from(["derived", "printed", "E1", "E3", "E4"]),
})


@settings(max_examples=60, deadline=None)
@given(p=params, model=st.sampled_from(["imm", "ihs"]),
       alpha=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=8))
def test_vectorized_and_scalar_paths_agree(p, model, alpha):
    vec = coefficients(model, alpha, beta=0.5, **p)
    for k, a in enumerate(alpha):
        one = coefficients(model, [a], beta=0.5, **p)
        for name, v in vec.items():
            np.testing.assert_array_equal(v[k], one[name][0], err_msg=name)


@settings(max_examples=60, deadline=None)
@given(p=params, model=st.sampled_from(["imm", "ihs"]))
def test_elastic_limit_everywhere(p, model):
    c = coefficients(model, [1.0], beta=0.5, **p)
    assert c["a2"][0] == 0 and c["Delta"][0] == 0 and c["mu"][0] == 0 and c["eD"][0] == 0
    np.testing.assert_allclose([c["eta_ratio"][0], c["kappa_ratio"][0]], [1.0, 1.0], rtol=1e-13)


# --- float64 against 50 digits over random valid parameters -----------------------------

import mpmath as mp  # noqa: E402
from hypothesis import example, note  # noqa: E402

import reference as ref  # noqa: E402
from imm_ns.models import imm  # noqa: E402
from imm_ns.models.numerics import condition  # noqa: E402

KEYS = ("a2", "Delta", "eta", "kappa", "mu", "eD", "eta_ratio", "kappa_ratio")


def _imm_condition(a, d, q, xi):
    z, n40, n21 = imm.cooling_rate(a, d), imm.nu_4_0(a, d), imm.nu_2_1(a, d)
    g = (xi - z) / 2
    return max(float(condition(z, -n40 / 2, -q * g, -(1 - q) * xi / 2)),
               float(condition(n21, xi / 2, -(q + 1.5) * z)))


@pytest.mark.filterwarnings("ignore::imm_ns.models.numerics.PoleWarning")   # expected where a draw lands on a pole;
@settings(max_examples=150, deadline=None)                           # the warning itself: test_stability.py
@given(model=st.sampled_from(["imm", "ihs"]), a=st.floats(0.0, 1.0), d=st.integers(2, 8),
       q=st.floats(0.0, 3.0), xi_over=st.floats(0.0, 1e3), threshold=st.booleans())
@example(model="imm", a=0.16188119341855803, d=6, q=2.140625, xi_over=0.0, threshold=False)   # found by CI
def test_float_against_mpmath(model, a, d, q, xi_over, threshold):
    """Within 1e-12 relative (1e-15 absolute) of the 50-digit reference, near a pole too (the
    condition number is reported); non-finite only at a pole (condition > 1e12). Near a zero of kappa*'s or
    mu*'s numerator (its terms cancelling; the denominators are refined in double-double, the numerators not),
    within 1e-12 times that cancellation (found by CI: kappa* = -0.0028 at alpha 0.162, d 6, q 2.14,
    xi*_s = zeta*, off by 3.5e-12 relative, 1e-14 absolute, where 1 + 2 a2 and (1+q) xi* Delta cancel)."""
    beta = 0.0 if threshold else 0.5
    if model == "imm":
        z = float(ref.imm_rates(a, d)["zeta"])
        xi = "threshold" if threshold else z + xi_over
        xs = z if threshold else xi
        try:
            want = ref.imm_all(mp.mpf(a), d, q, xs)
        except ZeroDivisionError:              # exactly at a pole: the float result must not be finite
            c = coefficients(model, [a], d=d, q=q, beta=beta, xi=xi)
            assert not all(np.isfinite(c[k][0]) for k in KEYS)
            return
        cond = _imm_condition(a, d, q, xs)
    else:
        q = 0.5
        th = ref.ihs_threshold(a, d)
        xi = "threshold" if threshold else float(th) + xi_over
        want = ref.ihs_all(mp.mpf(a), d, th if threshold else xi)
        cond = 1.0
    c = coefficients(model, [a], d=d, q=q, beta=beta, xi=xi)
    tol = 1e-12          # near a pole too: the denominator is refined in double-double (docs/stability.md)
    note(f"condition number {cond:.3g}")
    num = _numerator_condition(model, want, a, d, q, xs) if model == "imm" else {}
    for k in KEYS:
        got, w = c[k][0], float(want[k])
        if not np.isfinite(got):
            assert cond > 1e12, (k, got, w)          # inf/NaN only at a pole
            continue
        assert abs(got - w) <= max(1e-15, tol * abs(w) * num.get(k, 1.0)), (k, got, w, cond, num.get(k, 1.0))


def _numerator_condition(model, w, a, d, q, xi):
    """sum |terms| / |sum| of the numerators of kappa* (5.15) and mu* (5.16) of IMM, from the reference
    values (1 where nothing cancels; IHS: not needed so far, {})."""
    if model != "imm":
        return {}
    f = {k: float(w[k]) for k in ("a2", "Delta", "kappa", "theta", "a2_theta")}
    if not all(np.isfinite(list(f.values()))):
        return {}
    c = 2 * (d - 1) / (d * (d + 2))
    z = float(ref.imm_rates(a, d)["zeta"])
    k_num = float(condition(1.0, 2 * f["a2"], -(1 + q) * xi * f["Delta"]))
    m_num = float(condition(z * f["kappa"], c * f["a2"], -c * f["theta"] / (1 + q) * f["a2_theta"], -c * xi * f["Delta"]))
    return {"kappa": k_num, "kappa_ratio": k_num, "mu": max(k_num, m_num)}


@settings(max_examples=40, deadline=None)
@given(model=st.sampled_from(["imm", "ihs"]), d=st.integers(2, 6), q=st.floats(0.0, 0.7),
       xi=st.floats(0.26, 100.0), variant=st.sampled_from(["derived", "printed"]))
def test_continuous_in_alpha(model, d, q, xi, variant):
    """No jumps between neighbouring alpha: second differences stay O(h) smaller than first ones.
    (q <= 0.7 has no pole for any xi > 1/4; poles are tested in test_stability.py.)"""
    a = np.linspace(0.0, 1.0, 2001)
    c = coefficients(model, a, d=d, q=q, beta=0.5, xi=xi, variant=variant)
    for k, y in c.items():
        assert np.all(np.isfinite(y)), k
        d1 = np.abs(np.diff(y))
        d2 = np.abs(np.diff(y, 2))
        assert d2.max() <= 0.05 * d1.max() + 1e-13, (k, d2.max(), d1.max())
