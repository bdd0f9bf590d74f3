"""Least-squares fits of periodic Fourier series and the search for their period (private).

Notation
--------
``tau`` [s] (K,) sample times from the time origin ``t0``; ``Q`` [rad] (n, K)
the samples of ``n`` joints; ``m`` harmonics, ``T`` [s] the period; basis rows
``(1, cos(j theta), sin(j theta))``, ``theta = 2 pi tau / T``, in the layout of
:meth:`ecd_opt.fourier.FourierBasis.rows` (here for any ``m >= 1``). ``w``
(n,) the joints' weights (inverse variances); ``RSS_i`` joint ``i``'s residual
sum of squares; the score of a period is ``sum_i w_i RSS_i``. The method is
that of :mod:`ecd_opt.samples`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

__all__ = ["rows", "fit", "evaluate", "candidates", "refine_period", "bic_table",
           "max_harmonics", "SEARCH_SAMPLES", "CANDIDATES"]

#: most samples of the scan around a spectral peak (evenly thinned; the refinement uses all)
SEARCH_SAMPLES = 2000
#: spectral peaks refined by Gauss-Newton
CANDIDATES = 3
#: most points of the resampled signal whose spectrum proposes the periods
MAX_RESAMPLED = 1 << 20


def bic_table(tau: NDArray[np.float64], Q: NDArray[np.float64], T: float, dt: float,
              floor: NDArray[np.float64], ms: Iterable[int]) -> list[tuple[int, float]]:
    """``(m, BIC(T, m))`` for each ``m`` (the criterion of :mod:`ecd_opt.samples`).

    One QR factorisation of the basis of the largest ``m``, its columns ordered by
    harmonic (``1, cos theta, sin theta, cos 2 theta, ...``), gives every smaller model
    as a leading block; each residual is formed explicitly (no cancellation).
    """
    ms = list(ms)
    K = tau.size
    for m in ms:
        if 2 * m + 1 > min(K - 1, T / dt):
            raise InputError(f"harmonics: {m} harmonics need at least {2 * m + 1} samples per "
                             f"period and more in all; there are {T / dt:.3g} per period, "
                             f"{K} in all")
    M = max(ms)
    th = 2.0 * np.pi * tau / T
    cols = [np.ones_like(th)]
    for j in range(1, M + 1):
        cols += [np.cos(j * th), np.sin(j * th)]
    Qm, _ = np.linalg.qr(np.column_stack(cols))
    P = Qm.T @ Q.T  # (2M + 1, n)
    r = Q.T - np.outer(Qm[:, 0], P[0])
    rss = {0: np.sum(r**2, axis=0)}
    for j in range(1, M + 1):
        k = slice(2 * j - 1, 2 * j + 1)
        r = r - Qm[:, k] @ P[k]
        rss[j] = np.sum(r**2, axis=0)
    return [(m, float(K * np.sum(np.log(np.maximum(rss[m] / K, floor)))
                      + Q.shape[0] * (2 * m + 1) * math.log(K))) for m in ms]


def max_harmonics(T: float, dt: float, K: int, cap: int) -> int:
    return int(max(1, min(cap, (T / dt - 1) // 2, (K - 2) // 2, 64)))


def rows(m: int, theta: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Basis rows at phases ``theta`` and their first two phase derivatives, any ``m >= 1``
    (the layout of :meth:`ecd_opt.fourier.FourierBasis.rows`, which needs ``m >= 2``)."""
    th = np.atleast_1d(theta)[:, None]
    j = np.arange(1, m + 1)[None, :]
    c, s = np.cos(j * th), np.sin(j * th)
    one, zero = np.ones_like(th), np.zeros_like(th)
    return (np.hstack([one, c, s]), np.hstack([zero, -j * s, j * c]),
            np.hstack([zero, -(j**2) * c, -(j**2) * s]))


