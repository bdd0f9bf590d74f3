"""Symbolic two-link arm: energies, dynamics, kinematics and power flow.

Notation
--------
``q = (q1, q2)``: ``q1`` the angle of link 1 from the horizontal x axis
(counter-clockwise), ``q2`` the elbow angle of link 2 relative to link 1 [rad];
``q = (-pi/2, 0)`` hangs straight down. ``dq``, ``ddq`` are the joint velocity
[rad/s] and acceleration [rad/s^2]. ``p`` is the parameter vector of
:data:`ecd_opt.params.PARAM_NAMES`; ``F`` the constant force [N] applied at
the end effector (task-space ``(Fx, Fy)``, y up).

Link energies [J], the physical forms (``docs/conventions.md`` section 2; the
paper prints two typos):

- ``K1 = 1/2 (m1 lc1^2 + I1) dq1^2``, ``K2 = 1/2 dq^T D2(q) dq``,
- ``V1 = m1 g (H + lc1 sin q1)``, ``V2 = m2 g (H + l1 sin q1 + lc2 sin(q1+q2))``,
- ``E_i = K_i + V_i``.

The dynamics are *derived* from these by Euler-Lagrange with CasADi's
differentiation: ``M = d^2 K / d dq^2``, ``G = dV/dq``,
``C(q, dq) dq = d(M dq)/dq dq - dK/dq``, and the inverse dynamics
``tau = M ddq + C dq + G - J^T F`` [N m]. The power flow between the links
[W] follows the paper: ``dE1/dt = phi12 + tau1 dq1`` and
``dE2/dt = phi21 + tau2 dq2 + F . v_ee``; along the equations of motion
``phi21 = -phi12``.

Every Function takes ``p`` as an input, so NLPs can treat the arm as a
parameter, and accepts numeric or symbolic (SX/MX) arguments.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ._cache import cached

__all__ = ["ArmModel", "build_arm_model", "shared_arm_model"]


@dataclass(frozen=True)
class ArmModel:
    """CasADi Functions of the arm, built once by :func:`build_arm_model`.

    Attributes
    ----------
    energies : casadi.Function
        ``(q, dq, p) -> (K1, K2, V1, V2, E1, E2)`` [J].
    mass_matrix : casadi.Function
        ``(q, p) -> M`` (2x2) [kg m^2].
    coriolis_matrix : casadi.Function
        ``(q, dq, p) -> C`` (2x2, Christoffel form, ``dM/dt - 2C`` skew).
    coriolis : casadi.Function
        ``(q, dq, p) -> C dq`` [N m].
    gravity : casadi.Function
        ``(q, p) -> G = dV/dq`` [N m].
    inverse_dynamics : casadi.Function
        ``(q, dq, ddq, F, p) -> tau`` [N m].
    kinematics : casadi.Function
        ``(q, p) -> (elbow, ee, J)``: positions [m] and the end-effector
        Jacobian ``d ee / d q`` [m].
    ee_velocity : casadi.Function
        ``(q, dq, p) -> v_ee`` [m/s].
    power_flow : casadi.Function
        ``(q, dq, ddq, F, p) -> (tau, joint_power, phi12, phi21, dE1, dE2,
        P_ext, E1, E2)``: torques [N m], joint powers ``tau_i dq_i`` [W],
        inter-link powers [W], energy rates [W], the force's power
        ``F . v_ee`` [W] and the link energies [J].
    """

    energies: ca.Function
    mass_matrix: ca.Function
    coriolis_matrix: ca.Function
    coriolis: ca.Function
    gravity: ca.Function
    inverse_dynamics: ca.Function
    kinematics: ca.Function
    ee_velocity: ca.Function
    power_flow: ca.Function


def _energy_expressions(q: ca.SX, dq: ca.SX, p: ca.SX) -> tuple[ca.SX, ...]:
    m1, m2, I1, I2, l1, l2, lc1, lc2, H, g = (p[i] for i in range(10))
    q1, q2 = q[0], q[1]
    K1 = 0.5 * (m1 * lc1**2 + I1) * dq[0] ** 2
    c2 = ca.cos(q2)
    d11 = m2 * (l1**2 + 2 * l1 * lc2 * c2 + lc2**2) + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    D2 = ca.blockcat([[d11, d12], [d12, d22]])
    K2 = 0.5 * ca.mtimes([dq.T, D2, dq])
    V1 = m1 * g * (H + lc1 * ca.sin(q1))
    V2 = m2 * g * (H + l1 * ca.sin(q1) + lc2 * ca.sin(q1 + q2))
    return K1, K2, V1, V2


def shared_arm_model() -> ArmModel:
    """The arm's Functions built once per process (:mod:`ecd_opt._cache`; for worker tasks)."""
    return cached(("model",), build_arm_model)


