"""Why a torque or speed limit made the efficiency NLP fail: the peaks without it.

Notation
--------
``tau_max`` [N m] and ``speed_max`` [rad/s] the per-joint limits of
``[solve]``; the torque limit bounds the motor torque ``tau_m`` (the
rigid-body torque plus the drive terms: rotor inertia, friction, spring;
:mod:`ecd_opt.actuator`). ``peak_tau_i = max_t |tau_m,i(t)|`` and
``peak_dq_i = max_t |dq_i(t)|`` on the fine grid of the optimum solved
without any limit. A limit below the matching peak is what the diagnosis
names. The Coulomb friction ``c_i tanh(dq_i / v_s)`` (``[drive] coulomb``,
``v_s``) is named first when it alone needs more than ``tau_max_i``: a cycle
``A -> B -> A`` of period ``T <= T_max`` moves joint ``i`` by ``2 |qB_i -
qA_i|``, so its fastest instant has ``|dq_i| >= 2 |qB_i - qA_i| / T_max``
and the friction there is at least ``friction_floor_i = c_i tanh(2 |qB_i -
qA_i| / (T_max v_s))``; above the limit (say ``c = 1e6`` N m against a
limit of tens of N m) the limit, not the arm, makes every motion infeasible.
A chain of ``n`` links has ``n`` joints; with free postures (no ``qA``,
``qB`` in the task) the joints' travel is not known before the solve, and no
friction floor is stated.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..config.core import Config
from ..errors import ConvergenceWarning
from .postures import free_postures
from .problem import EfficiencyProblem, EfficiencyResult

__all__ = ["LimitDiagnosis", "diagnose_limits", "friction_floor"]


@dataclass(frozen=True)
class LimitDiagnosis:
    """Peaks of the optimum without limits against the configured limits.

    Attributes
    ----------
    success : bool
        The optimum without limits was verified.
    peak_tau : ndarray (n,)
        ``max |tau_i|`` of that optimum [N m].
    peak_speed : ndarray (n,)
        ``max |dq_i|`` of that optimum [rad/s].
    tau_max, speed_max : tuple of float or None
        The configured limits.
    eta : float
        Its efficiency [-].
    friction_floor : tuple of float
        The least Coulomb friction torque per joint at the fastest instant of
        any admissible cycle [N m] (see the module docstring).
    """

    success: bool
    peak_tau: NDArray[np.float64]
    peak_speed: NDArray[np.float64]
    tau_max: tuple[float, ...] | None
    speed_max: tuple[float, ...] | None
    eta: float
    friction_floor: tuple[float, ...] = (0.0, 0.0)

    def friction_joints(self) -> list[int]:
        """Joints (0-based) whose Coulomb friction alone needs more than the torque limit."""
        if self.tau_max is None:
            return []
        return [i for i, f in enumerate(self.friction_floor) if f > self.tau_max[i]]

    def message(self) -> str:
        """One line naming each limit below the unconstrained peak.

        Returns
        -------
        str
            E.g. ``solve.tau_max = [3, 3] N m is below the peak torque (50.6,
            28.7) N m of the optimum without limits``.
        """
        friction = self.friction_joints()
        if friction and self.tau_max is not None:
            limit, fl = self.tau_max, self.friction_floor
            joints = ", ".join(f"joint {i + 1} needs at least {fl[i]:.3g} N m" for i in friction)
            return (f"the Coulomb friction (drive.coulomb) alone exceeds solve.tau_max = "
                    f"{_listed(limit)} N m at the fastest instant of any cycle from A "
                    f"to B and back ({joints}): no motion meets the torque limit")
        if not self.success:
            return ("the limits may be infeasible: the optimum without limits was not "
                    "verified either, so no peak torque or speed is known")
        parts = []
        for name, lim, peak, unit, what in (
                ("tau_max", self.tau_max, self.peak_tau, "N m", "torque"),
                ("speed_max", self.speed_max, self.peak_speed, "rad/s", "speed")):
            if lim is None:
                continue
            low = [i for i in range(len(lim)) if lim[i] < peak[i]]
            if low:
                joints = ", ".join(f"joint {i + 1}" for i in low)
                parts.append(f"solve.{name} = {_listed(lim)} {unit} is below the peak "
                             f"{what} {_peaks(peak)} {unit} of the optimum "
                             f"without limits ({joints})")
        if not parts:
            return ("the limits are above the peaks of the optimum without limits (torque "
                    f"{_peaks(self.peak_tau)} N m, speed {_peaks(self.peak_speed)} rad/s): "
                    "the failure is not the limits'")
        return "; ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict.

        Returns
        -------
        dict
            Every field, arrays as lists.
        """
        return {"success": self.success, "peak_tau": self.peak_tau.tolist(),
                "peak_speed": self.peak_speed.tolist(), "tau_max": self.tau_max,
                "speed_max": self.speed_max, "eta": self.eta,
                "friction_floor": list(self.friction_floor), "message": self.message()}


