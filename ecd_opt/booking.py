"""The energy booking of the ECD quantities: the drive's stored energy in the links.

Notation
--------
``q, dq, ddq`` joint angles [rad], speeds, accelerations (``2 x K``, one
column per instant); the drive vector ``d`` of :data:`ecd_opt.config.drive.DRIVE_VECTOR`
(parallel spring ``ks`` [N m/rad], ``kq = ks q0`` [N m]; rotor inertia ``J``
[kg m^2] and gear ``n``). ``E_i`` [J] the rigid link energies, ``phi12`` [W]
the inter-link power, ``tau_i`` [N m] the rigid-body joint torque.

Motor ``i``'s power goes to link ``i`` (``dE1/dt = phi12 + tau1 dq1``,
``dE2/dt = -phi12 + tau2 dq2 + F . v_ee``). Booking an element of drive
``i`` to link ``i`` (:class:`~ecd_opt.config.ecd.EcdSettings`) adds its
stored energy to ``E_i`` and gives link ``i`` the power of the drive's
torque without that element's; ``phi12`` is then again ``dE1/dt`` minus
link 1's input:

- spring ``i`` (torque ``tau_s,i = -ks_i (q_i - q0_i)``, energy ``V_s,i =
  1/2 ks_i (q_i - q0_i)^2``): ``E_i += V_s,i``, link ``i`` receives ``(tau_i
  - tau_s,i) dq_i``, and since ``dV_s,i/dt = -tau_s,i dq_i`` the inter-link
  power is unchanged, ``phi12`` itself at every instant (so the ECD class
  of every motion is the same under both bookings);
- rotor ``i`` (``K_r,1 = 1/2 J1 n1^2 dq1^2``, ``K_r,2 = 1/2 J2 (dq1 + n2
  dq2)^2``, torque ``M_r ddq`` of :mod:`ecd_opt.actuator`): ``E_i +=
  K_r,i``, link ``i`` receives ``(tau_i + (M_r ddq)_i) dq_i``, and
  ``phi12`` gains ``dK_r,1/dt - (M_r ddq)_1 dq1 = -J2 (ddq1 + n2 ddq2)
  dq1``: rotor 2 rides on link 1 and its reaction there is link 1's. Its
  cycle average is ``-J2 n2 avg(ddq2 dq1)``, zero when ``J2 = 0`` or for a
  time-symmetric motion (``dq`` odd and ``ddq`` even about ``t_b``).

``gamma_21 = sup avg(E1) / avg(E2)`` under the link booking: with a spring
at the shoulder (``k1 > 0``) it is unbounded, since a static posture ``q1 =
q01 + 2 pi j`` (the same arm, the spring wound ``j`` turns) has ``avg(E1) =
V1 + 2 pi^2 j^2 k1`` and the same ``avg(E2)``; the averaged second law
``phi12 (E1 - gamma E2) <= 0`` is then vacuous (``gamma = inf``), and only
the class row ``phi12_avg >= phi_min`` constrains, the same under both
bookings. With the shoulder rigid and a spring at the elbow, ``E2`` only
grows (``E2 + V_s,2``), so the rigid arm's ``gamma_21`` is still an upper
bound of the ratio (attained where ``V_s,2`` vanishes at the maximiser).

The spring's energy is zero at its rest angle: ``V_s = 1/2 (ks q^2 - 2 kq
q) + kq^2 / (2 ks)`` (0 for ``ks = 0``).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .config.drive import DRIVE_INDEX

__all__ = ["booked_terms", "spring_energy", "shoulder_spring", "link_gamma_note"]

#: stiffness [N m/rad] below which ``kq^2 / ks`` is taken as ``kq^2 / _K_FLOOR`` (``|kq| <=
#: |q0| ks``, so the constant is then below ``q0^2 ks^2 / _K_FLOOR``, at most 1e-12 q0^2 J)
_K_FLOOR = 1e-12


def spring_energy(q: Any, d: Any) -> Any:
    """``V_s,i = 1/2 ks_i (q_i - q0_i)^2`` [J] from ``(ks, kq)`` of the drive vector ``d``."""
    ks, kq = d[DRIVE_INDEX["spring_k"]], d[DRIVE_INDEX["spring_kq0"]]
    rows = []
    for i in range(2):
        k, kq_i, qi = ks[i], kq[i], q[i, :]
        const = kq_i**2 / ca.fmax(k, _K_FLOOR)  # kq = k q0: 0 for k = 0, finite derivatives
        rows.append(0.5 * (k * qi**2 - 2 * kq_i * qi + const))
    return ca.vertcat(*rows)


def shoulder_spring(config: Any) -> bool:
    """The config may put a spring at joint 1 (fixed ``k1 > 0`` or co-designed ``k1max > 0``)."""
    sp = config.springs
    if sp.mode == "fixed":
        return bool(sp.stiffness[0] > 0.0)
    if sp.mode == "codesign":
        return bool(sp.stiffness_max[0] > 0.0)
    return False


def link_gamma_note(config: Any) -> str | None:
    """What the computed ``gamma`` means under the config's ``[ecd]`` booking (``None``: the
    drive booking, ``gamma_21`` of the rigid arm)."""
    ecd = config.ecd
    if ecd.default:
        return None
    if ecd.springs_to_links and shoulder_spring(config):
        return ("spring_energy = link with a shoulder spring: gamma_21 = sup E1_avg / E2_avg is "
                "unbounded (a static posture with the spring wound j turns adds "
                "2 pi^2 j^2 k1 to E1), so the averaged second law is vacuous (gamma = inf); "
                "the ECD class phi12_avg >= phi_min is the same under both bookings")
    parts = []
    if ecd.springs_to_links:
        parts.append("with the shoulder rigid the elbow spring only adds to E2, so the rigid "
                     "arm's gamma_21 bounds the booked ratio")
    if ecd.rotors_to_links:
        parts.append("rotor_energy = link: the computed gamma is the rigid arm's gamma_21, not "
                     "the sup of the booked ratio (give solve.gamma for another weight)")
    return "; ".join(parts)


def booked_terms(q: Any, dq: Any, ddq: Any, d: Any, *, springs: bool,
                 rotors: bool) -> tuple[Any, Any]:
    """What the link booking adds to ``(E1, E2)`` [J] (``2 x K``) and to ``phi12`` [W] (``1 x K``).

    Parameters
    ----------
    q, dq, ddq : SX or MX, 2 x K
        Joint states at ``K`` instants.
    d : SX or MX
        The drive vector (:data:`~ecd_opt.config.drive.DRIVE_VECTOR`).
    springs, rotors : bool
        Book the springs' potential energy, the rotors' kinetic energy, to the links.

    Returns
    -------
    dE, dphi
        Zero matrices for what stays in the drive.
    """
    K = q.shape[1]
    dE = ca.DM.zeros(2, K) if not springs else spring_energy(q, d)
    dphi: Any = ca.DM.zeros(1, K)
    if rotors:
        J, n = d[DRIVE_INDEX["rotor_inertia"]], d[DRIVE_INDEX["gear"]]
        w2 = dq[0, :] + n[1] * dq[1, :]
        dE = dE + ca.vertcat(0.5 * J[0] * n[0] ** 2 * dq[0, :] ** 2, 0.5 * J[1] * w2**2)
        dphi = -J[1] * (ddq[0, :] + n[1] * ddq[1, :]) * dq[0, :]
    return dE, dphi
