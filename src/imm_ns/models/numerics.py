"""Division by a published denominator that can vanish (a pole): ±inf or NaN there, never noise.

A denominator is passed as its terms. Near a pole the sum of the terms cancels: in float64 it
keeps only ``eps * condition`` relative accuracy, where the condition number is
sum |terms| / |sum terms|. Where that condition number exceeds :data:`REFINE_COND`, the
denominator is evaluated again by the caller's ``exact`` function, in double-double arithmetic
(:class:`DD`) from the exact float inputs, which is accurate to rounding unless the input lies
within about 1e-30 relative of the pole. Where the (refined) denominator is within
:data:`POLE_RTOL` of zero relative to sum |terms|, the quotient is +-inf (NaN if the numerator
is also zero), and a :class:`PoleWarning` is issued once per equation label.
"""
from __future__ import annotations

import warnings

import numpy as np

POLE_RTOL = 16 * np.finfo(float).eps
"""The guard: |denominator| <= POLE_RTOL * sum |terms| counts as the pole itself (+-inf / NaN)."""
REFINE_COND = 64.0
"""Condition number beyond which a denominator is re-evaluated in double-double."""
_warned: set = set()


class PoleWarning(RuntimeWarning):
    """A formula was evaluated at (or within rounding of) a zero of its denominator."""


def terms_sum(*terms):
    den = 0.0
    scale = 0.0
    for t in terms:
        t = np.asarray(t, dtype=float)
        den = den + t
        scale = scale + np.abs(t)
    return den, scale


def condition(*terms):
    """sum |terms| / |sum terms|: the relative error amplification of the denominator (inf at a pole)."""
    den, scale = terms_sum(*terms)
    with np.errstate(divide="ignore", invalid="ignore"):
        return scale / np.abs(den)


def divide(num, *terms, label, exact=None):
    """``num / sum(terms)`` with poles returned as +-inf (or NaN for 0/0), warning once per ``label``.

    ``exact``, if given, is called with a boolean mask (of the broadcast shape of the terms) of the
    points where the condition number exceeds :data:`REFINE_COND` and returns the denominator there,
    evaluated without cancellation (e.g. with :class:`DD`); the pole test and the quotient then use it.
    """
    num = np.asarray(num, dtype=float)
    den, scale = terms_sum(*terms)
    if exact is not None:
        refine = np.abs(den) * REFINE_COND <= scale
        if np.any(refine):
            den = np.array(np.broadcast_to(den, refine.shape), dtype=float)
            den[refine] = exact(refine)
    pole = np.abs(den) <= POLE_RTOL * scale
    if not np.any(pole):
        return num / den
    with np.errstate(invalid="ignore"):
        out = num / np.where(pole, 1.0, den)       # no overflow from a tiny denominator at the pole
        out = np.where(pole, np.where(num == 0, np.nan, np.copysign(np.inf, num)), out)
    warn_once(label, f"{label}: denominator vanishes (pole); returning inf/NaN there")
    return out


def warn_once(label, message):
    """Issue ``message`` as a PoleWarning the first time ``label`` is seen in this process."""
    if label not in _warned:
        _warned.add(label)
        warnings.warn(message, PoleWarning, stacklevel=4)


def at(mask, *arrays):
    """Each of ``arrays`` broadcast to ``mask.shape`` and restricted to ``mask`` (1-d float arrays)."""
    return [np.broadcast_to(np.asarray(x, dtype=float), mask.shape)[mask] for x in arrays]


# --- double-double arithmetic (Dekker 1971; Knuth TAOCP 4.2.2) --------------------------------

_SPLITTER = 134217729.0      # 2**27 + 1 (Veltkamp splitting); inputs must stay below ~1e290


def two_sum(a, b):
    """``(s, e)`` with ``s = fl(a + b)`` and ``s + e = a + b`` exactly (Knuth)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _fast_two_sum(a, b):
    s = a + b
    return s, b - (s - a)


def _split(a):
    t = _SPLITTER * a
    hi = t - (t - a)
    return hi, a - hi


def two_prod(a, b):
    """``(p, e)`` with ``p = fl(a * b)`` and ``p + e = a * b`` exactly (Dekker, Veltkamp splitting)."""
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


class DD:
    """A double-double number ``hi + lo`` (about 32 significant digits), vectorized over arrays.

    Supports ``+``, ``-`` and ``*`` with other DD values and with floats or float arrays (taken as
    exact). Multiplication and division by powers of two are exact. Used to evaluate a published
    denominator near its zero, where float64 cancels (:func:`divide`).
    """

    __slots__ = ("hi", "lo")
    __array_ufunc__ = None      # ndarray (op) DD defers to DD's reflected operators

    def __init__(self, hi, lo=0.0):
        self.hi = np.asarray(hi, dtype=float)
        self.lo = np.asarray(lo, dtype=float) + np.zeros_like(self.hi)

    @staticmethod
    def of(x):
        return x if isinstance(x, DD) else DD(x)

    def __add__(self, other):
        o = DD.of(other)
        s, e = two_sum(self.hi, o.hi)
        t, f = two_sum(self.lo, o.lo)
        s, e = _fast_two_sum(s, e + t)
        return DD(*_fast_two_sum(s, e + f))

    __radd__ = __add__

    def __neg__(self):
        return DD(-self.hi, -self.lo)

    def __sub__(self, other):
        return self + (-DD.of(other))

    def __rsub__(self, other):
        return DD.of(other) + (-self)

    def __mul__(self, other):
        o = DD.of(other)
        p, e = two_prod(self.hi, o.hi)
        return DD(*_fast_two_sum(p, e + (self.hi * o.lo + self.lo * o.hi)))

    __rmul__ = __mul__

    def value(self):
        """The nearest float64 array (``hi + lo`` rounded once)."""
        return self.hi + self.lo
