"""Run a set of DSMC points: from the cache, or in parallel over local processes, or on Dask.

Local processes use ``concurrent.futures.ProcessPoolExecutor``; ``scheduler=ADDRESS`` submits the
same function to a ``dask.distributed`` cluster (optional extra ``imm-ns[dask]``).

Interrupts: Ctrl-C (SIGINT) in the calling process asks every running simulation, local or in a
worker process, to save its checkpoint after its current chunk (milliseconds) and stop; the
workers ignore SIGINT themselves and are stopped by SIGTERM from the caller, so nothing runs on
after the command returns. A worker also stops when its parent dies (Linux: PR_SET_PDEATHSIG; a
watchdog thread elsewhere). Rerunning the same command resumes every point from its checkpoint.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time
from contextlib import contextmanager

from imm_ns.errors import SweepInterrupted
from imm_ns.dsmc import cache
from imm_ns.dsmc.simulate import Interrupted, Simulation, clear_stop, request_stop, stop_requested

STOP_GRACE_S = 4.0          # how long interrupted workers get to write their checkpoints


def stopping_rule(accuracy=None, samples=None):
    return {"accuracy": accuracy} if accuracy is not None else {"samples": int(samples or 2000)}


def run_point(params, stopping, folder=None, resim=False, progress=False):
    """Simulate one point (resuming a checkpoint if there is one) and store its result.

    Returns the stored result plus what describes this run only (not stored): ``resumed_from``
    (samples, collisions and wall time of the earlier runs, or None), ``wall_run_s`` (this run's
    simulation time) and ``compile_s`` (kernel compilation or loading, apart from the simulation).
    """
    if not resim:
        hit = cache.load(params, stopping, folder)
        if hit is not None:
            return hit

    def waiting():
        sys.stderr.write(f"{_label(params)}: another run of the same point holds its lock; waiting for it\n")

    with cache.point_lock(params, stopping, folder, on_wait=waiting):
        if not resim:                   # a concurrent identical run may have finished meanwhile
            hit = cache.load(params, stopping, folder)
            if hit is not None:
                return hit
        path, ckpt = cache.paths(params, stopping, folder)
        if resim:                       # the old result goes now: an interrupted --resim rerun without --resim
            if ckpt.exists():           # resumes this point instead of returning the result it was to replace
                ckpt.unlink()
            if path.exists():
                os.replace(path, path.with_name(path.name + ".before-resim"))
        ckpt.parent.mkdir(parents=True, exist_ok=True)
        sim = Simulation(params, checkpoint=ckpt)
        if progress and sim.resumed_from:
            r = sim.resumed_from
            sys.stderr.write(f"resuming {_label(params)} from its checkpoint at sample {r['samples']} "
                             f"({r['collisions']:.3e} collisions, {r['wall_s']:.1f} s of earlier runs)\n")
        res = sim.run(accuracy=stopping.get("accuracy"), max_samples=stopping.get("samples"),
                      progress=_progress if progress else None)
        if res["samples"] and res["a2"] == res["a2"]:          # never cache a run without an estimate
            cache.store(params, stopping, res, folder)
    return {**res, "resumed_from": sim.resumed_from, "wall_run_s": sim.wall_run, "compile_s": sim.compile_s}


def _label(p):
    return f"{p.model.upper()} d={p.d} alpha={p.alpha:g}"


def _progress(sim, est):
    p = sim.p
    sys.stderr.write(f"\r{_label(p)}: a2 = {est['a2']:.5f} +- {est['a2_err']:.1e} "
                     f"after {sim.collisions:.2e} collisions, {sim.wall:.0f} s   ")
    sys.stderr.flush()


@contextmanager
def graceful_interrupt():
    """Within this block the first Ctrl-C asks the simulations to checkpoint and stop (a second one
    interrupts at once). Only in the main thread; elsewhere it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if stop_requested():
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


# --- worker processes -------------------------------------------------------------------------
_BUSY = False


def _worker_term(signum, frame):
    if _BUSY:
        request_stop()              # the running simulation checkpoints after its chunk, then we exit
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
        try:
            os.kill(parent, 0)
        except ProcessLookupError:
            return False
        except OSError:
            return True
        return os.getppid() != 1            # reparented to init: the parent died

    if not parent_alive():                  # the parent died before prctl took effect
        os._exit(1)

    def watchdog():                         # portable fallback: poll the parent
        while True:
            time.sleep(1.0)
            if not parent_alive():
                os.kill(os.getpid(), signal.SIGTERM)
                return
    threading.Thread(target=watchdog, daemon=True).start()


def _worker_run(params, stopping, folder, resim):
    global _BUSY
    _BUSY = True
    try:
        return run_point(params, stopping, folder, resim)
    except Interrupted:
        os._exit(130)              # checkpoint saved; leave no queued work running
    finally:
        _BUSY = False


def _grace(points):
    """Seconds the workers get to finish a chunk and write a checkpoint: more for large N (measured:
    a chunk plus a save take ~0.4 s at N = 2e6, ~4 s at 2e7 on a local disk)."""
    return STOP_GRACE_S + 5e-7 * max((p.particles for p in points), default=0)


