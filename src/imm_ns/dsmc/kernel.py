"""Compiled (numba) kernels of the direct simulation Monte Carlo: one pass over a chunk of events.

The random numbers come from xoshiro256** generators with ziggurat normals and exponentials compiled
into the loop (two streams of four uint64 words each, saved in checkpoints), so a run is
reproducible from its seed, resumable exactly, and the cost of the random numbers alone
(``random_floor``) is the floor of the method.

Scheme ``exact``: collision attempts form a Poisson process in time (rate ``rate``); an attempt
picks a random pair, advances both particles from their own last event time with the exact
Ornstein-Uhlenbeck propagator of the thermostat (drag gamma_b, noise xi_b^2), and collides them
(IHS: accepted with probability |g|/g_max, sigma drawn from the hard-sphere kernel). Events are
processed strictly one after another, so no particle is ever updated on a stale velocity and
there is no time step: the only approximations are finite N and the Monte Carlo noise.

Particle state: one row per particle, ``s[p, :d]`` its velocity at its own last event and
``s[p, d]`` its clock. With drag (gamma > 0) the clock is G_p = exp(gamma (t_p - t_ref)) and the
kernel carries F = exp(-gamma (t - t_ref)), so the OU factor exp(-gamma (t - t_p)) = F G_p costs a
multiplication (F is advanced by a short Taylor series of exp(-gamma dt) per attempt, and the
reference t_ref is moved whenever convenient: G_p *= F, F = 1). Without drag the clock is t_p.
A row is one 32-byte block for d = 3 (one cache line touched per particle), and the pair indices
are drawn a few attempts ahead from their own stream so that their rows can be prefetched.

Uniform shear flow (compile-time option ``shear``, see ``exact_chunk`` and docs/dsmc_transport.md):
between events the peculiar velocity also obeys dV_x/dt = -a V_y; the exact propagator is
exp(-gamma tau) (I - A tau) with A = a e_x e_y^T and a closed-form Gaussian noise covariance. The
state then has one more column, ``s[p, d + 1]`` = t_p (the shear term needs tau itself). With
``shear`` omitted (None) the branch is removed at compile time and the loop is the a2 one.

Running moment sums (compile-time option ``sums``, the heat-flux runs; docs/dsmc_heatflux.md section 6):
given its stored velocity v and clock G, a particle's velocity at time t is Gaussian with mean e v and
variance var = cvar (1 - e^2) per component, e = F G, so its conditional moments are polynomials in
F and G; their sums over the particles are combinations of running sums of G^k v-monomials
(``_tally_add``, closed under a shift of v), which the loop updates when it moves particles i and j (old
contributions out, new in; ``lite``: the sums of T alone). The particle's velocity is s[p, :d] - O, O the
offset at the end of the array. ``tally_measure`` gives the numbers of ``conditional_flux`` (the mean of
the stored velocities removed, then the conditional moments at t) in O(1), the removal applied lazily
(O += delta, the sums shifted in closed form). ``pair_chunk``: two such states with the same draws.
"""
from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import carray, njit, types, uint64
from numba.core import cgutils
from numba.extending import intrinsic


# --- ziggurat tables (Marsaglia & Tsang 2000), built at import: compiled into the draws below ---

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
KN, _WN, _FN = _ziggurat(128, _R, 9.91256303526217e-3, lambda x: math.exp(-0.5 * x * x),
                       lambda y: math.sqrt(-2.0 * math.log(y)), _M)
# |hz| < KN[i] for an integer hz is |hz| < ceil(KN[i]): an integer table, compared without a conversion
_KNI = np.ceil(KN).astype(np.int64)

_RE = 7.697117470131487          # start of the exponential's tail
# exponentials: 256 layers, values in [0, 2^53); k as integers (ceil), compared without a conversion
_KE, _WE, _FE = _ziggurat(256, _RE, 3.949659822581572e-3, lambda x: math.exp(-x), lambda y: -math.log(y), 2.0**53)
_KE = np.ceil(_KE).astype(np.int64)



LOOKAHEAD = 16          # attempts whose pair indices are drawn (and rows prefetched) ahead


def dims(d):
    """The ``dims`` argument of the kernels: a tuple whose length d is a compile-time constant, so that
    the loops over components unroll and the small vectors (relative velocity, noise, sigma) live in
    registers (about 2x faster than a run-time d with heap scratch arrays, measured)."""
    return (0,) * int(d)


@intrinsic
def prefetch(typingctx, arr, idx):
    """Hint the CPU to bring row ``idx`` of the 2-d array ``arr`` into cache (llvm.prefetch; no effect
    on results)."""
    if not (isinstance(arr, types.Array) and arr.ndim == 2):
        return None
    sig = types.void(arr, types.intp)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        zero = context.get_constant(types.intp, 0)
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1], zero], wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = builder.module.declare_intrinsic("llvm.prefetch", [i8p], fnty)    # name mangled by llvmlite
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(1), i32(3), i32(1)])   # write, keep, data
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _stack(typingctx, shape, mult, dtype):
    """Pointer to a buffer of len(shape) * mult elements of ``dtype`` on the stack of the calling
    kernel (shape: a tuple or an integer literal; mult: an integer literal). Unlike np.empty, the
    compiler knows it aliases nothing, and keeps it in registers when it is indexed by constants."""
    if isinstance(shape, types.BaseTuple):
        size = len(shape)
    elif isinstance(shape, types.IntegerLiteral):
        size = shape.literal_value
    else:
        return None
    if not isinstance(mult, types.IntegerLiteral) or not isinstance(dtype, types.NumberClass):
        return None
    elem = dtype.instance_type
    sig = types.CPointer(elem)(shape, mult, dtype)

    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(elem), size=size * mult.literal_value)

    return sig, codegen


# --- random numbers: xoshiro256** words, ziggurat normals and exponentials (tables in rng.py) ---
# The generator state S is a tuple of four uint64 words passed in and returned by every draw, so that
# inside a kernel it lives in registers (a state array would be re-read after every store to the
# particle arrays, which the compiler cannot prove distinct from it). ``load`` / ``store`` move it
# between a kernel and the checkpointed state array.

@njit(cache=True, inline="always")
def load(st, off):
    return (st[off], st[off + 1], st[off + 2], st[off + 3])


@njit(cache=True, inline="always")
def store(st, off, S):
    st[off], st[off + 1], st[off + 2], st[off + 3] = S


@njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << uint64(k)) | (x >> uint64(64 - k))


@njit(cache=True, inline="always")
def next_u64(S):
    s0, s1, s2, s3 = S
    result = _rotl(s1 * uint64(5), 7) * uint64(9)
    t = s1 << uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    return result, (s0, s1, s2, s3)


@njit(cache=True, inline="always")
def uniform(S):
    """U in (0, 1]: the top 53 bits, offset by half an ulp (never 0, so log is safe; exactly 1.0 with
    probability 2^-53, where the half ulp rounds up — harmless everywhere but in ``index``)."""
    u, S = next_u64(S)
    return (float(u >> uint64(11)) + 0.5) * (1.0 / 9007199254740992.0), S


@njit(cache=True, inline="always")
def index(S, n):
    """Uniform integer in [0, n) (bias below n / 2^53); clamped, because U can be exactly 1.0 (found in
    review: an out-of-bounds particle once in ~10^16 draws, with no bounds check to catch it)."""
    u, S = uniform(S)
    return min(int(u * n), n - 1), S


