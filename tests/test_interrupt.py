"""Ctrl-C and kills during a multi-process DSMC sweep: every worker stops within seconds, the
checkpoints are kept, the message says how to resume, and the rerun resumes and says so.

Each test runs ``imm-ns plot`` in its own session (process group), as a terminal would, and finds
the workers by the unique cache path in their command line (forked workers share the parent's).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and process groups")

CONFIG = """figure: sweep
params: {q: 0.5, beta: 0.5, xi: 0.62}
alpha: {start: 0.0, stop: 1.0, num: 11}
panels: [{d: 3}]
series: [{model: imm, quantity: QUANTITY}]
simulated:
  - {model: imm, quantity: QUANTITY, alpha: [0.2, 0.4, 0.6, 0.8], particles: PARTICLES, seed: 5EXTRA}
"""
# every kind of run a config can ask for, each long enough to be interrupted (minutes per point)
KINDS = {"a2": ("a2", 20000, ", accuracy: 1.0e-6"), "eta": ("eta_ratio", 100000, ""), "heat": ("kappa_ratio", 20000, "")}
# (N = 2e4 heat points: a replica, hence a checkpoint, in about a second; what is tested does not depend on N)


def config(kind):
    q, n, extra = KINDS[kind]
    return CONFIG.replace("QUANTITY", q).replace("PARTICLES", str(n)).replace("EXTRA", extra)


def _procs_with(token):
    """PIDs of live processes whose command line contains ``token``."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                state = [ln for ln in (d / "status").read_text().splitlines() if ln.startswith("State:")]
            except OSError:
                continue
            if token in cmd and not (state and "Z" in state[0]):
                out.append(int(d.name))
    return out


class Run:
    """``imm-ns plot`` of the sweep config in its own session; stderr goes to a file read by ``err``."""

    def __init__(self, tmp_path, *extra, kind="a2"):
        cfg = tmp_path / "sweep.yaml"
        cfg.write_text(config(kind))
        self.cache = tmp_path / "cache"
        self.log = tmp_path / f"stderr-{time.monotonic_ns()}.txt"
        env = {**os.environ, "IMM_NS_CHECKPOINT_EVERY": "5"}
        cmd = [sys.executable, "-m", "imm_ns.cli", "plot", "--config", str(cfg), "--out", str(tmp_path / "out"),
               "--workers", "2", "--cache", str(self.cache), *extra]
        with open(self.log, "w") as fh:
            self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=fh, start_new_session=True)
        t0 = self.mtimes()
        deadline = time.time() + 180           # running: both workers have written a (fresh) checkpoint
        while time.time() < deadline and not (len(self.mtimes()) == 2 and all(
                self.mtimes()[k] > t0.get(k, 0) for k in self.mtimes())):
            time.sleep(0.05)
        assert len(self.mtimes()) == 2, "the two workers wrote no checkpoints: " + self.err

    def mtimes(self):
        return {p.name: p.stat().st_mtime_ns for p in self.cache.glob("*.ckpt.npz")}

    @property
    def err(self):
        return self.log.read_text()

    def interrupt(self):
        """Ctrl-C as a terminal sends it (to the whole process group); returns the seconds to exit."""
        t0 = time.monotonic()
        os.killpg(self.proc.pid, signal.SIGINT)
        self.proc.wait(timeout=30)
        return time.monotonic() - t0


@pytest.mark.parametrize("kind", list(KINDS))
def test_ctrl_c_stops_every_worker_and_the_rerun_resumes(tmp_path, kind):
    run = Run(tmp_path, kind=kind)
    before = run.mtimes()
    took = run.interrupt()
    assert took < 5, f"took {took:.1f} s to stop"
    err = run.err
    assert run.proc.returncode == 130, err
    assert "interrupted" in err and "run the same command again to resume" in err and str(run.cache) in err
    assert "Traceback" not in err, err
    time.sleep(0.5)
    assert _procs_with(str(run.cache)) == [], "workers still running after the command returned"
    after = run.mtimes()
    assert set(after) == set(before) and all(after[k] >= before[k] for k in after)   # kept (and refreshed)
    assert not list(run.cache.glob("*.json")), "an interrupted point was stored as a result"
    assert not (tmp_path / "out").exists(), "an interrupted plot wrote its outputs"
    # the rerun says it resumes, from the checkpoints just kept
    again = Run(tmp_path, kind=kind)
    again.interrupt()
    assert "2 of them resumed from their checkpoints" in again.err, again.err
    assert "forecast" in again.err, again.err


