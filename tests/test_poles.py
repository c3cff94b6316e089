"""Near every pole, a printed finite value is accurate (issue 10, item 11): no large wrong number.

Each pole is located at 45 digits by mpmath from the denominators of ``reference.py`` (written from
the rates (2.17)-(2.21), not from imm_ns). On alpha = alpha_0 +- 10^-k (k = 1..15) and the 40 floats
on either side of alpha_0, every finite float64 result must agree with the 50-digit evaluation of
the same equations (``reference.imm_all``, ``reference.imm_free_cooling``) to 1e-12 relative; a
non-finite one is allowed only inside the guard (within 1e-13 of alpha_0, i.e. |den| <= 16 eps sum
|terms|, docs/stability.md), and the float nearest alpha_0 must be non-finite, with one
PoleWarning per equation.
"""
import warnings

import mpmath as mp
import numpy as np
import pytest

from imm_ns.models import numerics
from imm_ns.models.numerics import DD, PoleWarning, two_prod, two_sum
from imm_ns.models.transport import coefficients

import reference as ref

RTOL = 1e-12           # guaranteed (docs/stability.md); measured worst 1.3e-14
GUARD = 1e-13          # |alpha - alpha_0| beyond which a result must be finite
STEADY = ("a2", "Delta", "a2_theta", "eta", "kappa", "mu", "eD", "eta_ratio", "kappa_ratio")
FREE = ("eta_free_cooling", "kappa_free_cooling", "mu_free_cooling")

# (equation, d, q, xi): free-cooling poles (5.12) at (4-d)/3d, (5.13) with its second pole
# (q = 0.1) and the double pole (q = 0); the steady (5.15) and (4.17) for q > 0.75 / 1.06,
# at the threshold (xi*_s = zeta*_s exactly) and at fixed xi*_s.
CASES = [("Eq. (5.12)", 2, 0.5, None), ("Eq. (5.12)", 3, 0.5, None), ("Eq. (5.12)", 4, 0.5, None),
         ("Eq. (5.13)", 2, 0.1, None), ("Eq. (5.13)", 2, 0.0, None), ("Eq. (5.13)", 3, 0.0, None),
         ("Eq. (5.15)", 2, 1.5, "threshold"), ("Eq. (4.17)", 2, 1.5, "threshold"),
         ("Eq. (5.15)", 2, 1.0, "threshold"), ("Eq. (4.17)", 3, 1.7, "threshold"),
         ("Eq. (5.15)", 2, 2.0, 0.3), ("Eq. (4.17)", 2, 2.0, 0.3),
         ("Eq. (5.15)", 3, 2.0, 0.2), ("Eq. (4.17)", 3, 2.0, 0.2),
         ("Eq. (5.15)", 5, 3.0, 0.11), ("Eq. (4.17)", 5, 3.0, 0.11),
         ("Eq. (5.15)", 8, 2.5, 0.07), ("Eq. (4.17)", 8, 2.5, "threshold")]


def _poles(label, d, q, xi):
    """Zeros in [0, 1] of the reference denominator, at 45 digits (bracketed on a 1/400 grid)."""
    f = lambda x: ref.imm_denominators(x, d, q, "threshold" if xi is None else xi)[label]  # noqa: E731
    grid = [mp.mpf(k) / 400 for k in range(401)]
    vals = [f(x) for x in grid]
    out = [x for x, v in zip(grid, vals) if v == 0]
    out += [mp.findroot(f, (grid[k], grid[k + 1]), solver="anderson", tol=mp.mpf(10) ** -45)
            for k in range(400) if vals[k] * vals[k + 1] < 0]
    return out


def _approach(a0):
    """alpha_0 +- 10^-k, k = 1..15, and the 40 floats on each side of the float nearest alpha_0."""
    pts = {float(a0 + s * mp.mpf(10) ** -k) for k in range(1, 16) for s in (-1, 1)}
    x = y = float(a0)
    pts.add(x)
    for _ in range(40):
        x, y = np.nextafter(x, 2.0), np.nextafter(y, -1.0)
        pts |= {x, y}
    return sorted(p for p in pts if 0 <= p <= 1)