@njit(cache=True, inline="always")
def exponential(S):
    """Standard exponential, Marsaglia-Tsang ziggurat (256 layers; about 1.02 words, rarely a log)."""
    while True:
        u, S = next_u64(S)
        jz = np.int64(u >> uint64(11))                # uniform in [0, 2^53)
        iz = int(u & uint64(255))
        x = jz * _WE[iz]
        if jz < _KE[iz]:
            break
        if iz == 0:                                   # the base strip: the tail beyond RE
            w, S = uniform(S)
            x = _RE - math.log(w)
            break
        w, S = uniform(S)
        if _FE[iz] + w * (_FE[iz - 1] - _FE[iz]) < math.exp(-x):
            break                                     # accepted in the wedge
    return x, S


@njit(cache=True, inline="always")
def normal(S):
    """Standard normal, Marsaglia-Tsang ziggurat (about 1.01 words per normal)."""
    while True:
        u, S = next_u64(S)
        hz = np.int64(u >> uint64(8)) - np.int64(36028797018963968)   # uniform in [-2^55, 2^55)
        iz = int(u & uint64(127))
        x = hz * _WN[iz]
        if abs(hz) < _KNI[iz]:
            break
        if iz == 0:                                   # the base strip: the tail beyond R
            while True:
                w1, S = uniform(S)
                w2, S = uniform(S)
                x = -math.log(w1) / _R
                y = -math.log(w2)
                if y + y >= x * x:
                    break
            x = _R + x if hz > 0 else -_R - x
            break
        w, S = uniform(S)
        if _FN[iz] + w * (_FN[iz - 1] - _FN[iz]) < math.exp(-0.5 * x * x):
            break                                     # accepted in the wedge
    return x, S


@njit(cache=True, inline="always")
def unit_vector(S, out, d):
    """A direction uniform on the unit sphere of R^d into ``out``: Marsaglia (1972) for d = 3 (two
    uniforms on the disk, no normal deviates), normalized normal deviates otherwise. Returns S."""
    if d == 3:
        while True:
            a, S = uniform(S)
            b, S = uniform(S)
            a = 2.0 * a - 1.0
            b = 2.0 * b - 1.0
            q = a * a + b * b
            if q < 1.0:
                break
        r = 2.0 * math.sqrt(1.0 - q)
        out[0] = a * r
        out[1] = b * r
        out[2] = 1.0 - 2.0 * q
        return S
    nn = 0.0
    for c in range(d):
        x, S = normal(S)
        out[c] = x
        nn += x * x
    nn = math.sqrt(nn)
    for c in range(d):
        out[c] /= nn
    return S


# Array-in, array-out versions (tests, benchmarks, the driver): ``st`` is a 4-word state array.

@njit(cache=True)
def _variates(st, n, expo):
    S = load(st, 0)
    out = np.empty(n)
    for i in range(n):
        if expo:
            out[i], S = exponential(S)
        else:
            out[i], S = normal(S)
    store(st, 0, S)
    return out


def normals(st, n):
    """n standard normals from the 4-word state ``st`` (advanced in place)."""
    return _variates(st, n, False)


def exponentials(st, n):
    """n standard exponentials from the 4-word state ``st`` (advanced in place)."""
    return _variates(st, n, True)


@njit(cache=True)
def unit_vectors(st, n, d):
    S = load(st, 0)
    out = np.empty((n, d))
    u = np.empty(d)
    for i in range(n):
        S = unit_vector(S, u, d)
        out[i] = u
    store(st, 0, S)
    return out


# --- dynamics -------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _expneg(x):
    """exp(-x), x >= 0: Taylor to x^5 below 1e-3 (relative error < x^6/720 < 2e-21), else math.exp."""
    if x < 1e-3:
        return 1.0 - x * (1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0)))))
    return math.exp(-x)


@njit(cache=True, inline="always")
def _ou(s, p, t, F, Finv, gamma, xi2, cvar, noise, off, d):
    """Exact OU update of particle p from its clock to time t: v e + sqrt(var) N, with
    e = exp(-gamma (t - t_p)) = F G_p and var = xi2 (1 - e^2) / (2 gamma) (xi2 (t - t_p) without drag);
    cvar = xi2 / (2 gamma) (or xi2). Sets the clock to t (G_p = 1/F)."""
    if gamma > 0.0:
        e = F * s[p, d]
        if xi2 > 0.0:
            sd = math.sqrt(cvar * max(0.0, (1.0 - e) * (1.0 + e)))
            for c in range(d):
                s[p, c] = s[p, c] * e + sd * noise[off + c]
        else:
            for c in range(d):
                s[p, c] *= e
        s[p, d] = Finv
    else:
        sd = math.sqrt(cvar * max(0.0, t - s[p, d]))
        for c in range(d):
            s[p, c] += sd * noise[off + c]
        s[p, d] = t


@njit(cache=True, inline="always")
def trunc_exp_moments(x, e):
    """Mean m and variance v of s in [0, 1] with density proportional to exp(-x s), x = 2 gamma tau >= 0,
    given e = exp(-gamma tau) = exp(-x/2): m = 1/x - 1/expm1(x), v = 1/x^2 - e^x/expm1(x)^2. Series
    below x = 0.1 (truncation < 1e-17; the closed forms lose ~3 digits there), closed forms above, written
    with e so that no transcendental is evaluated."""
    if x < 0.1:
        x2 = x * x
        m = 0.5 - x * (1.0 / 12.0 - x2 * (1.0 / 720.0 - x2 * (1.0 / 30240.0 - x2 * (1.0 / 1209600.0))))
        v = 1.0 / 12.0 - x2 * (1.0 / 240.0 - x2 * (1.0 / 6048.0 - x2 * (1.0 / 172800.0 - x2 * (1.0 / 5322240.0))))
        return m, v
    w = (1.0 - e) * (1.0 + e)                       # 1 - e^-x
    inv = 1.0 / (x * w)                             # one division for both
    ix = w * inv                                    # 1/x
    r = e * e * x * inv                             # 1/expm1(x)
    return ix - r, ix * ix - r * (1.0 + r)          # e^x / expm1(x)^2 = r (1 + r)


@njit(cache=True, inline="always")
def _ou_shear(s, p, t, F, Finv, gamma, xi2, cvar, noise, off, d, a):
    """Exact update of particle p from its clock to t under drag, noise and the shear dV_x/dt = -a V_y:
    mean e (I - A tau) V, A = a e_x e_y^T; noise n_y = sd Z_y, n_c = sd Z_c (c >= 2) and
    n_x = -a tau m n_y + sd sqrt(1 + (a tau)^2 v) Z_x, with sd^2 = xi2 (1 - e^2)/(2 gamma) and (m, v) the
    moments of ``trunc_exp_moments`` (no drag: sd^2 = xi2 tau, m = 1/2, v = 1/12) -- the closed-form
    covariance xi2 int_0^tau exp(-2 gamma u) (I - A u)(I - A u)^T du. With a = 0 every operation
    reduces exactly (bit for bit) to ``_ou``. Sets both clocks (G_p = 1/F with drag, t_p = t)."""
    tau = t - s[p, d + 1]
    if gamma > 0.0:
        e = F * s[p, d]
        s[p, d] = Finv
    else:
        e = 1.0
        s[p, d] = t
    vy = s[p, 1]
    vx = s[p, 0] - a * tau * vy
    if xi2 > 0.0:
        if gamma > 0.0:
            sd = math.sqrt(cvar * max(0.0, (1.0 - e) * (1.0 + e)))
            m, v = trunc_exp_moments(2.0 * gamma * tau, e)
        else:
            sd = math.sqrt(cvar * max(0.0, tau))
            m, v = 0.5, 1.0 / 12.0
        at = a * tau
        ny = sd * noise[off + 1]
        s[p, 0] = vx * e + (-at * m * ny + sd * math.sqrt(1.0 + at * at * v) * noise[off])
        s[p, 1] = vy * e + ny
        for c in range(2, d):
            s[p, c] = s[p, c] * e + sd * noise[off + c]
    else:
        s[p, 0] = vx * e
        s[p, 1] = vy * e
        for c in range(2, d):
            s[p, c] *= e
    s[p, d + 1] = t


