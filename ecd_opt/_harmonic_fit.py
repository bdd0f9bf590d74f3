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

#: most samples of the grid search (evenly thinned; the refinement uses all)
SEARCH_SAMPLES = 2000
#: grid minima refined by Gauss-Newton
CANDIDATES = 3


def bic_table(tau: NDArray[np.float64], Q: NDArray[np.float64], T: float, dt: float,
               floor: NDArray[np.float64], ms: Iterable[int]) -> list[tuple[int, float]]:
    """``(m, BIC(T, m))`` for each ``m`` (module docstring)."""
    K = tau.size
    out = []
    for m in ms:
        if 2 * m + 1 > min(K - 1, T / dt):
            raise InputError(f"harmonics: {m} harmonics need at least {2 * m + 1} samples per "
                             f"period and more in all; there are {T / dt:.3g} per period, "
                             f"{K} in all")
        rss = fit(tau, Q, m, T)[1]
        out.append((m, float(K * np.sum(np.log(np.maximum(rss / K, floor)))
                             + Q.shape[0] * (2 * m + 1) * math.log(K))))
    return out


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
    coef, *_ = np.linalg.lstsq(B0, Q.T, rcond=None)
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
                lo: float, hi: float, m: int, span: float) -> list[float]:
    """The best local minima of the variance-weighted residual over a frequency grid."""
    stride = max(1, tau.size // SEARCH_SAMPLES)
    ts, Qs = tau[::stride], Q[:, ::stride]
    df = 1.0 / (4 * m * span)
    freqs = np.arange(1.0 / hi, 1.0 / lo + df, df)
    qq = np.sum(Qs**2, axis=1)
    score = np.empty(freqs.size)
    for k, fr in enumerate(freqs):  # normal equations: 2m + 1 unknowns, enough for a grid
        B0 = rows(m, 2.0 * np.pi * fr * ts)[0]
        P = B0.T @ Qs.T
        try:
            x = np.linalg.solve(B0.T @ B0, P)
        except np.linalg.LinAlgError:
            score[k] = np.inf
            continue
        score[k] = float(np.dot(w, qq - np.sum(P * x, axis=0)))
    inner = [k for k in range(freqs.size)
             if (k == 0 or score[k] <= score[k - 1]) and
             (k == freqs.size - 1 or score[k] <= score[k + 1])]
    inner.sort(key=lambda k: score[k])
    out: list[float] = []
    for k in inner[:CANDIDATES]:
        T = refine_period(tau, Q, w, m, 1.0 / freqs[k], lo, hi)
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
        for _ in range(12):  # backtrack until the residual does not grow
            T_new = float(np.clip(T + step, lo, hi))
            new = score(tau, Q, w, m, T_new)
            if new <= current:
                break
            step /= 2.0
        else:
            break
        done = abs(T_new - T) <= 4e-16 * T
        T, current = T_new, new
        if done:
            break
    return T
