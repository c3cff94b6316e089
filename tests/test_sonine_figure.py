"""fig9 (kind: sonine, issue 19): its lines are the two IHS forms of the models (themselves checked against
two independent derivations in test_sonine.py), its DSMC points those of the shipped store, its chi^2 the
plain sum, and its config errors one line each."""
import warnings

import numpy as np
import pytest
import yaml

from imm_ns.errors import InputError
from imm_ns.figures.config import find_config
from imm_ns.figures.kinds import evaluate, load_builtin, parse_config
from imm_ns.figures.sonine import chi2_of_forms
from imm_ns.models.numerics import PoleWarning
from imm_ns.models.transport import coefficients


@pytest.fixture(scope="module")
def fig9():
    scene = load_builtin("fig9")
    return scene, evaluate(scene, sim="off")[0]


@pytest.mark.parametrize("cond,beta,xi", [("threshold", 0.0, "threshold"), ("xi1", 0.5, 1.0)])
@pytest.mark.parametrize("q", ["kappa_ratio", "mu", "eta_ratio"])
@pytest.mark.parametrize("d", [2, 3])
def test_lines_are_the_two_forms_of_the_models(fig9, cond, beta, xi, q, d):
    scene, cols = fig9
    a = scene.alpha
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PoleWarning)
        mod = coefficients("ihs", a, d=d, q=0.5, beta=beta, xi=xi)[q]
        std = coefficients("ihs", a, d=d, q=0.5, beta=beta, xi=xi, variant="standard")[q]
    np.testing.assert_allclose(cols[f"{cond}_{q}_ihs_d{d}"], mod, rtol=1e-13)
    np.testing.assert_allclose(cols[f"{cond}_{q}_ihs_standard_d{d}"], std, rtol=1e-13)
    with np.errstate(invalid="ignore"):                # mu* = 0 / 0 at alpha = 1: NaN in both
        np.testing.assert_allclose(cols[f"{cond}_{q}_standard_rel_d{d}"], std / mod - 1, rtol=1e-12, atol=1e-15)


def test_the_forms_differ_where_the_dsmc_is_placed(fig9):
    """At the threshold the forms differ by more than 20 % in kappa* and mu* at alpha = 0.2 (d = 2): far more
    than the ~2.5 % error bars of 32 heat-flux replicas; at alpha = 1 they coincide (a2 = 0)."""
    scene, cols = fig9
    i = int(np.argmin(np.abs(scene.alpha - 0.2)))
    for q in ("kappa_ratio", "mu"):
        assert cols[f"threshold_{q}_standard_rel_d2"][i] > 0.2
    assert abs(cols["threshold_kappa_ratio_standard_rel_d2"][-1]) < 1e-12


def test_chi2_is_the_plain_sum_over_points():
    scene = load_builtin("fig9")
    n = len(scene.alpha)
    cols = {}
    for c in scene.conditions:
        for q in scene.quantities:
            for d in scene.dimensions:
                cols[f"{c.name}_{q}_ihs_d{d}"] = np.ones(n)
                cols[f"{c.name}_{q}_ihs_standard_d{d}"] = np.full(n, 1.1)
                cols[f"{c.name}_{q}_imm_d{d}"] = np.full(n, 2.0)
                for model in ("ihs", "imm"):
                    v = np.full(n, np.nan)
                    v[[10, 20]] = [1.02, 1.05] if model == "ihs" else [2.0, 2.0]
                    cols[f"{c.name}_{q}_dsmc_{model}_d{d}"] = v
                    cols[f"{c.name}_{q}_dsmc_{model}_d{d}_err"] = np.full(n, 0.01)
    table = chi2_of_forms(cols, scene)
    chi, k = table[("threshold", "kappa_ratio", "modified")]
    assert k == 4 and chi == pytest.approx(2 * (2.0 ** 2 + 5.0 ** 2))
    chi, k = table[("xi1", "mu", "standard")]
    assert k == 4 and chi == pytest.approx(2 * (8.0 ** 2 + 5.0 ** 2))
    assert table[("xi1", "eta_ratio", "imm")] == (0.0, 4)


BASE = yaml.safe_load(find_config("fig9").read_text())


