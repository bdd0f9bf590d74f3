"""Figures that show the motion: the arm along its path, torque-speed, energy.

Notation
--------
``series`` as in ``trajectory.npz`` (:mod:`ecd_opt.plotting._cycle`): ``t``
[s] (M,), ``q`` [rad], ``dq`` [rad/s], ``tau`` [N m], ``joint_power`` [W]
(2 x M), ``ee`` [m] (2 x M). Shoulder at the origin, elbow at ``l1 (cos q1,
sin q1)``, end effector ``elbow + l2 (cos(q1 + q2), sin(q1 + q2))``; ``A``
and ``B`` the task points [m]; ``F_ext`` [N] the constant end-effector
force. The input energy ``E_in(t) = int_0^t sum_i ([P_i]^+ - rho [P_i]^-)
ds`` [J] with ``P_i`` a joint power and ``rho`` the regeneration share.
Every legend sits outside the data (right of the axes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from numpy.typing import ArrayLike, NDArray

__all__ = ["arm_points", "plot_arm_path", "plot_torque_speed", "plot_cumulative_energy",
           "plot_eta_vs_T", "cumulative_input_energy", "legend_outside"]

_FREE_STYLE = {"color": "tab:orange", "ls": "--", "lw": 1.2}


def legend_outside(ax: Axes, **kwargs: Any) -> Any:
    """A legend right of the axes, outside the data.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes whose handles are listed.
    **kwargs
        Passed to :meth:`matplotlib.axes.Axes.legend` (override placement).

    Returns
    -------
    matplotlib.legend.Legend
        The legend.
    """
    opts: dict[str, Any] = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0),
                            "borderaxespad": 0.0, "fontsize": "small", "frameon": False}
    opts.update(kwargs)
    return ax.legend(**opts)


def _ax(ax: Axes | None, size: tuple[float, float] = (7.0, 3.6)) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=size, layout="constrained")
    return ax


def arm_points(q: ArrayLike, l1: float, l2: float) -> NDArray[np.float64]:
    """Shoulder, elbow and end-effector positions [m] of joint angles ``q``.

    Parameters
    ----------
    q : array_like (2,) or (2, M)
        Joint angles [rad].
    l1, l2 : float
        Link lengths [m].

    Returns
    -------
    ndarray (3, 2) or (3, 2, M)
        Rows shoulder, elbow, end effector; columns x, y [m].
    """
    qq = np.asarray(q, dtype=float)
    q1, q12 = qq[0], qq[0] + qq[1]
    elbow = np.stack([l1 * np.cos(q1), l1 * np.sin(q1)])
    ee = elbow + np.stack([l2 * np.cos(q12), l2 * np.sin(q12)])
    return np.stack([np.zeros_like(elbow), elbow, ee])


def _arrow_along(ax: Axes, xy: NDArray[np.float64], k: int, color: str) -> None:
    n = xy.shape[1]
    a, b = xy[:, k], xy[:, (k + max(n // 50, 1)) % n]
    ax.annotate("", xy=(b[0], b[1]), xytext=(a[0], a[1]),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.5,
                            "mutation_scale": 14})


def plot_arm_path(
    series: Mapping[str, Any],
    A: Sequence[float],
    B: Sequence[float],
    *,
    l1: float,
    l2: float,
    force: Sequence[float] | None = None,
    free: Mapping[str, Any] | None = None,
    ghosts: int = 4,
    ax: Axes | None = None,
    label: str = "with ECD",
    tb_fraction: float = 0.5,
) -> Axes:
    """The end-effector path with the arm drawn at A, at B and at ghost poses.

    Arrows give the direction of travel (out A -> B and back), a red arrow
    at the end effector the external force, and the optimum without ECD
    (``free``) is overlaid dashed.

    Parameters
    ----------
    series : mapping
        Fine-grid series of the optimum (``t``, ``q``, ``ee``).
    A, B : pair of float
        Task points [m].
    l1, l2 : float
        Link lengths [m].
    force : pair of float, optional
        External end-effector force [N]; drawn at A, scaled to 0.3 m for the
        largest component.
    free : mapping, optional
        Series of the optimum without ECD, overlaid.
    ghosts : int
        Number of faint poses between A and B on the way out and back.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).
    label : str
        Name of the drawn motion in the legend.
    tb_fraction : float
        ``t_b / T``: the sample nearest ``t_b`` is drawn as the arm at B.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, ``x [m]`` and ``y [m]`` labelled, equal aspect.
    """
    ax = _ax(ax, (7.5, 5.5))
    q = np.atleast_2d(np.asarray(series["q"], dtype=float))
    ee = np.atleast_2d(np.asarray(series["ee"], dtype=float))
    M = q.shape[1]
    half = M // 2 if tb_fraction == 0.5 else min(max(int(round(tb_fraction * M)), 1), M - 1)
    ax.plot(ee[0, :half + 1], ee[1, :half + 1], color="tab:blue", lw=2,
            label=f"{label}: out A -> B")
    ax.plot(np.r_[ee[0, half:], ee[0, 0]], np.r_[ee[1, half:], ee[1, 0]], color="tab:cyan",
            lw=2, label=f"{label}: back B -> A")
    back = half + half // 2 if tb_fraction == 0.5 else (half + M) // 2
    for k, col in ((half // 2, "tab:blue"), (back, "tab:cyan")):
        _arrow_along(ax, ee, k, col)
    if free is not None:
        fe = np.atleast_2d(np.asarray(free["ee"], dtype=float))
        ax.plot(np.r_[fe[0], fe[0, 0]], np.r_[fe[1], fe[1, 0]], label="without ECD",
                **_FREE_STYLE)  # type: ignore[arg-type]
    idx = [int(round(x)) % M for x in np.linspace(0, M, 2 * (ghosts + 1), endpoint=False)]
    for j, k in enumerate(idx):
        pts = arm_points(q[:, k], l1, l2)
        if k in (0, half):
            continue
        ax.plot(pts[:, 0], pts[:, 1], "-", color="0.55", lw=2.5, alpha=0.3,
                label="ghost poses" if j == 1 else None)
    for k, col, name in ((0, "tab:green", "arm at A"), (half, "tab:red", "arm at B")):
        pts = arm_points(q[:, k], l1, l2)
        ax.plot(pts[:, 0], pts[:, 1], "o-", color=col, lw=3.5, ms=5, label=name)
    ax.plot([A[0]], [A[1]], "o", ms=10, mfc="none", mec="tab:green")
    ax.plot([B[0]], [B[1]], "s", ms=10, mfc="none", mec="tab:red")
    ax.annotate("A", (A[0], A[1]), xytext=(8, -12), textcoords="offset points")
    ax.annotate("B", (B[0], B[1]), xytext=(8, 4), textcoords="offset points")
    ax.plot([0.0], [0.0], "k^", ms=9, label="shoulder")
    if force is not None and np.any(np.asarray(force) != 0):
        f = np.asarray(force, dtype=float)
        d = 0.3 * f / float(np.max(np.abs(f)))
        ax.annotate("", xy=(A[0] + d[0], A[1] + d[1]), xytext=(A[0], A[1]),
                    arrowprops={"arrowstyle": "-|>", "color": "darkred", "lw": 2})
        ax.plot([A[0] + d[0]], [A[1] + d[1]], alpha=0.0)  # keep the arrow tip in view
        ax.plot([], [], color="darkred", lw=2,
                label=f"F_ext = ({f[0]:g}, {f[1]:g}) N")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("arm and end-effector path over one cycle")
    legend_outside(ax)
    return ax


def plot_torque_speed(
    series: Mapping[str, Any],
    joint: int,
    *,
    tau_max: Sequence[float] | None = None,
    speed_max: Sequence[float] | None = None,
    free: Mapping[str, Any] | None = None,
    ax: Axes | None = None,
    label: str = "with ECD",
) -> Axes:
    """Torque against speed of one joint over the cycle (the motor's operating curve).

    Parameters
    ----------
    series : mapping
        Fine-grid series (``dq``, ``tau``).
    joint : {0, 1}
        Which joint.
    tau_max, speed_max : pair of float, optional
        Limits [N m], [rad/s]; drawn as a dashed box when given.
    free : mapping, optional
        The optimum without ECD, overlaid dashed.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.
    label : str
        Name of the drawn motion in the legend.

    Returns
    -------
    matplotlib.axes.Axes
        ``speed [rad/s]`` against ``torque [N m]``.
    """
    ax = _ax(ax, (6.0, 4.0))
    j = int(joint)
    for s, name, style in ((series, label, {"color": "tab:blue", "lw": 1.8}),
                           (free, "without ECD", _FREE_STYLE)):
        if s is None:
            continue
        dq = np.atleast_2d(np.asarray(s["dq"], dtype=float))[j]
        tau = np.atleast_2d(np.asarray(s["tau"], dtype=float))[j]
        ax.plot(np.r_[dq, dq[0]], np.r_[tau, tau[0]], label=name, **style)  # type: ignore[arg-type]
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.axvline(0.0, color="0.7", lw=0.6)
    if tau_max is not None:
        for sgn in (1, -1):
            ax.axhline(sgn * tau_max[j], color="k", ls=":", lw=1.0,
                       label="torque limit" if sgn > 0 else None)
    if speed_max is not None:
        for sgn in (1, -1):
            ax.axvline(sgn * speed_max[j], color="k", ls="-.", lw=1.0,
                       label="speed limit" if sgn > 0 else None)
    ax.set_xlabel(f"speed dq{j + 1} [rad/s]")
    ax.set_ylabel(f"torque tau{j + 1} [N m]")
    ax.set_title(f"joint {j + 1}: torque against speed")
    legend_outside(ax)
    return ax


def cumulative_input_energy(t: ArrayLike, power: ArrayLike, *, regen: float = 0.0
                            ) -> NDArray[np.float64]:
    """Cumulative input energy over one period on equally spaced nodes [J].

    Parameters
    ----------
    t : array_like (M,)
        Equally spaced times over one period, ``t[0] = 0`` [s].
    power : array_like (2, M)
        Joint (or electrical) powers [W].
    regen : float
        Share ``rho`` of negative power recovered, in [0, 1].

    Returns
    -------
    ndarray (M + 1,)
        ``E_in`` at ``t`` and at the period's end (the periodic trapezoid
        rule's running sum; the last value is the cycle's ``E_in``).
    """
    tt = np.asarray(t, dtype=float)
    P = np.atleast_2d(np.asarray(power, dtype=float))
    dt = float(tt[1] - tt[0]) if tt.size > 1 else 0.0
    rate = (np.maximum(P, 0.0) - regen * np.maximum(-P, 0.0)).sum(axis=0)
    return np.concatenate([[0.0], np.cumsum(rate) * dt])


def plot_cumulative_energy(
    series: Mapping[str, Any],
    *,
    power_key: str = "joint_power",
    regen: float = 0.0,
    W_out: float | None = None,
    free: Mapping[str, Any] | None = None,
    ax: Axes | None = None,
    label: str = "with ECD",
) -> Axes:
    """Cumulative input energy ``E_in(t)`` [J] over one cycle.

    Parameters
    ----------
    series : mapping
        Fine-grid series (``t`` and ``power_key``).
    power_key : str
        ``"joint_power"`` (mechanical drive) or ``"electrical_power"``.
    regen : float
        Regeneration share ``rho`` (electrical drive).
    W_out : float, optional
        Useful work per cycle [J], drawn as a level (``eta`` is its ratio to
        the final value).
    free : mapping, optional
        The optimum without ECD, overlaid dashed.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.
    label : str
        Name of the drawn motion in the legend.

    Returns
    -------
    matplotlib.axes.Axes
        ``t [s]`` against ``input energy [J]``.
    """
    ax = _ax(ax)
    for s, name, style in ((series, label, {"color": "tab:blue", "lw": 1.8}),
                           (free, "without ECD", _FREE_STYLE)):
        if s is None:
            continue
        t = np.asarray(s["t"], dtype=float)
        E = cumulative_input_energy(t, s[power_key], regen=regen)
        tt = np.r_[t, t[-1] + (t[1] - t[0])]
        ax.plot(tt, E, label=f"{name}: E_in = {E[-1]:.4g} J", **style)  # type: ignore[arg-type]
    if W_out is not None:
        ax.axhline(W_out, color="tab:green", ls=":", label=f"W_out = {W_out:.4g} J")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("input energy [J]")
    ax.set_title("cumulative input energy over one cycle")
    legend_outside(ax)
    return ax


def plot_eta_vs_T(
    T: ArrayLike,
    eta: ArrayLike,
    *,
    T_opt: float | None = None,
    eta_opt: float | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Efficiency against the period, each point re-optimised over ``z``.

    Parameters
    ----------
    T, eta : array_like
        Fixed periods [s] and the best efficiency [-] at each (NaN where a
        solve failed).
    T_opt, eta_opt : float, optional
        The free-``T`` optimum, marked.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.

    Returns
    -------
    matplotlib.axes.Axes
        ``T [s]`` against ``eta [-]``.
    """
    ax = _ax(ax, (6.5, 3.8))
    ax.plot(np.asarray(T, dtype=float), np.asarray(eta, dtype=float), "o-",
            color="tab:blue", label="eta at fixed T (optimal z)")
    if T_opt is not None and eta_opt is not None:
        ax.plot([T_opt], [eta_opt], "*", ms=14, color="tab:red",
                label=f"optimum: T = {T_opt:.3g} s, eta = {eta_opt:.4g}")
    ax.set_xlabel("period T [s]")
    ax.set_ylabel("efficiency eta [-]")
    ax.set_title("efficiency along the optimum against the period")
    legend_outside(ax)
    return ax
