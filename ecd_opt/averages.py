"""Cycle averages of a Fourier trajectory, as one CasADi Function.

Notation
--------
``avg(V) = (1/T) oint V dt`` over one period ``T`` [s]; ``oint V dt`` the
integral over the cycle. Both use the periodic trapezoid rule on ``N``
equally spaced nodes ``t_k = k T / N`` (spectrally accurate for smooth
periodic integrands): ``avg(V) ~ (1/N) sum_k V(t_k)``.

Outputs of :attr:`CycleAverages.of_coefficients` and ``of_free``
(:data:`AVERAGE_NAMES`, units in brackets):

``E1_avg``, ``E2_avg`` [J] link energies; ``phi12_avg`` [W] inter-link power
(equal to ``-avg(tau1 dq1)``); ``work_net`` [J] (2) net work of each rigid-body
joint torque per cycle (zero for a periodic motion against a constant force,
summed with the force's work); ``work_pos`` [J] (2) positive work of each motor
(motor torque ``tau_m`` of :mod:`ecd_opt.actuator`: rigid-body torque plus
rotor inertia, friction and parallel spring);
``E_in_mechanical``, ``E_in_electrical`` [J] input energy per cycle under the
two drive models of :mod:`ecd_opt.config.drive` (per-axis or shared bus);
``W_out`` [J] useful work
``-F . (p_ee(t_b) - p_ee(0))``; ``eta_mechanical``, ``eta_electrical`` [-]
``W_out / E_in``; ``W_ext`` [J] ``oint F . v_ee dt`` (zero for a periodic
motion).

The ECD quantities (``E1``, ``E2``, ``phi12``) use the rigid-body torque
``tau``; the drive terms only change ``motor_torque``, the powers and
``E_in``. That is the default ``[ecd]`` booking (springs and rotors in the
drive); with ``spring_energy`` or ``rotor_energy = "link"`` (``booking``)
their stored energy is part of the links (:mod:`ecd_opt.booking`).

The Fourier basis at the nodes depends only on ``N``; it is precomputed as
constants and the time derivatives are scaled by ``w = 2 pi / T``.

The Functions are built either as one scalar graph unrolled over the nodes
(``symbolic = "SX"``: what NLPs differentiate and compiled kernels
generate) or as a matrix graph that calls the per-node Functions mapped over
the nodes (``"MX"``: the same values, for numeric evaluation on many nodes;
at 1024 nodes built in 0.12 s instead of 0.6 s, evaluated in 4 ms instead
of 2.5 ms).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from . import _validate as v
from ._nodes import node_states
from .actuator import build_actuator
from .booking import booked_terms
from .config.core import DEFAULT_POINTS
from .config.drive import DRIVE_INDEX, DRIVE_SIZE, drive_layout
from .config.ecd import EcdSettings
from .errors import InputError
from .fourier import BoundaryMap, FourierBasis
from .model import Model

__all__ = ["CycleAverages", "build_cycle_averages", "AVERAGE_NAMES", "NODE_NAMES",
           "DEFAULT_POINTS", "average_names", "node_names_of", "state_names"]


#: the outputs of every arm: ``E_avg`` (n) and ``phi_avg`` (n - 1) are the link energies'
#: and the interface powers' averages, ``phi_avg[i - 1]`` that of ``phi_{i,i+1}``
_COMMON_AVERAGES: tuple[str, ...] = (
    "work_net", "work_pos", "E_in_mechanical", "E_in_electrical", "W_out", "eta_mechanical",
    "eta_electrical", "W_ext", "E_avg", "phi_avg",
)
#: the averages of the two-link arm (its named ones first, then those of every arm)
AVERAGE_NAMES: tuple[str, ...] = ("E1_avg", "E2_avg", "phi12_avg", *_COMMON_AVERAGES)
_CHAIN_NODES: tuple[str, ...] = ("phi", "E", "joints")
#: the node series of the two-link arm; ``joints`` (2 x n N, node after node) holds the
#: positions of joints 2..n and of the tip, ``phi`` (n - 1 x N) and ``E`` (n x N) are the
#: chain's layout
NODE_NAMES: tuple[str, ...] = (
    "t", "q", "dq", "ddq", "tau", "joint_power", "electrical_power", "phi12", "E1", "E2",
    "ee", "P_ext", "motor_torque", "motor_power", "spring_torque", *_CHAIN_NODES,
)
_COMMON_NODES: tuple[str, ...] = tuple(k for k in NODE_NAMES if k not in ("phi12", "E1", "E2"))


def average_names(n_links: int = 2) -> tuple[str, ...]:
    """The outputs of :attr:`CycleAverages.of_coefficients` for ``n_links`` links."""
    return AVERAGE_NAMES if n_links == 2 else _COMMON_AVERAGES


def node_names_of(n_links: int = 2) -> tuple[str, ...]:
    """The outputs of :attr:`CycleAverages.nodes` for ``n_links`` links."""
    return NODE_NAMES if n_links == 2 else _COMMON_NODES
INPUT_NAMES_C: tuple[str, ...] = ("c", "T", "F", "p", "drive")
#: outputs of :attr:`CycleAverages.state_node` (one node)
NODE_FUNCTION_NAMES: tuple[str, ...] = ("electrical_power", "phi12", "E1", "E2",
                                        "motor_torque", "dq", "q")
#: the input ``y`` of :attr:`CycleAverages.state_node`: joint angles, their first and
#: second derivatives in the phase, the period
STATE_NAMES: tuple[str, ...] = ("q1", "q2", "q1'", "q2'", "q1''", "q2''", "T")
INPUT_NAMES_Z: tuple[str, ...] = ("z", "T", "qAB", "F", "p", "drive")


def positive_part_exact(x: ca.SX) -> ca.SX:
    """``[x]^+ = max(x, 0)``, exact (for numeric evaluation)."""
    return ca.fmax(x, 0)


def positive_part_smooth(x: ca.SX, delta: float) -> ca.SX:
    """Smooth ``[x]^+ ~ (x + sqrt(x^2 + delta^2)) / 2``; error at most ``delta / 2``."""
    return 0.5 * (x + ca.sqrt(x**2 + delta**2))


@dataclass(frozen=True)
class CycleAverages:
    """CasADi Functions of the cycle averages, built once.

    Attributes
    ----------
    basis, bmap : FourierBasis, BoundaryMap
        The trajectory parameterisation.
    points : int
        Quadrature nodes ``N``.
    positive_part : {"exact", "smooth"}
        How ``[x]^+`` is computed; ``smoothing`` [W] is the smoothing width.
    of_coefficients : casadi.Function
        ``(c, T, F, p, drive) ->`` :data:`AVERAGE_NAMES`.
    of_free : casadi.Function
        ``(z, T, qAB, F, p, drive) ->`` :data:`AVERAGE_NAMES`, with
        ``qAB = (qA1, qA2, qB1, qB2)`` and ``c = S qAB + N_s z``.
    nodes : casadi.Function
        ``(c, T, F, p, drive) ->`` :data:`NODE_NAMES`: time series at the
        nodes, one column per node (``q`` is ``2 x N``...).
    actuator : casadi.Function
        :func:`ecd_opt.actuator.build_actuator`, for evaluation off the nodes.
    state_node : casadi.Function
        One node from its *states*: ``(y, F, p, drive) ->``
        :data:`NODE_FUNCTION_NAMES` (columns ``2 x 1`` or scalars) with ``y``
        the :data:`STATE_NAMES` ``(q, q', q'', T)``, ``q'`` and ``q''`` the
        derivatives in the phase ``theta = 2 pi t / T`` (``dq = w q'``, ``ddq
        = w^2 q''``, ``w = 2 pi / T``). The states are affine in ``(z, T)``,
        so the NLP's derivatives are those of this Function, built once per
        node and mapped back by the basis
        (:mod:`ecd_opt.efficiency._derivatives`).
    """

    basis: FourierBasis
    bmap: BoundaryMap
    points: int
    positive_part: str
    smoothing: float
    of_coefficients: ca.Function
    of_free: ca.Function
    nodes: ca.Function
    actuator: ca.Function
    state_node: ca.Function

    def coefficients_expr(self, z: ca.SX, qAB: ca.SX) -> ca.SX:
        """Symbolic ``c = S qAB + N_s z`` for NLPs (SX; MX works the same)."""
        return ca.mtimes(ca.DM(self.bmap.S), qAB) + ca.mtimes(ca.DM(self.bmap.Ns), z)


def _node_expressions(
    model: Model, actuator: ca.Function, basis: FourierBasis, points: int,
    c: ca.SX, T: ca.SX, F: ca.SX, p: ca.SX, drive: ca.SX, booking: EcdSettings,
) -> dict[str, ca.SX]:
    q, dq, ddq = node_states(basis, points, c, T)
    pf = model.power_flow.map(points).call({"q": q, "dq": dq, "ddq": ddq, "F": F, "p": p})
    tau, jp = pf["tau"], pf["joint_power"]
    tau_m, P_m, P_el, tau_s = actuator.map(points)(q, dq, ddq, tau, drive)
    kin = model.kinematics.map(points).call({"q": q, "p": p})
    t = T * ca.DM(np.arange(points) / points).T
    out = {"t": t, "q": q, "dq": dq, "ddq": ddq, "tau": tau, "joint_power": jp,
           "electrical_power": P_el, "ee": kin["ee"], "P_ext": pf["P_ext"],
           "motor_torque": tau_m, "motor_power": P_m, "spring_torque": tau_s,
           "phi": pf["phi"], "E": pf["E"], "joints": kin["joints"]}
    if model.n_links == 2:
        out.update(_two_link_names(pf))
    if not booking.default:  # the drive's stored energy in the links (ecd_opt.booking)
        dE, dphi = booked_terms(q, dq, ddq, drive, springs=booking.springs_to_links,
                                rotors=booking.rotors_to_links)
        out.update(E=out["E"] + dE, phi=out["phi"] + dphi, E1=out["E1"] + dE[0, :],
                   E2=out["E2"] + dE[1, :], phi12=out["phi12"] + dphi)
    return out


def _two_link_names(pf: dict[str, Any]) -> dict[str, Any]:
    """``phi12``, ``E1``, ``E2`` of two links (the two-link model's own, or the chain's rows)."""
    if "phi12" in pf:
        return {"phi12": pf["phi12"], "E1": pf["E1"], "E2": pf["E2"]}
    return {"phi12": pf["phi"][0, :], "E1": pf["E"][0, :], "E2": pf["E"][1, :]}


def bus_input_energy(P: ca.SX, rho: ca.SX | float, drive: ca.SX, pos: Any, cyc: Any) -> ca.SX:
    """``oint (1 - rho) [.]^+ + rho P dt`` per axis or on the shared bus.

    ``P`` is ``n x N`` (one row per motor); ``beta = drive[bus]`` is 0 (per
    axis: rows ``P1 .. Pn``) or 1 (shared: rows ``P1 + .. + Pn``, 0, .., 0),
    so ``[P]^+ - rho [P]^- = (1 - rho) [P]^+ + rho P`` applies to each row.
    """
    n = P.shape[0]
    idx = DRIVE_INDEX if n == 2 else drive_layout(n)[0]
    beta = drive[idx["bus"]][0]
    if n == 2:
        rows = ca.vertcat(P[0, :] + beta * P[1, :], (1 - beta) * P[1, :])
    else:
        rest = P[1, :]
        for i in range(2, n):
            rest = rest + P[i, :]
        rows = ca.vertcat(P[0, :] + beta * rest, *((1 - beta) * P[i, :] for i in range(1, n)))
    return ca.sum1(cyc((1 - rho) * pos(rows) + rho * P))


def build_cycle_averages(
    model: Model,
    *,
    harmonics: int = 4,
    points: int = DEFAULT_POINTS,
    tb_fraction: float = 0.5,
    positive_part: Literal["exact", "smooth"] = "exact",
    smoothing: float = 1e-3,
    symbolic: Literal["SX", "MX"] = "SX",
    booking: EcdSettings | None = None,
) -> CycleAverages:
    """Build the cycle-average Functions.

    Parameters
    ----------
    model : ArmModel or ChainModel
        From :func:`ecd_opt.model.build_arm_model` (two links) or
        :func:`ecd_opt.model.build_chain_model`; the averages are those of its links.
    harmonics : int
        Fourier harmonics ``m`` (>= 2).
    points : int
        Quadrature nodes ``N`` (>= 8). Must exceed ``4 m`` so the energy
        averages of a trajectory are resolved.
    tb_fraction : float
        ``t_b / T`` in ``(0, 1)``.
    positive_part : {"exact", "smooth"}
        ``exact`` uses ``max(x, 0)`` (numeric evaluation); ``smooth`` a
        differentiable approximation of width ``smoothing`` [W] for NLPs.
    smoothing : float
        Width ``delta`` [W] of the smooth positive part, > 0.
    symbolic : {"SX", "MX"}
        The graph of the Functions (see the module notes): ``"SX"`` for
        NLPs and code generation, ``"MX"`` for numeric evaluation only
        (built faster on many nodes).
    booking : EcdSettings, optional
        The ``[ecd]`` booking of the springs' and rotors' energy (default:
        both in the drive, ``E1``, ``E2``, ``phi12`` of the rigid arm); with
        ``"link"`` the outputs ``E1_avg``, ``E2_avg``, ``phi12_avg`` (and the
        node series ``E1``, ``E2``, ``phi12``, ``E``, ``phi``) follow
        :mod:`ecd_opt.booking`. Two links only.

    Returns
    -------
    CycleAverages
    """
    n_links = model.n_links
    booking = EcdSettings() if booking is None else booking
    if n_links != 2 and not booking.default:
        raise InputError(f"booking: the link booking is implemented for two links, not {n_links}")
    basis = FourierBasis(harmonics, n_links)
    bmap = BoundaryMap(basis, tb_fraction)
    points = v.integer("quadrature.points", points, max(8, 4 * basis.harmonics + 1), 1 << 16)
    if positive_part not in ("exact", "smooth"):
        raise InputError(f"positive_part must be 'exact' or 'smooth', got {positive_part!r}")
    delta = v.positive("smoothing", smoothing)
    if symbolic not in ("SX", "MX"):
        raise InputError(f"symbolic must be 'SX' or 'MX', got {symbolic!r}")
    sym: Any = ca.SX.sym if symbolic == "SX" else ca.MX.sym  # SX or MX: the same graph code

    def pos(x: ca.SX) -> ca.SX:
        if positive_part == "exact":
            return positive_part_exact(x)
        return positive_part_smooth(x, delta)

    c = sym("c", basis.n_coeffs)
    T = sym("T")
    F = sym("F", 2)
    p = sym("p", 4 * n_links + 2)
    idx, drive_size = drive_layout(n_links)
    drive = sym("drive", drive_size)
    actuator = build_actuator(n_links)
    nd = _node_expressions(model, actuator, basis, points, c, T, F, p, drive, booking)

    def avg(row: ca.SX) -> ca.SX:
        return ca.sum2(row) / points

    def cyc(row: ca.SX) -> ca.SX:  # oint row dt
        return T * ca.sum2(row) / points

    jp, Pm, Pel = nd["joint_power"], nd["motor_power"], nd["electrical_power"]
    rho = drive[idx["regen"]][0]
    E_in_mech = bus_input_energy(Pm, 0.0, drive, pos, cyc)
    E_in_el = bus_input_energy(Pel, rho, drive, pos, cyc)
    C = ca.reshape(c, basis.n_joint, n_links)
    B0a, _, _ = basis.rows([0.0])
    B0b, _, _ = basis.rows([2 * np.pi * bmap.tb_fraction])
    qa = ca.mtimes(ca.DM(B0a), C).T
    qb = ca.mtimes(ca.DM(B0b), C).T
    ee_a = model.kinematics.call({"q": qa, "p": p})["ee"]
    ee_b = model.kinematics.call({"q": qb, "p": p})["ee"]
    W_out = -ca.dot(F, ee_b - ee_a)
    common = [cyc(jp), cyc(pos(Pm)), E_in_mech, E_in_el, W_out, W_out / E_in_mech,
              W_out / E_in_el, cyc(nd["P_ext"]), avg(nd["E"]), avg(nd["phi"])]
    if n_links == 2:
        outs = [avg(nd["E1"]), avg(nd["E2"]), avg(nd["phi12"]), *common]
    else:
        outs = common
    avg_names, node_names = average_names(n_links), node_names_of(n_links)
    of_c = ca.Function("cycle_averages", [c, T, F, p, drive], outs,
                       list(INPUT_NAMES_C), list(avg_names))
    nodes = ca.Function("cycle_nodes", [c, T, F, p, drive], [nd[k] for k in node_names],
                        list(INPUT_NAMES_C), list(node_names))
    z = sym("z", bmap.n_free)
    qAB = sym("qAB", 2 * n_links)
    cz = ca.mtimes(ca.DM(bmap.S), qAB) + ca.mtimes(ca.DM(bmap.Ns), z)
    of_z = ca.Function("cycle_averages_free", [z, T, qAB, F, p, drive],
                       list(of_c(cz, T, F, p, drive)), list(INPUT_NAMES_Z), list(avg_names))
    state_node = _state_node_function(model, actuator, booking)
    return CycleAverages(basis=basis, bmap=bmap, points=points, positive_part=positive_part,
                         smoothing=delta, of_coefficients=of_c, of_free=of_z, nodes=nodes,
                         actuator=actuator, state_node=state_node)


def state_names(n_links: int = 2) -> tuple[str, ...]:
    """The states ``y = (q, q', q'', T)`` of one node of ``n_links`` links (:data:`STATE_NAMES`
    for two)."""
    if n_links == 2:
        return STATE_NAMES
    r = range(1, n_links + 1)
    return (*(f"q{i}" for i in r), *(f"q{i}'" for i in r), *(f"q{i}''" for i in r), "T")


def _state_node_function(model: Model, actuator: ca.Function,
                         booking: EcdSettings) -> ca.Function:
    """:attr:`CycleAverages.state_node`: the node quantities from ``y = (q, q', q'', T)``.

    Two links: :data:`NODE_FUNCTION_NAMES`; a chain: ``phi`` (n - 1) and ``E`` (n) in
    place of ``phi12``, ``E1``, ``E2``.
    """
    n = model.n_links
    names = state_names(n)
    y = ca.SX.sym("y", len(names))
    F = ca.SX.sym("F", 2)
    p = ca.SX.sym("p", 4 * n + 2)
    drive = ca.SX.sym("drive", DRIVE_SIZE if n == 2 else drive_layout(n)[1])
    w = 2 * np.pi / y[names.index("T")]
    q, dq, ddq = y[0:n], w * y[n:2 * n], w**2 * y[2 * n:3 * n]
    pf = model.power_flow.call({"q": q, "dq": dq, "ddq": ddq, "F": F, "p": p})
    tau_m, _, P_el, _ = actuator(q, dq, ddq, pf["tau"], drive)
    if n == 2:
        two = _two_link_names(pf)
        if not booking.default:
            dE, dphi = booked_terms(q, dq, ddq, drive, springs=booking.springs_to_links,
                                    rotors=booking.rotors_to_links)
            two = {"phi12": two["phi12"] + dphi, "E1": two["E1"] + dE[0],
                   "E2": two["E2"] + dE[1]}
        return ca.Function("cycle_state_node", [y, F, p, drive],
                           [P_el, two["phi12"], two["E1"], two["E2"], tau_m, dq, q],
                           ["y", "F", "p", "drive"], list(NODE_FUNCTION_NAMES))
    return ca.Function("cycle_state_node", [y, F, p, drive],
                       [P_el, pf["phi"], pf["E"], tau_m, dq, q], ["y", "F", "p", "drive"],
                       ["electrical_power", "phi", "E", "motor_torque", "dq", "q"])
