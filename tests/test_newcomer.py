"""What a new user hit (issue 9): the tool works from any folder, says what it does, and rejects the
options it would otherwise ignore. Each test failed on the version before the fix."""
from __future__ import annotations

import csv
import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from imm_ns.cli import main

ROOT = Path(__file__).parents[1]


def run(*args):
    return CliRunner().invoke(main, list(args))


def one_line_error(r, *needles):
    assert r.exit_code == 2, r.output
    err = r.stderr.strip()
    assert err.startswith("imm-ns: error: ") and "\n" not in err, err
    for n in needles:
        assert n in err, err


def cli(args, cwd, env=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "imm_ns.cli", *args], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=timeout)


# --- 1. every listed command works after the plain install ---------------------------------------
def test_runtime_dependencies_cover_every_command():
    """accuracy needs mpmath and scipy; the cache folder needs platformdirs: runtime, not [test]."""
    import tomllib
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    runtime = {d.split(">")[0].split("=")[0].split("[")[0].strip().lower() for d in meta["dependencies"]}
    assert {"numpy", "matplotlib", "click", "pyyaml", "numba", "scipy", "mpmath", "platformdirs"} <= runtime


def test_accuracy_checks_out_before_measuring(tmp_path, monkeypatch):
    import imm_ns.studies.accuracy as study
    monkeypatch.setattr(study, "run_study", lambda *a, **k: pytest.fail("measured before checking --out"))
    f = tmp_path / "file"
    f.write_text("x")
    one_line_error(run("accuracy", "--quick", "--out", str(f)), "--out", "is not a folder")
    one_line_error(run("accuracy", "--quick", "--out", "/proc/imm-ns-test/x"), "--out", "cannot write")


def test_accuracy_says_where_it_wrote(tmp_path, monkeypatch):
    import imm_ns.studies.accuracy as study
    monkeypatch.setattr(study, "run_study", lambda out, quick: "table\n")
    r = run("accuracy", "--quick", "--out", str(tmp_path / "q"))
    assert r.exit_code == 0, r.output
    assert f"wrote {tmp_path / 'q' / 'accuracy_dsmc.csv'}" in r.output and "accuracy_numerics.png" in r.output


