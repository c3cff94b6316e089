"""The one run driver of every DSMC measurement (a2, shear eta*, heat-flux kappa*/mu*/e_D*, transients).

A measurement kind is a plug-in (:class:`Measurement`): it defines its state, one step, its stopping
test, its checkpoint arrays and its result, nothing else. The driver owns, for all of them:

    store lookup -> per-point lock -> resume from a checked checkpoint (or start) -> warm-up (compile
    time reported apart) -> step until done or stopped -> result validated -> stored

with checkpoints every ``checkpoint_every`` steps (and on a stop), Ctrl-C / SIGTERM through the stop
flag (:mod:`.stop`: the checkpoint is saved and :class:`Interrupted` raised), progress on stderr with
a live estimate and an ETA (the reporter reads the measurement's recorded series only: measuring can
change the state), and wall time accumulated over every run of the point, resumed parts included.
The kernel never touches a file; the plug-ins never touch the store.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
import time

from imm_ns.dsmc.params import SIM_VERSION
from imm_ns.dsmc.stop import Interrupted, check_stop
from imm_ns.dsmc.store import Outcome, Store
from imm_ns.errors import CorruptEntry, RunFailed

SAVE_EVERY_S = 60.0           # a checkpoint at least this often (wall time), whatever the step count


class Measurement:
    """Base of the measurement plug-ins. Construction is cheap and picklable (parameters and stopping rule
    only); :meth:`start` or :meth:`restore` builds the state in the process that runs it."""

    kind = ""
    version = ""
    checkpoint_every = 50                 # steps between checkpoints (IMM_NS_CHECKPOINT_EVERY overrides)

    def __init__(self, params, rule):
        self.params = params
        self.rule = dict(rule)
        self.wall = 0.0
        self.collisions = 0

    # --- identity: everything the result depends on --------------------------------------------
    def theory_inputs(self):
        """Values the estimator takes from theory (they are part of the key)."""
        return {}

    def identity(self):
        inputs = self.theory_inputs()
        return {"kind": self.kind, "version": self.version, "sim_version": SIM_VERSION,
                "params": self.params.as_json(), "rule": self.rule, **({"theory_inputs": inputs} if inputs else {})}

    def key(self):
        if getattr(self, "_key", None) is None:       # the identity can cost theory evaluations: once
            blob = json.dumps(self.identity(), sort_keys=True, default=str)
            self._key = f"{self.kind}-" + hashlib.sha256(blob.encode()).hexdigest()[:20]
        return self._key

    def label(self):
        return f"{self.params.label()} [{self.kind}]"

    # --- the plug-in's part ------------------------------------------------------------------------
    def start(self):
        raise NotImplementedError

    def warmup(self):
        """Compile (or load) the kernels the steps will call, on a tiny copy of the state."""

    def step(self):
        raise NotImplementedError

    def done(self):
        raise NotImplementedError

    def state(self):
        """Checkpoint arrays (dict of numpy arrays) holding everything needed to continue exactly."""
        raise NotImplementedError

    def restore(self, arrays):
        """Continue from :meth:`state` arrays; raise CorruptEntry if they are inconsistent."""
        raise NotImplementedError

    def resume_info(self):
        """How far the restored run had come, in words ('sample 120', '8 of 32 replicas')."""
        return ""

    def progress(self):
        """(live estimate in words, fraction done in [0, 1] or None), from the recorded series only."""
        return "", None

    def result(self):
        """The entry body: common fields (values, xi_reached, collisions, samples or replicas, details)."""
        raise NotImplementedError

    @classmethod
    def check_body(cls, body):
        """Kind-specific validation of a stored body (raise CorruptEntry)."""

    def forecast(self):
        """dict(seconds=..., collisions=..., memory=bytes, basis=words) before the run starts."""
        return {"seconds": float("nan"), "collisions": 0, "memory": 0, "basis": "no forecast"}

    def checkpoint_limit(self):
        """The largest checkpoint file (bytes) this measurement can write; larger ones are refused."""
        return 1 << 30


class Progress:
    """Progress of one run on stderr: the measurement's live estimate, the fraction done and an ETA; on a
    terminal updated in place about once a second, elsewhere one line every 30 s."""

    def __init__(self, m, stream=None):
        self.m, self.stream = m, stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every = 1.0 if self.tty else 30.0
        self.t0 = self.last = time.perf_counter()
        self.f0 = None
        self.shown = False

    def tick(self, force=False):
        now = time.perf_counter()
        if not force and now - self.last < self.every:
            return
        self.last = now
        text, f = self.m.progress()
        eta = ""
        if f is not None:
            if self.f0 is None:
                self.f0, self.t0 = f, now
            elif f > self.f0 and now > self.t0:
                left = (1 - f) * (now - self.t0) / (f - self.f0)
                eta = f", {100 * f:.0f} % done, about {_duration(left)} left"
        line = f"{self.m.params.label()}: {text}{eta} ({self.m.wall:.0f} s)"
        self.stream.write(("\r" + line + "   ") if self.tty else line + "\n")
        self.stream.flush()
        self.shown = True

    def close(self):
        if self.tty and self.shown:
            self.stream.write("\n")
            self.stream.flush()


def _duration(s):
    return f"{s:.0f} s" if s < 120 else (f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.1f} h")


def measure(m):
    """Run ``m`` to its stopping rule in memory (no store, no checkpoint, no lock) and return its result
    body: for studies and benchmarks that need the run itself, not a stored point."""
    m.start()
    m.warmup()
    while not m.done():
        m.step()
    return m.result()


def run(m, folder=None, resim=False, progress=False, on_wait=None, stop_after_steps=None):
    """Run the measurement ``m`` of one point to its stopping rule, or read its stored result.

    ``folder``: the writable store (None: $IMM_NS_CACHE or the per-user cache). ``resim``: ignore the stored
    result and any checkpoint (the old result is set aside as ``*.before-resim`` first). ``progress``:
    write progress to stderr. ``stop_after_steps``: stop after a checkpoint as if killed (tests).
    Returns an :class:`~imm_ns.dsmc.store.Outcome`; raises :class:`Interrupted` (checkpoint kept) on a stop request and
    :class:`RunFailed` when the run ends without a usable result (nothing is stored)."""
    store = Store(folder)
    if not resim:
        hit = store.load(m)
        if hit is not None:
            return hit
    with store.lock(m, on_wait=on_wait):
        if not resim:
            hit = store.load(m)               # a concurrent identical run may have finished meanwhile
            if hit is not None:
                return hit
        else:
            store.set_aside(m)
        arrays = None if resim else store.load_checkpoint(m)
        resumed = ""
        if arrays is not None:
            try:
                m.restore(arrays)
                resumed = m.resume_info()
            except CorruptEntry as exc:
                store.checkpoint_aside(m, exc)
                m.start()
        else:
            m.start()
        t0 = time.perf_counter()
        m.warmup()
        compile_s = time.perf_counter() - t0
        reporter = Progress(m) if progress else None
        every = int(os.environ.get("IMM_NS_CHECKPOINT_EVERY", "0")) or m.checkpoint_every
        start = last = time.perf_counter()
        wall0 = m.wall
        steps = 0
        try:
            while not m.done():
                m.step()
                steps += 1
                m.wall = wall0 + time.perf_counter() - start
                if reporter:
                    reporter.tick()
                if steps % every == 0 or time.perf_counter() - last > SAVE_EVERY_S:
                    store.save_checkpoint(m)
                    last = time.perf_counter()
                if stop_after_steps is not None and steps >= stop_after_steps:
                    store.save_checkpoint(m)
                    return None
                check_stop()
        except Interrupted:
            m.wall = wall0 + time.perf_counter() - start
            store.save_checkpoint(m)
            if reporter:
                reporter.close()
            raise
        if reporter:
            reporter.close()
        body = m.result()
        body["wall_s"] = m.wall
        problem = store.problem(m, body)
        if problem:
            store.drop_checkpoint(m)              # deterministic: a rerun would fail the same way
            raise RunFailed(f"{m.params.label()}: the run gave no usable result ({problem}); nothing was cached")
        entry, path = store.write(m, body)
    return Outcome(entry, cached=False, source=str(path), compile_s=compile_s,
                   wall_run_s=time.perf_counter() - start, resumed_from=resumed, pid=os.getpid())
