"""Figures of one optimal cycle: joint motion, torques, powers, energies, path.

Notation
--------
``series`` is a mapping of fine-grid time series over one period, as in
``trajectory.npz`` of ``ecd-opt solve``: ``t`` [s] (M,), ``q`` [rad],
``dq`` [rad/s], ``tau`` [N m], ``joint_power`` [W] (each 2 x M), ``E1``,
``E2`` [J] and ``phi12`` [W] (M,), ``ee`` [m] (2 x M). ``[P]^+`` is the
positive part of a joint power (what the motors pay for without
regeneration).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .._io import save_figure

__all__ = ["plot_joint_angles", "plot_joint_speeds", "plot_torques", "plot_joint_powers",
           "plot_energies", "plot_ee_path", "cycle_figures", "write_cycle_figures"]

_JOINTS = ("joint 1", "joint 2")


def _ax(ax: Axes | None) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3.2))
    return ax


def _rows(series: Mapping[str, Any], key: str) -> np.ndarray:
    return np.atleast_2d(np.asarray(series[key], dtype=float))


def plot_joint_angles(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Joint angles ``q_i(t)`` [rad] over one cycle."""
    ax = _ax(ax)
    t, q = np.asarray(series["t"]), _rows(series, "q")
    for i in range(q.shape[0]):
        ax.plot(t, q[i], label=f"q{i + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("angle [rad]")
    ax.legend(loc="best")
    ax.set_title("joint angles")
    return ax


def plot_joint_speeds(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Joint speeds ``dq_i(t)`` [rad/s] over one cycle."""
    ax = _ax(ax)
    t, dq = np.asarray(series["t"]), _rows(series, "dq")
    for i in range(dq.shape[0]):
        ax.plot(t, dq[i], label=f"dq{i + 1}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed [rad/s]")
    ax.legend(loc="best")
    ax.set_title("joint speeds")
    return ax


def plot_torques(series: Mapping[str, Any], ax: Axes | None = None,
                 tau_max: Sequence[float] | None = None) -> Axes:
    """Joint torques ``tau_i(t)`` [N m]; dashed limits when ``tau_max`` is given."""
    ax = _ax(ax)
    t, tau = np.asarray(series["t"]), _rows(series, "tau")
    for i in range(tau.shape[0]):
        (line,) = ax.plot(t, tau[i], label=f"tau{i + 1}")
        if tau_max is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * tau_max[i], color=line.get_color(), ls="--", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque [N m]")
    ax.legend(loc="best")
    ax.set_title("joint torques")
    return ax


def plot_joint_powers(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Joint powers ``tau_i dq_i`` [W] with their positive parts ``[P]^+`` shaded."""
    ax = _ax(ax)
    t, P = np.asarray(series["t"]), _rows(series, "joint_power")
    for i in range(P.shape[0]):
        (line,) = ax.plot(t, P[i], label=f"P{i + 1} = tau{i + 1} dq{i + 1}")
        ax.fill_between(t, 0.0, P[i], where=P[i] > 0, color=line.get_color(), alpha=0.25,
                        interpolate=True, label=f"[P{i + 1}]+")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("power [W]")
    ax.legend(loc="best", fontsize="small")
    ax.set_title("joint powers (shaded: positive part, paid by the motors)")
    return ax


def plot_energies(series: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Link energies ``E1, E2`` [J] and, on a twin axis, ``phi12(t)`` [W]."""
    ax = _ax(ax)
    t = np.asarray(series["t"])
    ax.plot(t, np.ravel(series["E1"]), label="E1")
    ax.plot(t, np.ravel(series["E2"]), label="E2")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("energy [J]")
    ax2 = ax.twinx()
    phi = np.ravel(series["phi12"])
    ax2.plot(t, phi, color="tab:red", lw=1.0, label="phi12")
    ax2.axhline(float(np.mean(phi)), color="tab:red", ls=":", lw=1.0, label="avg(phi12)")
    ax2.set_ylabel("phi12 [W]", color="tab:red")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="best", fontsize="small")
    ax.set_title("link energies and inter-link power")
    return ax


def plot_ee_path(series: Mapping[str, Any], A: Sequence[float], B: Sequence[float],
                 ax: Axes | None = None) -> Axes:
    """End-effector path [m] over one cycle, with the task points A and B."""
    ax = _ax(ax)
    ee = _rows(series, "ee")
    ax.plot(ee[0], ee[1], label="end effector")
    ax.plot([A[0]], [A[1]], "o", color="tab:green", label="A")
    ax.plot([B[0]], [B[1]], "s", color="tab:red", label="B")
    ax.plot([0.0], [0.0], "k+", label="shoulder")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize="small")
    ax.set_title("end-effector path")
    return ax


def cycle_figures(series: Mapping[str, Any], A: Sequence[float], B: Sequence[float],
                  tau_max: Sequence[float] | None = None) -> dict[str, Figure]:
    """All cycle figures by file stem: ``joints``, ``torques``, ``powers``,
    ``energies``, ``path``."""
    figs: dict[str, Figure] = {}
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True)
    plot_joint_angles(series, a1)
    plot_joint_speeds(series, a2)
    a1.set_xlabel("")
    figs["joints"] = fig
    for name, draw in (("torques", lambda ax: plot_torques(series, ax, tau_max)),
                       ("powers", lambda ax: plot_joint_powers(series, ax)),
                       ("energies", lambda ax: plot_energies(series, ax)),
                       ("path", lambda ax: plot_ee_path(series, A, B, ax))):
        fig, ax = plt.subplots(figsize=(6, 3.6) if name != "path" else (5, 5))
        draw(ax)
        figs[name] = fig
    for fig in figs.values():
        fig.tight_layout()
    return figs


def write_cycle_figures(out_dir: str | os.PathLike[str], series: Mapping[str, Any],
                        A: Sequence[float], B: Sequence[float],
                        tau_max: Sequence[float] | None = None, *, dpi: int = 90) -> list[Path]:
    """Save :func:`cycle_figures` as ``<stem>.png`` in ``out_dir`` (atomically) and close them."""
    paths = []
    for name, fig in cycle_figures(series, A, B, tau_max).items():
        try:
            paths.append(save_figure(fig, Path(out_dir) / f"{name}.png", dpi=dpi))
        finally:
            plt.close(fig)
    return paths
