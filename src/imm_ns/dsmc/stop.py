"""The stop flag of this process: Ctrl-C and SIGTERM set it (through the sweep's signal handlers), and
every running measurement sees it between steps (the driver) or inside a long step (:func:`check_stop`),
saves its checkpoint and raises :class:`Interrupted`."""
from __future__ import annotations

import threading

_STOP = threading.Event()
_STOPPED = set()                 # tokens of stopped Dask sweeps (a worker process serves many sweeps)
_local = threading.local()


class Interrupted(KeyboardInterrupt):
    """A run stopped on request (Ctrl-C, SIGTERM) after saving its checkpoint."""


def request_stop(*_):
    """Ask every running measurement of this process to checkpoint and stop (usable as a signal handler)."""
    _STOP.set()


def clear_stop():
    _STOP.clear()


def stop_requested():
    return _STOP.is_set() or getattr(_local, "token", None) in _STOPPED


def stop_token(token):
    """Stop the tasks of the sweep ``token`` running in this process (run on Dask workers)."""
    _STOPPED.add(token)


def set_token(token):
    """Mark the calling thread as running a task of the sweep ``token`` (None: none)."""
    _local.token = token


def check_stop():
    """Raise :class:`Interrupted` if a stop was requested: for steps that take long (a heat-flux replica,
    a transient replica), which are then abandoned whole and rerun on resume (they are deterministic)."""
    if stop_requested():
        raise Interrupted("stopped on request")
