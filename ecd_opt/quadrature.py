"""Numerical integration over one period, independent of CasADi.

Notation
--------
Samples ``y[..., k] = y(t_k)`` at ``t_k = k T / M``, ``k = 0..M-1`` of a
``T``-periodic function. ``oint y dt`` is the integral over one period.

:func:`cycle_integral` is the periodic trapezoid rule (spectral for smooth
integrands). :func:`cycle_positive_integral` integrates ``[y]^+`` exactly
for the piecewise-linear interpolant of the samples, splitting each
interval at its zero crossing, which removes the ``O(h)`` kink error of
``max(y, 0)`` sampled at the nodes and leaves ``O(h^2)``.
:func:`cycle_positive_integral_exact` needs the function itself, not samples:
it locates every zero crossing within its bracket and integrates each signed piece
by Gauss-Legendre quadrature, which is accurate to near machine precision for
smooth integrands. It is the reference the reported ``E_in`` comes from.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["cycle_integral", "cycle_positive_integral", "cycle_positive_integral_exact"]


def cycle_integral(y: ArrayLike, T: float) -> NDArray[np.float64]:
    """Periodic trapezoid rule ``oint y dt`` over the last axis."""
    y = np.asarray(y, dtype=np.float64)
    return T * y.mean(axis=-1)


def cycle_positive_integral(y: ArrayLike, T: float) -> NDArray[np.float64]:
    """``oint [y]^+ dt`` of the periodic piecewise-linear interpolant (last axis)."""
    y = np.asarray(y, dtype=np.float64)
    h = T / y.shape[-1]
    y0, y1 = y, np.roll(y, -1, axis=-1)
    both = np.where((y0 >= 0) & (y1 >= 0), 0.5 * (y0 + y1), 0.0)
    mixed = (y0 * y1) < 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ypos = np.maximum(y0, y1)
        part = np.where(mixed, 0.5 * ypos**2 / (np.abs(y0) + np.abs(y1)), 0.0)
    return h * (both + part).sum(axis=-1)


def _bracketed_roots(
    f: Callable[[NDArray[Any]], ArrayLike],
    rows: NDArray[np.intp], lo: NDArray[Any], hi: NDArray[Any], iterations: int,
) -> NDArray[np.float64]:
    """Vectorised Illinois (safeguarded regula falsi) root of row ``rows[k]`` on ``[lo, hi]``.

    The bracket always contains the root; convergence is superlinear, so a
    few tens of iterations reach machine precision from any grid interval.
    """
    k = np.arange(rows.size)
    a, b = lo.astype(np.float64), hi.astype(np.float64)
    fa = np.asarray(f(a), dtype=np.float64)[rows, k]
    fb = np.asarray(f(b), dtype=np.float64)[rows, k]
    for _ in range(iterations):
        denom = fb - fa
        c = np.where(denom != 0, (a * fb - b * fa) / np.where(denom != 0, denom, 1.0), b)
        c = np.clip(c, np.minimum(a, b), np.maximum(a, b))
        fc = np.asarray(f(c), dtype=np.float64)[rows, k]
        flip = fc * fb < 0
        a = np.where(flip, b, a)
        fa = np.where(flip, fb, 0.5 * fa)
        b, fb = c, fc
        if np.all((fb == 0) | (np.abs(b - a) <= 4e-16 * np.maximum(np.abs(b), 1.0))):
            break
    return b


def cycle_positive_integral_exact(
    f: Callable[[NDArray[Any]], ArrayLike],
    T: float,
    samples: int,
    *,
    gauss: int = 8,
    iterations: int = 50,
) -> NDArray[np.float64]:
    """``oint [f_r(t)]^+ dt`` of each row ``r`` of smooth periodic ``f``, near machine precision.

    The period is cut into ``samples`` intervals; each sign change of a row is
    located by safeguarded regula falsi (Illinois), and ``f`` is integrated on both sides of it with
    ``gauss``-point Gauss-Legendre quadrature, keeping the positive side. This
    assumes at most one zero of each row per interval (choose ``samples``
    well above the number of zeros).

    Parameters
    ----------
    f : callable
        ``f(t)`` for a 1-D array ``t`` [s] returns an array ``(rows, len(t))``.
    T : float
        Period [s].
    samples : int
        Number of intervals.
    """
    t = np.arange(samples + 1) * (T / samples)
    y = np.asarray(f(t), dtype=np.float64)
    n_rows = y.shape[0]
    y0, y1 = y[:, :-1], y[:, 1:]
    split = np.broadcast_to(t[1:], y0.shape).copy()
    r_idx, i_idx = np.nonzero(y0 * y1 < 0)
    if r_idx.size:
        split[r_idx, i_idx] = _bracketed_roots(f, r_idx, t[i_idx], t[i_idx + 1], iterations)
    # the positive pieces: whole intervals with both ends >= 0 (not both zero), and the
    # positive side of each interval with a zero crossing
    whole_r, whole_i = np.nonzero((y0 >= 0) & (y1 >= 0) & ((y0 > 0) | (y1 > 0)))
    left = y0[r_idx, i_idx] > 0  # crossing from + to -: the positive side is on the left
    rows = np.concatenate([whole_r, r_idx])
    a = np.concatenate([t[whole_i], np.where(left, t[i_idx], split[r_idx, i_idx])])
    b = np.concatenate([t[whole_i + 1], np.where(left, split[r_idx, i_idx], t[i_idx + 1])])
    xg, wg = np.polynomial.legendre.leggauss(gauss)
    half = 0.5 * (b - a)
    nodes = (0.5 * (a + b))[:, None] + half[:, None] * xg[None, :]
    vals = np.asarray(f(nodes.ravel()), dtype=np.float64)
    vals = vals[np.repeat(rows, gauss), np.arange(nodes.size)].reshape(nodes.shape)
    return np.bincount(rows, weights=half * (vals @ wg), minlength=n_rows).astype(np.float64)
