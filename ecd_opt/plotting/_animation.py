"""Animated stick figure of one cycle (GIF through Pillow).

Notation
--------
``q`` [rad] (2 x M) joint angles sampled over one period at times ``t``
[s]; ``l1``, ``l2`` [m] link lengths; shoulder at the origin, elbow at
``l1 (cos q1, sin q1)``, end effector ``elbow + l2 (cos(q1+q2), sin(q1+q2))``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from .._io import atomic_path

__all__ = ["animate_cycle", "save_gif", "write_cycle_gif"]


def animate_cycle(
    t: ArrayLike,
    q: ArrayLike,
    l1: float,
    l2: float,
    A: Sequence[float],
    B: Sequence[float],
    *,
    frames: int = 40,
    interval_ms: float | None = None,
    ax: Axes | None = None,
) -> FuncAnimation:
    """A stick-figure animation of the arm over one cycle.

    Parameters
    ----------
    t, q : array_like
        Times [s] (M,) and joint angles [rad] (2, M) of one period.
    l1, l2 : float
        Link lengths [m].
    A, B : pair of float
        Task points [m], drawn as markers.
    frames : int
        Number of frames (samples picked evenly from the M).
    interval_ms : float, optional
        Delay between frames [ms]; default real time.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new 4 x 4 in figure).

    Returns
    -------
    matplotlib.animation.FuncAnimation
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    idx = np.linspace(0, t.size, frames, endpoint=False).astype(int)
    q1, q2 = q[0, idx], q[1, idx]
    elbow = np.stack([l1 * np.cos(q1), l1 * np.sin(q1)])
    ee = elbow + np.stack([l2 * np.cos(q1 + q2), l2 * np.sin(q1 + q2)])
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 4))
    parent = ax.figure
    fig = parent if isinstance(parent, Figure) else parent.figure  # root of a sub-figure
    r = 1.05 * (l1 + l2)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.plot(ee[0], ee[1], color="0.75", lw=0.8)
    ax.plot([A[0]], [A[1]], "o", color="tab:green")
    ax.plot([B[0]], [B[1]], "s", color="tab:red")
    (arm,) = ax.plot([], [], "o-", color="tab:blue", lw=3)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes)
    period = float(t[-1] + (t[1] - t[0])) if t.size > 1 else 1.0

    def draw(k: int) -> tuple[Any, ...]:
        arm.set_data([0.0, elbow[0, k], ee[0, k]], [0.0, elbow[1, k], ee[1, k]])
        label.set_text(f"t = {t[idx[k]]:.2f} s")
        return arm, label

    delay = 1000.0 * period / frames if interval_ms is None else interval_ms
    return FuncAnimation(fig, draw, frames=frames, interval=delay, blit=True)


def save_gif(anim: FuncAnimation, path: str | os.PathLike[str], *, fps: int = 10,
             dpi: int = 60) -> Path:
    """Write the animation as a GIF atomically (temp file renamed into place)."""
    with atomic_path(path, suffix=".gif") as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps), dpi=dpi)
    return Path(path)


def write_cycle_gif(
    path: str | os.PathLike[str],
    t: ArrayLike,
    q: ArrayLike,
    l1: float,
    l2: float,
    A: Sequence[float],
    B: Sequence[float],
    *,
    frames: int = 40,
    dpi: int = 60,
) -> Path:
    """Animate one cycle (:func:`animate_cycle`) and save it as a GIF, closing the figure.

    The GIF plays the cycle in real time, capped to 2 to 25 frames per second.
    """
    fig, ax = plt.subplots(figsize=(4, 4))
    anim = animate_cycle(t, q, l1, l2, A, B, frames=frames, ax=ax)
    tt = np.asarray(t, dtype=float)
    period = float(tt[-1] + (tt[1] - tt[0])) if tt.size > 1 else 1.0
    fps = int(np.clip(round(frames / period), 2, 25))
    try:
        return save_gif(anim, path, fps=fps, dpi=dpi)
    finally:
        plt.close(fig)
