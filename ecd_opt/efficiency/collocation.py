"""An independent check of an efficiency optimum: the same problem by direct collocation.

Notation
--------
``q``, ``dq``, ``ddq`` joint angles [rad], speeds [rad/s], accelerations
[rad/s^2]; ``T`` period [s]; ``t_b = f T`` the time at ``B``; ``K``
intervals, ``K_a = round(K f)`` of them on ``[0, t_b]`` and ``K_b = K -
K_a`` on ``[t_b, T]`` (widths ``h_a = f T / K_a``, ``h_b = (1 - f) T /
K_b``); knots ``t_k`` (``k = 0 .. K - 1``, the knot ``K`` is knot 0: the
motion is periodic) and interval midpoints. ``P_i`` the input power of
joint ``i`` [W] (``tau_m dq + R (tau_m / (n k))^2``, the motor torque
``tau_m`` of :mod:`ecd_opt.actuator`), ``rho`` the regeneration
efficiency, ``s`` slacks bounding the positive part of each bus row;
``eta = W_out / E_in`` [-].

The transcription is Hermite-Simpson collocation (compressed form) of the
double integrator ``d(q, dq)/dt = (dq, ddq)``: states ``(q, dq)`` at the
knots, controls ``ddq`` at the knots and midpoints, the midpoint state
``x_m = (x_k + x_{k+1}) / 2 + h (f_k - f_{k+1}) / 8`` and the defects
``x_{k+1} - x_k = h (f_k + 4 f_m + f_{k+1}) / 6``. The rigid-body torque is
the arm's inverse dynamics (:mod:`ecd_opt.model`); ``E_in`` and the
averages of ``phi12``, ``E1``, ``E2`` are Simpson's rule over each interval
(epigraph slacks at knots and midpoints, as in
:mod:`ecd_opt.efficiency._epigraph`). The problem is the efficiency NLP of
``docs/conventions.md`` section 8 over any such motion: ``q(0) = qA``,
``dq(0) = 0``, ``q(t_b) = qB``, ``dq(t_b) = 0``, ``T_min <= T <= T_max``,
the ECD class ``phi12_avg >= phi_min`` and the averaged second law, the
torque, speed and joint limits at the knots and midpoints.

It shares only the arm model and the drive with the package's Fourier NLP
(no Fourier basis, no quadrature nodes, no derivatives of its own, its own
solver through CasADi's ``Opti``: the one solve of the package not made
through :mod:`ecd_opt._nlp`), so the two transcriptions agreeing is
evidence for both. A Fourier motion with ``m`` harmonics is one motion of
this class (up to the collocation's discretisation error), so on a drive
with losses the collocation optimum on a fine mesh bounds what more
harmonics can give; on a drive without losses its torque peaks grow with
the mesh (the problem has no smooth optimum).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from ..actuator import build_actuator
from ..config.core import BASE_HARMONICS, Config
from ..config.drive import DRIVE_INDEX
from ..errors import InputError
from ..fourier import FourierTrajectory
from ..model import ArmModel, build_arm_model
from ..result import ResultContract
from ..status import SolveStatus, status_from_ipopt
from .verification import high_harmonic_share

__all__ = ["CollocationOptions", "CollocationResult", "solve_collocation", "SCHEMES"]

#: transcriptions
SCHEMES: tuple[str, ...] = ("hermite_simpson",)
#: W, the slacks start this far above the positive part of their rows
_SLACK_MARGIN = 1e-3


@dataclass(frozen=True)
class CollocationOptions:
    """How :func:`solve_collocation` transcribes and solves.

    Attributes
    ----------
    intervals : int
        Mesh intervals ``K`` per period (4 to 10,000).
    ecd : bool
        Impose the ECD class and the averaged second law.
    scheme : str
        ``"hermite_simpson"``.
    max_iter : int
        Ipopt iteration limit (1 to 100,000).
    tol : float
        Ipopt tolerance, in ``(0, 1e-2]``.
    """

    intervals: int = 100
    ecd: bool = True
    scheme: str = "hermite_simpson"
    max_iter: int = 3000
    tol: float = 1e-8

    def __post_init__(self) -> None:
        object.__setattr__(self, "intervals", v.integer("intervals", self.intervals, 4, 10_000))
        if self.scheme not in SCHEMES:
            raise InputError(f"scheme must be one of {', '.join(SCHEMES)}, got {self.scheme!r}")
        object.__setattr__(self, "max_iter", v.integer("max_iter", self.max_iter, 1, 100_000))
        tol = v.positive("tol", self.tol)
        if tol > 1e-2:
            raise InputError(f"tol must be in (0, 0.01], got {tol!r}")
        object.__setattr__(self, "tol", tol)


@dataclass(frozen=True, repr=False)
class CollocationResult(ResultContract):
    """The collocation optimum (figures on its own mesh).

    Attributes
    ----------
    success : bool
        Ipopt converged.
    status : SolveStatus
        Ipopt's status.
    message : str
        Ipopt's ``return_status``.
    stats : dict
        ``iterations``, ``seconds``, ``intervals``, ``scheme``.
    eta, E_in, W_out : float
        Efficiency [-], input and useful energy per cycle [J].
    T : float
        Period [s].
    phi12_avg, E1_avg, E2_avg : float
        Averages [W], [J], [J].
    tau_peak : tuple of float
        Peaks of the motor torques over knots and midpoints [N m].
    torque_high_share : float
        Share of the motor torques' power above the base harmonics [-]
        (:func:`~ecd_opt.efficiency.verification.high_harmonic_share`, on
        the knots and midpoints interpolated to an even grid).
    t : ndarray
        Times of the knots and midpoints, increasing [s].
    q, dq, ddq, tau : ndarray (2, n)
        Angles, speeds, accelerations and motor torques there.
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    eta: float
    E_in: float
    W_out: float
    T: float
    phi12_avg: float
    E1_avg: float
    E2_avg: float
    tau_peak: tuple[float, float]
    torque_high_share: float
    t: NDArray[np.float64] = field(repr=False)
    q: NDArray[np.float64] = field(repr=False)
    dq: NDArray[np.float64] = field(repr=False)
    ddq: NDArray[np.float64] = field(repr=False)
    tau: NDArray[np.float64] = field(repr=False)

    _headline: ClassVar[tuple[str, ...]] = ("eta", "T", "tau_peak", "torque_high_share")
    _json_exclude: ClassVar[tuple[str, ...]] = ("t", "q", "dq", "ddq", "tau")


