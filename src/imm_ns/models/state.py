"""Physical parameters of one family of steady states, validated with one-line errors.

Knows nothing of YAML, files or plotting: the config reader, the table
command and the Python user all come through :func:`check_params` and
:func:`alpha_grid`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from imm_ns.errors import InputError

MODELS = ("imm", "ihs")
THRESHOLD = "threshold"
MAX_POINTS = 10_000_000

D_MAX = 10**6
"""Largest dimension accepted (docs/stability.md, "Domain")."""
Q_MAX = 100.0
"""Largest collision-frequency exponent q accepted (docs/stability.md, "Domain")."""
XI_MAX = 1e100
"""Largest reduced noise strength xi*_s accepted. Results scale as xi*_s^-2 (Delta, mu*, e*_D) to
xi*_s (theta) and intermediates reach xi*_s^2 (gamma* xi* in (5.16)-(5.17)), so inside the domain
every number stays between about 1e-250 and 1e200, far inside float64 (imm-ns docs stability, "Domain");
beyond xi*_s ~ 1e154 the formulas overflow."""


def _shown(value):
    """``value`` for a message: an integer of more than 20 digits is abridged (no 300-digit lines)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        return f"an integer of {len(str(abs(value)))} digits"
    if isinstance(value, str) and len(value) > 40:
        return repr(value[:37] + "...")
    return repr(value)


def as_number(value, where, *, integer=False, what="an integer"):
    """``value`` as a float (or, with ``integer``, an exact int); strings such as ``'1e-3'`` (YAML 1.1)
    are accepted. Integers given as text are parsed exactly (a seed of 2**63 - 1 stays itself), not
    through a float."""
    if isinstance(value, bool):
        raise InputError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, str):
        text = value.strip()
        if integer and text.lstrip("+-").isdigit() and len(text) < 400:
            return int(text)
        try:
            value = float(text)
        except ValueError:
            raise InputError(f"{where}: expected a number, got {_shown(value)}") from None
    if integer and isinstance(value, int):
        return value
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where}: expected a finite number, got {_shown(value)}")
    if integer:
        if float(value) != int(value):
            raise InputError(f"{where}: expected {what}, got {_shown(value)}")
        return int(value)
    return float(value)


@dataclass(frozen=True)
class Params:
    """d, q, beta and xi (a number, or ``'threshold'`` for xi*_s = zeta*_s)."""

    d: int = 3
    q: float = 0.5
    beta: float = 0.5
    xi: object = 1.0


def check_params(d=3, q=0.5, beta=0.5, xi=1.0, where=""):
    """Validate and normalize the parameters; ``where`` prefixes error messages (``where="--"``:
    the command line's option names, ``--d``, ``--q``, ...)."""
    p = "--" if where == "--" else (f"{where}: " if where else "")
    d = as_number(d, f"{p}d", integer=True, what="an integer >= 2")
    if d < 2:
        raise InputError(f"{p}d: expected an integer >= 2, got {_shown(d)}; allowed: integers 2 <= d <= {D_MAX}")
    if d > D_MAX:
        raise InputError(f"{p}d: {_shown(d)} is outside the domain (imm-ns docs stability); allowed: integers 2 <= d <= {D_MAX}")
    q = as_number(q, f"{p}q")
    if q < 0:
        raise InputError(f"{p}q: expected a number >= 0, got {q}; allowed: 0 <= q <= {Q_MAX:g}")
    if q > Q_MAX:
        raise InputError(f"{p}q: {q:g} is outside the domain (imm-ns docs stability); allowed: 0 <= q <= {Q_MAX:g}")
    beta = as_number(beta, f"{p}beta")
    if beta < 0:
        raise InputError(f"{p}beta: expected a number >= 0, got {beta}; allowed: beta >= 0")
    if isinstance(xi, str) and xi.strip() == THRESHOLD:
        xi = THRESHOLD
    else:
        xi = as_number(xi, f"{p}xi")
        if xi < 0:
            raise InputError(f"{p}xi: expected a number >= 0 or 'threshold', got {xi}; allowed: 'threshold' or zeta*_s <= xi <= {XI_MAX:g}")
        if xi > XI_MAX:
            raise InputError(f"{p}xi: xi*_s = {xi:g} is outside the domain (imm-ns docs stability); "
                             f"allowed: 0 <= xi <= {XI_MAX:g} or 'threshold'")
        if beta == 0:
            raise InputError(f"{p}beta: beta = 0 (the stochastic thermostat, no drag) fixes xi*_s = zeta*_s, got xi {xi}; "
                             f"allowed: {'--xi threshold with --beta 0' if p == '--' else 'xi: threshold with beta: 0'}, or beta > 0")
    return Params(d, q, beta, xi)


