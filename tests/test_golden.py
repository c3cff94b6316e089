"""Every figure's CSV, regenerated into a temporary folder, against the committed golden files.

The golden files are made by the tool (``imm-ns check --regenerate``) and are
justified by the independent tests in test_imm.py and test_ihs.py; this test
guards against unintended changes. Comparison: |got - want| <= atol + rtol |want|.
"""
from pathlib import Path

import numpy as np

from imm_ns.studies.golden import check_all
from imm_ns.figures.records import compare, read_csv, write_csv
from imm_ns.figures.kinds import builtin_names

from imm_ns.studies.golden import SHIPPED_GOLDEN as GOLDEN  # Fig. 1's DSMC results ship with the package too


def test_figures_match_golden_files(tmp_path):
    report = check_all(GOLDEN, workdir=tmp_path)
    assert sorted(report.checked) == builtin_names()
    assert report.ok, "\n" + report.text()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{n}.csv" for n in builtin_names())


def test_comparison_reports_the_worst_rows(tmp_path):
    """The diff can fail: a perturbed value is found, named by file, column and alpha."""
    cols, meta = read_csv(GOLDEN / "fig3.csv")
    bad = {k: v.copy() for k, v in cols.items()}
    bad["eta_ratio_ihs_d3"][10] *= 1 + 1e-6
    bad["eta_ratio_imm_d2"][20] *= 1 + 1e-3
    problems = compare("fig3.csv", cols, bad)
    assert [p.column for p in problems] == ["eta_ratio_imm_d2", "eta_ratio_ihs_d3"]
    assert problems[0].alpha == cols["alpha"][20]
    assert "relative error 0.001" in str(problems[0])
    # a tiny (ulp-level) perturbation passes
    ok = {k: v * (1 + 1e-15) for k, v in cols.items()}
    assert compare("fig3.csv", cols, ok) == []
    # the check command's path fails on a mismatching golden folder
    write_csv(tmp_path / "fig3.csv", bad, meta)
    for name in builtin_names():
        if name != "fig3":
            (tmp_path / f"{name}.csv").write_text((GOLDEN / f"{name}.csv").read_text())
    report = check_all(tmp_path)
    assert not report.ok and list(report.problems) == ["fig3"]
    assert "FAIL  fig3" in report.text()


def test_golden_files_have_full_precision_and_metadata():
    cols, meta = read_csv(GOLDEN / "fig4.csv")
    assert list(cols)[:3] == ["alpha", "kappa_ratio_imm_d2", "kappa_ratio_ihs_d2"]
    assert meta["columns"]["kappa_ratio_ihs_d3"] == {"model": "ihs", "quantity": "kappa_ratio", "d": 3, "q": 0.5,
                                                     "beta": 0.5, "xi": 1.0, "variant": "derived"}
    text = (GOLDEN / "fig4.csv").read_text().splitlines()
    assert text[0].startswith("# imm-ns ")
    assert np.all(np.isfinite(cols["kappa_ratio_imm_d3"]))


def test_fig1_says_when_its_error_bars_hide_under_the_symbols():
    """Fig. 1's DSMC errors (~5e-5) are below a pixel: the PNG says so, and does not once they are visible."""
    from imm_ns.figures.draw import render
    from imm_ns.figures.kinds import load_builtin
    cols, _ = read_csv(GOLDEN / "fig1.csv")
    scene = load_builtin("fig1")

    def notes(columns):
        fig = render(scene, columns)
        return [t.get_text() for ax in fig.axes for t in ax.texts if "error bars" in t.get_text()]
    assert notes(cols) == ["DSMC error bars are smaller\nthan the symbols"]
    big = {k: (np.asarray(v) * 100 if k.endswith("_err") else v) for k, v in cols.items()}
    assert notes(big) == []


def test_trajectory_columns_compare_to_the_integrators_accuracy_only():
    """Fig. 7's moment-equation trajectories are compared to 1e-9 absolute (the integrator's
    reproducibility, measured 7e-11 between two CPUs), every other column to 1e-9 relative: a 1e-10
    change of a trajectory passes, the same change of the normal solution fails, and 1e-8 fails both."""
    cols, _ = read_csv(GOLDEN / "fig7.csv")
    from imm_ns.figures.records import column_atol
    from imm_ns.figures.unsteady_scene import TRAJECTORY_ATOL, evaluate_unsteady
    from imm_ns.figures.kinds import load_builtin
    _, meta = evaluate_unsteady(load_builtin("fig7"), sim="off")
    tol = column_atol(meta)
    traj = "traj_d3_theta0.5_T100_a-0.1_a2"
    assert tol and set(tol.values()) == {TRAJECTORY_ATOL} and all(k.startswith("traj_") for k in tol)
    for col, delta, fails in ((traj, 1e-10, False), (traj, 1e-8, True), ("a2_imm_d3_theta0.5", 1e-10, True)):
        new = {k: v.copy() for k, v in cols.items()}
        new[col][-3] += delta
        assert bool(compare("fig7.csv", cols, new, atol_of=tol)) == fails, (col, delta)
