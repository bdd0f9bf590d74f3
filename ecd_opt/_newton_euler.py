"""A planar chain's link energies and interface powers by the Newton-Euler recursion (private).

Notation
--------
Link ``i = 1..n`` has mass ``m_i`` [kg], inertia ``I_i`` about its centre of
mass [kg m^2], length ``l_i`` and centre of mass at ``lc_i`` along the link
[m]; ``p = (m_1..m_n, I_1..I_n, l_1..l_n, lc_1..lc_n, H, g)`` as in
:meth:`ecd_opt.params.ChainParams.to_vector`; ``F`` [N] the force on the tip
of link ``n``; gravity ``-g`` along y. The states of one instant are the
*absolute* angles ``theta_i = q_1 + ... + q_i`` [rad] with their rates
``omega_i`` [rad/s] and ``alpha_i`` [rad/s^2]; ``e_i = (cos theta_i, sin
theta_i)``, ``n_i = (-sin theta_i, cos theta_i)``, ``a x b = a_x b_y - a_y b_x``.

Forward pass (base to tip), joint ``1`` fixed at the origin: link ``i``'s
centre of mass moves with ``v_ci = v_Ji + lc_i omega_i n_i`` and
``a_ci = a_Ji + lc_i (alpha_i n_i - omega_i^2 e_i)``, the next joint with
``l_i`` in place of ``lc_i``; ``E_i = 1/2 m_i |v_ci|^2 + 1/2 I_i omega_i^2 +
m_i g (H + y_ci)``. Backward pass (tip to base): ``f_i`` [N], the force of
link ``i - 1`` on link ``i`` at joint ``i``, and ``tau_i`` [N m], motor
``i``'s torque, from Newton's and Euler's laws of link ``i``,
``f_i = f_{i+1} + m_i (a_ci + (0, g))`` and ``tau_i = I_i alpha_i + tau_{i+1}
+ lc_i e_i x f_i + (l_i - lc_i) e_i x f_{i+1}``, starting from
``f_{n+1} = -F``, ``tau_{n+1} = 0``. The power from link ``i + 1`` into link
``i`` through joint ``i + 1`` (its force at the joint, moving with
``v_J{i+1}``, and the reaction ``-tau_{i+1}`` of motor ``i + 1`` on link
``i``) is ``phi_{i,i+1} = -f_{i+1} . v_J{i+1} - tau_{i+1} omega_i``.

With motor ``i``'s power ``tau_i dq_i`` booked to link ``i`` this is the
interface power of :func:`ecd_opt.model.build_chain_model`,
``d/dt (E_1 + ... + E_i) - (tau_1 dq_1 + ... + tau_i dq_i)``, along its
inverse dynamics: the same numbers from the other side of the balance
(Euler-Lagrange there, Newton-Euler here), in ``O(n)`` operations per
instant instead of the ``O(n^3)`` of the symbolic mass matrix and Coriolis
terms, and with one ``sin``/``cos`` pair per link. The batch kernels of
:mod:`ecd_opt.batch` are built from it; the tests hold it to the chain
model's cycle averages.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca

__all__ = ["link_power_flow"]

SinCos = Callable[[ca.SX], tuple[ca.SX, ca.SX]]


def _exact_sincos(x: ca.SX) -> tuple[ca.SX, ca.SX]:
    return ca.sin(x), ca.cos(x)


def link_power_flow(
    states: tuple[ca.SX, ca.SX, ca.SX],
    F: Sequence[Any],
    p: Sequence[Any],
    sincos: SinCos | None = None,
) -> tuple[ca.SX, ca.SX]:
    """``(phi, E)`` of one instant: the ``n - 1`` interface powers [W] and ``n`` energies [J].

    Parameters
    ----------
    states : (theta, omega, alpha)
        Absolute angles [rad], their rates [rad/s] and accelerations
        [rad/s^2], ``n`` entries each (SX).
    F : sequence of 2 numbers or SX
        Force on the tip [N].
    p : sequence of ``4 n + 2`` numbers or SX
        The chain's parameters.
    sincos : callable, optional
        ``x -> (sin x, cos x)`` (default CasADi's ``sin`` and ``cos``;
        :func:`ecd_opt._simd.poly_sincos` for the SIMD kernel).

    Returns
    -------
    phi : casadi.SX (n - 1)
        ``phi_{i,i+1}``, from link ``i + 1`` into link ``i``.
    E : casadi.SX (n)
        The link energies.
    """
    theta, omega, alpha = states
    n = theta.numel()
    trig = _exact_sincos if sincos is None else sincos
    m, inertia = p[:n], p[n:2 * n]
    length, lc, H, g = p[2 * n:3 * n], p[3 * n:4 * n], p[4 * n], p[4 * n + 1]
    vx: Any = 0.0
    vy: Any = 0.0
    ax: Any = 0.0
    ay: Any = 0.0
    y: Any = 0.0
    E, links = [], []
    for i in range(n):
        s, c = trig(theta[i])
        w, al = omega[i], alpha[i]
        w2 = w * w
        ux, uy = -w * s, w * c  # d e_i / dt = omega_i n_i
        tx, ty = -al * s - w2 * c, al * c - w2 * s  # d^2 e_i / dt^2
        vcx, vcy = vx + lc[i] * ux, vy + lc[i] * uy
        acx, acy = ax + lc[i] * tx, ay + lc[i] * ty
        E.append(0.5 * m[i] * (vcx * vcx + vcy * vcy) + 0.5 * inertia[i] * w2
                 + m[i] * g * (H + (y + lc[i] * s)))
        vx, vy = vx + length[i] * ux, vy + length[i] * uy  # joint i + 1 (or the tip)
        ax, ay = ax + length[i] * tx, ay + length[i] * ty
        y = y + length[i] * s
        links.append((s, c, acx, acy, vx, vy))
    fx, fy = -F[0], -F[1]  # the force of link n on what holds its tip
    tau: Any = 0.0
    phi: list[Any] = [0.0] * (n - 1)
    for i in range(n - 1, 0, -1):  # link 1's own force and torque are not needed
        s, c, acx, acy, _, _ = links[i]
        gx, gy = fx + m[i] * acx, fy + m[i] * (acy + g)  # f_i
        tau = (inertia[i] * alpha[i] + tau + lc[i] * (c * gy - s * gx)
               + (length[i] - lc[i]) * (c * fy - s * fx))
        fx, fy = gx, gy
        vjx, vjy = links[i - 1][4], links[i - 1][5]  # joint i (the end of link i - 1)
        phi[i - 1] = -(fx * vjx + fy * vjy) - tau * omega[i - 1]
    return ca.vertcat(*phi), ca.vertcat(*E)