@pytest.mark.parametrize("change,needle", [
    ({"colour": 1}, "unknown key 'colour'"),
    ({"quantities": ["kappa"]}, "quantities: 'kappa' unknown or repeated"),
    ({"dimensions": [4]}, "dimensions: expected distinct values among 2, 3"),
    ({"conditions": [{"name": "a", "beta": 0, "xi": "threshold", "alpha": [0.255]}]}, "must be a point of the alpha grid"),
    ({"conditions": [{"name": "a", "beta": 0, "xi": 1.0}]}, "beta = 0"),
    ({"conditions": [{"name": "a", "beta": 0.5, "xi": 1.0}, {"name": "a", "beta": 0.5, "xi": 2.0}]}, "expected a new"),
    ({"conditions": [{"name": "a", "beta": 0.5, "xi": 1.0, "replicas": 3}]}, "replicas: expected an integer in [16"),
    ({"conditions": [{"name": "a", "beta": 0.5, "xi": 1.0, "heat_seeds": [1]}]}, "expected two integer seeds"),
    ({"output": ".."}, "output: expected a file stem"),
    ({"dimensions": [2, 2]}, "dimensions: expected distinct values among 2, 3"),
])
def test_bad_sonine_config_is_one_line_error(change, needle):
    with pytest.raises(InputError) as exc:
        parse_config({**BASE, **change}, "fig9.yaml")
    msg = str(exc.value)
    assert needle in msg and msg.startswith("fig9.yaml") and "\n" not in msg, msg


def test_shipped_dsmc_points_are_read_from_the_store():
    """Every point of fig9 is shipped: its evaluation from the store alone succeeds, IHS points at every
    condition's alpha (both d), the IMM control wherever the heat-flux method accepts the point."""
    scene = load_builtin("fig9")
    cols, meta = evaluate(scene, sim="cache")
    for c in scene.conditions:
        rows = [int(np.argmin(np.abs(scene.alpha - a))) for a in c.alpha]
        for q in c.simulate or scene.quantities:
            for d in scene.dims_of(c):
                y = cols[f"{c.name}_{q}_dsmc_ihs_rel_d{d}"]
                e = cols[f"{c.name}_{q}_dsmc_ihs_rel_d{d}_err"]
                assert np.all(np.isfinite(y[rows])) and np.all(e[rows] > 0), (c.name, q, d)
                assert np.count_nonzero(np.isfinite(y)) == len(rows)


def test_the_verdict_is_checked_and_its_control_passes_where_it_is_used():
    """C17, C18 from the shipped points: every form gets a chi^2. The IMM control (same estimators, same
    parameters, exact theory) passes at the 1 % level for eta* at both conditions and for kappa*, mu* at
    xi*_s = 1, the results docs/sonine.md rests its verdict on; at the threshold its kappa*, mu* are marginal
    (p ~ 0.02 each, stated there), and their sum with the rest is not asserted."""
    from imm_ns.studies.claims import sonine_claims
    from imm_ns.studies.sonine_verdict import _total, fig9_chi2, p_value
    table, scene = fig9_chi2()
    for form in ("modified", "standard", "imm"):
        chi, n = _total(table, form)
        assert n >= 30 and chi > 0, (form, n)
    for key in [("threshold", "eta_ratio"), ("xi1", "eta_ratio"), ("xi1", "kappa_ratio"), ("xi1", "mu")]:
        assert p_value(*table[(*key, "imm")]) >= 0.01, (key, table[(*key, "imm")])
    for q in ("kappa_ratio", "mu"):
        assert p_value(*table[("threshold", q, "imm")]) >= 0.005, table[("threshold", q, "imm")]
    for claim in sonine_claims():
        assert claim.holds is not None and "modified: chi^2" in claim.evidence and "standard: chi^2" in claim.evidence


def test_p_value_of_chi2():
    from imm_ns.studies.sonine_verdict import p_value
    assert p_value(10.0, 10) == pytest.approx(0.44049, abs=1e-4)     # chi^2 table, 10 degrees of freedom
    assert p_value(23.21, 10) == pytest.approx(0.01, abs=2e-4)
