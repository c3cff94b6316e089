"""Run many DSMC points, of any measurement kind: from the store, or in this process, or over local
processes, or on a Dask cluster; with a forecast before, progress during, and a clean stop.

Every point is a :class:`~imm_ns.dsmc.driver.Measurement` run by :func:`~imm_ns.dsmc.driver.run`, so
the promises are the same for every kind: per-point locks, checkpoints and exact resume, results
validated and stored.

Interrupts: Ctrl-C (SIGINT) or SIGTERM in the calling process asks every running measurement, local
or in a worker, to save its checkpoint and stop (within a chunk, or a fraction of a replica); the
workers ignore SIGINT themselves and are stopped by SIGTERM from the caller, so nothing runs on after
the command returns. A worker also stops when its parent dies (Linux: PR_SET_PDEATHSIG; a watchdog
thread elsewhere). Rerunning the same command resumes every point from its checkpoint.
"""
from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
from contextlib import contextmanager

from imm_ns.dsmc import driver
from imm_ns.dsmc.forecast import MAX_SECONDS, duration
from imm_ns.dsmc.stop import Interrupted, clear_stop, request_stop, stop_requested
from imm_ns.dsmc.store import Store
from imm_ns.errors import InputError, RunFailed, SweepInterrupted

STOP_GRACE_S = 4.0          # how long interrupted workers get to write their checkpoints
SUMMARY_EVERY_S = 30.0      # a progress line of a parallel sweep at least this often


