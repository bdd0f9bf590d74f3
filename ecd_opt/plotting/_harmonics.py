"""Figure of a harmonic continuation: ``eta`` against the harmonics, with the torque peaks.

Notation
--------
``m`` harmonics of the joint Fourier series; ``eta`` [-] the verified
(fine-grid) efficiency of the ECD optimum at each level, ``eta_free`` that of
the optimum without ECD (when solved); ``tau_peak`` [N m] the larger of the
two motor-torque peaks. A level whose answer is the level below's motion
(no solve of it verified better) is drawn open.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .._io import save_figure

__all__ = ["plot_harmonics", "write_harmonics_figure"]


def plot_harmonics(levels: Sequence[Mapping[str, Any]], ax: Any = None) -> Any:
    """``eta`` of each level against its harmonics, the peak torque on a second axis.

    Parameters
    ----------
    levels : sequence of mapping
        One row per level with the keys ``harmonics``, ``eta``, ``eta_free``
        (NaN when not solved), ``tau_peak`` (two values), ``held`` and
        ``nodes_tau_peak`` (NaN when none), as
        :meth:`ecd_opt.efficiency.continuation.Level.to_dict` writes them.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The ``eta`` axes (the torque axes is its twin).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    m = np.array([lv["harmonics"] for lv in levels], float)
    eta = np.array([lv["eta"] for lv in levels], float)
    free = np.array([_num(lv.get("eta_free")) for lv in levels], float)
    held = np.array([bool(lv.get("held", False)) for lv in levels])
    ax.plot(m, eta, "-", color="C0", label="eta with ECD")
    ax.scatter(m[~held], eta[~held], color="C0", zorder=3)
    if held.any():
        ax.scatter(m[held], eta[held], facecolors="none", edgecolors="C0", zorder=3,
                   label="level below held")
    if np.isfinite(free).any():
        ax.plot(m, free, "--", color="C1", label="eta without ECD")
    for mi, ei in zip(m, eta):
        ax.annotate(f"{ei:.6f}", (mi, ei), textcoords="offset points", xytext=(4, -12),
                    fontsize="small", color="C0")
    ax.set_xlabel("harmonics m")
    ax.set_ylabel("eta [-] (fine grid)")
    ax.set_xticks(m)
    ax.grid(True, alpha=0.3)
    tw = ax.twinx()
    peak = np.array([max(lv["tau_peak"]) for lv in levels], float)
    nodes = np.array([_num(lv.get("nodes_tau_peak")) for lv in levels], float)
    tw.plot(m, peak, ":", marker="s", color="C3", label="peak torque")
    if np.isfinite(nodes).any():
        tw.scatter(m, nodes, marker="x", color="C3", label="peak torque, best at the nodes")
    tw.set_ylabel("peak motor torque [N m]", color="C3")
    lines = ax.get_legend_handles_labels()
    more = tw.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="lower right", fontsize="small")
    ax.set_title("the optimum against the harmonics")
    return ax


def write_harmonics_figure(path: str | Path, levels: Sequence[Mapping[str, Any]]) -> Path:
    """Draw :func:`plot_harmonics` and save it to ``path`` (PNG, written atomically).

    Parameters
    ----------
    path : path-like
        Target ``.png``.
    levels : sequence of mapping
        The rows of :func:`plot_harmonics`.

    Returns
    -------
    Path
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    try:
        plot_harmonics(levels, ax=ax)
        return save_figure(fig, Path(path), dpi=90)
    finally:
        plt.close(fig)


def _num(x: Any) -> float:
    return float("nan") if x is None else float(x)
