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
it finds every zero crossing, also two or more inside one grid interval (a
short sign excursion), by bisecting intervals whose local parabola leaves
room for one, locates each by regula falsi and integrates each signed piece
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
        tiny = 4e-16 * np.maximum(np.abs(c), 1.0)
        stalled = np.abs(c - b) <= tiny  # the step rounds to nothing: b is as good as it gets
        flip = fc * fb < 0
        a = np.where(flip, b, a)
        fa = np.where(flip, fb, 0.5 * fa)
        b, fb = c, fc
        if np.all((fb == 0) | stalled | (np.abs(b - a) <= tiny)):
            break
    return b


def _parabola_safe(ya: NDArray[Any], ym: NDArray[Any], yb: NDArray[Any], margin: float
                   ) -> NDArray[np.bool_]:
    """True where the parabola through ``(-1, ya), (0, ym), (1, yb)`` explains the signs seen.

    With no sign change among the three values the parabola must not reach
    zero in ``[-1, 1]`` nor come within ``margin`` times its curvature term
    of it (a dip between the samples could hide two roots); with a sign
    change it has as many roots in ``[-1, 1]`` as sign changes, always.
    """
    slope, curv = 0.5 * (yb - ya), 0.5 * (ya + yb) - ym
    changes = (ya * ym < 0) | (ym * yb < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s_star = np.where(curv != 0, -slope / (2 * np.where(curv != 0, curv, 1.0)), 2.0)
        ext = ym + slope * s_star + curv * s_star**2
    inside = np.abs(s_star) < 1.0
    ref = np.where(ym != 0, ym, np.where(ya != 0, ya, yb))
    dips = inside & ((ext * ref <= 0) | (np.abs(ext) <= margin * np.abs(curv)))
    return changes | ~dips


def _sign_brackets(
    f: Callable[[NDArray[Any]], ArrayLike], t: NDArray[np.float64], y: NDArray[np.float64],
    depth: int, margin: float,
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Brackets ``(row, lo, hi)`` of every sign change of every row of ``f`` on ``[t0, t-1]``.

    Each grid interval is bisected while the parabola through its ends and
    midpoint does not explain the signs seen (:func:`_parabola_safe`), at
    most ``depth`` times; then every half with a sign change is one bracket.
    """
    n_rows = y.shape[0]
    rows = np.repeat(np.arange(n_rows), t.size - 1)
    a, b = np.tile(t[:-1], n_rows), np.tile(t[1:], n_rows)
    ya, yb = y[:, :-1].ravel(), y[:, 1:].ravel()
    out_r, out_lo, out_hi = [], [], []
    for level in range(depth + 1):
        if rows.size == 0:
            break
        m = 0.5 * (a + b)
        mu, inv = np.unique(m, return_inverse=True)  # rows share their midpoints
        ym = np.asarray(f(mu), dtype=np.float64)[rows, inv]
        done = _parabola_safe(ya, ym, yb, margin) | (level == depth)
        for lo, hi, flo, fhi in ((a, m, ya, ym), (m, b, ym, yb)):
            hit = done & (flo * fhi < 0)
            out_r.append(rows[hit])
            out_lo.append(lo[hit])
            out_hi.append(hi[hit])
        keep = ~done
        rows = np.concatenate([rows[keep], rows[keep]])
        a, b = np.concatenate([a[keep], m[keep]]), np.concatenate([m[keep], b[keep]])
        ya, yb = np.concatenate([ya[keep], ym[keep]]), np.concatenate([ym[keep], yb[keep]])
    return (np.concatenate(out_r).astype(np.intp), np.concatenate(out_lo),
            np.concatenate(out_hi))


def cycle_positive_integral_exact(
    f: Callable[[NDArray[Any]], ArrayLike],
    T: float,
    samples: int,
    *,
    gauss: int = 8,
    iterations: int = 50,
    depth: int = 12,
    margin: float = 1.0,
    intervals: bool = False,
) -> NDArray[np.float64]:
    """``oint [f_r(t)]^+ dt`` of each row ``r`` of smooth periodic ``f``, near machine precision.

    Every zero of each row is located, however many fall in one of the
    ``samples`` intervals: each interval is bisected while the parabola
    through its ends and midpoint leaves room for a sign change the samples
    do not show (a short excursion between two samples has two zeros), up to
    ``depth`` times (an excursion down to ``T / (samples 2^depth)`` long is
    resolved); each sign change is then located by safeguarded regula falsi
    (Illinois). Each row is integrated between consecutive zeros and grid
    points with ``gauss``-point Gauss-Legendre quadrature, keeping the
    positive pieces.

    Parameters
    ----------
    f : callable
        ``f(t)`` for a 1-D array ``t`` [s] returns an array ``(rows, len(t))``.
    T : float
        Period [s].
    samples : int
        Number of intervals of the grid.
    gauss : int
        Gauss-Legendre points per piece.
    iterations : int
        Largest number of Illinois steps per zero.
    depth : int
        Largest number of bisections of a grid interval.
    margin : float
        An interval is bisected when the parabola's extremum comes within
        ``margin`` times its curvature term of zero.
    intervals : bool
        Return the integral over each grid interval ``[t_k, t_k+1]`` instead,
        ``(rows, samples)`` (a running sum gives ``int_0^t [f_r]^+``; the
        pieces are those of the total).
    """
    t = np.arange(samples + 1, dtype=np.float64) * (T / samples)
    y = np.asarray(f(t), dtype=np.float64)
    n_rows = y.shape[0]
    r_idx, lo, hi = _sign_brackets(f, t, y, depth, margin)
    roots = _bracketed_roots(f, r_idx, lo, hi, iterations) if r_idx.size else lo
    piece_r, piece_a, piece_b, piece_s = [], [], [], []
    for r in range(n_rows):  # pieces of row r: between consecutive grid points and zeros
        knots = np.concatenate([t, roots[r_idx == r]])
        vals = np.concatenate([y[r], np.zeros(knots.size - t.size)])
        order = np.argsort(knots, kind="stable")
        knots, vals = knots[order], vals[order]
        # each piece has one sign: that of a grid end with f != 0 (found below otherwise)
        sign = np.where(vals[:-1] != 0, np.sign(vals[:-1]), np.sign(vals[1:]))
        keep = knots[1:] > knots[:-1]
        piece_r.append(np.full(int(keep.sum()), r))
        piece_a.append(knots[:-1][keep])
        piece_b.append(knots[1:][keep])
        piece_s.append(sign[keep])
    rows = np.concatenate(piece_r)
    a, b, sign = np.concatenate(piece_a), np.concatenate(piece_b), np.concatenate(piece_s)
    unknown = np.flatnonzero(sign == 0)  # between two zeros (or a zero and a zero node)
    if unknown.size:
        mid = 0.5 * (a[unknown] + b[unknown])
        sign[unknown] = np.sign(np.asarray(f(mid), dtype=np.float64)[rows[unknown],
                                                                     np.arange(unknown.size)])
    positive = sign > 0
    rows, a, b = rows[positive], a[positive], b[positive]
    xg, wg = np.polynomial.legendre.leggauss(gauss)
    half = 0.5 * (b - a)
    nodes = (0.5 * (a + b))[:, None] + half[:, None] * xg[None, :]
    # rows share most pieces (grid intervals without a zero): evaluate each time once
    tu, inv = np.unique(nodes.ravel(), return_inverse=True)
    vals = np.asarray(f(tu), dtype=np.float64)
    vals = vals[np.repeat(rows, gauss), inv].reshape(nodes.shape)
    piece = half * (vals @ wg)
    if intervals:  # each piece lies inside one grid interval (the grid points are knots)
        k = np.clip(np.searchsorted(t, 0.5 * (a + b), side="right") - 1, 0, samples - 1)
        out = np.zeros((n_rows, samples))
        np.add.at(out, (rows, k), np.maximum(piece, 0.0))
        return out
    return np.bincount(rows, weights=np.maximum(piece, 0.0), minlength=n_rows).astype(np.float64)
