"""Cache of DSMC results and checkpoints, keyed by every parameter that changes them.

The key hashes the physical and numerical parameters (model, d, alpha, xi, beta, q, N, seed,
scheme, dt), the stopping rule (accuracy or sample count) and the simulator version. Results are
JSON files ``<key>.json``; a running simulation checkpoints to ``<key>.ckpt.npz`` and resumes from it.

Two places are looked in, in this order:

1. the writable cache: ``--cache DIR``, else ``$IMM_NS_CACHE``, else the platform's per-user
   cache directory (``~/.cache/imm-ns/dsmc`` on Linux; :func:`platformdirs.user_cache_dir`).
   New results and checkpoints go there, never into the working directory unless asked;
2. the results shipped with the package (``imm_ns/data/dsmc``, read-only): the runs behind the
   shipped figures, so that re-plotting them costs no simulation from any folder.

``--resim`` ignores both and overwrites the writable cache.

Every entry is validated when read (:func:`check_entry`): a JSON object with the result's fields,
finite values, the parameters, stopping rule and simulator version of the key it is filed under, and
a SHA-256 checksum of its own payload (so an edited or truncated file, or another point's result,
is never used). An entry that fails is reported once (a warning), moved aside as
``<key>.json.corrupt-<time>`` and recomputed.

Concurrent identical runs: :func:`point_lock` is an exclusive lock per key (``<key>.lock``,
``fcntl.flock``), so a second run of the same point waits for the first and then reuses its result.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import time
import warnings
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

from imm_ns.figures.records import atomic_write

REQUIRED = {"a2": float, "a2_err": float, "T": float, "T_err": float, "samples": int, "collisions": int,
            "wall_s": float, "xi_reached": float, "a2_theory": float, "params": dict, "sim_version": str,
            "stopping": dict}
MAX_ENTRY_BYTES = 1 << 20


class CorruptEntry(ValueError):
    """A cache entry or checkpoint that cannot be trusted; the message says why."""


def checksum(payload):
    """SHA-256 of the canonical JSON of an entry without its ``checksum`` field."""
    body = {k: v for k, v in payload.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def check_entry(entry, params, stopping):
    """Raise :class:`CorruptEntry` unless ``entry`` is a trustworthy result of ``params``/``stopping``."""
    from imm_ns.dsmc.simulate import SIM_VERSION
    if not isinstance(entry, dict):
        raise CorruptEntry(f"not a JSON object ({type(entry).__name__})")
    for key, kind in REQUIRED.items():
        v = entry.get(key)
        if kind is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if not isinstance(v, kind) or isinstance(v, bool):
            raise CorruptEntry(f"field {key!r} missing or not {kind.__name__}")
    if entry.get("checksum") != checksum(entry):
        raise CorruptEntry("checksum mismatch (edited or damaged)")
    if entry["sim_version"] != SIM_VERSION:
        raise CorruptEntry(f"simulator version {entry['sim_version']!r}, expected {SIM_VERSION!r}")
    if entry["params"] != json.loads(json.dumps(asdict(params), default=str)):
        raise CorruptEntry("its parameters are not those of the point it is filed under")
    if entry["stopping"] != json.loads(json.dumps(stopping)):
        raise CorruptEntry("its stopping rule is not that of the point it is filed under")
    for key in ("a2", "T", "xi_reached", "wall_s"):
        if not math.isfinite(entry[key]):
            raise CorruptEntry(f"{key} is not finite")
    if not (entry["T"] > 0 and entry["collisions"] > 0 and entry["samples"] > 0 and entry["a2"] > -1):
        raise CorruptEntry("implausible values (T, collisions and samples must be positive, a2 > -1)")

SHIPPED = Path(__file__).resolve().parents[1] / "data" / "dsmc"


def user_cache_dir():
    """The platform's per-user cache folder for DSMC results (``<user cache>/imm-ns/dsmc``)."""
    from platformdirs import user_cache_dir as _ucd
    return Path(_ucd("imm-ns", appauthor=False)) / "dsmc"


def cache_dir(folder=None):
    """The writable cache: ``folder``, else ``$IMM_NS_CACHE``, else :func:`user_cache_dir`."""
    return Path(folder or os.environ.get("IMM_NS_CACHE") or user_cache_dir())


def paths(params, stopping, folder=None):
    """(result JSON, checkpoint) paths of one point in the writable cache."""
    key = params.key(**stopping)
    base = cache_dir(folder)
    return base / f"{key}.json", base / f"{key}.ckpt.npz"