def solve_collocation(config: Config, gamma: float, start: FourierTrajectory,
                      options: CollocationOptions | None = None, *,
                      model: ArmModel | None = None) -> CollocationResult:
    """The efficiency optimum of ``config``'s task by direct collocation, started from ``start``.

    Parameters
    ----------
    config : Config
        Task, arm, drive and ``[solve]`` bounds and limits (co-designed
        springs are not supported; a fixed spring is).
    gamma : float
        Second-law weight [-], > 0.
    start : FourierTrajectory
        The initial motion, sampled at the knots and midpoints (e.g. the
        package's optimum, ``result.trajectory``).
    options : CollocationOptions, optional
        Mesh and solver settings.
    model : ArmModel, optional
        Reuse a built arm model.

    Returns
    -------
    CollocationResult

    Raises
    ------
    InputError
        For co-designed springs, ``gamma <= 0`` or a task with ``W_out <= 0``.
    """
    opt = CollocationOptions() if options is None else options
    gamma = v.positive("gamma", gamma)
    if config.springs.mode == "codesign":
        raise InputError("springs: the collocation check takes a fixed spring, not co-design")
    W_out = config.task.W_out
    if not W_out > 0:
        raise InputError(f"task: W_out = {W_out:.6g} J must be > 0")
    model = build_arm_model() if model is None else model
    mesh = _Mesh.of(opt.intervals, config.task.tb_fraction)
    t0 = time.perf_counter()
    opti = ca.Opti()
    tr = _transcribe(opti, config, gamma, mesh, opt.ecd, model)
    _initial_guess(opti, tr, start, mesh, _point_function(model))
    opti.solver("ipopt", {"expand": True, "print_time": False, "ipopt.sb": "yes"},
                {"print_level": 0, "max_iter": opt.max_iter, "tol": opt.tol,
                 "mu_strategy": "adaptive"})
    sol = opti.solve_limited()
    stats = opti.stats()
    message = str(stats.get("return_status", "unknown"))
    return _result(sol, tr, mesh, config, W_out, {
        "iterations": int(stats.get("iter_count", -1)), "seconds": time.perf_counter() - t0,
        "intervals": opt.intervals, "scheme": opt.scheme, "success": bool(stats["success"]),
        "message": message})


