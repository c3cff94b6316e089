"""One DSMC point: its parameters, their limits, the theory's steady state and the bath that makes it.

Units: m = 1, and the steady temperature is targeted at T_s = 1. IMM: nu(T) = T^q (A n = 1).
IHS: n sigma^{d-1} = 1, so nu(T) = (d+2) nu_0 / 2 = 2 Omega_d sqrt(T) / sqrt(pi) (Eqs. 2.12.2-2.12.3),
the frequency that reduces xi*_s, gamma*_s and zeta*_s. The thermostat is chosen so that the
theory's steady state at T_s = 1 has the requested xi*_s and gamma*_s = (xi*_s - zeta*_s)/2:
xi_b^2 = xi*_s nu_s, gamma_b = gamma*_s nu_s. For IMM this is exact; for IHS zeta*_s is only known
approximately (b6), T_s settles slightly away from 1, and the xi*_s reached, xi_b^2/(T_s nu(T_s)),
is measured and reported.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass

from imm_ns.errors import InputError
from imm_ns.models import ihs, imm
from imm_ns.models.state import THRESHOLD, _shown, check_model

SIM_VERSION = "5"                # the event loop and its measurements: part of every cache key
SCHEMES = ("exact", "split")

MIN_PARTICLES = 1000             # the O(1/N) bias of a2 (about -0.2/N) is then below 2e-4
MAX_PARTICLES = 20_000_000       # about 2 GB at its peak (d = 3): several fit a 24 GB machine
MAX_D = 64                       # the kernel unrolls its loops over d (compile time grows with d; docs/stability.md)
MAX_STATE_NUMBERS = 10**8        # N (d + 1) doubles of one particle state: 800 MB
MAX_Q = 4.0                      # nu ~ T^q: beyond, T^q of the fluctuating temperature overflows
DT_RANGE = (1e-4, 1.0)           # split scheme, units of 1/nu_s: below 1e-4 a run needs 1e4 steps per chunk
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class SimParams:
    model: str
    d: int
    alpha: float
    xi: object = 0.62            # number or 'threshold'
    beta: float = 0.5
    q: float = 0.5
    particles: int = 20_000
    seed: int = 0
    scheme: str = "exact"
    dt: float | None = None      # split scheme only, in units of 1/nu_s

    def as_json(self):
        """The parameters as stored in entries (JSON types; xi a number or 'threshold')."""
        return json.loads(json.dumps(asdict(self), default=str))

    def key(self, **stopping):
        """The a2 runs' historical key (kept for the a2 hash tests of the event loop): a hash of the
        parameters, the stopping rule and SIM_VERSION. Cache entries use the driver's keys."""
        blob = json.dumps({"v": SIM_VERSION, **asdict(self), **stopping}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    def label(self):
        return f"{self.model.upper()} d={self.d} alpha={self.alpha:g}"

    @property
    def physical(self):
        """(model, d, alpha, xi, beta, q): the physical point, without the seed, the particles or the scheme
        (what the theory inputs of a measurement depend on, and what several measurements share)."""
        return (self.model, self.d, self.alpha, self.xi, self.beta, self.q)


def check_sim_params(p, where=None):
    """Validate one DSMC point; errors name ``--option`` (command line) or ``<where>.key`` (a config)."""
    def at(key):
        return f"--{key}" if where is None else f"{where}.{key}"
    check_model(p.model, at("model"))
    if not isinstance(p.d, int) or isinstance(p.d, bool) or not 2 <= p.d <= MAX_D:
        raise InputError(f"{at('d')}: the DSMC runs 2 <= d <= {MAX_D} (its compiled loops unroll over d); "
                         f"got {_shown(p.d)}; allowed: integers 2 to {MAX_D}")
    if not 0 <= p.alpha <= 1:
        raise InputError(f"{at('alpha')}: alpha must lie in [0, 1], got {p.alpha:g}; allowed: 0 <= alpha <= 1")
    if not MIN_PARTICLES <= p.particles <= MAX_PARTICLES:
        raise InputError(f"{at('particles')}: expected an integer in [{MIN_PARTICLES}, {MAX_PARTICLES:.0e}] (fewer "
                         f"particles bias a2 by about -0.2/N; more do not fit in memory), got {_shown(p.particles)}; allowed: "
                         f"{MIN_PARTICLES} to {MAX_PARTICLES:.0e}")
    if p.particles * (p.d + 1) > MAX_STATE_NUMBERS:
        raise InputError(f"{at('particles')}: N (d + 1) = {p.particles * (p.d + 1):.3g} numbers exceed "
                         f"{MAX_STATE_NUMBERS:.0e} (800 MB of particle state); allowed: fewer particles or a smaller d")
    if not isinstance(p.seed, int) or not 0 <= p.seed <= MAX_SEED:
        raise InputError(f"{at('seed')}: expected an integer in [0, 2**63 - 1], got {_shown(p.seed)}; allowed: 0 to "
                         f"9223372036854775807")
    if p.scheme not in SCHEMES:
        raise InputError(f"{at('scheme')}: unknown scheme {p.scheme!r}; allowed: {', '.join(SCHEMES)}")
    if p.scheme == "split":
        if p.model != "imm" or p.dt is None:
            raise InputError(f"{at('scheme')} split: IMM only, and needs --dt (allowed: {DT_RANGE[0]:g} to "
                             f"{DT_RANGE[1]:g}, units of 1/nu_s)")
        if not DT_RANGE[0] <= p.dt <= DT_RANGE[1]:
            raise InputError(f"{at('dt')}: expected a time step in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] (units of "
                             f"1/nu_s), got {p.dt:g}; allowed: {DT_RANGE[0]:g} to {DT_RANGE[1]:g}")
    elif p.dt is not None:
        raise InputError(f"{at('dt')}: a time step is used by the split scheme only; allowed: --dt with "
                         f"--scheme split, or no --dt")
    if p.beta < 0:
        raise InputError(f"{at('beta')}: expected a number >= 0, got {p.beta:g}; allowed: beta >= 0")
    if not 0 <= p.q <= MAX_Q:
        raise InputError(f"{at('q')}: expected a number in [0, {MAX_Q:g}] for the DSMC, got {p.q:g}; allowed: 0 <= q <= "
                         f"{MAX_Q:g} (nu ~ T^q of the fluctuating temperature overflows beyond)")
    if p.model == "ihs" and p.q != 0.5:
        raise InputError(f"{at('q')}: inelastic hard spheres have q = 1/2 fixed, got {p.q:g}; allowed: q = 0.5 (or omit it) "
                         f"with --model ihs")
    if p.xi != THRESHOLD and p.beta == 0:
        raise InputError(f"{at('beta')}: beta = 0 (the stochastic thermostat, no drag) fixes xi*_s = zeta*_s; allowed: "
                         f"{'--xi threshold with --beta 0' if where is None else 'xi: threshold with beta: 0'}, "
                         f"or beta > 0 with a number for xi")
    return p


def solid_angle(d):
    """Omega_d = 2 pi^{d/2} / Gamma(d/2), the total solid angle in d dimensions (below Eq. 2.2)."""
    return 2 * math.pi ** (d / 2) / math.gamma(d / 2)


def collision_frequency(model, d, q, T):
    """nu(T) in simulation units: IMM T^q; IHS 2 Omega_d sqrt(T)/sqrt(pi) (Eq. 2.12.2)."""
    if model == "imm":
        return T**q
    return 2 * solid_angle(d) * math.sqrt(T) / math.sqrt(math.pi)


def theory(p):
    """(xi*_s target, zeta*_s, a2 theory) for the parameters."""
    if p.model == "imm":
        z = float(imm.cooling_rate(p.alpha, p.d))
        xi = z if p.xi == THRESHOLD else float(p.xi)
        return xi, z, float(imm.kurtosis_steady(p.alpha, p.d, xi))
    if p.xi == THRESHOLD:
        xi = float(ihs.threshold_noise(p.alpha, p.d))
        return xi, xi, float(ihs.kurtosis_threshold(p.alpha, p.d))
    xi = float(p.xi)
    a2 = float(ihs.kurtosis_steady(p.alpha, p.d, xi))
    return xi, float(ihs.cooling_rate(p.alpha, p.d, a2)), a2


def thermostat(p):
    """(gamma_b, xi_b^2) giving the theory's steady state at T_s = 1."""
    xi, z, _ = theory(p)
    if xi < z * (1 - 1e-12):
        raise InputError(f"--xi: no steady state: xi*_s = {xi:g} is below the threshold zeta*_s = {z:g}; "
                         f"allowed: xi*_s >= {z:g}, or 'threshold'")
    nu_s = collision_frequency(p.model, p.d, p.q, 1.0)
    gamma_star = 0.0 if (p.xi == THRESHOLD or p.beta == 0) else (xi - z) / 2
    return gamma_star * nu_s, xi * nu_s
