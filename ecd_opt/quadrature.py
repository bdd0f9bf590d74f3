"""Numerical integration over one period, independent of CasADi.

Notation
--------
Samples ``y[..., k] = y(t_k)`` at ``t_k = k T / M``, ``k = 0..M-1`` of a
``T``-periodic function. ``oint y dt`` is the integral over one period.

:func:`cycle_integral` is the periodic trapezoid rule (spectral for smooth
integrands). :func:`cycle_positive_integral` integrates ``[y]^+`` exactly
for the piecewise-linear interpolant of the samples, splitting each
interval at its zero crossing, which removes the ``O(h)`` kink error of
``max(y, 0)`` sampled at the nodes and leaves ``O(h^2)``. These are the
fine-grid references the NLP answers are verified against.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["cycle_integral", "cycle_positive_integral"]


def cycle_integral(y: ArrayLike, T: float) -> NDArray[np.float64]:
    """Periodic trapezoid rule ``oint y dt`` over the last axis."""
    y = np.asarray(y, dtype=float)
    return T * y.mean(axis=-1)


def cycle_positive_integral(y: ArrayLike, T: float) -> NDArray[np.float64]:
    """``oint [y]^+ dt`` of the periodic piecewise-linear interpolant (last axis)."""
    y = np.asarray(y, dtype=float)
    h = T / y.shape[-1]
    y0, y1 = y, np.roll(y, -1, axis=-1)
    both = np.where((y0 >= 0) & (y1 >= 0), 0.5 * (y0 + y1), 0.0)
    mixed = (y0 * y1) < 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ypos = np.maximum(y0, y1)
        part = np.where(mixed, 0.5 * ypos**2 / (np.abs(y0) + np.abs(y1)), 0.0)
    return h * (both + part).sum(axis=-1)