@pytest.mark.parametrize("label,d,q,xi", CASES)
def test_finite_values_near_poles_match_50_digits(label, d, q, xi):
    poles = _poles(label, d, q, xi)
    assert poles, "the case was chosen to have a pole in [0, 1]"
    free = xi is None
    for a0 in poles:
        alpha = _approach(a0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PoleWarning)
            if free:
                c = coefficients("imm", alpha, d=d, q=q, beta=0.5, xi=1.0, free_cooling=True)
            else:
                c = coefficients("imm", alpha, d=d, q=q, beta=0.0 if xi == "threshold" else 0.5, xi=xi)
        keys = FREE if free else STEADY
        for k, a in enumerate(alpha):
            try:
                if free:
                    want = ref.imm_free_cooling(mp.mpf(a), d, q)
                else:
                    want = ref.imm_all(mp.mpf(a), d, q, ref.imm_rates(a, d)["zeta"] if xi == "threshold" else xi)
            except ZeroDivisionError:          # a float exactly on the pole
                want = None
            for key in keys:
                got = c[key][k]
                if not np.isfinite(got):
                    assert abs(a - a0) <= GUARD, (key, a, float(a0), got)
                    continue
                if want is None:                 # the pole itself: asserted below
                    continue
                w = float(want[key])
                assert abs(got - w) <= RTOL * abs(w), (label, d, q, xi, key, a, got, w, abs(got / w - 1))
        # at the float nearest the pole: +-inf / NaN in the quantity with that denominator
        at = alpha.index(float(a0))
        key = {"Eq. (5.12)": "kappa_free_cooling", "Eq. (5.13)": "mu_free_cooling",
               "Eq. (5.15)": "kappa", "Eq. (4.17)": "Delta"}[label]
        assert not np.isfinite(c[key][at]), (label, float(a0), c[key][at])


def test_issue_examples():
    """The two examples of the issue: now within 1e-12 of 60-digit mpmath, or the pole itself."""
    mp.mp.dps = 60
    try:
        a = 0.600000000000008           # imm-ns table --d 2 --q 1.5 --xi threshold (was 1.1 % off)
        c = coefficients("imm", [a], d=2, q=1.5, beta=0.0, xi="threshold")
        want = ref.imm_all(mp.mpf(a), 2, mp.mpf(1.5), ref.imm_rates(a, 2)["zeta"])
        for key in ("kappa", "mu", "kappa_ratio"):
            assert abs(c[key][0] / float(want[key]) - 1) <= RTOL, key
        a = 0.3333333333333207          # (5.12), d = 2 (was 2 % off): inside the guard
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PoleWarning)
            got = coefficients("imm", [a], d=2, free_cooling=True)["kappa_free_cooling"][0]
        w = float(ref.imm_free_cooling(mp.mpf(a), 2, 0.5)["kappa_free_cooling"])
        assert not np.isfinite(got) or abs(got / w - 1) <= RTOL
    finally:
        mp.mp.dps = 50


def test_one_warning_per_equation_at_a_pole():
    numerics._warned.discard("Eq. (5.15)")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        for _ in range(2):
            coefficients("imm", [0.6, 0.6, 0.5], d=2, q=1.5, beta=0.0, xi="threshold")
    assert sum("Eq. (5.15)" in str(x.message) for x in w if issubclass(x.category, PoleWarning)) == 1


def test_double_double_primitives():
    """two_sum / two_prod are error-free (checked with exact rationals); DD keeps ~32 digits."""
    from fractions import Fraction as F
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-1, 1, 200) * 10.0 ** rng.integers(-8, 8, 200), rng.uniform(-1, 1, 200)
    s, e = two_sum(a, b)
    p, f = two_prod(a, b)
    for k in range(200):
        assert F(s[k]) + F(e[k]) == F(a[k]) + F(b[k])
        assert F(p[k]) + F(f[k]) == F(a[k]) * F(b[k])
    # (1 + x)(1 - x) - 1 + x^2 = 0 exactly in rationals; in DD it is below 1e-30 for |x| <= 1
    x = rng.uniform(-1, 1, 200)
    r = DD(*two_sum(1.0, x)) * DD(*two_sum(1.0, -x)) - 1.0 + DD(x) * x
    assert np.all(np.abs(r.value()) <= 1e-30)


def test_refinement_broadcasts_over_d():
    """The functions broadcast over d as well as alpha; the refined path too (same values as scalars)."""
    from imm_ns.models import imm
    a = np.array([[1 / 3 + 3e-13], [1 / 9 - 2e-13], [0.3]])
    d = np.array([2, 3, 4])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PoleWarning)
        grid = imm.thermal_conductivity_free_cooling(a, d)
        mu = imm.heat_flux_density_coefficient_free_cooling(a, d, 0.0)
        for i in range(3):
            for j in range(3):
                assert grid[i, j] == imm.thermal_conductivity_free_cooling(a[i, 0], d[j])
                assert mu[i, j] == imm.heat_flux_density_coefficient_free_cooling(a[i, 0], d[j], 0.0)
    for i, dd in ((0, 2), (1, 3)):                 # next to a pole: refined, and right
        want = float(ref.imm_free_cooling(mp.mpf(a[i, 0]), dd, 0.5)["kappa_free_cooling"])
        assert abs(grid[i, i] / want - 1) <= RTOL
