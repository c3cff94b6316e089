"""Seeds and streams of the DSMC (the generators themselves are compiled in kernel.py, so that numba's
cache sees one file).

A run's random numbers come from two xoshiro256** streams (8 words, saved in checkpoints): one for
the particle indices (drawn ahead of use so that their memory can be prefetched), one for everything
else; :func:`seed_state` fills them from an integer seed by splitmix64.

Every other seed is derived, never added to: :func:`point_seed` gives each point of a sweep (model,
d, alpha, xi, beta, q, N, quantity) its own seed from the series' base seed, and :func:`child_seed`
gives each run, replica or population inside a point its own, both through
:class:`numpy.random.SeedSequence` (its hash of the entropy and the spawn key), so no two points,
panels, runs or replicas share a stream whatever their seeds (found: ``seed + n + k`` gave run 1 of
point n and run 0 of point n + 1 the same state and streams).
"""
from __future__ import annotations

import hashlib
import json

import numpy as np

MASK63 = (1 << 63) - 1


def seed_state(seed, words=4):
    """uint64 words from splitmix64(seed): 4 for one xoshiro256** stream, 8 for a run's two streams."""
    x = int(seed) & 0xFFFFFFFFFFFFFFFF
    out = []
    for _ in range(words):
        x = (x + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
        out.append(z ^ (z >> 31))
    return np.array(out, dtype=np.uint64)


def _seed_of(seq):
    """A 63-bit integer seed from a SeedSequence (its first two 32-bit words of state)."""
    lo, hi = (int(w) for w in seq.generate_state(2, np.uint32))
    return (hi << 32 | lo) & MASK63


def _words(text):
    """Four 32-bit integers hashing ``text`` (a SeedSequence spawn key from any JSON-able identity)."""
    h = hashlib.sha256(text.encode()).digest()
    return tuple(int.from_bytes(h[4 * i: 4 * i + 4], "little") for i in range(4))


def point_seed(base, identity):
    """The seed of one point of a sweep: SeedSequence(base, spawn key = hash of ``identity``), where
    ``identity`` (JSON-able) names the point: model, d, alpha, xi, beta, q, N and the quantity measured.
    Two points of the same base seed get independent streams."""
    key = _words(json.dumps(identity, sort_keys=True, default=str))
    return _seed_of(np.random.SeedSequence(int(base), spawn_key=key))


def child_seed(seed, *path):
    """The seed of the part ``path`` (e.g. ("replica", 3) or ("shear run", 1)) of the run seeded ``seed``:
    SeedSequence(seed, spawn key = hash of the path). Distinct paths give independent streams."""
    key = _words(json.dumps([str(p) for p in path]))
    return _seed_of(np.random.SeedSequence(int(seed), spawn_key=key))