def check_model(model, where="model"):
    if model not in MODELS:
        raise InputError(f"{where}: unknown model {model!r}; allowed: {', '.join(MODELS)}")
    return model


def check_alpha(alpha, where="alpha"):
    """A 1-d float array of coefficients of restitution in [0, 1], non-empty."""
    a = np.atleast_1d(np.asarray(alpha, dtype=float))
    if a.ndim != 1 or a.size == 0:
        raise InputError(f"{where}: expected a non-empty list of values in [0, 1]")
    bad = a[~((a >= 0) & (a <= 1))]
    if bad.size:
        raise InputError(f"{where}: alpha must lie in [0, 1], got {float(bad[0]):g}; allowed: 0 <= alpha <= 1")
    return a


def alpha_grid(start, stop, num, where="alpha", max_points=None):
    """``num`` equally spaced values from ``start`` to ``stop`` (both included)."""
    max_points = max_points or MAX_POINTS
    start = as_number(start, f"{where}.start")
    stop = as_number(stop, f"{where}.stop")
    num = as_number(num, f"{where}.num")
    if num > max_points:
        raise InputError(f"{where}.num: at most {max_points} points, got {num:g}; allowed: 1 to {max_points}")
    if num != int(num) or num < 1:
        raise InputError(f"{where}.num: expected an integer >= 1 (an empty alpha grid has nothing to compute), got {num!r}")
    for key, v in (("start", start), ("stop", stop)):
        if not 0 <= v <= 1:
            raise InputError(f"{where}.{key}: alpha must lie in [0, 1], got {v!r}; allowed: 0 <= alpha <= 1")
    if stop < start:
        raise InputError(f"{where}: stop ({stop}) is below start ({start}); allowed: start <= stop")
    num = int(num)
    if num == 1:
        return np.array([start])
    # start + (stop - start) k/(num - 1), k/(num - 1) rounded once: 0:1:11 gives 0.3, not linspace's
    # 0.1 * 3 = 0.30000000000000004 (issue 17 item 8); both ends exact
    grid = start + (stop - start) * (np.arange(num) / (num - 1))
    grid[-1] = stop
    return grid


TABLE_MAX_POINTS = 100_000


def parse_alpha_option(text, where="--alpha"):
    """``'0.3,0.5'`` or ``'START:STOP:NUM'`` -> array (the table's --alpha, at most 10^5 values)."""
    text = text.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise InputError(f"{where}: expected START:STOP:NUM or a comma list, got {text!r}")
        return alpha_grid(*parts, where=where, max_points=TABLE_MAX_POINTS)
    items = text.split(",")
    if not text or any(not s.strip() for s in items):
        raise InputError(f"{where}: empty alpha list or empty item in {text!r}; expected START:STOP:NUM or a comma list")
    if len(items) > TABLE_MAX_POINTS:
        raise InputError(f"{where}: at most {TABLE_MAX_POINTS} values, got {len(items)}; allowed: 1 to {TABLE_MAX_POINTS}")
    return check_alpha([as_number(s, where) for s in items], where)