def check_workers(workers, where="--workers"):
    """A worker count: an integer >= 1 (None: all cores)."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"{where}: expected an integer >= 1, got {workers}")
    return workers


def check_scheduler(address, where="--scheduler"):
    """A Dask scheduler address, checked before anything runs: 'tcp://host:port' (or tls://, ws://, wss://,
    ucx://; inproc:// for a cluster in this process) or 'host:port'."""
    import re
    if address is None:
        return None
    bad = InputError(f"{where}: not a Dask scheduler address: {address!r}; allowed: tcp://HOST:PORT (or tls://, "
                     "ws://, wss://, ucx://), or HOST:PORT")
    if not (isinstance(address, str) and address.isascii() and address.isprintable() and " " not in address):
        raise bad
    scheme, _, loc = address.rpartition("://")
    if scheme == "inproc" and loc:
        return address
    if scheme not in ("", "tcp", "tls", "ws", "wss", "ucx"):
        raise bad
    m = re.fullmatch(r"(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+)(?::(\d{1,5}))?/?", loc)
    if not m or (m.group(2) and not 0 < int(m.group(2)) < 65536) or (not scheme and not m.group(2)):
        raise bad
    return address


@contextmanager
def graceful_interrupt():
    """Within this block the first Ctrl-C (or SIGTERM) asks the measurements to checkpoint and stop; a
    second Ctrl-C interrupts at once. Only in the main thread; elsewhere it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if stop_requested() and signum == signal.SIGINT:
            raise KeyboardInterrupt
        request_stop()

    clear_stop()
    old = signal.signal(signal.SIGINT, handler)
    old_term = signal.signal(signal.SIGTERM, handler)     # timeout(1), batch schedulers: the same clean stop
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        signal.signal(signal.SIGTERM, old_term)
        clear_stop()


# --- forecast -----------------------------------------------------------------------------------

def available_memory():
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


class Pace:
    """Time left in a sweep: by the forecast until a point has finished, then by the measured pace (the
    elapsed time scaled by the forecast seconds still to run over those already run)."""

    def __init__(self, seconds, wall):
        self.seconds = [s if math.isfinite(s) else 0.0 for s in seconds]
        self.wall, self.done, self.t0 = wall, 0.0, time.perf_counter()
        self.left_fc = sum(self.seconds)

    def finished(self, i):
        self.done += self.seconds[i]
        self.left_fc -= self.seconds[i]

    def words(self):
        el = time.perf_counter() - self.t0
        if self.done > 0:
            return f"about {duration(el * self.left_fc / self.done)} left at the pace so far"
        if math.isfinite(self.wall):
            return (f"about {duration(self.wall - el)} left by the forecast" if el < self.wall
                    else "slower than the forecast")
        return "no forecast"


def forecast(todo, workers):
    """(seconds of wall time for ``todo`` on ``workers`` processes, words, per-point seconds). Raises
    InputError if it exceeds a day or the points do not fit in memory."""
    fc = [m.forecast() for m in todo]
    secs = [f["seconds"] for f in fc]
    known = [s for s in secs if math.isfinite(s)]
    wall = (sum(known) / max(1, min(workers, len(todo)))) if known else float("nan")
    if known and max(known) > wall:
        wall = max(known)
    mem, avail = max(f["memory"] for f in fc), available_memory()
    if avail and mem > 0.8 * avail:
        raise InputError(f"DSMC: one point needs about {mem / 2**30:.1f} GiB of memory, more than this machine "
                         f"has free ({avail / 2**30:.1f} GiB); allowed: fewer particles (or --no-sim)")
    if math.isfinite(wall) and wall > MAX_SECONDS:
        raise InputError(f"DSMC: {len(todo)} point(s) forecast to take about {duration(wall)} on {workers} "
                         f"process(es) ({fc[secs.index(max(known))]['basis']}); allowed: runs forecast to finish "
                         f"within a day (fewer points, particles or samples; --no-sim skips the DSMC)")
    words = (f"~{duration(wall)} on {workers} process{'es' if workers > 1 else ''}" if math.isfinite(wall)
             else "no time forecast (no speed measured for this kind)")
    return wall, words, secs


# --- worker processes ---------------------------------------------------------------------------
_BUSY = False


def _worker_term(signum, frame):
    if _BUSY:
        request_stop()              # the running measurement checkpoints, then the worker exits
    else:
        os._exit(128 + signum)


def _worker_init(parent):
    """Worker set-up: ignore the terminal's SIGINT (the caller coordinates), stop on SIGTERM, and
    die with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_term)
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM)                   # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass

    def parent_alive():
        return os.getppid() == parent       # reparented (to init or a subreaper): the parent died

    if not parent_alive():                  # the parent died before prctl took effect
        os._exit(1)

    def watchdog():                         # portable fallback: poll the parent
        while True:
            time.sleep(1.0)
            if not parent_alive():
                os.kill(os.getpid(), signal.SIGTERM)
                return
    threading.Thread(target=watchdog, daemon=True).start()


def _worker_run(m, folder, resim):
    global _BUSY
    _BUSY = True
    try:
        return driver.run(m, folder, resim)
    except Interrupted:
        os._exit(130)              # checkpoint saved; leave no queued work running
    finally:
        _BUSY = False


def _dask_run(m, folder, resim, token):
    """A point on a Dask worker (the folder is the client's, absolute). A stop of the sweep ``token``
    (:func:`stop_token`, run on every worker) makes it checkpoint and return None."""
    from imm_ns.dsmc.stop import set_token
    set_token(token)
    try:
        return driver.run(m, folder, resim)
    except Interrupted:
        return None
    finally:
        set_token(None)


def _grace(todo):
    """Seconds the workers get to finish a step and write a checkpoint: more for large N (measured:
    a chunk plus a save take ~0.4 s at N = 2e6, ~4 s at 2e7 on a local disk)."""
    return STOP_GRACE_S + 5e-7 * max((m.params.particles for m in todo), default=0)


def _stop_pool(pool, futures, grace=STOP_GRACE_S):
    """Cancel what has not started, then SIGTERM every worker: each running measurement saves its
    checkpoint and the worker exits; stragglers are killed after the grace time."""
    procs = list((getattr(pool, "_processes", None) or {}).values())      # shutdown() forgets them
    pool.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + 0.5
    while time.monotonic() < deadline and not all(f.cancelled() or f.running() or f.done() for f in futures):
        time.sleep(0.01)
    for p in procs:
        try:
            os.kill(p.pid, signal.SIGTERM)
        except (ProcessLookupError, OSError):
            pass
    deadline = time.monotonic() + grace
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
    for p in procs:
        if p.is_alive():
            p.kill()


