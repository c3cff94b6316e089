"""The DSMC at the edges of its domain (issue 18, items 6-12): what the methods cannot do is refused in one
line before anything runs (with the allowed values), a run that cannot reach its target says so, seeds
are exact, and no message is preceded by output or a traceback."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from imm_ns.cli import main


def one_line(r, *needles, code=2):
    assert r.exit_code == code, (r.exit_code, r.output)
    err = r.stderr.strip()
    assert "\n" not in err and err.startswith("imm-ns: "), err
    for n in needles:
        assert n in err, err
    assert r.stdout == "", r.stdout                      # nothing printed before the error
    return err


def run(*args):
    return CliRunner().invoke(main, ["simulate", *args])


@pytest.mark.parametrize("args, needles", [
    (["--d", "65"], ["--d:", "2 <= d <= 64", "allowed: integers 2 to 64"]),
    (["--d", "1001"], ["--d:", "allowed: integers 2 to 64"]),
    (["--d", "1000000", "--particles", "1000"], ["--d:", "allowed: integers 2 to 64"]),
    (["--d", "1e308"], ["--d:", "an integer of 309 digits"]),
    (["--quantity", "eta", "--xi", "1e8"], ["--xi:", "allowed: xi*_s <= 10000"]),
    (["--quantity", "eta", "--xi", "1e100"], ["--xi:", "allowed: xi*_s <= 10000"]),
    (["--quantity", "kappa", "--xi", "100"], ["outside the domain of the heat-flux method", "allowed: rate <= 12"]),
    (["--quantity", "kappa", "--xi", "1e4"], ["outside the domain of the heat-flux method"]),
    (["--quantity", "kappa", "--xi", "1e100"], ["outside the domain of the heat-flux method"]),
    (["--quantity", "kappa", "--xi", "0.01"], ["no steady state", "allowed:"]),
    (["--quantity", "kappa", "--replicas", "8"], ["--replicas:", "allowed: 16 to 4096"]),
    (["--quantity", "kappa", "--replicas", "1e308"], ["--replicas:", "allowed: 16 to 4096"]),
    (["--q", "5"], ["--q:", "allowed: 0 <= q <= 4"]),
    (["--seed", "9223372036854775808"], ["--seed:", "allowed: 0 to 9223372036854775807"]),
    (["--cache", ""], ["--cache:", "empty"]),
    (["--quantity", "eta", "--particles", "20000000", "--samples", "100000000"], ["forecast to take about",
                                                                                "within a day"]),
])
def test_refused_in_one_line_before_anything_runs(args, needles, tmp_path):
    one_line(run(*args, "--cache", str(tmp_path)) if "--cache" not in args else run(*args), *needles)


def test_seeds_are_parsed_exactly(tmp_path):
    """--seed 9007199254740993 ran as 9007199254740992 (through a float), and 2**63 - 1 was refused."""
    for seed in ("9007199254740993", "9223372036854775807"):
        r = run("--particles", "1000", "--samples", "1100", "--seed", seed, "--format", "json", "--cache", str(tmp_path))
        assert r.exit_code == 0, r.output
        assert json.loads(r.stdout)["seed"] == int(seed)


def test_an_accuracy_the_replicas_cannot_reach_is_said_after_the_pilot(tmp_path):
    """--accuracy 1e-3 escalated silently to 4096 replicas: after the 16-replica pilot the run says how many
    it would need and stops (exit 1, one line), instead of running for days."""
    r = run("--quantity", "kappa", "--particles", "1000", "--accuracy", "1e-5", "--cache", str(tmp_path))
    assert r.exit_code == 1, r.output
    last = r.stderr.strip().splitlines()[-1]
    assert "replicas are needed" in last and "allowed: at most 4096 replicas" in last, r.stderr


def test_a_bad_scheduler_address_is_refused_before_the_sweep(tmp_path):
    for bad in ("nan", "not an address", "tcp://[::1", "tcp://h\u00e9:1", "ftp://host:1"):
        r = CliRunner().invoke(main, ["plot", "fig1", "--scheduler", bad, "--resim", "--out", str(tmp_path / "o"),
                                      "--cache", str(tmp_path / "c")])
        one_line(r, "--scheduler:", "allowed: tcp://HOST:PORT")
        assert not (tmp_path / "c").exists()                 # refused before any point was looked at


def test_ctrl_c_in_the_first_instant_is_not_a_traceback():
    """SIGINT while the command line is still being imported gave a KeyboardInterrupt traceback."""
    exe = os.path.join(os.path.dirname(sys.executable), "imm-ns")
    if not os.path.exists(exe):
        pytest.skip("the imm-ns script is not installed beside this Python")
    for delay in (0.1, 0.2, 0.4):         # (a Ctrl-C within the interpreter's own start, ~30 ms, is Python's)
        p = subprocess.Popen([exe, "table", "--d", "3"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        assert "Traceback" not in err, (delay, err)
        # -2 with nothing printed: the signal came while Python itself was still starting (on a loaded
        # machine that can take longer than 0.1-0.4 s), before any imm-ns code ran
        assert p.returncode in (0, 130) or (p.returncode == -2 and not err.strip()), (delay, p.returncode, err)