def basis(m: int, tau: NDArray[np.float64], T: float
           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    B0, B1, _ = rows(m, 2.0 * np.pi * tau / T)
    return B0, B1


def fit(tau: NDArray[np.float64], Q: NDArray[np.float64], m: int, T: float
         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares coefficients ``(n, 2m + 1)`` and each joint's RSS at period ``T``."""
    B0, _ = basis(m, tau, T)
    Qm, Rm = np.linalg.qr(B0)
    coef = np.linalg.solve(Rm, Qm.T @ Q.T)
    r = Q.T - B0 @ coef
    return np.asarray(coef.T, dtype=float), np.asarray(np.sum(r**2, axis=0), dtype=float)


def evaluate(a: NDArray[np.float64], b: NDArray[np.float64], T: float,
              tau: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    m = b.shape[1]
    w = 2.0 * np.pi / T
    B0, B1, B2 = rows(m, w * np.atleast_1d(tau))
    c = np.hstack([a, b])
    return (B0 @ c.T).T, w * (B1 @ c.T).T, w**2 * (B2 @ c.T).T


def score(tau: NDArray[np.float64], Q: NDArray[np.float64], w: NDArray[np.float64], m: int,
           T: float) -> float:
    return float(np.dot(w, fit(tau, Q, m, T)[1]))


def candidates(tau: NDArray[np.float64], Q: NDArray[np.float64], w: NDArray[np.float64],
               lo: float, hi: float, m: int, span: float, dt: float) -> list[float]:
    """Periods to refine: the peaks of the harmonic sum of the power spectrum, each polished
    on the least-squares residual, and the whole record.

    The samples, linearly resampled at ``dt``, centred and weighed, are zero-padded to
    8 times their length; ``H(f) = sum_{j <= m} P(j f)`` (``P`` the power summed over the
    joints) peaks at the fundamental of a periodic motion. Around each of the best
    :data:`CANDIDATES` peaks (and at ``f = 1 / hi``) the residual of ``m`` harmonics is
    scanned in steps of ``1 / (8 m span)``; the best point goes to :func:`refine_period`.
    """
    n_u = min(int(np.floor((tau[-1] - tau[0]) / dt)) + 1, MAX_RESAMPLED)
    step = float(tau[-1] - tau[0]) / (n_u - 1)
    tu = tau[0] + step * np.arange(n_u)
    X = np.stack([np.interp(tu, tau, q) for q in Q])
    X = (X - X.mean(axis=1, keepdims=True)) * np.sqrt(w)[:, None]
    N = 1 << int(np.ceil(np.log2(8 * n_u)))
    power = np.sum(np.abs(np.fft.rfft(X, n=N, axis=1)) ** 2, axis=0)
    df = 1.0 / (N * step)
    ks = np.arange(max(1, int(1.0 / (hi * df))), min(int(1.0 / (lo * df)) + 1, power.size))
    H = np.zeros(ks.size)
    for j in range(1, m + 1):
        idx = j * ks
        ok = idx < power.size
        H[ok] += power[idx[ok]]
    peaks = [i for i in range(ks.size) if (i == 0 or H[i] >= H[i - 1])
             and (i == ks.size - 1 or H[i] >= H[i + 1])]
    peaks.sort(key=lambda i: -H[i])
    starts = [ks[i] * df for i in peaks[:CANDIDATES]] + [1.0 / hi]
    out: list[float] = []
    for f0 in starts:
        fs = np.arange(max(f0 - 2 * df, 1.0 / hi), min(f0 + 2 * df, 1.0 / lo),
                       1.0 / (8 * m * span))
        fs = np.append(fs, f0) if fs.size else np.array([f0])
        stride = max(1, min(tau.size // SEARCH_SAMPLES,
                            int(1.0 / (f0 * dt * 4 * (2 * m + 1)))))
        ts, Qs = tau[::stride], Q[:, ::stride]
        best = min(fs, key=lambda f: score(ts, Qs, w, m, 1.0 / f))
        T = refine_period(ts, Qs, w, m, 1.0 / best, lo, hi)  # the caller refines on all
        if all(abs(T - x) > 1e-9 * x for x in out):
            out.append(T)
    return out


def refine_period(tau: NDArray[np.float64], Q: NDArray[np.float64], w: NDArray[np.float64],
                   m: int, T0: float, lo: float, hi: float, iters: int = 60) -> float:
    """Gauss-Newton on ``T`` with the coefficients projected out (Kaufman's Jacobian)."""
    T = float(np.clip(T0, lo, hi))
    current = score(tau, Q, w, m, T)
    for _ in range(iters):
        B0, B1 = basis(m, tau, T)
        Qm, Rm = np.linalg.qr(B0)
        coef = np.linalg.solve(Rm, Qm.T @ Q.T)
        R = Q.T - B0 @ coef
        D = (B1 @ coef) * (-2.0 * np.pi * tau / T**2)[:, None]  # d q_fit / dT
        Dp = D - Qm @ (Qm.T @ D)
        den = float(np.sum(w * np.sum(Dp**2, axis=0)))
        if den <= 0.0:
            break
        step = float(np.sum(w * np.sum(Dp * R, axis=0))) / den
        if abs(step) <= 4e-16 * T:
            break
        for _ in range(4):  # backtrack until the residual does not grow
            T_new = float(np.clip(T + step, lo, hi))
            new = score(tau, Q, w, m, T_new)
            if new <= current:
                break
            step /= 2.0
        else:
            break
        done = abs(T_new - T) <= 1e-14 * T  # one more step would be round-off
        T, current = T_new, new
        if done:
            break
    return T
