"""Figure of the landscape of local optima of the efficiency NLP.

Notation
--------
``eta`` [-] fine-grid efficiency and ``T`` [s] period of each distinct local
optimum (:class:`ecd_opt.efficiency.landscape.LocalOptimum`), with and
without the ECD constraints; the marker size grows with the number of starts
that reached the optimum, open markers are optima that failed the fine-grid
check, a cross marks an elbow flip (the arm passes straight).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .._io import save_figure

__all__ = ["plot_landscape", "write_landscape_figure"]


def plot_landscape(with_ecd: Sequence[Mapping[str, Any]],
                   without_ecd: Sequence[Mapping[str, Any]] = (), ax: Any = None) -> Any:
    """``eta`` of each distinct local optimum against its ``T``, with and without ECD.

    Parameters
    ----------
    with_ecd, without_ecd : sequence of mapping
        The distinct local optima of the two solves, one row each with the
        keys ``T``, ``eta``, ``count``, ``verified`` and ``elbow_flip``
        (:meth:`ecd_opt.efficiency.landscape.LocalOptimum.to_dict`).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    for opts, label, color in ((with_ecd, "with ECD", "C0"),
                               (without_ecd, "without ECD", "C1")):
        if not opts:
            continue
        T = np.array([o["T"] for o in opts], float)
        eta = np.array([o["eta"] for o in opts], float)
        size = 30 + 20 * np.sqrt([o["count"] for o in opts])
        ok = np.array([o["verified"] for o in opts], bool)
        ax.scatter(T[ok], eta[ok], s=size[ok], color=color, label=label, alpha=0.8)
        if (~ok).any():
            ax.scatter(T[~ok], eta[~ok], s=size[~ok], facecolors="none", edgecolors=color,
                       label=f"{label} (not verified)")
        flip = np.array([o["elbow_flip"] for o in opts], bool)
        if flip.any():
            ax.scatter(T[flip], eta[flip], marker="x", color="k", s=20)
        best = int(np.argmax(np.where(ok, eta, -np.inf))) if ok.any() else None
        if best is not None:
            ax.annotate(f"{eta[best]:.4g}", (T[best], eta[best]), textcoords="offset points",
                        xytext=(6, 6), color=color)
    ax.set_xlabel("T [s]")
    ax.set_ylabel("eta [-]")
    ax.set_title("distinct local optima (x: elbow flip)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def write_landscape_figure(path: str | Path, with_ecd: Sequence[Mapping[str, Any]],
                           without_ecd: Sequence[Mapping[str, Any]] = ()) -> Path:
    """Draw :func:`plot_landscape` and save it to ``path`` (PNG, written atomically).

    Parameters
    ----------
    path : path-like
        Target ``.png``.
    with_ecd, without_ecd : sequence of mapping
        The rows of :func:`plot_landscape`.

    Returns
    -------
    Path
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    try:
        plot_landscape(with_ecd, without_ecd, ax=ax)
        return save_figure(fig, Path(path), dpi=90)
    finally:
        plt.close(fig)