def test_resim_interrupt_says_to_drop_resim(tmp_path):
    """--resim discards checkpoints, so rerunning it would not resume: the message says so."""
    run = Run(tmp_path, "--resim")
    run.interrupt()
    assert run.proc.returncode == 130 and "again without --resim to resume" in run.err, run.err


@pytest.mark.parametrize("kind", ["a2", "heat"])
def test_workers_exit_when_the_parent_is_killed(tmp_path, kind):
    run = Run(tmp_path, kind=kind)
    workers = [p for p in _procs_with(str(run.cache)) if p != run.proc.pid]
    assert len(workers) == 2, workers
    run.proc.send_signal(signal.SIGKILL)                   # the parent alone, no chance to clean up
    run.proc.wait()
    deadline = time.time() + 10
    while time.time() < deadline and _procs_with(str(run.cache)):
        time.sleep(0.1)
    assert _procs_with(str(run.cache)) == [], "orphaned workers kept running"
    assert len(run.mtimes()) == 2                           # each saved its checkpoint on the way out
    assert not list(run.cache.glob("*.json")), "a worker went on after its parent died"


def test_a_worker_killed_from_outside_ends_in_one_message(tmp_path):
    """Review finding: a worker dying (OOM killer, kill -9) broke the pool with a raw traceback."""
    run = Run(tmp_path)
    workers = [p for p in _procs_with(str(run.cache)) if p != run.proc.pid]
    os.kill(workers[0], signal.SIGKILL)
    run.proc.wait(timeout=30)
    err = run.err
    assert run.proc.returncode == 130 and "a DSMC worker process died" in err and "Traceback" not in err, err
    time.sleep(0.5)
    assert _procs_with(str(run.cache)) == []


DASK_SWEEP = r'''
import os, sys
from dask.distributed import LocalCluster
from imm_ns.dsmc.measurements import A2, Eta, Heat
from imm_ns.dsmc.params import SimParams
from imm_ns.dsmc.sweep import run_points
from imm_ns.errors import SweepInterrupted
kind = sys.argv[2]
if kind == "a2":
    pts = [A2(SimParams("imm", 3, a, 0.62, particles=20000, seed=5), {"accuracy": 1e-6}) for a in (0.2, 0.4)]
elif kind == "eta":
    pts = [Eta(SimParams("imm", 3, a, 1.0, particles=int(sys.argv[3]), seed=5)) for a in (0.2, 0.4)]
else:
    pts = [Heat(SimParams("imm", 3, a, 1.0, particles=int(sys.argv[3]), seed=5)) for a in (0.2, 0.4)]
with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None) as cl:
    try:
        outs = run_points(pts, sys.argv[1], scheduler=cl.scheduler_address, report=print)
        print("PIDS", os.getpid(), *[o.pid for o in outs], flush=True)
    except SweepInterrupted as e:
        print("INTERRUPTED", e, flush=True)
'''


@pytest.mark.parametrize("kind", ["a2", "eta", "heat"])
def test_ctrl_c_stops_a_dask_sweep(tmp_path, kind):
    """On Dask the first Ctrl-C stops every kind: the workers are told to stop (their measurements
    checkpoint) and the call returns at once."""
    pytest.importorskip("dask.distributed")
    cache = tmp_path / "cache"
    env = {**os.environ, "IMM_NS_CHECKPOINT_EVERY": "5"}
    n = "20000" if kind == "heat" else "100000"
    proc = subprocess.Popen([sys.executable, "-c", DASK_SWEEP, str(cache), kind, n], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env)
    deadline = time.time() + 180
    while time.time() < deadline and len(list(cache.glob("*.ckpt.npz"))) < 2:
        time.sleep(0.1)
    assert len(list(cache.glob("*.ckpt.npz"))) == 2
    before = {p.name: p.stat().st_mtime_ns for p in cache.glob("*.ckpt.npz")}
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 5 and "INTERRUPTED" in out and "to resume" in out, out
    time.sleep(2)
    after = {p.name: p.stat().st_mtime_ns for p in cache.glob("*.ckpt.npz")}
    assert set(after) == set(before) and not list(cache.glob("*.json"))


