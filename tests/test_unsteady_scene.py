"""Figs. 7-8 (kind: unsteady): configs parse and reject bad input in one line, the columns are the
unsteady module's own numbers, the DSMC transients come from the shipped results, and the CSV and
PNG are written like those of Figs. 1-6."""
from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from imm_ns.models import imm
from imm_ns.unsteady import solver as unsteady
from imm_ns.cli import main
from imm_ns.errors import InputError
from imm_ns.figures.evaluate import evaluate
from imm_ns.figures.scene import load_builtin, parse_scene


def test_fig8_columns_are_the_normal_solution_with_the_steady_value_on_the_grid():
    scene = load_builtin("fig8")
    cols, meta = evaluate(scene, sim="off")
    x = cols["xi_ratio"]
    assert 1.0 in x and x[0] == pytest.approx(0.05) and x[-1] == pytest.approx(20)
    for d in (2, 3):
        xs = unsteady.steady_point(d, 0.5, 0.5, 0.5)
        want = unsteady.normal_solution(x * xs, d, 0.5, 0.5, 0.5)
        for k in ("eta", "kappa", "mu", "eD"):
            np.testing.assert_allclose(cols[f"{k}_imm_d{d}_theta0.5"], want[k], rtol=1e-14)
        i = int(np.flatnonzero(x == 1.0)[0])                     # the steady value, (5.14) of imm.py
        assert cols[f"eta_imm_d{d}_theta0.5"][i] == pytest.approx(float(imm.shear_viscosity(0.5, d, xs)), rel=1e-12)


def test_fig7_dsmc_transients_are_shipped_and_never_simulated_by_check(monkeypatch):
    import imm_ns.dsmc.transient as tr
    monkeypatch.setattr(tr, "transient_replicas", lambda *a, **k: pytest.fail("simulated"))
    cols, _ = evaluate(load_builtin("fig7"), sim="cache")
    for T0 in (0.05, 20, 100):
        y = cols[f"dsmc_d3_theta0.5_T{T0:g}_a2"]
        assert np.isfinite(y).sum() == 60 and np.all(cols[f"dsmc_d3_theta0.5_T{T0:g}_a2_err"][np.isfinite(y)] > 0)


def test_fig7_moment_trajectories_end_at_the_steady_point():
    cols, _ = evaluate(load_builtin("fig7"), sim="off")
    a2_s = float(imm.kurtosis_steady(0.5, 3, unsteady.steady_point(3, 0.5, 0.5, 0.5)))
    for T0 in (0.01, 0.05, 100, 1000):
        for a0 in (-0.1, 0.3):
            x, a2 = cols[f"traj_d3_theta0.5_T{T0:g}_a{a0:g}_x"], cols[f"traj_d3_theta0.5_T{T0:g}_a{a0:g}_a2"]
            assert a2[0] == pytest.approx(a0) and x[0] == pytest.approx(T0 ** -1.5, rel=1e-9)
            assert x[-1] == pytest.approx(1, abs=1e-6) and a2[-1] == pytest.approx(a2_s, abs=1e-6)


BASE = {"figure": "t", "kind": "unsteady", "params": {"q": 0.5, "alpha": 0.5}, "panels": [{"quantity": "a2"}],
        "series": [{"d": 3, "theta": 0.5}]}


@pytest.mark.parametrize("change,needle", [
    ({"kind": "sideways"}, "kind: unknown kind"),
    ({"panels": [{"quantity": "pressure"}]}, "unknown quantity 'pressure'"),
    ({"xi_ratio": {"start": 2, "stop": 20}}, "both sides of the steady point"),
    ({"series": [{"d": 3, "theta": -1}]}, "theta: expected a number in (0, 100]"),
    ({"simulated": [{"theta": 0.5, "T0": [0.05], "particles": 10}]}, "particles 1000-1e6"),
    ({"trajectories": [{"theta": 0.5, "T0": [1e9]}]}, "out of range"),
    ({"colour": "red"}, "unknown key 'colour'"),
])
def test_bad_unsteady_configs(change, needle):
    with pytest.raises(InputError, match=None) as exc:
        parse_scene({**BASE, **change}, "t.yaml")
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_plot_writes_fig7_and_fig8(tmp_path):
    r = CliRunner().invoke(main, ["plot", "fig7", "fig8", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig7.csv", "fig7.png", "fig8.csv", "fig8.png"]
    assert "DSMC" not in r.stderr                      # shipped