@dataclass(frozen=True)
class _Mesh:
    """Interval widths as fractions of ``T`` (``frac``), ``K`` and the knot of ``B``."""

    K: int
    K_a: int
    frac: NDArray[np.float64]

    @classmethod
    def of(cls, K: int, f: float) -> _Mesh:
        K_a = min(max(int(round(K * f)), 1), K - 1)
        frac = np.concatenate([np.full(K_a, f / K_a), np.full(K - K_a, (1.0 - f) / (K - K_a))])
        return cls(K=K, K_a=K_a, frac=frac)

    def times(self, T: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Knot and midpoint times [s] for the period ``T``."""
        h = T * self.frac
        knots = np.concatenate([[0.0], np.cumsum(h)[:-1]])
        return knots, knots + h / 2


@dataclass(frozen=True)
class _Transcription:
    """The Opti variables and expressions of one collocation NLP."""

    T: Any
    Q: Any
    V: Any
    U: Any
    Um: Any
    S: Any
    Sm: Any
    E_in: Any
    phi12: Any
    E1: Any
    E2: Any
    tau: Any
    tau_m: Any
    mid: Any
    drive: NDArray[np.float64]
    F: NDArray[np.float64]
    p: NDArray[np.float64]


def _point_function(model: ArmModel) -> ca.Function:
    """``(q, dq, ddq, F, p, drive) -> (bus rows, sum P, phi12, E1, E2, tau_m)`` at one instant."""
    q, dq, ddq = (ca.SX.sym(s, 2) for s in ("q", "dq", "ddq"))
    F, p = ca.SX.sym("F", 2), ca.SX.sym("p", 10)
    act = build_actuator()
    d = ca.SX.sym("drive", act.size1_in(4))
    pf = model.power_flow.call({"q": q, "dq": dq, "ddq": ddq, "F": F, "p": p})
    tau_m, _, P, _ = act(q, dq, ddq, pf["tau"], d)
    beta = d[DRIVE_INDEX["bus"]][0]
    bus = ca.vertcat(P[0] + beta * P[1], (1 - beta) * P[1])
    return ca.Function("collocation_point", [q, dq, ddq, F, p, d],
                       [bus, ca.sum1(P), pf["phi12"], pf["E1"], pf["E2"], tau_m])


def _drive(config: Config) -> NDArray[np.float64]:
    """The drive vector of the input power (mechanical: no copper loss, no regeneration)."""
    d = config.drive.to_vector(config.springs.fixed_vector())
    if config.drive.model == "mechanical":
        d[DRIVE_INDEX["R"]] = 0.0
        d[DRIVE_INDEX["regen"]] = 0.0
    return d


def _transcribe(opti: ca.Opti, config: Config, gamma: float, mesh: _Mesh, ecd: bool,
                model: ArmModel) -> _Transcription:
    """Variables, the Hermite-Simpson defects, boundary conditions, rows and the objective."""
    K, st = mesh.K, config.solve
    T = opti.variable()
    Q, V, U, Um, S, Sm = (opti.variable(2, K) for _ in range(6))
    h = T * ca.DM(mesh.frac).T  # 1 x K

    def nxt(X: Any) -> Any:
        return ca.horzcat(X[:, 1:], X[:, 0])

    Qn, Vn, Un = nxt(Q), nxt(V), nxt(U)
    H = ca.repmat(h, 2, 1)
    Qm = (Q + Qn) / 2 + H / 8 * (V - Vn)
    Vm = (V + Vn) / 2 + H / 8 * (U - Un)
    opti.subject_to(ca.vec(Qn - Q - H / 6 * (V + 4 * Vm + Vn)) == 0)
    opti.subject_to(ca.vec(Vn - V - H / 6 * (U + 4 * Um + Un)) == 0)
    qA, qB = config.task.joint_endpoints(config.arm)
    opti.subject_to(Q[:, 0] == qA)
    opti.subject_to(V[:, 0] == 0)
    opti.subject_to(Q[:, mesh.K_a] == qB)
    opti.subject_to(V[:, mesh.K_a] == 0)
    opti.subject_to(opti.bounded(st.T_min, T, st.T_max))
    drive = _drive(config)
    pt = _point_function(model).map(K)
    F, p = np.asarray(config.task.force, float), config.arm.to_vector()
    bus_k, P_k, phi_k, E1_k, E2_k, tau_k = pt(Q, V, U, F, p, drive)
    bus_m, P_m, phi_m, E1_m, E2_m, tau_mid = pt(Qm, Vm, Um, F, p, drive)
    opti.subject_to(ca.vec(S - bus_k) >= 0)
    opti.subject_to(ca.vec(Sm - bus_m) >= 0)
    opti.subject_to(ca.vec(S) >= 0)
    opti.subject_to(ca.vec(Sm) >= 0)
    rho = float(drive[DRIVE_INDEX["regen"]][0])

    def simpson(xk: Any, xm: Any) -> Any:  # oint x dt over the cycle, x at knots and midpoints
        return ca.sum2(h / 6 * (xk + 4 * xm + nxt(xk)))

    E_in = simpson((1 - rho) * ca.sum1(S) + rho * P_k, (1 - rho) * ca.sum1(Sm) + rho * P_m)
    phi12, E1, E2 = (simpson(a, b) / T for a, b in ((phi_k, phi_m), (E1_k, E1_m), (E2_k, E2_m)))
    if ecd:  # the averages as variables: the product row's Hessian is then 2 x 2, not dense
        Phi, D = opti.variable(), opti.variable()
        opti.subject_to(Phi * T == simpson(phi_k, phi_m))
        opti.subject_to(D * T == simpson(E1_k - gamma * E2_k, E1_m - gamma * E2_m))
        opti.subject_to(Phi >= float(st.interface_bounds(2)[0]))
        opti.subject_to(Phi * D <= 0)
    _limits(opti, config, ca.horzcat(Q, Qm), ca.horzcat(V, Vm), ca.horzcat(tau_k, tau_mid))
    opti.minimize(E_in / config.task.W_out)
    return _Transcription(T=T, Q=Q, V=V, U=U, Um=Um, S=S, Sm=Sm, E_in=E_in, phi12=phi12,
                          E1=E1, E2=E2, tau=tau_k, tau_m=tau_mid, mid=(Qm, Vm), drive=drive,
                          F=F, p=p)


def _limits(opti: ca.Opti, config: Config, q: Any, dq: Any, tau: Any) -> None:
    """Torque, speed and joint-position limits of ``[solve]`` at the knots and midpoints."""
    st = config.solve
    for lim, x in ((st.tau_max, tau), (st.speed_max, dq)):
        if lim is not None:
            for i in range(2):
                opti.subject_to(opti.bounded(-lim[i], x[i, :], lim[i]))
    lo = np.full(2, -np.inf) if st.q_min is None else np.array(st.q_min, float)
    hi = np.full(2, np.inf) if st.q_max is None else np.array(st.q_max, float)
    if st.keep_elbow:
        if config.task.elbow_signs(2)[0] > 0:
            lo[1] = max(lo[1], st.elbow_margin)
        else:
            hi[1] = min(hi[1], -st.elbow_margin)
    for i in range(2):
        if np.isfinite(lo[i]):
            opti.subject_to(q[i, :] >= lo[i])
        if np.isfinite(hi[i]):
            opti.subject_to(q[i, :] <= hi[i])


def _initial_guess(opti: ca.Opti, tr: _Transcription, start: FourierTrajectory, mesh: _Mesh,
                   point: ca.Function) -> None:
    """The start motion sampled at the knots and midpoints; slacks just above their rows."""
    if not isinstance(start, FourierTrajectory):
        raise InputError("start must be a FourierTrajectory (e.g. result.trajectory)")
    knots, mids = mesh.times(start.T)
    opti.set_initial(tr.T, start.T)
    m = point.map(mesh.K)
    for (Q, V, U, S), t in (((tr.Q, tr.V, tr.U, tr.S), knots), ((None, None, tr.Um, tr.Sm), mids)):
        q, dq, ddq = start.evaluate(t)
        for var, x in ((Q, q), (V, dq), (U, ddq)):
            if var is not None:
                opti.set_initial(var, x)
        bus = np.asarray(m(q, dq, ddq, tr.F, tr.p, tr.drive)[0])
        opti.set_initial(S, np.maximum(bus, 0.0) + _SLACK_MARGIN)


def _result(sol: Any, tr: _Transcription, mesh: _Mesh, config: Config, W_out: float,
            info: dict[str, Any]) -> CollocationResult:
    """The figures of the collocation optimum."""
    val = sol.value
    T = float(val(tr.T))
    E_in = float(val(tr.E_in))
    Qm, Vm = tr.mid
    knots, mids = mesh.times(T)
    order = np.argsort(np.concatenate([knots, mids]), kind="stable")
    t = np.concatenate([knots, mids])[order]

    def both(a: Any, b: Any) -> NDArray[np.float64]:
        return np.hstack([np.atleast_2d(val(a)), np.atleast_2d(val(b))])[:, order]

    tau = both(tr.tau, tr.tau_m)
    grid = np.linspace(0.0, T, 2 * mesh.K, endpoint=False)
    even = np.vstack([np.interp(grid, t, tau[i], period=T) for i in range(2)])
    success = info["success"]
    return CollocationResult(
        success=success, status=status_from_ipopt(info["message"]), message=info["message"],
        stats={k: info[k] for k in ("iterations", "seconds", "intervals", "scheme")},
        eta=W_out / E_in if E_in > 0 else float("nan"), E_in=E_in, W_out=W_out, T=T,
        phi12_avg=float(val(tr.phi12)), E1_avg=float(val(tr.E1)), E2_avg=float(val(tr.E2)),
        tau_peak=(float(np.abs(tau[0]).max()), float(np.abs(tau[1]).max())),
        torque_high_share=high_harmonic_share(even, BASE_HARMONICS), t=t,
        q=both(tr.Q, Qm), dq=both(tr.V, Vm), ddq=both(tr.U, tr.Um), tau=tau)