# --- 2. shipped data, per-user cache, the same answers from any folder ---------------------------
def test_wheel_ships_results_and_golden_files(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(tmp_path), str(ROOT)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("imm_ns-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    shipped = sorted(p.name for p in (ROOT / "src/imm_ns/data/dsmc").glob("*.json"))
    assert shipped and all(f"imm_ns/data/dsmc/{n}" in names for n in shipped)
    assert all(f"imm_ns/data/golden/fig{k}.csv" in names for k in range(1, 7))
    assert "imm_ns/data/accuracy_fit.json" in names


def test_default_cache_is_per_user_not_the_working_directory(monkeypatch):
    from imm_ns.dsmc import store
    monkeypatch.delenv("IMM_NS_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "/somewhere/cache")
    assert store.cache_dir() == Path("/somewhere/cache/imm-ns/dsmc")
    monkeypatch.setenv("IMM_NS_CACHE", "/elsewhere")
    assert store.cache_dir() == Path("/elsewhere") and store.cache_dir("/given") == Path("/given")
    # a relative folder is resolved where the command runs (Dask workers get the absolute path)
    monkeypatch.chdir("/tmp")
    assert store.cache_dir("rel") == Path("/tmp/rel") and store.Store("rel").folder == Path("/tmp/rel")


def test_plot_claims_check_from_an_empty_folder(tmp_path):
    """From an unrelated folder with an empty user cache: Fig. 1 comes from the shipped results (no
    DSMC line on stderr), claims count C13/C14 from them, check passes; nothing lands in the folder
    but what --out names."""
    work = tmp_path / "empty"
    work.mkdir()
    env = {"XDG_CACHE_HOME": str(tmp_path / "xdg"), "IMM_NS_CACHE": ""}
    r = cli(["plot", "fig1", "--out", "out"], work, env)
    assert r.returncode == 0 and "DSMC" not in r.stderr, r.stderr
    assert sorted(p.name for p in work.iterdir()) == ["out"]
    from imm_ns.figures.records import read_csv
    cols, _ = read_csv(work / "out" / "fig1.csv")
    assert np.isfinite(cols["a2_dsmc_ihs_d3"]).sum() == 9 and np.isfinite(cols["a2_dsmc_imm_d3"]).sum() == 9
    r = cli(["claims"], work, env)
    assert r.returncode == 0 and "C14 [DOES NOT HOLD]" in r.stdout and "C13 [holds]" in r.stdout, r.stdout
    assert "could not be checked" not in r.stdout
    r = cli(["check"], work, env)
    assert r.returncode == 0 and "9 of 9 figures match" in r.stdout, r.stdout + r.stderr
    assert sorted(p.name for p in work.iterdir()) == ["out"]
    assert not (tmp_path / "xdg" / "imm-ns").exists()     # reading shipped results writes no cache


def test_check_takes_cache_and_regenerate_needs_a_folder(tmp_path):
    r = run("check", "--cache", str(tmp_path / "c"))
    assert r.exit_code == 0 and "9 of 9" in r.output
    one_line_error(run("check", "--regenerate"), "--golden DIR")


# --- 4. one-line errors instead of tracebacks ---------------------------------------------------
@pytest.mark.parametrize("args,needle", [
    (["simulate", "--seed", "-1"], "--seed: expected an integer in [0, 2**63 - 1]"),
    (["plot", "fig1", "--workers", "-3"], "--workers: expected an integer >= 1"),
    (["plot", "fig1", "--workers", "two"], "--workers"),
    (["simulate", "--particles", "2"], "--particles: expected an integer in [1000"),
    (["simulate", "--samples", "10"], "--samples: expected an integer in [1100"),
    (["simulate", "--accuracy", "1e-3", "--samples", "2000"], "cannot be combined with --accuracy"),
    (["simulate", "--dt", "0.1"], "--dt: a time step is used by the split scheme only"),
    (["simulate", "--model", "ihs", "--q", "0.7"], "--q: inelastic hard spheres have the exponent q = 1/2"),
    (["table", "--model", "ihs", "--q", "1"], "--q: inelastic hard spheres"),
    (["table", "--model", "ihs", "--variant", "E1"], "--variant: variant E1 concerns model imm, not ihs"),
    (["table", "--model", "imm", "--variant", "E4"], "--variant: variant E4 concerns model ihs, not imm"),
    (["table", "--d", "1"], "--d: expected an integer >= 2"),
    (["table", "--xi", "0.01", "--beta", "0.5"], "--xi: "),
    (["tabel"], "No such command 'tabel' (did you mean 'table'?); allowed commands: accuracy, check"),
])
def test_one_line_errors(args, needle):
    one_line_error(run(*args), needle)


def test_ihs_accepts_its_own_exponent_and_both_models_take_q():
    assert run("table", "--model", "ihs", "--q", "0.5", "--alpha", "0.5").exit_code == 0
    assert run("table", "--model", "both", "--q", "1", "--alpha", "0.5").exit_code == 0
    assert run("table", "--model", "both", "--variant", "E1", "--alpha", "0.5").exit_code == 0


# --- 5. every CSV the tool writes parses with one field count -----------------------------------
def _fields(text):
    rows = [r for r in csv.reader(io.StringIO("\n".join(ln for ln in text.splitlines() if not ln.startswith("#"))))]
    return {len(r) for r in rows}


@pytest.mark.parametrize("variant", ["derived", "printed", "E1,E3", "E2,E4"])
def test_table_csv_has_consistent_fields(variant):
    r = run("table", "--d", "2", "--alpha", "0:1:3", "--variant", variant, "--format", "csv")
    assert r.exit_code == 0, r.output
    assert _fields(r.output) == {21}
    rows = list(csv.DictReader(io.StringIO(r.output)))
    assert {x["variant"] for x in rows if x["model"] == "imm"} <= {"derived", "printed", "E1", "E2"}
    data = np.genfromtxt(io.StringIO(r.output), delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert len(data) == 6


def test_figure_and_accuracy_csvs_have_consistent_fields(tmp_path):
    assert run("plot", "all", "--out", str(tmp_path), "--no-png").exit_code == 0
    for f in list(tmp_path.glob("*.csv")) + list((ROOT / "figures").glob("accuracy_*.csv")):
        assert len(_fields(f.read_text())) == 1, f


# --- 6. simulate says what happened -------------------------------------------------------------
SIM = ["simulate", "--model", "imm", "--d", "3", "--particles", "2000", "--accuracy", "2e-3", "--seed", "3"]


def test_cached_result_has_no_forecast(tmp_path):
    first = run(*SIM, "--cache", str(tmp_path))
    assert first.exit_code == 0 and "expected: ~" in first.stderr and "this run:" in first.stderr
    again = run(*SIM, "--cache", str(tmp_path))
    assert f"read from the cache at {tmp_path}" in again.stderr and "expected" not in again.stderr


def test_split_scheme_has_no_forecast(tmp_path):
    r = run("simulate", "--scheme", "split", "--dt", "0.2", "--particles", "1000", "--accuracy", "3e-3",
            "--cache", str(tmp_path))
    assert r.exit_code == 0, r.output
    assert "no time forecast" in r.stderr and "expected: ~" not in r.stderr


def test_compile_time_is_apart_from_simulation_time(tmp_path):
    from imm_ns.dsmc import driver
    from imm_ns.dsmc.measurements import A2
    from imm_ns.dsmc.params import SimParams
    o = driver.run(A2(SimParams("imm", 3, 0.5, 0.62, particles=1000, seed=1), {"samples": 1100}), tmp_path)
    assert o.compile_s >= 0 and o.wall_run_s > 0
    assert o.entry["wall_s"] <= o.wall_run_s and o.entry["wall_s"] == pytest.approx(o.wall_run_s, rel=0.2, abs=0.05)


def test_resumed_run_says_so_and_counts_the_earlier_time(tmp_path):
    """A resumed run reports where it resumed and how long the earlier runs took, and its stored wall time
    is the total of all runs (issue 16: only the resumed part was reported, for heat-flux runs)."""
    from imm_ns.dsmc import driver
    from imm_ns.dsmc.measurements import A2
    from imm_ns.dsmc.params import SimParams
    p = SimParams("imm", 3, 0.5, 0.62, particles=1000, seed=8)
    assert driver.run(A2(p, {"samples": 1500}), tmp_path, stop_after_steps=300) is None
    args = ["simulate", "--particles", "1000", "--seed", "8", "--samples", "1500", "--cache", str(tmp_path),
            "--format", "json"]
    r = run(*args)
    assert r.exit_code == 0, r.output
    assert "resumed from sample 300" in r.stderr and "earlier runs" in r.stderr
    this = float(r.stderr.split("this run: ")[1].split(" s")[0])
    assert json.loads(r.stdout)["wall_s"] > this


# --- 10. cosmetics -------------------------------------------------------------------------------
def test_no_negative_zeros(tmp_path):
    r = run("table", "--d", "3", "--alpha", "1")
    assert r.exit_code == 0 and " -0 " not in r.output + " " and "-0\n" not in r.output
    assert run("plot", "fig6", "--out", str(tmp_path), "--no-png").exit_code == 0
    text = (tmp_path / "fig6.csv").read_text()
    assert ",-0," not in text and ",-0\n" not in text


def test_readme_cites_the_paper_not_a_local_path():
    text = (ROOT / "README.md").read_text()
    assert "../shared/paper" not in text and "arXiv" in text


def test_config_and_command_line_share_the_particle_minimum():
    from imm_ns.figures import scene
    from imm_ns.dsmc import params
    assert scene.MIN_PARTICLES == params.MIN_PARTICLES


def test_simulate_refuses_a_run_that_cannot_finish():
    """Issue 10 item 4: time estimated before starting; 1e8 samples of N = 1e6 (~1e14 collisions) refused."""
    one_line_error(run("simulate", "--samples", "1e8", "--particles", "1e6"), "forecast to take about", "allowed: runs forecast")
    one_line_error(run("simulate", "--accuracy", "1e-7", "--particles", "1e6"), "forecast to take about", "within a day")
