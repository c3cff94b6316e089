"""Hard cases: alpha -> 1, xi* -> 0, thresholds, large xi*, poles (issue: never a wrong finite number)."""
import itertools
import warnings

import mpmath as mp
import numpy as np
import pytest

from imm_ns.models import ihs, imm
from imm_ns.errors import NoSteadyStateError
from imm_ns.models.numerics import PoleWarning
from imm_ns.models.transport import coefficients

import reference as ref

KEYS = ("a2", "Delta", "a2_theta", "eta", "kappa", "mu", "eD", "eta_ratio", "kappa_ratio")
NEAR_ONE = [1 - 10.0**-k for k in range(1, 13)]


def _reference(model, a, d, xi, q=0.5):
    if model == "imm":
        x = ref.imm_rates(a, d)["zeta"] if xi == "threshold" else xi
        return ref.imm_all(mp.mpf(a), d, q, x)
    x = ref.ihs_threshold(a, d) if xi == "threshold" else xi
    return ref.ihs_all(mp.mpf(a), d, x)


def _close(got, want):
    err = abs(got - want)
    return err <= 1e-15 or err <= 1e-12 * abs(want)


@pytest.mark.parametrize("model,d,xi", list(itertools.product(("imm", "ihs"), (2, 3, 5), (1.0, 0.62, "threshold"))))
def test_near_elastic_matches_50_digits(model, d, xi):
    """alpha = 1 - 10^-k, k = 1..12: every quantity within 1e-12 relative or 1e-15 absolute of mpmath."""
    beta = 0.0 if xi == "threshold" else 0.5
    c = coefficients(model, NEAR_ONE + [1.0], d=d, beta=beta, xi=xi)
    for k, a in enumerate(NEAR_ONE):
        r = _reference(model, a, d, xi)
        for key in KEYS:
            assert _close(c[key][k], float(r[key])), (key, a, c[key][k], float(r[key]))
    for key in KEYS:                              # continuous up to alpha = 1
        assert np.all(np.isfinite(c[key])), key
        assert abs(c[key][-1] - c[key][-2]) <= 1e-10 * max(1.0, abs(c[key][-1])), key


def test_ratio_of_moments_form_would_lose_digits():
    """Why (3.13) is evaluated in its closed form: the ratio of moments cancels near alpha = 1."""
    a = 1 - 1e-6
    exact = float(ref.imm_a2_moments(mp.mpf(a), 3, 1.0))
    assert abs(imm.kurtosis_steady(a, 3, 1.0) / exact - 1) < 1e-14
    assert abs(imm.kurtosis_from_moments(a, 3, 1.0) / exact - 1) > 1e-8


@pytest.mark.parametrize("model", ["imm", "ihs"])
def test_stochastic_thermostat_xi_to_zero(model):
    """beta = 0 sends xi*_s = zeta*_s -> 0 as alpha -> 1: theta = 0, no NaN from 0 * inf."""
    a = np.array(NEAR_ONE + [1.0])
    c = coefficients(model, a, d=3, beta=0.0, xi="threshold")
    for key, v in c.items():
        assert np.all(np.isfinite(v)), key
    assert np.all(c["theta"] == 0) and np.all(c["gamma"] == 0)
    assert c["xi"][-1] == 0.0
    # the printed variants too (the printed (b8) has theta xi^(-2/3))
    cp = coefficients(model, a, d=3, beta=0.0, xi="threshold", variant="printed")
    assert all(np.all(np.isfinite(v)) for v in cp.values())
    # theta of IMM and IHS at xi = 0 with gamma = 0
    assert imm.theta_steady(1.0, 3, 0.5, 0.0) == 0.0 and ihs.theta_steady(1.0, 3, 0.0) == 0.0