@njit(cache=True, inline="always")
def _ou_off(s, p, F, Finv, xi2, cvar, noise, off, d, O):
    """``_ou`` with drag for a row that holds v + O (the ``sums`` option's lazily applied offset): v e + sd N
    stored as (v + O) e + sd N + (1 - e) O. Sets the clock (G_p = 1/F)."""
    e = F * s[p, d]
    if xi2 > 0.0:
        sd = math.sqrt(cvar * max(0.0, (1.0 - e) * (1.0 + e)))
        for c in range(d):
            s[p, c] = s[p, c] * e + sd * noise[off + c] + (1.0 - e) * O[c]
    else:
        for c in range(d):
            s[p, c] = s[p, c] * e + (1.0 - e) * O[c]
    s[p, d] = Finv


@njit(cache=True, inline="always")
def _pair(S, n):
    i, S = index(S, n)
    j, S = index(S, n - 1)
    j += j >= i
    return i, j, S


@njit(cache=True, inline="always")
def _rebase(s, F, d):
    for p in range(s.shape[0]):
        s[p, d] *= F


@njit(cache=True)
def rebase_clocks(s, F):
    """Move the drag clocks' reference to the current time: G_p *= F (then F = 1). State (n, d+1)."""
    _rebase(s, F, s.shape[1] - 1)


def tally_size(d):
    """Length of the ``sums`` array of the ``sums`` option at dimension d: the running sums
    (``_tally_add``: 9 + 6d + d(d+1)/2 of them) followed by the offset O (d entries): the particle's
    velocity is s[p, :d] - O (the lazily applied shifts of ``tally_measure``)."""
    return 9 + 7 * d + d * (d + 1) // 2


@njit(cache=True, inline="always")
def _tally_count_jit(d):
    """The number of running sums (``tally_size`` without the offset)."""
    return 9 + 6 * d + d * (d + 1) // 2


# Layout of the running sums (v = s[p, :d] - O, G = s[p, d]; e = F G at time t):
#   [0, d)           S0v_c   = sum v_c                (the v6 centre: the mean of the stored velocities)
#   d, d+1           S1, S1x = sum G, sum G v_x
#   d+2, [d+3, 2d+3), 2d+3    S2, S2v_c, S2w = sum G^2 (1, v_c, |v|^2)
#   4 + 2d, [2d+5, 3d+5), [3d+5, 4d+5), 4d+5, 4d+6   S3, S3v_c, S3xv_c, S3w, S3wx = sum G^3 (1, v_c, v_x v_c, |v|^2, |v|^2 v_x)
#   4d+7, [4d+8, 5d+8), [5d+8, 5d+8+T), [5d+8+T, 6d+8+T), 6d+8+T   S4, S4v_c, S4vv_ab (a <= b), S4wv_c, S4ww
#       = sum G^4 (1, v_c, v_a v_b, |v|^2 v_c, |v|^4),  T = d(d+1)/2
# Closed under v -> v - delta (every lower monomial of each weight is kept), as ``tally_measure`` needs.


@njit(cache=True, inline="always")
def _tally_add(acc, s, p, d, G, sign):
    """Add (sign 1) or take out (sign -1) the terms of particle p (its row s[p, :d] as stored, clock G)."""
    g2 = G * G
    g1 = sign * G
    g3 = sign * g2 * G
    g4 = sign * g2 * g2
    g2 = sign * g2
    ww = 0.0
    for c in range(d):
        x = s[p, c]
        ww += x * x
    vx = s[p, 0]
    T = d * (d + 1) // 2
    acc[d] += g1
    acc[d + 1] += g1 * vx
    acc[d + 2] += g2
    acc[2 * d + 3] += g2 * ww
    acc[2 * d + 4] += g3
    acc[4 * d + 5] += g3 * ww
    acc[4 * d + 6] += g3 * ww * vx
    acc[4 * d + 7] += g4
    acc[6 * d + 8 + T] += g4 * ww * ww
    h3 = g3 * vx
    h4 = g4 * ww
    o = 5 * d + 8
    for c in range(d):
        x = s[p, c]
        acc[c] += sign * x
        acc[d + 3 + c] += g2 * x
        acc[2 * d + 5 + c] += g3 * x
        acc[3 * d + 5 + c] += h3 * x
        acc[4 * d + 8 + c] += g4 * x
        acc[5 * d + 8 + T + c] += h4 * x
        gx = g4 * x
        for k in range(c, d):
            acc[o] += gx * s[p, k]
            o += 1


@njit(cache=True, inline="always")
def _tally_pair(acc, s, i, j, d, oi, oj, Gi, Gj, g, full, q=True, m4=True):
    """One update of every running sum for an attempt: the terms of particles i and j at their old
    (actual) velocities ``oi``, ``oj`` and clocks Gi, Gj out, those at their new velocities (rows i, j of
    ``s``, actual) and common clock g = 1/F in (the ``_tally_add`` terms, each sum written once).
    ``full`` False: only the sums of T (S0v, S2, S2v, S2w), the others left as they are (stale). ``q`` False
    (with ``full``): the sums of the flux alone left stale (S1, S1x, S3, S3v, S3xv, S3w, S3wx); ``m4`` False:
    those of <v^4> alone (S4, S4v, S4vv, S4wv, S4ww). Each kept sum gets exactly the same additions."""
    T = d * (d + 1) // 2
    g2 = g * g
    g3 = g2 * g
    g4 = g2 * g2
    a2 = Gi * Gi
    a3 = a2 * Gi
    a4 = a2 * a2
    b2 = Gj * Gj
    b3 = b2 * Gj
    b4 = b2 * b2
    wi = 0.0
    wj = 0.0
    ui = 0.0
    uj = 0.0
    for c in range(d):
        wi += s[i, c] * s[i, c]
        wj += s[j, c] * s[j, c]
        ui += oi[c] * oi[c]
        uj += oj[c] * oj[c]
    xi = s[i, 0]
    xj = s[j, 0]
    yi = oi[0]
    yj = oj[0]
    acc[d + 2] += 2.0 * g2 - a2 - b2
    acc[2 * d + 3] += g2 * (wi + wj) - a2 * ui - b2 * uj
    if not full:                                      # T alone: S0v, S2, S2v, S2w
        for c in range(d):
            pi = s[i, c]
            pj = s[j, c]
            qi = oi[c]
            qj = oj[c]
            acc[c] += pi + pj - qi - qj
            acc[d + 3 + c] += g2 * (pi + pj) - a2 * qi - b2 * qj
        return
    if q:
        acc[d] += 2.0 * g - Gi - Gj
        acc[d + 1] += g * (xi + xj) - Gi * yi - Gj * yj
        acc[2 * d + 4] += 2.0 * g3 - a3 - b3
        acc[4 * d + 5] += g3 * (wi + wj) - a3 * ui - b3 * uj
        acc[4 * d + 6] += g3 * (wi * xi + wj * xj) - a3 * ui * yi - b3 * uj * yj
    if m4:
        acc[4 * d + 7] += 2.0 * g4 - a4 - b4
        acc[6 * d + 8 + T] += g4 * (wi * wi + wj * wj) - a4 * ui * ui - b4 * uj * uj
    o = 5 * d + 8
    for c in range(d):
        pi = s[i, c]
        pj = s[j, c]
        qi = oi[c]
        qj = oj[c]
        acc[c] += pi + pj - qi - qj
        acc[d + 3 + c] += g2 * (pi + pj) - a2 * qi - b2 * qj
        if q:
            acc[2 * d + 5 + c] += g3 * (pi + pj) - a3 * qi - b3 * qj
            acc[3 * d + 5 + c] += g3 * (xi * pi + xj * pj) - a3 * yi * qi - b3 * yj * qj
        if m4:
            acc[4 * d + 8 + c] += g4 * (pi + pj) - a4 * qi - b4 * qj
            acc[5 * d + 8 + T + c] += g4 * (wi * pi + wj * pj) - a4 * ui * qi - b4 * uj * qj
            for k in range(c, d):
                acc[o] += g4 * (pi * s[i, k] + pj * s[j, k]) - a4 * qi * oi[k] - b4 * qj * oj[k]
                o += 1


