"""The one store of DSMC results and checkpoints, for every measurement kind.

Files, named by the measurement's key (a hash of everything the result depends on: kind, its version,
the event loop's version, the parameters, the stopping rule, any theory input of the estimator):
``<key>.json`` (the result), ``<key>.ckpt.npz`` (the checkpoint of a running point), ``<key>.lock``.

Two places are looked in, in this order:

1. the writable store: ``--cache DIR``, else ``$IMM_NS_CACHE``, else the platform's per-user cache
   folder (``~/.cache/imm-ns/dsmc`` on Linux), resolved to an absolute path where the command runs
   (so Dask workers write where the client looks);
2. the results shipped with the package (``imm_ns/data/dsmc``, read-only).

Every entry and checkpoint is validated when read, the same way for every kind: size, JSON or npz
structure, a SHA-256 checksum (entries) or digest (checkpoints), the key's identity, and the schema
and ranges of its values (finite values, positive finite errors, consistent counts; then the kind's
own :meth:`~imm_ns.dsmc.driver.Measurement.check_body`). A bad one is reported in one warning, moved
aside (``*.corrupt-<time>``) and recomputed, never used and never re-signed. A result that fails the
same checks is never stored.

Concurrent identical runs: :meth:`Store.lock` is an exclusive ``flock`` per key; the second run waits
and then reuses the first one's result. The lock file is removed by its holder.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from imm_ns.dsmc.params import SIM_VERSION
from imm_ns.dsmc.stop import Interrupted, stop_requested
from imm_ns.errors import CorruptEntry, InputError
from imm_ns.files import atomic_write, temp_for

SHIPPED = Path(__file__).resolve().parents[1] / "data" / "dsmc"
MAX_ENTRY_BYTES = 1 << 20
_WARNED = set()


@dataclass
class Outcome:
    """A point's result and how it was obtained (not stored): ``cached`` (read, not run), ``source`` (the
    file it came from or went to), ``compile_s``, ``wall_run_s`` (this run only), ``resumed_from``."""

    entry: dict
    cached: bool
    source: str = ""
    compile_s: float = 0.0
    wall_run_s: float = 0.0
    resumed_from: str = ""
    pid: int = 0                        # the process that ran (or read) it: a Dask worker's, in a Dask sweep


def user_cache_dir():
    """The platform's per-user cache folder for DSMC results (``<user cache>/imm-ns/dsmc``)."""
    from platformdirs import user_cache_dir as _ucd
    return Path(_ucd("imm-ns", appauthor=False)) / "dsmc"


def cache_dir(folder=None):
    """The writable store as an absolute path: ``folder``, else ``$IMM_NS_CACHE``, else the per-user one."""
    if folder is not None and str(folder).strip() == "":
        raise InputError("--cache: an empty folder name; allowed: a folder path (or omit --cache for "
                         "$IMM_NS_CACHE or the per-user cache)")
    chosen = folder or os.environ.get("IMM_NS_CACHE") or user_cache_dir()
    return Path(chosen).expanduser().absolute()


def checksum(payload):
    """SHA-256 of the canonical JSON of an entry without its ``checksum`` field."""
    body = {k: v for k, v in payload.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def _json(x):
    return json.loads(json.dumps(x, default=str))


def _finite(x, positive=False):
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        f = float(x)
    except OverflowError:                  # an integer of hundreds of digits
        return False
    return math.isfinite(f) and (f > 0 if positive else True)


def _count(x, least=0):
    """A count: an integer in [least, 2**63)."""
    return isinstance(x, int) and not isinstance(x, bool) and least <= x < 2**63


def body_problem(m, body):
    """What is wrong with a result body of measurement ``m`` (the common schema and ranges, then the
    kind's own checks), or None."""
    if not isinstance(body, dict):
        return f"not a JSON object ({type(body).__name__})"
    values = body.get("values")
    if not isinstance(values, dict) or not values:
        return "no values"
    for name, v in values.items():
        if not isinstance(v, dict):
            return f"value {name!r} is not an object"
        if not _finite(v.get("value")):
            return f"{name} is not a finite number ({v.get('reason') or v.get('value')!r})"
        if not _finite(v.get("error"), positive=True):
            return f"{name} has no positive finite error bar ({v.get('reason') or v.get('error')!r})"
        if v.get("theory") is not None and not _finite(v.get("theory")):
            return f"the theory of {name} is not finite"
    if not _count(body.get("collisions"), 1):
        return "collisions missing or not a positive integer below 2**63"
    for k in ("samples", "replicas", "total_samples", "attempts"):
        if k in body and not _count(body[k]):
            return f"{k} is not an integer in [0, 2**63)"
    if not _finite(body.get("wall_s")) or body["wall_s"] < 0:
        return "wall_s missing or out of range"
    xr = body.get("xi_reached")
    if xr is not None and not _finite(xr, positive=True):
        return "xi_reached is not a positive finite number"
    try:
        type(m).check_body(body)
    except CorruptEntry as exc:
        return str(exc)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        return f"malformed ({type(exc).__name__}: {exc})"
    return None


def _digest(arrays):
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode() + str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())
    return h.hexdigest()


