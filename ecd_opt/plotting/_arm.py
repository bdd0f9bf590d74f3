"""Figures that show the motion: the arm along its path, torque-speed, energy.

Notation
--------
``series`` as in ``trajectory.npz`` (:mod:`ecd_opt.plotting._cycle`): ``t``
[s] (M,), ``q`` [rad], ``dq`` [rad/s], ``tau`` [N m], ``joint_power`` [W]
(n x M for ``n`` joints), ``ee`` [m] (2 x M). Shoulder (the base) at the
origin; with relative joint angles the end of link ``i`` is
``p_i = p_(i-1) + l_i (cos s_i, sin s_i)``, ``s_i = q_1 + ... + q_i``,
``p_0 = 0``: two links have the elbow at ``l1 (cos q1, sin q1)`` and the
end effector at ``elbow + l2 (cos(q1 + q2), sin(q1 + q2))``; ``A`` and
``B`` the task points [m]; ``F_ext`` [N] the constant end-effector
force. The input energy ``E_in(t)`` [J]: the series' ``input_energy`` (the
running integral of the drive's own input power ``input_power``, springs,
friction, rotor and bus included, whose value at ``T`` is the solve's
``E_in``) when it has one, else ``int_0^t sum_i ([P_i]^+ - rho [P_i]^-) ds``
with ``P_i`` the ``power_key`` rows and ``rho`` the regeneration share.
Every legend sits outside the data (right of the axes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..errors import InputError

__all__ = ["arm_points", "plot_arm_path", "plot_torque_speed", "plot_cumulative_energy",
           "plot_eta_vs_T", "cumulative_input_energy", "input_energy_of", "legend_outside",
           "link_lengths", "motor_torque"]

_FREE_STYLE = {"color": "tab:orange", "ls": "--", "lw": 1.2}
#: the motor torque counts as different from the link torque beyond this fraction of the
#: largest link torque (a drive with rotor inertia, friction or a spring)
_MOTOR_TORQUE_RTOL = 1e-12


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


def link_lengths(l1: float | None, l2: float | None, lengths: Sequence[float] | None,
                 joints: int) -> tuple[float, ...]:
    """The link lengths [m] of a drawing: ``(l1, l2)`` of two links or ``lengths`` of a chain.

    Parameters
    ----------
    l1, l2 : float or None
        The two-link arm's lengths [m] (both, or neither with ``lengths``).
    lengths : sequence of float or None
        One length per link [m] (any arm of 2 to 6 links).
    joints : int
        Rows of the joint angles drawn: the number of lengths needed.

    Returns
    -------
    tuple of float
        ``joints`` positive lengths [m].

    Raises
    ------
    InputError
        When both or neither are given, or their number differs from ``joints``.
    """
    if lengths is None:
        if l1 is None or l2 is None:
            raise InputError("lengths: give the link lengths, l1 and l2 (two links) or "
                             "lengths = (l_1, ..., l_n)")
        lengths = (l1, l2)
    elif l1 is not None or l2 is not None:
        raise InputError("lengths: give l1 and l2 (two links) or lengths, not both")
    if isinstance(lengths, (str, bytes)) or not isinstance(lengths, (Sequence, np.ndarray)):
        raise InputError(f"lengths must be a list of link lengths [m], got {v.show(lengths)}")
    if len(lengths) != joints:
        raise InputError(f"lengths: {len(lengths)} link lengths for joint angles of "
                         f"{joints} joints")
    return tuple(v.positive(f"lengths[{i}]", x) for i, x in enumerate(lengths))


def arm_points(q: ArrayLike, l1: float, l2: float, *more: float) -> NDArray[np.float64]:
    """Shoulder, every joint and end-effector positions [m] of joint angles ``q``.

    Parameters
    ----------
    q : array_like (n,) or (n, M)
        Relative joint angles [rad] of ``n`` joints.
    l1, l2, *more : float
        Link lengths [m], one per joint (``arm_points(q, l1, l2)`` for two links,
        ``arm_points(q, l1, l2, l3)`` for three...).

    Returns
    -------
    ndarray (n + 1, 2) or (n + 1, 2, M)
        Rows shoulder, joints 2..n, end effector; columns x, y [m] (two links:
        shoulder, elbow, end effector).
    """
    qq = np.asarray(q, dtype=float)
    lengths = (l1, l2, *more)
    if qq.shape[0] != len(lengths):
        raise InputError(f"q: {qq.shape[0]} joint angles for {len(lengths)} link lengths")
    angle = qq[0]
    point = np.stack([lengths[0] * np.cos(angle), lengths[0] * np.sin(angle)])
    points = [np.zeros_like(point), point]
    for i in range(1, len(lengths)):
        angle = angle + qq[i]
        point = point + np.stack([lengths[i] * np.cos(angle), lengths[i] * np.sin(angle)])
        points.append(point)
    return np.stack(points)


def motor_torque(series: Mapping[str, Any]) -> NDArray[np.float64] | None:
    """The series' motor torque ``tau_m`` (n x M) [N m] where it differs from the link torque
    ``tau``, else ``None`` (no ``motor_torque``, or a drive without rotor inertia, friction
    and spring: the two are the same)."""
    if "motor_torque" not in series:
        return None
    tau = np.atleast_2d(np.asarray(series["tau"], dtype=float))
    motor = np.atleast_2d(np.asarray(series["motor_torque"], dtype=float))
    scale = float(np.max(np.abs(tau), initial=0.0))
    if motor.shape != tau.shape or float(np.max(np.abs(motor - tau), initial=0.0)) <= (
            _MOTOR_TORQUE_RTOL * scale):
        return None
    return motor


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
    l1: float | None = None,
    l2: float | None = None,
    force: Sequence[float] | None = None,
    free: Mapping[str, Any] | None = None,
    ghosts: int = 4,
    ax: Axes | None = None,
    label: str = "with ECD",
    tb_fraction: float = 0.5,
    lengths: Sequence[float] | None = None,
) -> Axes:
    """The end-effector path with the arm drawn at A, at B and at ghost poses.

    The arm is drawn whole: the shoulder, every joint and the end effector
    (``n + 1`` points per pose for ``n`` links). Arrows give the direction
    of travel (out A -> B and back), a red arrow at the end effector the
    external force, and the optimum without ECD (``free``) is overlaid dashed.

    Parameters
    ----------
    series : mapping
        Fine-grid series of the optimum (``t``, ``q``, ``ee``).
    A, B : pair of float
        Task points [m].
    l1, l2 : float, optional
        Link lengths [m] of two links.
    lengths : sequence of float, optional
        Instead of ``l1``, ``l2``: one length per link [m] (a chain of ``n`` links).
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
    q = np.atleast_2d(np.asarray(series["q"], dtype=float))
    links = link_lengths(l1, l2, lengths, q.shape[0])
    ax = _ax(ax, (7.5, 5.5))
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
        pts = arm_points(q[:, k], *links)
        if k in (0, half):
            continue
        ax.plot(pts[:, 0], pts[:, 1], "-", color="0.55", lw=2.5, alpha=0.3,
                label="ghost poses" if j == 1 else None)
    for k, col, name in ((0, "tab:green", "arm at A"), (half, "tab:red", "arm at B")):
        pts = arm_points(q[:, k], *links)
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

    The torque is the motor torque ``tau_m`` (``motor_torque``, which the torque
    limit bounds) where the series has one that differs from the link torque
    ``tau``, else ``tau``.

    Parameters
    ----------
    series : mapping
        Fine-grid series (``dq``, ``tau``, optionally ``motor_torque``).
    joint : int
        Which joint, from 0.
    tau_max, speed_max : sequence of float, optional
        Limits [N m], [rad/s], one per joint; drawn as a dashed box when given.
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
    motor = motor_torque(series) is not None
    for s, name, style in ((series, label, {"color": "tab:blue", "lw": 1.8}),
                           (free, "without ECD", _FREE_STYLE)):
        if s is None:
            continue
        dq = np.atleast_2d(np.asarray(s["dq"], dtype=float))[j]
        key = "motor_torque" if motor and "motor_torque" in s else "tau"
        tau = np.atleast_2d(np.asarray(s[key], dtype=float))[j]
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
    ax.set_ylabel(f"motor torque tau_m{j + 1} [N m]" if motor else f"torque tau{j + 1} [N m]")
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
    power : array_like (n, M)
        Joint (or electrical) powers [W] of the ``n`` joints.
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