# --- the sweep ----------------------------------------------------------------------------------

def _summary(m, o):
    e = o.entry
    name, v = next(iter(e["values"].items()))
    return f"{m.params.label()} {name} = {v['value']:.5g} +- {v['error']:.1e}"


def run_points(points, folder=None, resim=False, workers=None, scheduler=None, only_cached=False, report=None):
    """Outcomes (:class:`~imm_ns.dsmc.store.Outcome`) of every measurement in ``points``, same order;
    identical points (same key) are run once. Stored ones cost nothing.

    only_cached: None for the missing ones instead of running (``imm-ns check``). report: a function of
    one line of text (the CLI: stderr) told the forecast, each finished point and, in a parallel sweep,
    a summary every 30 s. Raises :class:`SweepInterrupted` after Ctrl-C (every checkpoint kept),
    :class:`InputError` if the forecast exceeds a day, :class:`RunFailed` (after the others finished)
    if a point gave no usable result."""
    check_workers(workers)
    check_scheduler(scheduler)
    store = Store(folder)
    folder = str(store.folder)                 # resolved here, for local and remote workers alike
    out = [None] * len(points)
    first = {}
    for k, m in enumerate(points):
        first.setdefault(m.key(), k)
    for key, k in first.items():
        out[k] = None if resim else store.load(points[k])
    todo = [k for k in first.values() if out[k] is None]
    if todo and not only_cached:
        _run(points, todo, out, store, folder, resim, workers, scheduler, report or (lambda line: None))
    for k, m in enumerate(points):
        out[k] = out[first[m.key()]]
    return out


def _run(points, todo, out, store, folder, resim, workers, scheduler, say):
    ncpu = os.cpu_count() or 1
    workers = min(workers or ncpu, len(todo), ncpu)
    todo_m = [points[k] for k in todo]
    wall, words, secs = forecast(todo_m, 1 if scheduler else workers)
    pace = Pace(secs, wall)
    slot = {k: i for i, k in enumerate(todo)}
    resuming = 0 if resim else sum(store.has_checkpoint(m) for m in todo_m)
    kinds = sorted({m.kind for m in todo_m})
    say(f"DSMC: {len(todo)} point(s) to run ({', '.join(kinds)})"
        + (f", {resuming} of them resumed from their checkpoints" if resuming else "")
        + f"; forecast {words if not scheduler else 'on Dask at ' + scheduler + ' (' + words + ' on one process)'}"
        f"; results and checkpoints in {store.folder}; Ctrl-C stops, rerunning resumes; --no-sim skips the DSMC")
    t0 = time.perf_counter()
    done, failed = 0, []

    def finished(k, o):
        nonlocal done
        done += 1
        out[k] = o
        pace.finished(slot[k])
        again = f" (resumed from {o.resumed_from})" if o.resumed_from else ""
        say(f"DSMC {done}/{len(todo)}: {_summary(points[k], o)}{again} ({time.perf_counter() - t0:.0f} s)")

    def failure(k, exc):
        nonlocal done
        done += 1
        pace.finished(slot[k])
        failed.append(str(exc))
        say(f"DSMC {done}/{len(todo)}: failed: {exc}")

    try:
        with graceful_interrupt():
            if scheduler:
                _run_dask(points, todo, folder, resim, scheduler, finished, failure, say, t0, pace)
            elif workers == 1:
                for k in todo:
                    try:
                        finished(k, driver.run(points[k], folder, resim, progress=True,
                                               on_wait=lambda m=points[k]: say(f"{m.label()}: another run of the same "
                                                                                "point holds its lock; waiting for it")))
                    except RunFailed as exc:
                        failure(k, exc)
                    if stop_requested():
                        raise Interrupted
            else:
                _run_pool(points, todo, folder, resim, workers, finished, failure, say, t0, pace)
    except KeyboardInterrupt:
        raise SweepInterrupted(f"interrupted: {done} of {len(todo)} DSMC points finished; the checkpoints of the "
                               f"others are kept in {store.folder}; run the same command again"
                               + (" without --resim" if resim else "") + " to resume") from None
    if failed:
        raise RunFailed(f"{len(failed)} of {len(todo)} DSMC points failed (the others are stored): " + "; ".join(failed))


