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
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..records import atomic_write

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


def load(params, stopping, folder=None):
    """The stored result of one point (writable cache first, then the shipped results), or None."""
    path, _ = paths(params, stopping, folder)
    for candidate in (path, SHIPPED / path.name):
        if candidate.is_file():
            return json.loads(candidate.read_text())
    return None


def where(params, stopping, folder=None):
    """Which store holds the point's result: 'cache', 'shipped' or None."""
    path, _ = paths(params, stopping, folder)
    if path.is_file():
        return "cache"
    return "shipped" if (SHIPPED / path.name).is_file() else None


def store(params, stopping, result, folder=None):
    """Write one point's result into the writable cache and drop its checkpoint."""
    path, ckpt = paths(params, stopping, folder)
    atomic_write(path, json.dumps({**result, "stopping": stopping}, indent=1, sort_keys=True) + "\n")
    if ckpt.exists():
        ckpt.unlink()
    return path
