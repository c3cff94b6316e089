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
from imm_ns.figures.kinds import evaluate
from imm_ns.figures.kinds import load_builtin
from imm_ns.figures.kinds import parse_config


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
    from imm_ns.dsmc.measurements import Transient
    monkeypatch.setattr(Transient, "step", lambda *a, **k: pytest.fail("simulated"))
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
        parse_config({**BASE, **change}, "t.yaml")
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_plot_writes_fig7_and_fig8(tmp_path):
    r = CliRunner().invoke(main, ["plot", "fig7", "fig8", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig7.csv", "fig7.png", "fig8.csv", "fig8.png"]
    assert "DSMC" not in r.stderr                      # shipped


# --- adversarial trial: kind: unsteady configs (each failed on 16e40af) ------------------------------------

def _plot(tmp_path, data, *extra):
    import yaml
    cfg = tmp_path / "u.yaml"
    cfg.write_text(yaml.safe_dump(data))
    return CliRunner().invoke(main, ["plot", "--config", str(cfg), "--out", str(tmp_path / "out"), "--no-sim",
                                     *extra])


def _one_line(r, *needles):
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert r.exit_code == 2, (r.exit_code, r.output)
    err = r.stderr.splitlines()
    assert len(err) == 1 and err[0].startswith("imm-ns: error: "), r.stderr
    for n in needles:
        assert n in err[0], err[0]


@pytest.mark.parametrize("output", ["../escaped", "ABSOLUTE", "sub/dir", ".."])
def test_unsteady_output_is_a_file_stem(tmp_path, output):
    """``output: ../escaped`` or an absolute path wrote outside --out (the alpha configs refuse it)."""
    if output == "ABSOLUTE":
        output = str(tmp_path / "elsewhere" / "escaped")
        (tmp_path / "elsewhere").mkdir()
    r = _plot(tmp_path, {**BASE, "output": output})
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.suffix in (".csv", ".png"))
    _one_line(r, "output: expected a file stem")
    assert written == [] and not (tmp_path / "out").exists(), written


def test_unsteady_quantity_must_be_a_name(tmp_path):
    """``panels[0].quantity: [a2]`` was a TypeError traceback (a list is not hashable)."""
    _one_line(_plot(tmp_path, {**BASE, "panels": [{"quantity": ["a2"]}]}), "panels[0].quantity: unknown quantity")


def test_nan_columns_warn_once_each_saying_why(tmp_path):
    """q = 10, theta = 100: the CSV had 1682 NaN cells and no warning. Now the cooling side is computed, and each
    column that keeps NaN (eta*, kappa*, mu* above xi*_s for q >= 1, e*_D for q >= 2) gets one warning with the
    reason; columns without NaN get none."""
    data = {**BASE, "params": {"q": 10, "alpha": 0.5},
            "panels": [{"quantity": q} for q in ("a2", "a2_theta", "eta", "kappa", "mu", "eD")],
            "series": [{"d": 3, "theta": 100}]}
    r = _plot(tmp_path, data, "--no-png")
    assert r.exit_code == 0, r.output
    from imm_ns.figures.records import parse_csv
    cols = parse_csv((tmp_path / "out" / "t.csv").read_text())[0]
    nan_cols = sorted(c for c, v in cols.items() if np.isnan(np.asarray(v, float)).any())
    assert nan_cols == sorted(f"{q}_imm_d3_theta100" for q in ("eta", "kappa", "mu", "eD"))
    warned = [ln for ln in r.stderr.splitlines() if ln.startswith("imm-ns: warning: ")]
    assert len(warned) == len(nan_cols), r.stderr
    for c in nan_cols:
        line = next(ln for ln in warned if f"column {c} " in ln)
        assert "no unique normal solution" in line and "q = 10 >= " in line, line
        assert int(np.isnan(np.asarray(cols[c], float)).sum()) == int(line.split(" is NaN at ")[1].split()[0])


def test_moment_trajectories_are_bounded_before_anything_runs(tmp_path):
    """512 trajectories at theta = 100 ran for more than 600 s with --no-sim. Now the count (T0 x a2_0, all
    entries) and the a priori integrator cost are limited, and a config beyond is refused in one line at once."""
    import time

    import isolate
    import yaml
    many = [{"d": 3, "theta": 100, "T0": [0.01, 0.05, 0.1, 0.5, 2, 10, 100, 1000],
             "a2_0": [-0.1, 0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]}] * 8
    cfg = tmp_path / "many.yaml"
    cfg.write_text(yaml.safe_dump({**BASE, "trajectories": many}))
    r = isolate.run_cli(["plot", "--config", str(cfg), "--out", str(tmp_path / "out"), "--no-sim"], timeout=30)
    assert not r.timed_out and r.exit_code == 2 and r.seconds < 10, r
    assert "trajectories[0]" in r.stderr and "allowed: at most" in r.stderr and len(r.stderr.splitlines()) == 1
    t0 = time.monotonic()
    _one_line(_plot(tmp_path, {**BASE, "trajectories": [{"theta": 100, "T0": [0.05]}]}), "integrator evaluations")
    stiff = [{"d": 3, "theta": 5, "T0": [0.05, 0.5, 2, 5, 1000], "a2_0": [0.0]}] * 4        # 20 trajectories
    _one_line(_plot(tmp_path, {**BASE, "trajectories": stiff}), "trajectories[1]", "allowed: at most 1e+05 in all")
    _one_line(_plot(tmp_path, {**BASE, "trajectories": [{"theta": 0.5, "T0": [0.05, 2, 5, 8, 10, 20],
                                                          "a2_0": [0, 0.1, 0.2, 0.3, 0.4, 0.5]}]}),
              "36 trajectories", "allowed: at most 32 in all")
    assert time.monotonic() - t0 < 10
    ok = _plot(tmp_path, {**BASE, "trajectories": [{"d": 3, "theta": 5, "T0": [0.05, 1000], "a2_0": [0.0]}]},
               "--no-png")
    assert ok.exit_code == 0, ok.output


@pytest.mark.parametrize("q,theta,T0", [(0.5, 0.5, 0.01), (0.5, 0.5, 1000), (0.5, 5, 1000), (0.5, 20, 0.05),
                                        (2.0, 0.5, 1000), (0.0, 1.0, 1e-3), (0.25, 0.01, 100),
                                        pytest.param(1.0, 50, 3.0, marks=pytest.mark.slow)])   # 25 s: --slow
def test_evaluations_estimate_bounds_the_integrator(q, theta, T0):
    """The a priori cost of the refusal above is not below the integrator's own count of right-hand-side
    evaluations (solve_ivp's nfev: the same steps, tests/test_unsteady.py)."""
    from unittest import mock

    from imm_ns.unsteady import dop853, moments
    xs = unsteady.steady_point(3, q, 0.5, theta)
    seen = {"nfev": 0}
    solve = dop853.solve

    def spy(fun, *a, **k):
        def counted(t, y):
            seen["nfev"] += 1
            return fun(t, y)
        return solve(counted, *a, **k)
    with mock.patch.object(dop853, "solve", spy):
        moments.moment_trajectory(3, q, 0.5, xs, T0, 0.3, t_end=60.0, num=240)
    assert seen["nfev"] > 100
    assert seen["nfev"] <= moments.evaluations_estimate(3, q, 0.5, xs, T0, 60.0), seen


def test_no_sim_draws_unsteady_configs_with_dsmc_entries(tmp_path):
    """``imm-ns plot fig7 --no-sim`` is a KeyError traceback (found by the unsteady config fuzz)."""
    r = CliRunner().invoke(main, ["plot", "fig7", "--no-sim", "--no-png", "--out", str(tmp_path)])
    assert r.exit_code == 0 and r.exception is None, r.output
    r = CliRunner().invoke(main, ["plot", "fig7", "--no-sim", "--out", str(tmp_path / "png")])
    assert r.exit_code == 0 and r.exception is None, repr(r.exception)


def test_nan_column_warnings_wait_for_the_whole_config(tmp_path):
    """A config with NaN columns and a later error: exactly one stderr line, the error (no warning before it)."""
    data = {**BASE, "params": {"q": 10, "alpha": 0.5}, "panels": [{"quantity": "eta"}], "series": [{"d": 3, "theta": 100}],
            "trajectories": [{"theta": 100, "T0": [0.05]}]}
    _one_line(_plot(tmp_path, data), "integrator evaluations")
