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


def _tables():
    kn = np.zeros(128)
    wn = np.zeros(128)
    fn = np.zeros(128)
    dn = tn = _R
    vn = 9.91256303526217e-3
    q = vn / math.exp(-0.5 * dn * dn)
    kn[0] = (dn / q) * _M
    kn[1] = 0.0
    wn[0] = q / _M
    wn[127] = dn / _M
    fn[0] = 1.0
    fn[127] = math.exp(-0.5 * dn * dn)
    for i in range(126, 0, -1):
        dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
        kn[i + 1] = (dn / tn) * _M
        tn = dn
        fn[i] = math.exp(-0.5 * dn * dn)
        wn[i] = dn / _M
    return kn, wn, fn


KN, WN, FN = _tables()
# |hz| < KN[i] for an integer hz is |hz| < ceil(KN[i]): an integer table, compared without a conversion
KNI = np.ceil(KN).astype(np.int64)

_ME = 2.0**53
RE = 7.697117470131487          # start of the exponential's tail


def _exp_tables():
    """Marsaglia & Tsang (2000) tables of the 256-layer exponential ziggurat, for 53-bit values."""
    ke = np.zeros(256)
    we = np.zeros(256)
    fe = np.zeros(256)
    de = te = RE
    ve = 3.949659822581572e-3
    q = ve / math.exp(-de)
    ke[0] = (de / q) * _ME
    ke[1] = 0.0
    we[0] = q / _ME
    we[255] = de / _ME
    fe[0] = 1.0
    fe[255] = math.exp(-de)
    for i in range(254, 0, -1):
        de = -math.log(ve / de + math.exp(-de))
        ke[i + 1] = (de / te) * _ME
        te = de
        fe[i] = math.exp(-de)
        we[i] = de / _ME
    return np.ceil(ke).astype(np.int64), we, fe


KE, WE, FE = _exp_tables()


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