@njit(cache=True, inline="always")
def _tally_add_T(acc, s, p, d, G):
    """The terms of particle p (velocity s[p, :d], no offset, clock G) in the sums of T alone."""
    g2 = G * G
    ww = 0.0
    for c in range(d):
        x = s[p, c]
        ww += x * x
        acc[c] += x
        acc[d + 3 + c] += g2 * x
    acc[d + 2] += g2
    acc[2 * d + 3] += g2 * ww


@njit(cache=True, inline="always")
def _tally_all(s, d, acc):
    """The running sums from scratch (one pass over the particles; the offset entries untouched)."""
    for c in range(_tally_count_jit(d)):
        acc[c] = 0.0
    for p in range(s.shape[0]):
        _tally_add(acc, s, p, d, s[p, d], 1.0)


@njit(cache=True)
def tally_rebase(s, dims, F, sums):
    """Apply the offset to the state (s[p, :d] -= O, O = 0), rebase the drag clocks (G_p *= F; the caller
    continues with F = 1) and recompute the running sums from scratch (one pass over N: no rounding
    carried over). Afterwards s holds the actual stored velocities, as without ``sums``."""
    d = len(dims)
    K = _tally_count_jit(d)
    n = s.shape[0]
    for p in range(n):
        for c in range(d):
            s[p, c] -= sums[K + c]
        if F != 1.0:
            s[p, d] *= F
    for c in range(d):
        sums[K + c] = 0.0
    _tally_all(s, d, sums)


@njit(cache=True)
def tally_measure(sums, dims, n, F, gamma, xi2, full):
    """The measurement of ``conditional_flux`` (heat-flux version 6) in O(1) from the running sums: the
    mean delta of the stored velocities is removed from every particle, then (T, <v^4>, <|v|^2 v_x / 2>)
    are the conditional expectations at time t (e_p = F G_p, var_p = xi2 / (2 gamma) (1 - e_p^2)) of the
    shifted stored velocities w_p: T = sum (e^2 |w|^2 + d var) / (n d),
    <v^4> = sum (e^4 |w|^4 + 2 (d+2) e^2 |w|^2 var + d (d+2) var^2) / n, q_x = sum e w_x (e^2 |w|^2 + (d+2) var) / (2 n).
    The rows hold r_p = v_p + O and the sums are over r (``_tally_add``), so w_p = r_p - Delta with
    Delta = O + delta = the mean of the rows: the moments are the sums' polynomials evaluated at the shift
    Delta, and the removal itself is the new offset O = Delta (nothing else changes). The clocks are not
    rebased (the product F G is what ``conditional_flux`` leaves, up to rounding). Drag required.
    ``full`` False: the sums kept by exact_chunk's ``lite`` option, T alone (the other two NaN)."""
    d = len(dims)
    T = d * (d + 1) // 2
    K = _tally_count_jit(d)
    c = xi2 / (2.0 * gamma)
    a = sums
    dl = carray(_stack(dims, 1, np.float64), d)
    d2 = 0.0
    for k in range(d):
        dl[k] = a[k] / n
        d2 += dl[k] * dl[k]
        a[K + k] = dl[k]
    dx = dl[0]
    F2 = F * F
    S2 = a[d + 2]
    dS2v = 0.0
    for k in range(d):
        dS2v += dl[k] * a[d + 3 + k]
    A2w = a[2 * d + 3] - 2.0 * dS2v + d2 * S2
    s2 = F2 * A2w + d * c * (n - F2 * S2)
    if not full:                                          # T alone (the sums of exact_chunk's ``lite``)
        return s2 / (n * d), math.nan, math.nan
    S1, S1x = a[d], a[d + 1]
    S3, S3w, S3wx = a[2 * d + 4], a[4 * d + 5], a[4 * d + 6]
    S4, S4ww = a[4 * d + 7], a[6 * d + 8 + T]
    dS3v = 0.0
    dS3xv = 0.0
    dS4v = 0.0
    dS4wv = 0.0
    S4w = 0.0
    dS4vvd = 0.0
    o = 5 * d + 8
    for k in range(d):
        dS3v += dl[k] * a[2 * d + 5 + k]
        dS3xv += dl[k] * a[3 * d + 5 + k]
        dS4v += dl[k] * a[4 * d + 8 + k]
        dS4wv += dl[k] * a[5 * d + 8 + T + k]
        for m in range(k, d):
            q = a[o]
            o += 1
            if m == k:
                S4w += q
                dS4vvd += dl[k] * dl[k] * q
            else:
                dS4vvd += 2.0 * dl[k] * dl[m] * q
    S3vx = a[2 * d + 5]
    A1x = S1x - dx * S1
    A3x = S3vx - dx * S3
    A3wx = S3wx - 2.0 * dS3xv + d2 * S3vx - dx * S3w + 2.0 * dx * dS3v - dx * d2 * S3
    A4w = S4w - 2.0 * dS4v + d2 * S4
    A4ww = S4ww - 4.0 * dS4wv + 4.0 * dS4vvd + 2.0 * d2 * S4w - 4.0 * d2 * dS4v + d2 * d2 * S4
    F3 = F2 * F
    F4 = F2 * F2
    s4 = F4 * A4ww + 2.0 * (d + 2) * c * (F2 * A2w - F4 * A4w) + d * (d + 2) * c * c * (n - 2.0 * F2 * S2 + F4 * S4)
    qq = 0.5 * (F3 * A3wx + (d + 2) * c * (F * A1x - F3 * A3x))
    return s2 / (n * d), s4 / n, qq / n