@pytest.mark.parametrize("model,d", list(itertools.product(("imm", "ihs"), (2, 3, 5))))
def test_threshold_with_drag_and_just_below(model, d):
    """xi*_s = zeta*_s exactly with beta = 1/2 (gamma*_s = 0) works; just below is the documented error."""
    a = np.linspace(0, 1, 11)
    c = coefficients(model, a, d=d, beta=0.5, xi="threshold")
    assert np.all(c["gamma"] == 0) and all(np.all(np.isfinite(v)) for v in c.values())
    c0 = coefficients(model, a, d=d, beta=0.0, xi="threshold")
    for key in KEYS:
        np.testing.assert_array_equal(c[key], c0[key])
    th = float(c["xi"][3])
    coefficients(model, [a[3]], d=d, beta=0.5, xi=th * (1 + 1e-12))
    with pytest.raises(NoSteadyStateError, match="below the threshold"):
        coefficients(model, [a[3]], d=d, beta=0.5, xi=th * (1 - 1e-9))


@pytest.mark.parametrize("model,d", list(itertools.product(("imm", "ihs"), (2, 3, 5))))
def test_large_noise_and_small_alpha_are_finite(model, d):
    """xi*_s up to 10^3, alpha down to 0, q = 1/2: finite everywhere (no pole in this range)."""
    a = np.linspace(0, 1, 101)
    for xi in np.geomspace(0.26, 1e3, 25):
        c = coefficients(model, a, d=d, q=0.5, beta=0.5, xi=xi)
        for key, v in c.items():
            if not key.endswith("free_cooling"):
                assert np.all(np.isfinite(v)), (key, xi)
    # at large xi* the coefficients approach the elastic references and a2 -> 0 as 1/xi*
    c = coefficients(model, a, d=d, xi=1e3)
    assert np.all(np.abs(c["a2"]) < 1e-3)


@pytest.mark.parametrize("d", [2, 3, 4])
def test_free_cooling_poles(d):
    """(5.12) diverges at alpha = (4-d)/3d: +-inf there (warned once), opposite-signed large values beside it."""
    poles = imm.free_cooling_poles(d, 0.5)
    a0 = (4 - d) / (3 * d)
    assert poles["kappa"] == [a0]
    import imm_ns.models.numerics as nm
    nm._warned.discard("Eq. (5.12)")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        k = imm.thermal_conductivity_free_cooling(np.array([a0, a0]), d)
        imm.thermal_conductivity_free_cooling(np.array([a0]), d)
    assert np.all(np.isinf(k))
    assert sum(issubclass(x.category, PoleWarning) for x in w) == 1
    if a0 > 0:
        lo, hi = imm.thermal_conductivity_free_cooling(np.array([a0 - 1e-9, a0 + 1e-9]), d)
        assert lo < -1e6 and hi > 1e6


@pytest.mark.parametrize("d,q", [(2, 1.0), (2, 2.0), (3, 2.0), (5, 3.0)])
def test_steady_state_poles_are_inf_not_noise(d, q):
    """For q >~ 1 the denominators of (4.17) and (5.15) vanish inside the domain: located, +-inf there."""
    from scipy.optimize import brentq
    xi = 0.3 if d == 2 else 0.2 if d == 3 else 0.11
    a = np.linspace(0, 1, 2001)
    terms = {
        "Eq. (5.15)": lambda x: imm.nu_2_1(x, d) + xi / 2 - (q + 1.5) * imm.cooling_rate(x, d),
        "Eq. (4.17)": lambda x: (imm.cooling_rate(x, d) - imm.nu_4_0(x, d) / 2 - q * imm.drag_steady(x, d, xi)
                                 - (1 - q) * xi / 2),
    }
    found = 0
    for label, f in terms.items():
        s = np.sign(f(a))
        brackets = [(a[k], a[k + 1]) for k in np.flatnonzero(s[:-1] * s[1:] < 0)]
        brackets += [(a[k], a[k]) for k in np.flatnonzero(s == 0)]
        for lo, hi in brackets:
            root = lo if lo == hi else brentq(f, lo, hi, xtol=1e-16, rtol=1e-15)
            near = [root]
            for _ in range(8):                     # the float closest to the zero
                near += [np.nextafter(near[-1], 2.0)]
            near += [np.nextafter(root, -1.0)]
            for _ in range(7):
                near += [np.nextafter(near[-1], -1.0)]
            root = min(near, key=lambda x: abs(f(x)))
            found += 1
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PoleWarning)
                c = coefficients("imm", [root], d=d, q=q, beta=0.5, xi=xi)
            key = "kappa" if label == "Eq. (5.15)" else "Delta"
            assert not np.isfinite(c[key][0]), (label, root, c[key][0])
    assert found >= 1


