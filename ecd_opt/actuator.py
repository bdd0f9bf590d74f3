"""Motor torque and input power of the drives: rotor inertia, friction, parallel spring.

Notation
--------
``q, dq, ddq`` joint angle [rad], speed [rad/s], acceleration [rad/s^2];
``tau`` the rigid-body joint torque of :mod:`ecd_opt.model` [N m] (the one
the ECD quantities ``phi12``, ``E1``, ``E2`` use). The drive vector ``d`` has
the layout of :data:`ecd_opt.config.drive.DRIVE_VECTOR`: ``R, k, n, rho`` of
the motors, rotor inertia ``J`` [kg m^2, motor side], viscous ``b`` [N m
s/rad] and Coulomb ``c`` [N m] friction, smoothing speed ``v_s`` [rad/s], the
bus flag and the parallel spring ``ks`` [N m/rad], ``kq = ks q0`` [N m].

The motor (joint-side) torque is::

    tau_m = tau + M_r ddq + b dq + c tanh(dq / v_s) + ks q - kq

with ``M_r = [[J1 n1^2 + J2, J2 n2], [J2 n2, J2 n2^2]]`` (motor 2 rides on
link 1, its rotor turns at ``dq1 + n2 dq2``), and the parallel spring's own
torque is ``tau_s = -ks (q - q0) = kq - ks q``. Motor power ``tau_m dq`` [W];
electrical power ``P = tau_m dq + R (tau_m / (n k))^2`` [W].

Each output is affine in ``(ks, kq)``, which makes the best spring of a
fixed motion a convex problem (:mod:`ecd_opt.efficiency.springs`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .config.drive import DRIVE_INDEX, drive_layout

__all__ = ["motor_terms", "build_actuator", "ACTUATOR_NAMES"]

ACTUATOR_NAMES: tuple[str, ...] = ("motor_torque", "motor_power", "electrical_power",
                                   "spring_torque")


def motor_terms(q: Any, dq: Any, ddq: Any, tau: Any, d: Any,
                joints: int = 2) -> tuple[Any, Any, Any, Any]:
    """``(tau_m, tau_m dq, P, tau_s)`` for one column ``n x 1`` of SX/MX symbols.

    The drive vector ``d`` has the layout of :func:`ecd_opt.config.drive.drive_layout`
    for ``joints`` joints. Motor ``i`` rides on link ``i - 1``: its rotor turns at
    ``theta_{i-1}' + n_i q_i'`` (``theta_0' = 0``), so the rotors add
    ``M_r = sum_i J_i u_i u_i^T`` with ``u_i = (1, .., 1, n_i, 0, ..)`` (ones up to
    ``i - 1``) to the joint torques (for two joints the matrix of the module notes).
    """
    idx = DRIVE_INDEX if joints == 2 else drive_layout(joints)[0]
    R, k, n = d[idx["R"]], d[idx["k"]], d[idx["gear"]]
    J, b, c = d[idx["rotor_inertia"]], d[idx["viscous"]], d[idx["coulomb"]]
    v_s = d[idx["v_s"]]
    ks, kq = d[idx["spring_k"]], d[idx["spring_kq0"]]
    if joints == 2:
        rotor = ca.vertcat((J[0] * n[0] ** 2 + J[1]) * ddq[0] + J[1] * n[1] * ddq[1],
                           J[1] * n[1] * ddq[0] + J[1] * n[1] ** 2 * ddq[1])
    else:
        rows = [0] * joints
        for i in range(joints):  # motor i's rotor acceleration, then its torque on joints
            u = [1.0] * i + [n[i]] + [0.0] * (joints - i - 1)
            acc = sum(u[j] * ddq[j] for j in range(i + 1))
            for j in range(i + 1):
                rows[j] = rows[j] + J[i] * u[j] * acc
        rotor = ca.vertcat(*rows)
    tau_s = kq - ks * q
    tau_m = tau + rotor + b * dq + c * ca.tanh(dq / v_s) - tau_s
    P_m = tau_m * dq
    P_el = P_m + R * (tau_m / (n * k)) ** 2
    return tau_m, P_m, P_el, tau_s


def build_actuator(joints: int = 2) -> ca.Function:
    """``(q, dq, ddq, tau, drive) ->`` :data:`ACTUATOR_NAMES`, one column each.

    ``q``.. are ``joints x 1`` (call it with ``joints x K`` arrays to evaluate
    ``K`` instants at once, or ``.map(K)`` it into a graph).
    """
    q, dq, ddq, tau = (ca.SX.sym(s, joints) for s in ("q", "dq", "ddq", "tau"))
    d = ca.SX.sym("drive", drive_layout(joints)[1])
    outs = motor_terms(q, dq, ddq, tau, d, joints)
    return ca.Function("actuator", [q, dq, ddq, tau, d], list(outs),
                       ["q", "dq", "ddq", "tau", "drive"], list(ACTUATOR_NAMES))
