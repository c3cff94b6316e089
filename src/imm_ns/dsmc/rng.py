"""A small, fast, checkpointable random number generator for the compiled DSMC loop (tables and seeding;
the compiled functions are in kernel.py, so that numba's cache sees one file).

xoshiro256** (Blackman & Vigna) for 64-bit words, seeded with splitmix64; doubles from the top 53
bits; normals and exponentials by the Marsaglia-Tsang ziggurat (normals: 128 layers, layer index
from the low 7 bits, value from the top 56 bits; exponentials: 256 layers, low 8 bits and top 53
bits; so layer and value are independent). A run has two streams (8 words, saved in checkpoints):
one for the particle indices (drawn ahead of use so that their memory can be prefetched), one for
everything else. Tested for the moments and tails of its normals and exponentials.
"""
from __future__ import annotations

import math

import numpy as np

_M = 2.0**55
_R = 3.442619855899


def _ziggurat(layers, r, v, f, finv, m):
    """Marsaglia & Tsang (2000) ziggurat tables (k, w, f) for a decreasing density f with inverse finv:
    ``layers`` layers of area v, base strip from r, values scaled to integers below m."""
    kt = np.zeros(layers)
    wt = np.zeros(layers)
    ft = np.zeros(layers)
    x = xt = r
    q = v / f(x)
    kt[0] = (x / q) * m
    kt[1] = 0.0
    wt[0] = q / m
    wt[-1] = x / m
    ft[0] = 1.0
    ft[-1] = f(x)
    for i in range(layers - 2, 0, -1):
        x = finv(v / x + f(x))
        kt[i + 1] = (x / xt) * m
        xt = x
        ft[i] = f(x)
        wt[i] = x / m
    return kt, wt, ft


# normals: 128 layers, values in [-2^55, 2^55)
KN, WN, FN = _ziggurat(128, _R, 9.91256303526217e-3, lambda x: math.exp(-0.5 * x * x),
                       lambda y: math.sqrt(-2.0 * math.log(y)), _M)
# |hz| < KN[i] for an integer hz is |hz| < ceil(KN[i]): an integer table, compared without a conversion
KNI = np.ceil(KN).astype(np.int64)

RE = 7.697117470131487          # start of the exponential's tail
# exponentials: 256 layers, values in [0, 2^53); k as integers (ceil), compared without a conversion
KE, WE, FE = _ziggurat(256, RE, 3.949659822581572e-3, lambda x: math.exp(-x), lambda y: -math.log(y), 2.0**53)
KE = np.ceil(KE).astype(np.int64)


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