@njit(cache=True)
def exact_chunk(s, dims, t, F, rate, n_att, st, alpha, gamma, xi2, ihs, gmax, shear=None, crn=None, sums=None,
                lite=None):
    """Process n_att attempts on the particle state ``s`` (n, d+1) from time t (F = exp(-gamma (t - t_ref))),
    d = len(dims) (see ``dims``).

    ``shear``: omitted or None (the a2 runs; numba prunes the ``shear is not None`` branches at compile
    time -- the shear code would not even type with None -- so the a2 compilation performs exactly the
    operations it did before the option existed: tested by hashes of whole runs), or the shear rate a
    (a float, a separate compilation): uniform shear flow, dV_x/dt = -a V_y between events (``_ou_shear``); ``s`` is then
    (n, >= d+2) with ``s[p, d+1]`` = t_p (further columns are padding), and every particle is advanced at every attempt even without
    thermostat. The random numbers drawn are the same in both cases (shear draws none).

    Random numbers from the two streams in ``st`` (8 words): the pair indices from the second
    (drawn LOOKAHEAD attempts ahead, in order), all else from the first: per attempt an exponential waiting time, the OU noise of both particles (2d
    normals, if there is noise), then IMM: a direction sigma; IHS: a uniform for the acceptance
    |g|/g_max and, if accepted, a uniform and a direction for sigma from the hard-sphere kernel.
    The stream of each is the same however the attempts are split into chunks.

    ``crn``: omitted or None (as above; pruned at compile time), or True (a separate compilation, for
    runs differenced with common random numbers, dsmc/heatflux.py): IHS draws the uniform and the
    direction for sigma on every attempt, accepted or not, so that two states that accept differently
    keep drawing the same numbers for the same attempts (IMM draws a state-independent count anyway).

    ``sums``: omitted or None (as above; pruned at compile time), or the float array of ``tally_size(d)``
    entries, running sums then the offset O (a separate compilation; drag required, no shear): the rows
    hold v + O (``tally_measure`` moves O), the OU map is applied to v (``_ou_off``), and the terms of
    particles i and j go out of the sums before they move and back in once they have moved (after the
    collision, or after a rejected attempt's OU update: ``_tally_pair``). ``lite`` True: only the sums of
    T. The velocities v, clocks, streams and counters are those of the compilation without ``sums`` (to
    rounding in v; tests/test_heatflux.py), unless F falls below 1e-16 inside the chunk, where the clocks
    are rebased early (G^4 must not overflow; ``Gas`` rebases long before).
    Returns (t, F, collisions, majorant exceedances, max |g| seen).
    """
    n = s.shape[0]
    d = len(dims)
    if shear is not None:
        assert s.shape[1] >= d + 2 and d >= 2            # columns beyond d + 1: padding (one cache line per row)
        thermo = True
    else:
        assert s.shape[1] == d + 1
        thermo = gamma > 0.0 or xi2 > 0.0
    if sums is not None:
        assert shear is None and gamma > 0.0 and sums.shape[0] == 9 + 7 * d + d * (d + 1) // 2
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    inv_rate = 1.0 / rate
    g = carray(_stack(dims, 1, np.float64), d)
    z = carray(_stack(dims, 2, np.float64), 2 * d)
    perp = carray(_stack(dims, 1, np.float64), d)
    sig_v = carray(_stack(dims, 1, np.float64), d)
    ring_i = carray(_stack(LOOKAHEAD, 1, np.int64), LOOKAHEAD)
    ring_j = carray(_stack(LOOKAHEAD, 1, np.int64), LOOKAHEAD)
    if sums is not None:                                 # the sums and the offset on the stack: no aliasing
        nsum = 9 + 6 * d + d * (d + 1) // 2
        acc = carray(_stack(dims, 12, np.float64), 12 * d)
        off = carray(_stack(dims, 1, np.float64), d)
        oi = carray(_stack(dims, 1, np.float64), d)
        oj = carray(_stack(dims, 1, np.float64), d)
        Gi = Gj = 1.0
        for c in range(nsum):
            acc[c] = sums[c]
        for c in range(d):
            off[c] = sums[nsum + c]
    S = load(st, 0)
    Si = load(st, 4)
    for k in range(min(LOOKAHEAD, n_att)):
        ring_i[k], ring_j[k], Si = _pair(Si, n)
        prefetch(s, ring_i[k])
        prefetch(s, ring_j[k])
    coll = 0
    exceed = 0
    gseen = 0.0
    half = 0.5 * (1.0 + alpha)
    Finv = 1.0 / F
    for k in range(n_att):
        slot = k & (LOOKAHEAD - 1)
        i = ring_i[slot]
        j = ring_j[slot]
        if k + LOOKAHEAD < n_att:
            a, b, Si = _pair(Si, n)
            ring_i[slot] = a
            ring_j[slot] = b
            prefetch(s, a)
            prefetch(s, b)
        dt, S = exponential(S)
        dt *= inv_rate
        t += dt
        if thermo:
            if gamma > 0.0:
                F *= _expneg(gamma * dt)
                if sums is not None:
                    if F < 1e-16:                         # G^4 must stay finite: rebase, sums from scratch
                        _rebase(s, F, d)
                        F = 1.0
                        _tally_all(s, d, acc)
                    Gi = s[i, d]                          # i and j before the move, for _tally_pair
                    Gj = s[j, d]
                    for c in range(d):
                        oi[c] = s[i, c]
                        oj[c] = s[j, c]
                if F < 1e-100:                            # far from the reference: rebase (never in a chunk of ~N)
                    _rebase(s, F, d)
                    F = 1.0
                Finv = 1.0 / F
            if xi2 > 0.0:
                for c in range(2 * d):
                    z[c], S = normal(S)
            if shear is not None:
                _ou_shear(s, i, t, F, Finv, gamma, xi2, cvar, z, 0, d, shear)
                _ou_shear(s, j, t, F, Finv, gamma, xi2, cvar, z, d, d, shear)
            elif sums is not None:                        # rows hold v + O: the OU map of v, O added back
                _ou_off(s, i, F, Finv, xi2, cvar, z, 0, d, off)
                _ou_off(s, j, F, Finv, xi2, cvar, z, d, d, off)
            else:
                _ou(s, i, t, F, Finv, gamma, xi2, cvar, z, 0, d)
                _ou(s, j, t, F, Finv, gamma, xi2, cvar, z, d, d)
        gg = 0.0
        for c in range(d):
            g[c] = s[i, c] - s[j, c]
            gg += g[c] * g[c]
        if ihs:
            gn = math.sqrt(gg)
            if gn > gseen:
                gseen = gn
            w, S = uniform(S)
            if crn is not None:
                u, S = uniform(S)
                S = unit_vector(S, perp, d)
            if w * gmax >= gn:
                if sums is not None:                      # moved by the bath, not collided
                    _tally_pair(acc, s, i, j, d, oi, oj, Gi, Gj, Finv, lite is None)
                continue                                  # rejected attempt (thinning)
            if gn > gmax:
                exceed += 1
            # sigma from the kernel Theta(s.g)(s.g): cos(theta) = x with density x (1-x^2)^((d-3)/2)
            if crn is None:
                u, S = uniform(S)
                S = unit_vector(S, perp, d)
            x = math.sqrt(1.0 - (u if d == 3 else u ** (2.0 / (d - 1))))
            dot = 0.0
            for c in range(d):
                dot += perp[c] * g[c]
            nn = 0.0
            for c in range(d):
                perp[c] -= dot * g[c] / gg
                nn += perp[c] * perp[c]
            nn = math.sqrt(nn)
            y = math.sqrt(max(0.0, 1.0 - x * x))
            sg = 0.0
            for c in range(d):
                sig_v[c] = x * g[c] / gn + y * perp[c] / nn
                sg += sig_v[c] * g[c]
        else:
            S = unit_vector(S, sig_v, d)
            sg = 0.0
            for c in range(d):
                sg += sig_v[c] * g[c]
        f = half * sg
        for c in range(d):
            dv = f * sig_v[c]
            s[i, c] -= dv
            s[j, c] += dv
        if sums is not None:                              # i and j moved: offset back, new terms in
            _tally_pair(acc, s, i, j, d, oi, oj, Gi, Gj, Finv, lite is None)
        coll += 1
    if sums is not None:
        for c in range(nsum):
            sums[c] = acc[c]
    store(st, 0, S)
    store(st, 4, Si)
    return t, F, coll, exceed, gseen