def _progress_line(say, done, total, running, t0, pace):
    el = time.perf_counter() - t0
    say(f"DSMC: {done} of {total} points done, {running} running, {duration(el)} elapsed, {pace.words()}")


def _run_pool(points, todo, folder, resim, workers, finished, failure, say, t0, pace):
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, ProcessPoolExecutor, wait
    # fork where it exists: the workers' parent is then this process (forkserver, the default from
    # Python 3.14 on Linux, would make the forkserver their parent and break the parent-death check)
    ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init, initargs=(os.getpid(),), mp_context=ctx)
    futs = {pool.submit(_worker_run, points[k], folder, resim): k for k in todo}
    last = time.perf_counter()
    try:
        pending = set(futs)
        while pending:
            ready, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for f in ready:
                try:
                    finished(futs[f], f.result())
                except RunFailed as exc:
                    failure(futs[f], exc)
            if stop_requested():
                raise Interrupted
            if pending and time.perf_counter() - last > SUMMARY_EVERY_S:
                last = time.perf_counter()
                _progress_line(say, len(futs) - len(pending), len(futs), min(workers, len(pending)), t0, pace)
    except BrokenExecutor:
        _stop_pool(pool, futs, _grace([points[k] for k in todo]))
        raise SweepInterrupted(f"a DSMC worker process died (killed, or out of memory); the checkpoints of the "
                               f"unfinished points are kept in {folder}; run the same command again to resume") from None
    except BaseException:
        _stop_pool(pool, futs, _grace([points[k] for k in todo]))
        raise
    pool.shutdown(wait=True)


def _run_dask(points, todo, folder, resim, scheduler, finished, failure, say, t0, pace):
    """The same on a dask.distributed cluster. On Ctrl-C the workers are told to stop (:func:`request_stop`
    runs on each: their measurements checkpoint) and the remaining tasks are cancelled."""
    try:
        from dask.distributed import Client, wait as dwait
    except ImportError:
        raise InputError("--scheduler: needs dask.distributed; allowed: pip install 'imm-ns[dask]', or no "
                         "--scheduler") from None
    try:
        client = Client(scheduler, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler: cannot reach a Dask scheduler at {scheduler} ({exc}); allowed: the "
                         "address of a running scheduler") from None
    import uuid

    from imm_ns.dsmc.stop import stop_token
    token = uuid.uuid4().hex
    with client:
        futs = client.map(_dask_run, [points[k] for k in todo], folder=folder, resim=resim, token=token, pure=False)
        index = {f.key: k for f, k in zip(futs, todo)}
        pending = set(futs)
        last = time.perf_counter()
        try:
            while pending:
                try:
                    done, pending = dwait(list(pending), timeout=0.2, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for f in done:
                    try:
                        o = f.result()
                    except RunFailed as exc:
                        failure(index[f.key], exc)
                        continue
                    if o is None:                  # stopped on its worker
                        raise Interrupted
                    finished(index[f.key], o)
                if stop_requested():
                    raise Interrupted
                if pending and time.perf_counter() - last > SUMMARY_EVERY_S:
                    last = time.perf_counter()
                    _progress_line(say, len(futs) - len(pending), len(futs), len(pending), t0, pace)
        except BaseException:
            try:
                client.run(stop_token, token)
            finally:
                client.cancel(futs)
            raise
