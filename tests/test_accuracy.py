"""`imm-ns accuracy --quick` (the CI smoke test of the study) and the run-time prediction of `simulate --accuracy`."""
import csv
import json

import numpy as np
from click.testing import CliRunner

from imm_ns.studies.accuracy import FIT_FILE, fit, predict
from imm_ns.cli import main


def test_accuracy_quick(tmp_path):
    r = CliRunner().invoke(main, ["accuracy", "--quick", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    for name in ("accuracy_dsmc.csv", "accuracy_dsmc.png", "accuracy_numerics.csv", "accuracy_numerics.png",
                 "accuracy_parallel.csv"):
        assert (tmp_path / name).is_file(), name
    rows = list(csv.DictReader((tmp_path / "accuracy_dsmc.csv").open()))
    exact = [r for r in rows if r["scheme"] == "exact"]
    split = [r for r in rows if r["scheme"].startswith("split")]
    assert exact and split
    # the statistical error falls with time, and the split scheme's error is dominated by its bias
    se = np.array([float(r["a2_err"]) for r in exact])
    assert se[-1] < se[0]
    assert np.median([float(r["abs_err"]) for r in split]) > 2 * np.median([float(r["a2_err"]) for r in split])
    num = list(csv.DictReader((tmp_path / "accuracy_numerics.csv").open()))
    closed = [r for r in num if r["variant"] == "closed form"][0]
    assert float(closed["error"]) < 1e-15
    assert "What" not in r.output and "target std. error" in r.output
    # every CSV row has the header's columns (method names with commas are quoted), plain numbers only
    for name in ("accuracy_dsmc.csv", "accuracy_numerics.csv", "accuracy_parallel.csv"):
        rows = list(csv.reader((tmp_path / name).open()))
        assert all(len(row) == len(rows[0]) for row in rows), name
        assert "np." not in (tmp_path / name).read_text(), name
    # the plots are redrawn from the CSVs alone
    (tmp_path / "accuracy_dsmc.png").unlink()
    r = CliRunner().invoke(main, ["accuracy", "--replot", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "accuracy_dsmc.png").read_bytes()[:4] == b"\x89PNG"
    r = CliRunner().invoke(main, ["accuracy", "--replot", "--out", str(tmp_path / "nothing")])
    assert r.exit_code == 2 and "--replot: cannot read" in r.stderr


def test_fit_and_prediction():
    rows = [{"a2_err": 0.3 / np.sqrt(c), "collisions": c, "wall_s": c * 2e-7} for c in (1e6, 2e6, 4e6, 8e6)]
    fits = fit([("imm", "exact", 10_000, 0.5, rows)])
    assert abs(fits["imm,10000"]["c"] - 0.3) < 1e-12
    coll, sec, key = predict("imm", 10_000, 5e-5, fits)
    assert abs(coll - 3.6e7) < 1 and abs(sec - 7.2) < 1e-9 and key == "imm,10000"
    # never below the minimum run: 1000 samples after a short relaxation, about N collisions each
    coll, sec, key = predict("imm", 10_000, 1e-3, fits)
    assert coll == 1005 * 10_000 and abs(sec - 1005 * 10_000 * 2e-7) < 1e-9
    # the committed fit of the full study exists and predicts a finite time
    fits = json.loads(FIT_FILE.read_text())
    assert {"imm,10000", "imm,100000"} <= set(fits)
    assert 0 < predict("imm", 100_000, 1e-4)[1] < 1e3


def test_simulate_prints_expected_time(tmp_path):
    r = CliRunner().invoke(main, ["simulate", "--model", "imm", "--d", "3", "--alpha", "0.5", "--particles", "5000",
                                  "--accuracy", "5e-4", "--cache", str(tmp_path), "--format", "json"])
    assert r.exit_code == 0, r.output
    assert "expected: ~" in r.stderr and "this run:" in r.stderr and "forecast/actual" in r.stderr
    out = json.loads(r.stdout)
    assert out["error"] <= 5e-4
    for key in ("value", "error", "theory", "xi_reached", "collisions", "wall_s"):
        assert key in out