@njit(cache=True, inline="always")
def _pair_move(s, acc, off, oi, oj, i, j, d, t, F, Finv, gamma, xi2, cvar, z, ihs, gmax, w, u, perp0, sig0,
               g, perp, sig_v, half, q, m4):
    """One attempt of ``pair_chunk`` on one state: exactly the work of exact_chunk (crn, ``sums``) for the
    pair (i, j) given the attempt's draws (noise z, IHS: w, u and the direction perp0; IMM: sigma sig0).
    Returns (collided, exceeded, |g|)."""
    Gi = s[i, d]
    Gj = s[j, d]
    for c in range(d):
        oi[c] = s[i, c]
        oj[c] = s[j, c]
    _ou_off(s, i, F, Finv, xi2, cvar, z, 0, d, off)
    _ou_off(s, j, F, Finv, xi2, cvar, z, d, d, off)
    gg = 0.0
    for c in range(d):
        g[c] = s[i, c] - s[j, c]
        gg += g[c] * g[c]
    gn = 0.0
    collided = True
    exceeded = False
    if ihs:
        gn = math.sqrt(gg)
        if w * gmax >= gn:
            collided = False
        else:
            exceeded = gn > gmax
            x = math.sqrt(1.0 - (u if d == 3 else u ** (2.0 / (d - 1))))
            dot = 0.0
            for c in range(d):
                perp[c] = perp0[c]
                dot += perp[c] * g[c]
            nn = 0.0
            for c in range(d):
                perp[c] -= dot * g[c] / gg
                nn += perp[c] * perp[c]
            nn = math.sqrt(nn)
            y = math.sqrt(max(0.0, 1.0 - x * x))
            sg = 0.0
            for c in range(d):
                sig_v[c] = x * g[c] / gn + y * perp[c] / nn
                sg += sig_v[c] * g[c]
            f = half * sg
            for c in range(d):
                dv = f * sig_v[c]
                s[i, c] -= dv
                s[j, c] += dv
    else:
        sg = 0.0
        for c in range(d):
            sg += sig0[c] * g[c]
        f = half * sg
        for c in range(d):
            dv = f * sig0[c]
            s[i, c] -= dv
            s[j, c] += dv
    _tally_pair(acc, s, i, j, d, oi, oj, Gi, Gj, Finv, True, q, m4)
    return collided, exceeded, gn


@njit(cache=True)
def pair_chunk(sa, sb, dims, t, F, rate, n_att, st, alpha, gamma, xi2, ihs, gmax, sums_a, sums_b, no_q=None,
               no_m4=None):
    """exact_chunk (options ``crn`` True and ``sums``, full) on two states at once with the same draws: the
    +eps and -eps states of a heat-flux pair, which run with the same streams, attempt rate, clocks and
    g_max (heat_states.relax_pair). Every attempt's random numbers are drawn once and applied to both,
    so each state goes through exactly the operations of its own exact_chunk call (the stream ``st`` is
    left as that call would leave it; a second copy of it is the caller's to update). F, the clocks'
    factor, is common (both states start at F = 1 and rebase together). Returns (t, F, collisions a,
    collisions b, exceedances a, exceedances b, max |g| a, max |g| b). ``no_q`` / ``no_m4``: omitted or None, or
    True (a separate compilation each, pruned at compile time): the running sums of the heat flux / of <v^4>
    alone are not kept (``_tally_pair``'s ``q`` / ``m4``; the Gas ``tally`` "m4" / "q"); every other number is
    the same."""
    n = sa.shape[0]
    d = len(dims)
    assert sb.shape[0] == n and sa.shape[1] == d + 1 and sb.shape[1] == d + 1 and gamma > 0.0
    nsum = 9 + 6 * d + d * (d + 1) // 2
    assert sums_a.shape[0] == nsum + d and sums_b.shape[0] == nsum + d
    cvar = xi2 / (2.0 * gamma)
    inv_rate = 1.0 / rate
    g = carray(_stack(dims, 1, np.float64), d)
    z = carray(_stack(dims, 2, np.float64), 2 * d)
    perp = carray(_stack(dims, 1, np.float64), d)
    perp0 = carray(_stack(dims, 1, np.float64), d)
    sig_v = carray(_stack(dims, 1, np.float64), d)
    sig0 = carray(_stack(dims, 1, np.float64), d)
    ring_i = carray(_stack(LOOKAHEAD, 1, np.int64), LOOKAHEAD)
    ring_j = carray(_stack(LOOKAHEAD, 1, np.int64), LOOKAHEAD)
    acc_a = carray(_stack(dims, 12, np.float64), 12 * d)
    acc_b = carray(_stack(dims, 12, np.float64), 12 * d)
    off_a = carray(_stack(dims, 1, np.float64), d)
    off_b = carray(_stack(dims, 1, np.float64), d)
    oi = carray(_stack(dims, 1, np.float64), d)
    oj = carray(_stack(dims, 1, np.float64), d)
    for c in range(nsum):
        acc_a[c] = sums_a[c]
        acc_b[c] = sums_b[c]
    for c in range(d):
        off_a[c] = sums_a[nsum + c]
        off_b[c] = sums_b[nsum + c]
    for c in range(2 * d):
        z[c] = 0.0
    S = load(st, 0)
    Si = load(st, 4)
    for k in range(min(LOOKAHEAD, n_att)):
        ring_i[k], ring_j[k], Si = _pair(Si, n)
        prefetch(sa, ring_i[k])
        prefetch(sa, ring_j[k])
        prefetch(sb, ring_i[k])
        prefetch(sb, ring_j[k])
    coll_a = coll_b = 0
    exc_a = exc_b = 0
    gseen_a = gseen_b = 0.0
    half = 0.5 * (1.0 + alpha)
    w = 0.0
    u = 0.0
    keep_q = no_q is None
    keep_m4 = no_m4 is None
    for k in range(n_att):
        slot = k & (LOOKAHEAD - 1)
        i = ring_i[slot]
        j = ring_j[slot]
        if k + LOOKAHEAD < n_att:
            a, b, Si = _pair(Si, n)
            ring_i[slot] = a
            ring_j[slot] = b
            prefetch(sa, a)
            prefetch(sa, b)
            prefetch(sb, a)
            prefetch(sb, b)
        dt, S = exponential(S)
        dt *= inv_rate
        t += dt
        F *= _expneg(gamma * dt)
        if F < 1e-16:                                     # as exact_chunk: rebase, sums from scratch
            _rebase(sa, F, d)
            _rebase(sb, F, d)
            F = 1.0
            _tally_all(sa, d, acc_a)
            _tally_all(sb, d, acc_b)
        Finv = 1.0 / F
        if xi2 > 0.0:
            for c in range(2 * d):
                z[c], S = normal(S)
        if ihs:
            w, S = uniform(S)
            u, S = uniform(S)
            S = unit_vector(S, perp0, d)
        else:
            S = unit_vector(S, sig0, d)
        ca, ea, gna = _pair_move(sa, acc_a, off_a, oi, oj, i, j, d, t, F, Finv, gamma, xi2, cvar, z, ihs, gmax,
                                 w, u, perp0, sig0, g, perp, sig_v, half, keep_q, keep_m4)
        cb, eb, gnb = _pair_move(sb, acc_b, off_b, oi, oj, i, j, d, t, F, Finv, gamma, xi2, cvar, z, ihs, gmax,
                                 w, u, perp0, sig0, g, perp, sig_v, half, keep_q, keep_m4)
        coll_a += 1 if ca else 0
        coll_b += 1 if cb else 0
        exc_a += 1 if ea else 0
        exc_b += 1 if eb else 0
        if gna > gseen_a:
            gseen_a = gna
        if gnb > gseen_b:
            gseen_b = gnb
    for c in range(nsum):
        sums_a[c] = acc_a[c]
        sums_b[c] = acc_b[c]
    store(st, 0, S)
    store(st, 4, Si)
    return t, F, coll_a, coll_b, exc_a, exc_b, gseen_a, gseen_b


@njit(cache=True)
def random_floor(st, dims, n_att, n_acc, n, noise, ihs):
    """Draw exactly the random numbers of a chunk (n_att attempts, n_acc accepted) and nothing else."""
    d = len(dims)
    S = load(st, 0)
    Si = load(st, 4)
    acc = 0.0
    for k in range(n_att):
        x, S = exponential(S)
        i, j, Si = _pair(Si, n)
        acc += x + i + j
        if noise:
            for c in range(2 * d):
                x, S = normal(S)
                acc += x
        if ihs:
            x, S = uniform(S)
            acc += x
    u = carray(_stack(dims, 1, np.float64), d)
    for k in range(n_acc):
        if ihs:
            x, S = uniform(S)
            acc += x
        S = unit_vector(S, u, d)
        acc += u[0]
    store(st, 0, S)
    store(st, 4, Si)
    return acc