def build_arm_model() -> ArmModel:
    """Derive the arm's CasADi Functions symbolically.

    Returns
    -------
    ArmModel
        An immutable bundle of Functions; build it once and reuse it.
    """
    q = ca.SX.sym("q", 2)
    dq = ca.SX.sym("dq", 2)
    ddq = ca.SX.sym("ddq", 2)
    F = ca.SX.sym("F", 2)
    p = ca.SX.sym("p", 10)
    l1, l2 = p[4], p[5]

    K1, K2, V1, V2 = _energy_expressions(q, dq, p)
    E1, E2 = K1 + V1, K2 + V2
    K, V = K1 + K2, V1 + V2

    M = ca.simplify(ca.hessian(K, dq)[0])
    G = ca.gradient(V, q)
    Mdq = ca.mtimes(M, dq)
    Cdq = ca.mtimes(ca.jacobian(Mdq, q), dq) - ca.gradient(K, q)
    # Christoffel form: C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i
    dM = [ca.jacobian(M[:, j], q) for j in range(2)]  # dM[j][k, i] = dM_kj / dq_i
    C = ca.SX(2, 2)
    for k in range(2):
        for j in range(2):
            C[k, j] = sum(
                0.5 * (dM[j][k, i] + dM[i][k, j] - dM[j][i, k]) * dq[i] for i in range(2)
            )

    elbow = l1 * ca.vertcat(ca.cos(q[0]), ca.sin(q[0]))
    ee = elbow + l2 * ca.vertcat(ca.cos(q[0] + q[1]), ca.sin(q[0] + q[1]))
    J = ca.jacobian(ee, q)
    v_ee = ca.mtimes(J, dq)

    tau = ca.mtimes(M, ddq) + Cdq + G - ca.mtimes(J.T, F)
    joint_power = tau * dq

    def rate(E: ca.SX) -> ca.SX:
        return ca.dot(ca.gradient(E, q), dq) + ca.dot(ca.gradient(E, dq), ddq)

    dE1, dE2 = rate(E1), rate(E2)
    P_ext = ca.dot(F, v_ee)
    phi12 = dE1 - joint_power[0]
    phi21 = dE2 - joint_power[1] - P_ext

    names_qdp = ["q", "dq", "p"]
    return ArmModel(
        energies=ca.Function(
            "energies", [q, dq, p], [K1, K2, V1, V2, E1, E2], names_qdp,
            ["K1", "K2", "V1", "V2", "E1", "E2"],
        ),
        mass_matrix=ca.Function("mass_matrix", [q, p], [M], ["q", "p"], ["M"]),
        coriolis_matrix=ca.Function("coriolis_matrix", [q, dq, p], [C], names_qdp, ["C"]),
        coriolis=ca.Function("coriolis", [q, dq, p], [Cdq], names_qdp, ["Cdq"]),
        gravity=ca.Function("gravity", [q, p], [G], ["q", "p"], ["G"]),
        inverse_dynamics=ca.Function(
            "inverse_dynamics", [q, dq, ddq, F, p], [tau],
            ["q", "dq", "ddq", "F", "p"], ["tau"],
        ),
        kinematics=ca.Function(
            "kinematics", [q, p], [elbow, ee, J], ["q", "p"], ["elbow", "ee", "J"]
        ),
        ee_velocity=ca.Function("ee_velocity", [q, dq, p], [v_ee], names_qdp, ["v_ee"]),
        power_flow=ca.Function(
            "power_flow",
            [q, dq, ddq, F, p],
            [tau, joint_power, phi12, phi21, dE1, dE2, P_ext, E1, E2],
            ["q", "dq", "ddq", "F", "p"],
            ["tau", "joint_power", "phi12", "phi21", "dE1", "dE2", "P_ext", "E1", "E2"],
        ),
    )