def _warn(path, what):
    if str(path) not in _WARNED:
        _WARNED.add(str(path))
        warnings.warn(f"{path}: {what}", stacklevel=3)


class Store:
    """The writable store ``folder`` (absolute; see :func:`cache_dir`) and the shipped results."""

    def __init__(self, folder=None):
        self.folder = cache_dir(folder)

    def path(self, m, suffix=".json"):
        return self.folder / f"{m.key()}{suffix}"

    def where(self, path):
        """Words for messages: 'the shipped results' or 'the cache at PATH'."""
        return "the results shipped with imm-ns" if Path(path).parent == SHIPPED else f"the cache at {Path(path).parent}"

    # --- results ----------------------------------------------------------------------------
    def load(self, m):
        """The stored result of ``m`` as an Outcome(cached=True), writable store first, or None."""
        name = f"{m.key()}.json"
        for path in (self.folder / name, SHIPPED / name):
            entry = self._read(path, m)
            if entry is not None:
                return Outcome(entry, cached=True, source=str(path), pid=os.getpid())
        return None

    def _read(self, path, m):
        seen = None
        try:
            if not path.is_file():
                return None
            seen = path.stat()
            if seen.st_size > MAX_ENTRY_BYTES:
                raise CorruptEntry(f"larger than {MAX_ENTRY_BYTES} bytes")
            try:
                entry = json.loads(path.read_bytes().decode("utf-8"))
            except (UnicodeDecodeError, ValueError, RecursionError) as exc:
                raise CorruptEntry(f"not valid JSON ({type(exc).__name__})") from None
            self.check(entry, m)
            return entry
        except CorruptEntry as exc:
            try:
                if path.parent == SHIPPED:
                    raise OSError("shipped results are read-only")
                now = path.stat()
                if seen is not None and (now.st_ino, now.st_dev) != (seen.st_ino, seen.st_dev):
                    return self._read(path, m)          # replaced meanwhile (a concurrent store): reread
                aside = path.with_name(f"{path.name}.corrupt-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}")
                os.replace(path, aside)
                what = f"moved aside to {aside.name}; it will be recomputed"
            except OSError:
                what = "ignored"
            _warn(path, f"untrustworthy DSMC result ({exc}); {what}")
            return None
        except OSError as exc:
            _warn(path, f"cannot read DSMC result ({exc.strerror or exc}); ignored")
            return None

    def check(self, entry, m):
        """Raise CorruptEntry unless ``entry`` is a trustworthy result of ``m``."""
        if not isinstance(entry, dict):
            raise CorruptEntry(f"not a JSON object ({type(entry).__name__})")
        if entry.get("checksum") != checksum(entry):
            raise CorruptEntry("checksum mismatch (edited or damaged)")
        for k, want in (("kind", m.kind), ("version", m.version), ("sim_version", SIM_VERSION)):
            if entry.get(k) != want:
                raise CorruptEntry(f"{k} {entry.get(k)!r}, expected {want!r}")
        if entry.get("identity") != _json(m.identity()):
            raise CorruptEntry("its identity (parameters, stopping rule, theory inputs) is not that of the point "
                               "it is filed under")
        problem = body_problem(m, entry)
        if problem:
            raise CorruptEntry(problem)

    def problem(self, m, body):
        return body_problem(m, _json(body))

    def write(self, m, body):
        """Store the result body of ``m`` (atomically, checksummed) and drop its checkpoint."""
        entry = _json({**body, "kind": m.kind, "version": m.version, "sim_version": SIM_VERSION,
                       "identity": m.identity()})
        entry["checksum"] = checksum(entry)
        path = self.path(m)
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write(path, json.dumps(entry, indent=1, sort_keys=True, allow_nan=False) + "\n")
        self.drop_checkpoint(m)
        return entry, path

    def set_aside(self, m):
        """--resim: the old result goes (renamed ``*.before-resim``) and the checkpoint with it, so an
        interrupted --resim rerun without --resim resumes this point instead of returning the old result."""
        path = self.path(m)
        self.drop_checkpoint(m)
        if path.exists():
            os.replace(path, path.with_name(path.name + ".before-resim"))

    # --- checkpoints ------------------------------------------------------------------------
    def save_checkpoint(self, m):
        """Write ``m.state()`` atomically through a uniquely named temporary file, with a SHA-256 digest
        of every array and the key it belongs to."""
        arrays = dict(m.state())
        arrays["meta"] = np.array(json.dumps({"key": m.key(), "kind": m.kind, "version": m.version}))
        path = self.path(m, ".ckpt.npz")
        self.folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = temp_for(path)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, digest=np.array(_digest(arrays)), **arrays)
            os.replace(tmp, path)
        except OSError as exc:
            if os.path.exists(tmp):
                os.unlink(tmp)
            from imm_ns.errors import OutputError
            raise OutputError(f"{path}: cannot write the checkpoint ({exc.strerror or exc})") from None
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def load_checkpoint(self, m):
        """The checked arrays of ``m``'s checkpoint, or None (none, or bad: warned about, moved aside)."""
        path = self.path(m, ".ckpt.npz")
        if not path.exists():
            return None
        try:
            if path.stat().st_size > m.checkpoint_limit():
                raise CorruptEntry(f"larger than the {m.checkpoint_limit()} bytes this run can write")
            try:
                with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
                    arrays = {k: z[k] for k in z.files}
            except Exception as exc:       # truncated, empty, not a zip, pickled data...
                raise CorruptEntry(f"unreadable ({type(exc).__name__}: {exc})") from None
            digest = arrays.pop("digest", None)
            if digest is None or str(digest) != _digest(arrays):
                raise CorruptEntry("digest mismatch (edited or damaged)")
            try:
                meta = json.loads(str(arrays.pop("meta")))
            except (KeyError, ValueError) as exc:
                raise CorruptEntry(f"no readable key ({exc})") from None
            if meta != {"key": m.key(), "kind": m.kind, "version": m.version}:
                raise CorruptEntry("checkpoint of another point or version")
            return arrays
        except CorruptEntry as exc:
            self.checkpoint_aside(m, exc)
            return None
        except OSError as exc:
            _warn(path, f"cannot read the checkpoint ({exc.strerror or exc}); starting afresh")
            return None

    def checkpoint_aside(self, m, exc):
        path = self.path(m, ".ckpt.npz")
        aside = path.with_name(f"{path.name}.corrupt-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}")
        try:
            os.replace(path, aside)
            what = f"moved aside to {aside.name}"
        except OSError:
            what = "left in place"
        _warn(path, f"untrustworthy checkpoint ({exc}); {what}; starting afresh")

    def drop_checkpoint(self, m):
        try:
            self.path(m, ".ckpt.npz").unlink()
        except FileNotFoundError:
            pass

    def has_checkpoint(self, m):
        return self.path(m, ".ckpt.npz").exists()

    # --- the per-point lock -----------------------------------------------------------------
    @contextmanager
    def lock(self, m, on_wait=None):
        """Hold the exclusive lock of one point while it runs (POSIX ``flock``; elsewhere none). ``on_wait``
        is called once if another process holds it; this one then waits (a stop request ends the wait).
        The holder removes the lock file on release; a waiter that finds the file replaced retries, so two
        runs never hold the same point."""
        try:
            import fcntl
        except ImportError:                 # not POSIX: no lock
            yield
            return
        path = self.path(m, ".lock")
        self.folder.mkdir(parents=True, exist_ok=True)
        told = False
        while True:
            fh = open(path, "a+")
            try:
                while True:
                    try:
                        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                        break
                    except BlockingIOError:
                        if on_wait and not told:
                            on_wait()
                            told = True
                        if stop_requested():
                            raise Interrupted("stopped while waiting for another run of the same point")
                        time.sleep(0.2)
                    except OSError as exc:        # no locking on this file system (some NFS, CIFS, FUSE)
                        _warn(self.folder, f"cannot lock DSMC points ({exc.strerror or exc}); two identical runs at "
                                           "once may both simulate")
                        fh.close()
                        yield
                        return
                try:
                    same = os.fstat(fh.fileno()).st_ino == os.stat(path).st_ino
                except FileNotFoundError:
                    same = False
                if not same:                      # released and removed by its holder meanwhile: take the new one
                    fh.close()
                    continue
                try:
                    yield
                finally:
                    try:
                        os.unlink(path)
                    except OSError:
                        pass
                    fcntl.flock(fh, fcntl.LOCK_UN)
                return
            finally:
                fh.close()
