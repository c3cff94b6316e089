"""Estimators shared by every measurement kind: the relaxation cut (MSER-5), batch means, the
integrated autocorrelation time, the weighted quadratic fit of the shear-rate extrapolation, the
jackknife over replicas and the calibrated z rule of the validations.

Batch means: 20 batches of at least 50 samples each, which accounts for time correlation once the
batches are longer than it. Measured (benchmarks/dsmc_replicas.py): besides a lag-1 correlation of
~0.05, the a2 series has a weak tail of correlations that brings the effective correlation time to
~1.3 samples; batches of 10-20 samples underestimated the error by 5-10 %, batches of 100 do not.
Below 1000 post-relaxation samples a run reports its mean but no error (inf).
"""
from __future__ import annotations

import math

import numpy as np

BATCHES = 20
MIN_BATCH = 50                   # samples per batch at least: shorter batches miss a weak, long correlation tail
MIN_TAIL = BATCHES * MIN_BATCH


def mser5(y):
    """MSER-5 truncation point (in samples) of the series y: the cut k (over batch means of 5) that
    minimizes the squared standard error of the remaining tail, searched over the first half."""
    y = np.asarray(y, float)
    b = len(y) // 5
    if b < 10:
        return len(y)
    m = y[: 5 * b].reshape(b, 5).mean(axis=1)
    s1 = np.cumsum(m[::-1])[::-1]                 # tail sums from k to the end
    s2 = np.cumsum((m * m)[::-1])[::-1]
    cnt = np.arange(b, 0, -1, dtype=float)
    var = s2 / cnt - (s1 / cnt) ** 2
    crit = var / cnt
    return 5 * int(np.argmin(crit[: b // 2]))


def tau_int(y):
    """Integrated autocorrelation time (in samples) with Sokal's automatic window (c = 5)."""
    y = np.asarray(y, float) - np.mean(y)
    n = len(y)
    if n < 20 or not np.any(y):
        return float("nan")
    f = np.fft.rfft(y, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf /= acf[0]
    tau = 1.0
    for w in range(1, n):
        tau = 1 + 2 * acf[1: w + 1].sum()
        if w >= 5 * tau:
            break
    return float(tau)


def batch_estimate(series, cut_on):
    """Relaxation cut (the largest MSER-5 cut over the ``cut_on`` series, at least 5) and batch means of
    every series over BATCHES batches of the tail (the batches end at the last sample). Returns
    {name: mean, name_err: standard error (inf below MIN_TAIL samples), relaxation_samples, samples,
    batch_samples, tau_int (of cut_on[0])}."""
    arrs = {k: np.asarray(v, float) for k, v in series.items()}
    cut = max([mser5(arrs[k]) for k in cut_on] + [5])
    n = max(len(arrs[cut_on[0]]) - cut, 0)
    out = {"relaxation_samples": int(cut), "samples": int(n), "tau_int": float("nan")}
    for k, y in arrs.items():
        tail = y[cut:]
        out[k] = float(tail.mean()) if len(tail) else float("nan")
        out[k + "_err"] = float("inf")
        if n >= MIN_TAIL:
            size = n // BATCHES
            b = tail[n - size * BATCHES:].reshape(BATCHES, size).mean(axis=1)
            out[k + "_err"] = float(b.std(ddof=1) / math.sqrt(BATCHES))
            out["batch_samples"] = int(size)
    if n >= MIN_TAIL:
        out["tau_int"] = tau_int(arrs[cut_on[0]][cut:])
    return out


def estimate(a2, T):
    """The a2 runs' estimate: :func:`batch_estimate` of (a2, T), cut on both."""
    return batch_estimate({"a2": a2, "T": T}, ("a2", "T"))


def fit_quadratic(x, y, err):
    """Weighted least squares y = e0 + c x^2; returns e0 (as ``eta``), c, their errors and covariance,
    chi^2, dof. With one point: e0 = y, c = 0 (no extrapolation)."""
    x, y, err = (np.asarray(v, float) for v in (x, y, err))
    if len(x) == 1:
        return {"eta": float(y[0]), "eta_err": float(err[0]), "c": 0.0, "c_err": float("nan"), "cov": 0.0,
                "chi2": 0.0, "dof": 0}
    X = np.stack([np.ones_like(x), x * x], axis=1)
    W = 1 / err**2
    cov = np.linalg.inv(X.T @ (X * W[:, None]))
    beta = cov @ (X.T @ (W * y))
    r = (y - X @ beta) / err
    return {"eta": float(beta[0]), "eta_err": float(math.sqrt(cov[0, 0])), "c": float(beta[1]),
            "c_err": float(math.sqrt(cov[1, 1])), "cov": float(cov[0, 1]), "chi2": float(r @ r),
            "dof": len(x) - 2}


def jackknife(estimator, R, full=None):
    """Jackknife standard errors of the vector ``estimator(keep)`` over R replicas: ``estimator`` takes
    a boolean mask of the replicas to use; ``full`` its value on all of them (computed if None).
    Returns (full, errors)."""
    full = np.asarray(estimator(np.ones(R, bool)) if full is None else full, float)
    jk = []
    for i in range(R):
        keep = np.ones(R, bool)
        keep[i] = False
        jk.append(estimator(keep))
    jk = np.asarray(jk, float)
    return full, np.sqrt((R - 1) / R * np.sum((jk - jk.mean(0)) ** 2, axis=0))


FALSE_ALARM = 0.01


def z_limits(n, p=FALSE_ALARM):
    """(largest |z|, largest mean z^2) that n independent standard normal z's exceed with probability p/2
    each (so that a perfect simulator fails the rule with probability about p): max|z| from the maximum of
    n |N(0, 1)| (per value p/(4n), two-sided), mean z^2 from the chi^2_n quantile at p/2. n = 9: 3.45, 2.62;
    n = 12: 3.53, 2.36 (the earlier fixed rule, every |z| < 3 and mean z^2 < 2.2, was close to this at
    n = 12 but fails 11 % of the time for 42 perfect values); n = 42: 3.85, 1.65; n = 50: 3.89, 1.59.
    Measured over 4000 draws: 0.9 % (n = 9) and 1.05 % (n = 42) false alarms."""
    from scipy.stats import chi2, norm
    return float(norm.isf(p / (4 * n))), float(chi2.isf(p / 2, n) / n)


def z_rule(z, p=FALSE_ALARM):
    """The calibrated rule of every DSMC validation (claims C13, C15, C16): max |z| and mean z^2 below
    :func:`z_limits` of their number (false alarm about 1 % for a simulator that agrees with the theory)."""
    z = np.asarray(z, float)
    zmax, msq = z_limits(len(z), p)
    return bool(len(z) and np.all(np.abs(z) < zmax) and np.mean(z**2) < msq)


def z_rule_words(n):
    zmax, msq = z_limits(n)
    return f"every |z| < {zmax:.2f} and mean z^2 < {msq:.2f} (n = {n}: a 1 % false alarm for a correct theory)"