@pytest.mark.parametrize("model", ["imm", "ihs"])
def test_exhaustive_sweep_against_mpmath(model):
    """Exhaustive (about 4 s, so in every run): d = 2..10, q = 0..3, xi*_s from the threshold to 10^3, alpha on a grid incl. 1 - 10^-k."""
    from imm_ns.models.numerics import condition
    alphas = np.concatenate([np.linspace(0, 0.99, 34), NEAR_ONE[::2], [1.0]])
    qs = (0.0, 0.25, 0.5, 1.0, 2.0, 3.0) if model == "imm" else (0.5,)
    for d in range(2, 11):
        for q in qs:
            for xi in ("threshold", 0.51, 1.0, 7.0, 1e3):
                beta = 0.0 if xi == "threshold" else 0.5
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", PoleWarning)
                    c = coefficients(model, alphas, d=d, q=q, beta=beta, xi=xi)
                for k, a in enumerate(alphas):
                    xs = c["xi"][k]
                    try:
                        r = _reference(model, a, d, xi, q) if model == "imm" else _reference(model, a, d, xi)
                    except ZeroDivisionError:
                        continue
                    cond = 1.0
                    if model == "imm":
                        z, n40, n21 = imm.cooling_rate(a, d), imm.nu_4_0(a, d), imm.nu_2_1(a, d)
                        cond = max(float(condition(z, -n40 / 2, -q * (xs - z) / 2, -(1 - q) * xs / 2)),
                                   float(condition(n21, xs / 2, -(q + 1.5) * z)))
                    tol = 1e-12                # near poles too (double-double refinement)
                    for key in KEYS:
                        got, want = c[key][k], float(r[key])
                        if np.isfinite(got):
                            assert abs(got - want) <= max(1e-15, tol * abs(want)), (d, q, xi, a, key, got, want)
                        else:
                            assert cond > 1e12


def test_figures_draw_a_gap_at_poles():
    """The free-cooling kappa* of (5.12), d = 2, pole at alpha = 1/3: the drawn line has a gap there."""
    from pathlib import Path

    from imm_ns.figures.draw import break_at_poles, render
    from imm_ns.figures.kinds import evaluate
    from imm_ns.figures.kinds import load_scene
    scene = load_scene(Path(__file__).parents[1] / "examples" / "free_cooling.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PoleWarning)
        cols, _ = evaluate(scene)
    fig = render(scene, cols)
    line = fig.axes[0].lines[0]                       # kappa*, d = 2
    x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    pole = 1 / 3
    left, right = np.flatnonzero(x < pole), np.flatnonzero(x > pole)
    # between the last point left of the pole and the first right of it there is a NaN
    assert np.isnan(y[left[-1] + 1: right[0]]).any() or np.isnan(y[left[-1]]) or np.isnan(y[right[0]])
    # a genuine zero crossing is not broken
    xs = np.linspace(-1, 1, 11)
    assert not np.isnan(break_at_poles(xs, xs)[1]).any()
    # a jump across a pole between grid points is broken
    xp = np.linspace(0, 1, 10)
    bx, by = break_at_poles(xp, 1 / (xp - 0.55))
    assert np.isnan(by).sum() == 1