def diagnose_limits(problem: EfficiencyProblem, config: Config, gamma: float, *,
                    ecd: bool = True) -> LimitDiagnosis:
    """Solve without the torque and speed limits and measure the peaks.

    Parameters
    ----------
    problem : EfficiencyProblem
        The built problem.
    config : Config
        The run whose ``[solve]`` limits are diagnosed.
    gamma : float
        Second-law weight [-].
    ecd : bool
        With the ECD constraints (as the failed solve).

    Returns
    -------
    LimitDiagnosis
        The peaks on the fine grid of the optimum without limits.
    """
    free_cfg = dataclasses.replace(config, solve=dataclasses.replace(
        config.solve, tau_max=None, speed_max=None))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res: EfficiencyResult = problem.solve(gamma, config=free_cfg, ecd=ecd, starts=1)
    fine = problem.evaluator.fine
    out = fine.nodes(res.c, res.T, np.asarray(config.task.force), config.arm.to_vector(),
                     config.efficiency.to_vector())
    series = dict(zip(fine.nodes.name_out(), out))
    # the torque rows of the NLP bound the motor torque (with friction, rotor, spring)
    torque = series["motor_torque"] if "motor_torque" in series else series["tau"]
    tau = np.abs(np.asarray(torque, dtype=float)).max(axis=1)
    dq = np.abs(np.asarray(series["dq"], dtype=float)).max(axis=1)
    st = config.solve
    return LimitDiagnosis(
        success=bool(res.success), peak_tau=tau, peak_speed=dq,
        tau_max=None if st.tau_max is None else tuple(float(x) for x in st.tau_max),
        speed_max=None if st.speed_max is None else tuple(float(x) for x in st.speed_max),
        eta=float(res.eta), friction_floor=friction_floor(config))


def _listed(values: Any) -> str:
    """``[3, 3]``: a configured limit per joint."""
    return "[" + ", ".join(f"{float(x):g}" for x in values) + "]"


def _peaks(values: Any) -> str:
    """``(54, 33.3)``: a measured peak per joint, three digits."""
    return "(" + ", ".join(f"{float(x):.3g}" for x in values) + ")"


def friction_floor(config: Config) -> tuple[float, ...]:
    """The least Coulomb friction torque [N m] per joint at the fastest instant of any cycle.

    ``c_i tanh(2 |qB_i - qA_i| / (T_max v_s))``: see the module docstring.

    Parameters
    ----------
    config : Config
        The run (task, arm, ``[drive] coulomb`` and ``v_s``, ``[solve] T_max``).

    Returns
    -------
    tuple of float
        Per joint, >= 0 (all 0 with free postures: their travel is not known).
    """
    if free_postures(config):
        return (0.0,) * config.n_links
    qA, qB = config.task.joint_endpoints(config.arm)
    d = config.drive
    speed = 2.0 * np.abs(np.asarray(qB, dtype=float) - np.asarray(qA, dtype=float)) \
        / config.solve.T_max
    floor = np.asarray(d.coulomb, dtype=float) * np.tanh(speed / d.v_s)
    return tuple(float(x) for x in floor)