def input_energy_of(series: Mapping[str, Any], *, power_key: str = "joint_power",
                    regen: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The times [s] and running input energy [J] that ``input_energy`` draws.

    Parameters
    ----------
    series : mapping
        Fine-grid series (``t``, and ``input_energy`` or ``power_key``).
    power_key : str
        Without ``input_energy``: the power rows integrated.
    regen : float
        Without ``input_energy``: the regeneration share ``rho``.

    Returns
    -------
    tuple of ndarray
        ``(t, E)``, each ``(M + 1,)``: the samples and ``T``; the series'
        ``input_energy`` when it has one (the drive's own input power,
        integrated exactly: its last value is the solve's ``E_in``), else
        :func:`cumulative_input_energy` of ``series[power_key]``.
    """
    t = np.asarray(series["t"], dtype=float)
    tt = np.r_[t, t[-1] + (t[1] - t[0])]
    if "input_energy" in series and series["input_energy"] is not None:
        return tt, np.asarray(series["input_energy"], dtype=float)
    return tt, cumulative_input_energy(t, series[power_key], regen=regen)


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
    """Cumulative input energy ``E_in(t)`` [J] over one cycle (:func:`input_energy_of`).

    Parameters
    ----------
    series : mapping
        Fine-grid series (``t`` and ``input_energy``, or ``power_key``).
    power_key : str
        Without ``input_energy``: ``"joint_power"`` (mechanical drive) or
        ``"electrical_power"``.
    regen : float
        Without ``input_energy``: the regeneration share ``rho`` (electrical drive).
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
        ``t [s]`` against ``input energy [J]``; its first line holds the drawn data
        of ``series`` (``get_xydata()``: :func:`input_energy_of`), the second those of
        ``free``.
    """
    ax = _ax(ax)
    for s, name, style in ((series, label, {"color": "tab:blue", "lw": 1.8}),
                           (free, "without ECD", _FREE_STYLE)):
        if s is None:
            continue
        tt, E = input_energy_of(s, power_key=power_key, regen=regen)
        ax.plot(tt, E, label=f"{name}: E_in = {E[-1]:.4g} J", **style)  # type: ignore[arg-type]
    if W_out is not None:
        ax.axhline(W_out, color="tab:green", ls=":", label=f"W_out = {W_out:.4g} J")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("input energy [J]")
    ax.set_title("cumulative input energy of the drive over one cycle")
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
    # a flat valley's ticks differ in the 6th digit: full values, no offset text over the title
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    ax.set_title("efficiency along the optimum against the period")
    legend_outside(ax)
    return ax