@njit(cache=True, inline="always")
def _remove_mean(s, dims):
    """Subtract the mean velocity from every particle (total momentum to zero); returns nothing."""
    n = s.shape[0]
    d = len(dims)
    mean = carray(_stack(dims, 1, np.float64), d)
    for c in range(d):
        mean[c] = 0.0
    for p in range(n):
        for c in range(d):
            mean[c] += s[p, c]
    for c in range(d):
        mean[c] /= n
    for p in range(n):
        for c in range(d):
            s[p, c] -= mean[c]


@njit(cache=True)
def load_state(s, dims, v, clock, sums=None, full=True):
    """s[:, :d] = v and every clock s[:, d] = ``clock`` in one pass (the numbers of the NumPy assignments);
    with ``sums`` (the ``sums`` option's array) the running sums of the state in the same pass (those of
    ``tally_rebase``; ``full`` False: the sums of T alone), the offset zero."""
    d = len(dims)
    if sums is not None:
        for c in range(sums.shape[0]):
            sums[c] = 0.0
    uniform = False
    if sums is not None:
        uniform = full and clock == 1.0     # every clock 1: the sums of each weight G^k are the same monomial sums
    T = d * (d + 1) // 2
    nf = float(s.shape[0])
    mono = carray(_stack(dims, 12, np.float64), 12 * d)        # sum v_c, v_x v_c, |v|^2, |v|^2 v_c, v_a v_b, |v|^4
    for c in range(12 * d):
        mono[c] = 0.0
    for p in range(s.shape[0]):
        for c in range(d):
            s[p, c] = v[p, c]
        s[p, d] = clock
        if uniform:
            ww = 0.0
            for c in range(d):
                ww += s[p, c] * s[p, c]
            vx = s[p, 0]
            h = ww * vx
            mono[3 * d] += ww
            mono[3 * d + 1] += h
            mono[3 * d + 2] += ww * ww
            o = 3 * d + 3
            for c in range(d):
                x = s[p, c]
                mono[c] += x
                mono[d + c] += vx * x
                mono[2 * d + c] += ww * x
                for k in range(c, d):
                    mono[o] += x * s[p, k]
                    o += 1
        elif sums is not None:
            if full:
                _tally_add(sums, s, p, d, clock, 1.0)
            else:
                _tally_add_T(sums, s, p, d, clock)
    if uniform:                          # the layout of _tally_add (G = 1: each weight's sum is the plain sum)
        sums[d] = nf
        sums[d + 1] = mono[0]
        sums[d + 2] = nf
        sums[2 * d + 3] = mono[3 * d]
        sums[2 * d + 4] = nf
        sums[4 * d + 5] = mono[3 * d]
        sums[4 * d + 6] = mono[3 * d + 1]
        sums[4 * d + 7] = nf
        sums[6 * d + 8 + T] = mono[3 * d + 2]
        for c in range(d):
            sums[c] = mono[c]
            sums[d + 3 + c] = mono[c]
            sums[2 * d + 5 + c] = mono[c]
            sums[3 * d + 5 + c] = mono[d + c]
            sums[4 * d + 8 + c] = mono[c]
            sums[5 * d + 8 + T + c] = mono[2 * d + c]
        for k in range(T):
            sums[5 * d + 8 + k] = mono[3 * d + 3 + k]


@njit(cache=True, inline="always")
def _conditional(s, dims, t, F, gamma, xi2, flux):
    """(T, <v^4>, <|v|^2 v_x / 2> if ``flux`` else 0) at time t: the body of ``conditional_moments`` and
    ``conditional_flux`` (``flux`` a constant at each call site, folded by the compiler)."""
    n = s.shape[0]
    d = len(dims)
    _remove_mean(s, dims)
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    s2 = 0.0
    s4 = 0.0
    q = 0.0
    for p in range(n):
        ww = 0.0
        for c in range(d):
            ww += s[p, c] * s[p, c]
        if gamma > 0.0:
            e = F * s[p, d]
            s[p, d] = e
            e2 = e * e
            var = cvar * max(0.0, (1.0 - e) * (1.0 + e))
        else:
            e = 1.0
            e2 = 1.0
            var = cvar * max(0.0, t - s[p, d])
        s2 += e2 * ww + d * var
        s4 += e2 * e2 * ww * ww + 2.0 * (d + 2) * e2 * ww * var + d * (d + 2) * var * var
        if flux:
            q += 0.5 * e * s[p, 0] * (e2 * ww + (d + 2) * var)
    return s2 / (n * d), s4 / n, q / n


@njit(cache=True)
def conditional_moments(s, dims, t, F, gamma, xi2):
    """Moments at time t without moving any particle: E[|v_p(t)|^2] and E[|v_p(t)|^4] given v_p at
    its own last event, from the Gaussian OU transition (no random numbers). Returns (T, <v^4>).

    The mean velocity of the stored velocities is removed first (the thermostat's noise would
    otherwise let the total momentum random-walk; collisions conserve it). With drag, the clocks
    are rebased to t on the way (G_p *= F): the caller continues with F = 1.
    """
    T, m4, _ = _conditional(s, dims, t, F, gamma, xi2, False)
    return T, m4


@njit(cache=True)
def conditional_flux(s, dims, t, F, gamma, xi2):
    """``conditional_moments`` and the heat flux: (T, <v^4>, <|v|^2 v_x / 2>), from
    E[|v|^2 v_x] = e v_x (e^2 |v|^2 + (d + 2) var) (dsmc/heatflux.py)."""
    return _conditional(s, dims, t, F, gamma, xi2, True)


@njit(cache=True)
def conditional_T(s, dims, t, F, gamma, xi2):
    """The T of ``conditional_flux`` alone, with the same changes to the state (the mean of the stored
    velocities removed, the clocks rebased with drag) and the same number, in two passes instead of three
    (the subtraction of the mean and the sum of T in one)."""
    n = s.shape[0]
    d = len(dims)
    mean = carray(_stack(dims, 1, np.float64), d)
    for c in range(d):
        mean[c] = 0.0
    for p in range(n):
        for c in range(d):
            mean[c] += s[p, c]
    for c in range(d):
        mean[c] /= n
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    s2 = 0.0
    for p in range(n):
        ww = 0.0
        for c in range(d):
            s[p, c] -= mean[c]
            ww += s[p, c] * s[p, c]
        if gamma > 0.0:
            e = F * s[p, d]
            s[p, d] = e
            e2 = e * e
            var = cvar * max(0.0, (1.0 - e) * (1.0 + e))
        else:
            e2 = 1.0
            var = cvar * max(0.0, t - s[p, d])
        s2 += e2 * ww + d * var
    return s2 / (n * d)


@njit(cache=True)
def conditional_stress(s, dims, t, F, gamma, xi2, a):
    """<V_x V_y>, <V_x^2>, <V_y^2> and T = <V^2>/d at time t, each the expectation given every particle's
    stored velocity and the exact shear-OU transition since t_p (``_ou_shear``): no particle moved,
    no random number drawn. The mean of the stored velocities is removed first; with drag the clocks
    are rebased to t (G_p *= F, the caller continues with F = 1). Returns (T, Pxy, Pxx, Pyy) per particle."""
    n = s.shape[0]
    d = len(dims)
    _remove_mean(s, dims)                        # the a2 estimator's own mean removal
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    sxy = 0.0
    sxx = 0.0
    syy = 0.0
    s2 = 0.0
    for p in range(n):
        tau = t - s[p, d + 1]
        if gamma > 0.0:
            e = F * s[p, d]
            s[p, d] = e
            var = cvar * max(0.0, (1.0 - e) * (1.0 + e))
            m, v = trunc_exp_moments(2.0 * gamma * tau, e)
        else:
            e = 1.0
            var = cvar * max(0.0, tau)
            m, v = 0.5, 1.0 / 12.0
        at = a * tau
        vy = e * s[p, 1]
        vx = e * (s[p, 0] - at * s[p, 1])
        rest = 0.0
        for c in range(2, d):
            rest += s[p, c] * s[p, c]
        cxx = var * (1.0 + at * at * (m * m + v))
        sxy += vx * vy - at * m * var
        sxx += vx * vx + cxx
        syy += vy * vy + var
        s2 += vx * vx + vy * vy + e * e * rest + cxx + (d - 1) * var
    return s2 / (n * d), sxy / n, sxx / n, syy / n