@pytest.mark.parametrize("kind", ["eta", "heat"])
def test_dask_runs_every_kind_on_its_workers(tmp_path, kind):
    """--scheduler distributes eta* and kappa* points too (they ran inside the client before): each
    point is run by a Dask worker process, not the client, and stored in the client's folder."""
    pytest.importorskip("dask.distributed")
    out = subprocess.run([sys.executable, "-c", DASK_SWEEP, str(tmp_path / "c"), kind, "1000"], capture_output=True,
                         text=True, timeout=600).stdout
    pids = [ln for ln in out.splitlines() if ln.startswith("PIDS")]
    assert pids, out
    client, *ran = (int(x) for x in pids[0].split()[1:])
    assert len(ran) == 2 and client not in ran, out
    assert len(list((tmp_path / "c").glob(f"{kind}-*.json"))) == 2


def test_interrupted_resim_then_plain_rerun_resumes_not_the_old_result(tmp_path):
    """Review finding: after an interrupted --resim sweep, the plain rerun returned the old cached
    results of the unfinished points. The old result is now set aside when its point is rerun."""
    from imm_ns.dsmc import driver, stop
    from imm_ns.dsmc.measurements import A2
    from imm_ns.dsmc.params import SimParams
    from imm_ns.dsmc.store import Store
    m = A2(SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=4), {"samples": 1100})
    driver.run(m, tmp_path)
    path = Store(tmp_path).path(m)
    assert path.exists()
    stop.request_stop()                  # as if Ctrl-C came during the --resim rerun of this point
    try:
        with pytest.raises(stop.Interrupted):
            driver.run(m, tmp_path, resim=True)
    finally:
        stop.clear_stop()
    assert not path.exists() and path.with_name(path.name + ".before-resim").exists()
    assert Store(tmp_path).load(m) is None            # the plain rerun will resume, not reuse


def _group_alive(pgid):
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_ctrl_c_during_plot_all_leaves_no_figure_worker(tmp_path):
    """Ctrl-C (SIGINT to the terminal's process group) while plot all's workers draw: the command exits 130
    with its one line, and no process of the group is left. Before, a worker that took the Ctrl-C inside a
    figure passed it back as that figure's result and waited for a next job of a parent that had gone:
    idle orphans (38 found on the development machine after interrupted runs)."""
    proc = subprocess.Popen([sys.executable, "-m", "imm_ns.cli", "plot", "all", "--out", str(tmp_path / "out"),
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:           # until both figure workers exist (they draw for seconds)
        kids = subprocess.run(["ps", "--ppid", str(proc.pid), "-o", "pid="], capture_output=True, text=True).stdout.split()
        if len(kids) >= 2 or proc.poll() is not None:
            break
        time.sleep(0.05)
    assert proc.poll() is None and len(kids) >= 2, "plot all ended before its workers could be interrupted"
    time.sleep(0.3)                                # inside a figure
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (proc.returncode, err[-2000:])
    assert err.strip().splitlines()[-1] == "imm-ns: interrupted" and "Traceback" not in err, err[-2000:]
    deadline = time.monotonic() + 10
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = subprocess.run(["ps", "-eo", "pid,pgid,cmd"], capture_output=True, text=True).stdout
    assert not _group_alive(proc.pid), [l for l in left.splitlines() if l.split()[1:2] == [str(proc.pid)]]
    assert not (tmp_path / "out" / "fig1.png").exists()     # nothing half-written


def test_plot_all_workers_exit_when_the_parent_is_killed(tmp_path):
    """plot all's figure workers die with their parent (as the DSMC workers do): killed while they draw, the
    parent leaves no orphan. Before, they finished their figure and waited for a next job forever (the race
    by which an interrupted run, Ctrl-C landing while the pool was being forked, left idle orphans)."""
    proc = subprocess.Popen([sys.executable, "-m", "imm_ns.cli", "plot", "all", "--out", str(tmp_path / "out"),
                             "--workers", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    kids = []
    while time.monotonic() < deadline and proc.poll() is None:
        kids = subprocess.run(["ps", "--ppid", str(proc.pid), "-o", "pid="], capture_output=True, text=True).stdout.split()
        if len(kids) >= 2:
            break
        time.sleep(0.05)
    assert proc.poll() is None and len(kids) >= 2, "plot all ended before its workers could be seen"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 15
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    alive = _group_alive(proc.pid)
    if alive:
        os.killpg(proc.pid, signal.SIGKILL)
    assert not alive, "figure workers outlived their killed parent"