def _stop_pool(pool, futures, grace=STOP_GRACE_S):
    """Cancel what has not started, then SIGTERM every worker: each running simulation saves its
    checkpoint after its current chunk and the worker exits; stragglers are killed after
    STOP_GRACE_S. (Cancelling through ``shutdown`` first lets the executor drop the cancelled items,
    so its broken-pool handler does not trip over them.)"""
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


def check_workers(workers, where="--workers"):
    """A worker count: an integer >= 1 (None: all cores)."""
    from imm_ns.errors import InputError
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"{where}: expected an integer >= 1, got {workers}")
    return workers


def run_points(points, stopping, folder=None, resim=False, workers=None, scheduler=None, only_cached=False,
               report=None):
    """Results for every SimParams in ``points`` (same order). Cached ones cost nothing.

    only_cached: return None for the missing ones instead of simulating (used by ``imm-ns check``).
    report: a function of one line of text, told what is simulated and when each point is done
    (the CLI passes one that writes to stderr).
    Raises :class:`SweepInterrupted` after Ctrl-C, with every checkpoint kept.
    """
    check_workers(workers)
    results = [None if resim else cache.load(p, stopping, folder) for p in points]
    todo = [k for k, r in enumerate(results) if r is None]
    if not todo or only_cached:
        return results
    workers = min(workers or os.cpu_count() or 1, len(todo), os.cpu_count() or 1)
    say = report or (lambda line: None)
    where = cache.cache_dir(folder)
    resuming = 0 if resim else sum(cache.paths(points[k], stopping, folder)[1].exists() for k in todo)
    say(f"DSMC: {len(todo)} of {len(points)} points not cached"
        + (f", {resuming} of them resumed from their checkpoints" if resuming else "") + "; simulating with "
        f"{'Dask at ' + scheduler if scheduler else f'{workers} process' + ('es' if workers > 1 else '')} "
        f"(results and checkpoints in {where}; Ctrl-C stops, rerunning resumes)")
    t0 = time.perf_counter()
    done = 0

    def finished(k, r):
        nonlocal done
        done += 1
        results[k] = r
        again = r.get("resumed_from")
        say(f"DSMC {done}/{len(todo)}: {_label(points[k])} a2 = {r['a2']:.5f} +- {r['a2_err']:.1e} "
            + (f"(resumed from sample {again['samples']}) " if again else "") + f"({time.perf_counter() - t0:.0f} s)")

    try:
        with graceful_interrupt():
            if scheduler:
                _run_dask(points, todo, stopping, folder, resim, scheduler, finished)
            elif workers == 1:
                for k in todo:
                    finished(k, run_point(points[k], stopping, folder, resim, progress=sys.stderr.isatty()))
                    if stop_requested():
                        raise Interrupted
            else:
                _run_pool(points, todo, stopping, folder, resim, workers, finished)
    except KeyboardInterrupt:
        raise SweepInterrupted(f"interrupted: {done} of {len(todo)} DSMC points finished; the checkpoints of the "
                               f"others are kept in {where}; run the same command again"
                               + (" without --resim" if resim else "") + " to resume") from None
    return results


def _run_pool(points, todo, stopping, folder, resim, workers, finished):
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, ProcessPoolExecutor, wait
    # fork where it exists: the workers' parent is then this process (forkserver, the default from
    # Python 3.14 on Linux, would make the forkserver their parent and break the parent-death check)
    ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init, initargs=(os.getpid(),), mp_context=ctx)
    futs = {pool.submit(_worker_run, points[k], stopping, folder, resim): k for k in todo}
    try:
        pending = set(futs)
        while pending:
            ready, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for f in ready:
                finished(futs[f], f.result())
            if stop_requested():
                raise Interrupted
    except BrokenExecutor:
        _stop_pool(pool, futs, _grace(points))
        raise SweepInterrupted(f"a DSMC worker process died (killed, or out of memory); the checkpoints of the "
                               f"unfinished points are kept in {cache.cache_dir(folder)}; run the same command "
                               "again to resume") from None
    except BaseException:
        _stop_pool(pool, futs, _grace(points))
        raise
    pool.shutdown(wait=True)


def _run_dask(points, todo, stopping, folder, resim, scheduler, finished):
    """The same on a dask.distributed cluster. On Ctrl-C the workers are told to stop
    (:func:`request_stop` runs on each: their simulations checkpoint after the current chunk) and
    the remaining tasks are cancelled."""
    from dask.distributed import Client, wait as dwait
    with Client(scheduler) as client:
        futs = client.map(run_point, [points[k] for k in todo], stopping=stopping, folder=folder, resim=resim,
                          pure=False)
        index = {f.key: k for f, k in zip(futs, todo)}
        pending = set(futs)
        try:
            while pending:
                try:
                    done, pending = dwait(list(pending), timeout=0.2, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for f in done:
                    finished(index[f.key], f.result())
                if stop_requested():
                    raise Interrupted
        except BaseException:
            try:
                client.run(request_stop)
            finally:
                client.cancel(futs)
            raise