@njit(cache=True)
def sync_state(s, dims, t, F, gamma, xi2, st):
    """Move every particle to time t with the exact OU transition (noise from stream 0 of ``st``),
    then remove the mean velocity. Clocks: G_p = 1 (drag; the caller sets F = 1) or t_p = t."""
    n = s.shape[0]
    d = len(dims)
    S = load(st, 0)
    cvar = xi2 / (2.0 * gamma) if gamma > 0.0 else xi2
    for p in range(n):
        if gamma > 0.0:
            e = F * s[p, d]
            sd = math.sqrt(cvar * max(0.0, (1.0 - e) * (1.0 + e))) if xi2 > 0.0 else 0.0
            s[p, d] = 1.0
        else:
            e = 1.0
            sd = math.sqrt(cvar * max(0.0, t - s[p, d]))
            s[p, d] = t
        for c in range(d):
            x, S = normal(S)
            s[p, c] = s[p, c] * e + sd * x
    store(st, 0, S)
    _remove_mean(s, dims)


@njit(cache=True)
def split_step(v, dt, n_coll, pi, pj, sig, ou, alpha, gamma, xi2):
    """The naive split scheme (the baseline): thermostat on every particle for dt, then n_coll
    IMM collisions of random pairs. First order in dt: its a2 is biased by O(dt)."""
    n, d = v.shape
    e = math.exp(-gamma * dt)
    sd = math.sqrt(xi2 * (1.0 - e * e) / (2.0 * gamma)) if gamma > 0.0 else math.sqrt(xi2 * dt)
    for p in range(n):
        for c in range(d):
            v[p, c] = v[p, c] * e + sd * ou[p, c]
    half = 0.5 * (1.0 + alpha)
    for k in range(n_coll):
        i = pi[k]
        j = pj[k]
        if j >= i:
            j += 1
        nn = 0.0
        for c in range(d):
            nn += sig[k, c] * sig[k, c]
        nn = math.sqrt(nn)
        sg = 0.0
        for c in range(d):
            sg += sig[k, c] / nn * (v[i, c] - v[j, c])
        for c in range(d):
            dv = half * sg * sig[k, c] / nn
            v[i, c] -= dv
            v[j, c] += dv


# --- prepared states of the heat-flux method (measurements/heat_states.py: typed_state) ------------

@njit(cache=True)
def typed_sites(pops, K, w, c, eps, reflect, u, u2, stretch, iso, out):
    """The site loop of heat_states.typed_state, one pass, the same arithmetic as its NumPy form (bit for
    bit, tested): site i takes population k < K of ``pops`` (K, m, d) where the running sum of
    w_k (1 + c_k eps x0) first exceeds u[i] (x0 = pops[0, i, 0], or 1 if ``iso``), into out[i]; unless
    ``iso``: reflected (v -> -v) if u2[i] < max(0, -e), e = c_k eps (v_x - x0) - reflect eps v_x, then
    v -> v - stretch eps v_x v and v_x += eps. Returns the smallest type probability met (< 0: eps too
    large, the caller refuses)."""
    m = pops.shape[1]
    d = pops.shape[2]
    pmin = math.inf
    re = reflect * eps
    se = stretch * eps
    for i in range(m):
        x0 = 1.0 if iso else pops[0, i, 0]
        acc = 0.0
        kk = 0                          # the number of running sums at or below u[i] (NumPy's form; no branch)
        ui = u[i]
        for k in range(K):
            P = w[k] * (1.0 + c[k] * eps * x0)
            pmin = min(pmin, P)
            acc += P
            if k < K - 1:
                kk += 1 if ui >= acc else 0
        for a in range(d):
            out[i, a] = pops[kk, i, a]
        if iso:
            continue
        vx = out[i, 0]
        e = c[kk] * eps * (vx - x0) - re * vx
        sgn = -1.0 if u2[i] < max(0.0, -e) else 1.0       # reflected: v -> -v (x * -1.0 is exact)
        for a in range(d):
            out[i, a] *= sgn
        if stretch != 0.0:
            h = se * out[i, 0]
            for a in range(d):
                out[i, a] -= h * out[i, a]
        out[i, 0] += eps
    return pmin


@njit(cache=True)
def couple_scatter(out, order, ref, r_ref, r_o):
    """out[order[k]] = ref[k] * (r_o[k] / r_ref[k]) for every k (heat_states.Coupling: the reference's
    particles in speed order, given the speeds r_o of the other population in the same order)."""
    d = ref.shape[1]
    for k in range(order.shape[0]):
        f = r_o[k] / r_ref[k]
        p = order[k]
        for c in range(d):
            out[p, c] = ref[k, c] * f


@njit(cache=True)
def radix_argsort(x):
    """np.argsort(x, kind="stable") of a float array without NaNs and without both -0.0 and +0.0 (the
    only ties it orders differently): a least-significant-digit radix sort of the order-preserving
    integer keys, 16 bits per pass (stable, 4 passes; ~2x faster than NumPy's at N = 10^5, measured)."""
    n = x.shape[0]
    bits = x.view(np.uint64)
    top = uint64(1) << uint64(63)
    key = np.empty(n, dtype=np.uint64)
    for i in range(n):
        u = bits[i]
        key[i] = ~u if u & top else u | top
    idx = np.arange(n)
    key2 = np.empty_like(key)
    idx2 = np.empty_like(idx)
    cnt = np.empty(65536, dtype=np.int64)
    mask = uint64(65535)
    for sh in range(0, 64, 16):
        shift = uint64(sh)
        cnt[:] = 0
        for i in range(n):
            cnt[np.int64((key[i] >> shift) & mask)] += 1
        tot = 0
        for b in range(65536):
            c = cnt[b]
            cnt[b] = tot
            tot += c
        for i in range(n):
            b = np.int64((key[i] >> shift) & mask)
            q = cnt[b]
            cnt[b] = q + 1
            key2[q] = key[i]
            idx2[q] = idx[i]
        key, key2 = key2, key
        idx, idx2 = idx2, idx
    return idx


@njit(cache=True)
def radix_sort(x):
    """np.sort(x) of a float array of non-negative numbers (speeds; no NaNs): the radix sort of
    ``radix_argsort`` on the raw bits (in the order of the numbers when the sign bit is clear)."""
    n = x.shape[0]
    key = x.copy().view(np.uint64)
    key2 = np.empty_like(key)
    cnt = np.empty(65536, dtype=np.int64)
    mask = uint64(65535)
    for sh in range(0, 64, 16):
        shift = uint64(sh)
        cnt[:] = 0
        for i in range(n):
            cnt[np.int64((key[i] >> shift) & mask)] += 1
        tot = 0
        for b in range(65536):
            c = cnt[b]
            cnt[b] = tot
            tot += c
        for i in range(n):
            b = np.int64((key[i] >> shift) & mask)
            q = cnt[b]
            cnt[b] = q + 1
            key2[q] = key[i]
        key, key2 = key2, key
    return key.view(np.float64)