def _read(path, params, stopping):
    """A validated entry from ``path``, or None (missing, or corrupt: warned about and moved aside)."""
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
        check_entry(entry, params, stopping)
        return entry
    except CorruptEntry as exc:
        aside = path.with_name(f"{path.name}.corrupt-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}")
        try:
            if path.parent.resolve() == SHIPPED.resolve():
                raise OSError("shipped results are read-only")
            now = path.stat()
            if seen is not None and (now.st_ino, now.st_dev) != (seen.st_ino, seen.st_dev):
                return _read(path, params, stopping)        # replaced meanwhile (a concurrent store): reread
            os.replace(path, aside)
            what = f"moved aside to {aside.name}; it will be recomputed"
        except OSError:
            what = "ignored"
        warnings.warn(f"{path}: untrustworthy DSMC cache entry ({exc}); {what}", stacklevel=2)
        return None
    except OSError as exc:
        warnings.warn(f"{path}: cannot read DSMC cache entry ({exc.strerror or exc}); ignored", stacklevel=2)
        return None


def load(params, stopping, folder=None):
    """The stored result of one point (writable cache first, then the shipped results), or None.
    Each entry is validated (:func:`check_entry`); a corrupt one is moved aside with a warning."""
    path, _ = paths(params, stopping, folder)
    for candidate in (path, SHIPPED / path.name):
        hit = _read(candidate, params, stopping)
        if hit is not None:
            return hit
    return None


def where(params, stopping, folder=None):
    """Which store holds the point's result: 'cache', 'shipped' or None."""
    path, _ = paths(params, stopping, folder)
    if path.is_file():
        return "cache"
    return "shipped" if (SHIPPED / path.name).is_file() else None


def read_checked(name, want, folder=None, resim=False, what="DSMC entry"):
    """A checksummed JSON entry ``name`` from the writable cache, else the shipped results, whose
    fields equal ``want`` (floats to 1e-12 relative) and whose simulator version is this one; None if
    there is none (a bad one is reported in one warning and ignored). Used for the transient and
    shear-flow results, whose payloads differ from a steady a2 run's."""
    from imm_ns.dsmc.simulate import SIM_VERSION
    if resim:
        return None
    for path in (cache_dir(folder) / name, SHIPPED / name):
        if not path.is_file():
            continue
        try:
            entry = json.loads(path.read_bytes().decode("utf-8"))
            if not isinstance(entry, dict) or entry.get("checksum") != checksum(entry):
                raise ValueError("not an entry, or checksum mismatch")
            if entry.get("sim_version") != SIM_VERSION:
                raise ValueError(f"simulator version {entry.get('sim_version')!r}, expected {SIM_VERSION!r}")
            for k, v in want.items():
                got = entry.get(k)
                same = (math.isclose(got, v, rel_tol=1e-12) if isinstance(v, float) and isinstance(got, (int, float))
                        else got == v)
                if not same:
                    raise ValueError(f"its {k} is not that of the requested point")
            return entry
        except (ValueError, OSError, RecursionError, UnicodeDecodeError) as exc:
            warnings.warn(f"{path}: untrustworthy {what} ({exc}); ignored", stacklevel=3)
    return None


def entry(result, stopping):
    """The JSON object stored for a result: the result, its stopping rule and their checksum."""
    body = json.loads(json.dumps({**result, "stopping": stopping}, default=str))
    return {**body, "checksum": checksum(body)}


def write_entry(path, body):
    """Write ``body`` with its checksum as the JSON entry ``path`` (atomically; the shear-flow,
    transient and heat-flux results, read back by :func:`read_checked`). Returns the entry."""
    out = {**body, "checksum": checksum(body)}
    atomic_write(path, json.dumps(out, indent=1, sort_keys=True, default=str) + "\n")
    return out


def store(params, stopping, result, folder=None):
    """Write one point's result into the writable cache and drop its checkpoint."""
    path, ckpt = paths(params, stopping, folder)
    atomic_write(path, json.dumps(entry(result, stopping), indent=1, sort_keys=True) + "\n")
    if ckpt.exists():
        ckpt.unlink()
    return path


@contextmanager
def point_lock(params, stopping, folder=None, on_wait=None):
    """Hold the exclusive lock of one point while it is simulated (POSIX ``flock``; elsewhere no-op).

    ``on_wait`` is called once if another process holds it (then this one blocks until it is free).
    """
    path, _ = paths(params, stopping, folder)
    try:
        import fcntl
    except ImportError:                 # not POSIX: no lock
        yield
        return
    from imm_ns.dsmc.simulate import Interrupted, stop_requested
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "a+") as fh:
        locked, told = True, False
        while True:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if on_wait and not told:
                    on_wait()
                    told = True
                if stop_requested():          # Ctrl-C while waiting: stop without having simulated
                    raise Interrupted("stopped while waiting for another run of the same point")
                time.sleep(0.2)
            except OSError as exc:            # no locking on this file system (some NFS, CIFS, FUSE)
                warnings.warn(f"{path.parent}: cannot lock DSMC points ({exc.strerror or exc}); two identical runs "
                              "at once may both simulate", stacklevel=3)
                locked = False
                break
        try:
            yield
        finally:
            if locked:
                fcntl.flock(fh, fcntl.LOCK_UN)
