"""Constructive witnesses that the energy ratios at a chain's interfaces are unbounded.

Notation
--------
A chain of ``n`` links; ``theta_k = q_1 + ... + q_k`` the absolute angle of link
``k`` [rad] (``-pi/2`` hangs down), ``E_k = K_k + V_k`` its energy [J]
(:attr:`ecd_opt.model.ChainModel.energies`). Interface ``i`` joins links ``i``
and ``i + 1`` (joint ``i + 1``); ``gamma_{b,a} = sup avg(E_a) / avg(E_b)``.
Each family is a periodic motion of period ``T = 2 pi / omega`` [s], averaged
by the periodic trapezoid rule on ``points`` nodes; links not named are held
at ``theta = hold``, ``-pi/2`` (hanging; the motion functions take another). Three
families:

- **spin** (``gamma_{i,i+1} = sup avg(E_{i+1}) / avg(E_i)``, every interface):
  links ``1..i`` still, link ``i + 1`` spins, ``theta_{i+1} = hold + omega t``
  (the links beyond it turn with it). ``K_i = 0``, ``V_i`` is constant and
  ``avg(E_{i+1}) = 1/2 (m_{i+1} lc_{i+1}^2 + I_{i+1}) omega^2 + avg(V_{i+1})``
  exactly, so the ratio grows like ``omega^2``.
- **bend** (``gamma_{i+1,i} = sup avg(E_i) / avg(E_{i+1})``, ``i >= 2``): links
  ``i - 1`` and ``i`` oscillate about their straight posture against each other,
  ``theta_{i-1} = hold + beta l_i / (l_{i-1} + l_i) sin(omega t)``,
  ``theta_i = hold - beta l_{i-1} / (l_{i-1} + l_i) sin(omega t)`` (a bend of
  amplitude ``beta`` [rad] at joint ``i``), link ``i + 1`` and beyond held at
  ``hold``. Joint ``i + 1`` then moves only at second order (by ``O(beta^2)``),
  so ``avg(K_{i+1}) ~ beta^4 omega^2`` while ``avg(K_i) ~ beta^2 omega^2``; with
  ``omega = omega_scale / beta^3`` the kinetic energies dominate and
  ``avg(E_i) / avg(E_{i+1}) -> C / beta^2``,
  ``C = 4 (m_i (l_i - lc_i)^2 + I_i) / (m_{i+1} l_i^2)`` (link ``i`` turns about
  its far end, which stays put to first order).
- **four-bar** (``gamma_{i+1,i}``, ``i >= 3``): links ``i - 2, i - 1, i`` with
  joints ``i - 2`` and ``i + 1`` fixed form a four-bar linkage (one degree of
  freedom; the ground is the segment between the two fixed joints). The crank
  ``theta_{i-2} = hold + crank sin(omega t)`` drives it from the reference
  posture ``(hold, hold + opening, hold - opening)``; links ``i - 1`` and ``i``
  close the loop, link ``i + 1`` rests at ``hold``. ``K_{i+1} = 0`` exactly, so
  ``avg(E_i) / avg(E_{i+1}) = (avg(K_i) + avg(V_i)) / V_{i+1}`` grows like
  ``omega^2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from ._links import as_chain
from .errors import InputError
from .model import Model, build_chain_model
from .params import ArmParams, ChainParams
from .result import ResultContract
from .status import SolveStatus

__all__ = ["ChainWitness", "WitnessMotion", "spin_witness", "bend_witness", "four_bar_witness",
           "interface_witnesses", "spin_motion", "bend_motion", "four_bar_motion",
           "DEFAULT_SPIN_RATES", "DEFAULT_CRANK_RATES", "DEFAULT_BENDS", "FAMILIES"]

#: default spin rates omega [rad/s] (up to far beyond the motions of the NLP's box)
DEFAULT_SPIN_RATES: tuple[float, ...] = (1.0, 10.0, 100.0, 1e3, 1e4)
#: default crank rates omega [rad/s] of the four-bar (a small crank: its K_i grows slower)
DEFAULT_CRANK_RATES: tuple[float, ...] = (1.0, 10.0, 100.0, 1e3, 1e4, 1e5)
#: default bend amplitudes beta [rad] (decreasing: the ratio grows like 1/beta^2)
DEFAULT_BENDS: tuple[float, ...] = (0.3, 0.1, 0.03, 0.01, 0.003)
#: the families and the law of their growth
FAMILIES: dict[str, str] = {"spin": "omega^2", "bend": "beta^-2", "four-bar": "omega^2"}
#: half opening [rad] of the four-bar's reference posture at joints i - 1 and i
FOUR_BAR_OPENING = 0.6


@dataclass(frozen=True)
class WitnessMotion:
    """One periodic motion of a witness family at the trapezoid nodes.

    Attributes
    ----------
    omega : float
        Angular frequency [rad/s]; the period is ``T = 2 pi / omega``.
    theta, dtheta : ndarray (n, N)
        Absolute link angles [rad] and their rates [rad/s] at the nodes ``t_k = k T / N``.
    """

    omega: float
    theta: NDArray[np.float64]
    dtheta: NDArray[np.float64]

    @property
    def T(self) -> float:
        """Period [s]."""
        return 2 * np.pi / self.omega

    @property
    def t(self) -> NDArray[np.float64]:
        """The node times [s]."""
        return self.T * np.arange(self.theta.shape[1]) / self.theta.shape[1]

    @property
    def q(self) -> NDArray[np.float64]:
        """Joint angles ``q_k = theta_k - theta_{k-1}`` (n, N) [rad]."""
        return np.diff(self.theta, axis=0, prepend=0.0)

    @property
    def dq(self) -> NDArray[np.float64]:
        """Joint rates (n, N) [rad/s]."""
        return np.diff(self.dtheta, axis=0, prepend=0.0)


@dataclass(frozen=True, repr=False)
class ChainWitness(ResultContract):
    """Ratios ``avg(E_numerator) / avg(E_denominator)`` along one witness family.

    Attributes
    ----------
    family : {"spin", "bend", "four-bar"}
        The family (module docstring).
    interface : int
        Interface ``i`` (links ``i`` and ``i + 1``).
    numerator, denominator : int
        The links (1-based) whose average energies are divided.
    parameter : {"omega", "beta"}
        The family's parameter, in the order of growth.
    values : ndarray (K,)
        Its values (``omega`` [rad/s] or ``beta`` [rad]).
    omega : ndarray (K,)
        Angular frequency of each member [rad/s] (``T = 2 pi / omega``).
    E_avg, K_avg : ndarray (K, n)
        Average energy and kinetic energy of every link [J].
    constant : float
        The growth constant: ``ratio ~ constant omega^2`` (spin: ``1/2 (m lc^2 +
        I)_{i+1} / V_i``; four-bar: ``avg(K_i) / (omega^2 V_{i+1})``) or ``ratio ->
        constant / beta^2`` (bend, the closed form of the module docstring).
    reason : str
        Why the ratio is unbounded, in words.
    points : int
        Quadrature nodes per period.

    ``success`` (``status`` ``SOLVED``) when the ratios increase strictly along
    the family (:attr:`unbounded`).
    """

    family: str
    interface: int
    numerator: int
    denominator: int
    parameter: str
    values: NDArray[np.float64]
    omega: NDArray[np.float64]
    E_avg: NDArray[np.float64] = field(repr=False)
    K_avg: NDArray[np.float64] = field(repr=False)
    constant: float = 0.0
    reason: str = ""
    points: int = 64

    _headline: ClassVar[tuple[str, ...]] = ("family", "numerator", "denominator", "values",
                                            "ratio", "unbounded")
    _json_properties: ClassVar[tuple[str, ...]] = ("unbounded", "law", "label", "ratio")

    @property
    def label(self) -> str:
        """``E{a}/E{b}``."""
        return f"E{self.numerator}/E{self.denominator}"

    @property
    def E_num_avg(self) -> NDArray[np.float64]:
        """``avg(E_numerator)`` per member [J]."""
        return self.E_avg[:, self.numerator - 1]

    @property
    def E_den_avg(self) -> NDArray[np.float64]:
        """``avg(E_denominator)`` per member [J]."""
        return self.E_avg[:, self.denominator - 1]

    @property
    def ratio(self) -> NDArray[np.float64]:
        """``avg(E_numerator) / avg(E_denominator)`` per member [-]."""
        return self.E_num_avg / self.E_den_avg

    @property
    def law(self) -> str:
        """How the ratio grows: ``omega^2`` or ``beta^-2``."""
        return FAMILIES[self.family]

    @property
    def unbounded(self) -> bool:
        """The ratios increase strictly along the family."""
        return bool(self.ratio.size > 1 and np.all(np.diff(self.ratio) > 0))

    @property
    def success(self) -> bool:
        """The ratios grow along the family."""
        return self.unbounded

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when :attr:`unbounded`, else ``FAILED``."""
        return SolveStatus.SOLVED if self.unbounded else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """In words."""
        grows = "increases strictly" if self.unbounded else "does not increase strictly"
        return f"avg({self.label}) {grows} along the {self.family} family"

    @property
    def stats(self) -> dict[str, Any]:
        """``points`` and the number of members."""
        return {"points": self.points, "members": int(self.values.size)}

    def summary(self) -> str:
        """Readable table."""
        lines = [f"{self.family} witness of avg({self.label}) at interface {self.interface}: "
                 f"{self.reason}"]
        if self.parameter == "omega":
            lines.append("   omega [rad/s]   ratio")
            lines += [f"  {w:14.6g}   {r:.9g}" for w, r in zip(self.omega, self.ratio)]
        else:
            lines.append(f"  {self.parameter + ' [rad]':>14s}   omega [rad/s]   ratio")
            lines += [f"  {x:14.6g}   {w:13.6g}   {r:.9g}"
                      for x, w, r in zip(self.values, self.omega, self.ratio)]
        lines.append(f"  -> grows like {self.constant:.6g} {self.law}: unbounded"
                     if self.unbounded else "  -> does not grow strictly")
        return "\n".join(lines)


def _model_for(arm: ChainParams, model: Model | None) -> Model:
    if model is None:
        return build_chain_model(arm.n_links)
    if model.n_links != arm.n_links:
        raise InputError(f"model: built for {model.n_links} links, the arm has {arm.n_links}")
    return model


def _interface(arm: ChainParams, interface: int, lowest: int) -> int:
    n = arm.n_links
    if lowest > n - 1:
        raise InputError(f"interface: this family needs interface >= {lowest}, a chain of "
                         f"{n} links has interfaces 1..{n - 1}")
    return v.integer("interface", interface, lowest, n - 1)


def _rates(name: str, values: ArrayLike, hi: float | None = None) -> NDArray[np.float64]:
    w = np.atleast_1d(np.asarray(values, dtype=float))
    if w.ndim != 1 or w.size == 0:
        raise InputError(f"{name} must be a non-empty list of positive numbers")
    for k, x in enumerate(w):
        v.positive(f"{name}[{k}]", x, hi)
    return w


def _phase(points: int) -> NDArray[np.float64]:
    return 2 * np.pi * np.arange(points) / points


def _held(n: int, points: int, hold: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return np.full((n, points), hold), np.zeros((n, points))


def spin_motion(chain: ChainParams, interface: int, omega: float, *,
                hold: float = -np.pi / 2, points: int = 64) -> WitnessMotion:
    """Links ``1..i`` at ``hold``, links ``i + 1..n`` turning at ``omega`` [rad/s]."""
    i = interface
    theta, dtheta = _held(chain.n_links, points, hold)
    theta[i:] = hold + _phase(points)
    dtheta[i:] = omega
    return WitnessMotion(omega=float(omega), theta=theta, dtheta=dtheta)


def bend_motion(chain: ChainParams, interface: int, beta: float, *, omega: float,
                hold: float = -np.pi / 2, points: int = 64) -> WitnessMotion:
    """Links ``i - 1`` and ``i`` bent by ``beta`` [rad] at joint ``i`` about the straight
    posture ``hold``, at ``omega`` [rad/s]; the others at ``hold``."""
    i = interface
    la, lb = chain.links[i - 2].l, chain.links[i - 1].l
    theta, dtheta = _held(chain.n_links, points, hold)
    s, c = np.sin(_phase(points)), np.cos(_phase(points))
    for row, share in ((i - 2, lb / (la + lb)), (i - 1, -la / (la + lb))):
        theta[row] += beta * share * s
        dtheta[row] = beta * share * omega * c
    return WitnessMotion(omega=float(omega), theta=theta, dtheta=dtheta)


def four_bar_motion(chain: ChainParams, interface: int, omega: float, *, crank: float = 0.1,
                    hold: float = -np.pi / 2, points: int = 64) -> WitnessMotion:
    """The four-bar of links ``i - 2, i - 1, i`` (joints ``i - 2`` and ``i + 1`` fixed),
    cranked by ``crank sin(omega t)`` at link ``i - 2``; the others at ``hold``.

    Raises
    ------
    InputError
        When the loop cannot close along the cycle (too large a crank).
    """
    i = interface
    la, lb, lc = (chain.links[k].l for k in (i - 3, i - 2, i - 1))
    th0 = np.array([hold, hold + FOUR_BAR_OPENING, hold - FOUR_BAR_OPENING])
    pin = np.stack([np.cos(th0), np.sin(th0)]) @ np.array([la, lb, lc])  # from joint i - 2
    phase = _phase(points)
    cr = hold + crank * np.sin(phase)
    r = pin[:, None] - la * np.stack([np.cos(cr), np.sin(cr)])  # joint i - 1 -> joint i + 1
    d = np.hypot(r[0], r[1])
    cos_a = (lb**2 + d**2 - lc**2) / (2 * lb * d)
    if np.any(np.abs(cos_a) >= 1 - 1e-9):
        raise InputError(f"crank: {crank:g} rad breaks the four-bar loop of links {i - 2}.."
                         f"{i} (it cannot close); give a smaller crank amplitude")
    r0 = pin - la * np.array([np.cos(hold), np.sin(hold)])
    side = np.sign(np.sin(th0[1] - np.arctan2(r0[1], r0[0])))  # the reference's branch
    th1 = np.arctan2(r[1], r[0]) + side * np.arccos(cos_a)
    end = r - lb * np.stack([np.cos(th1), np.sin(th1)])
    theta3 = np.vstack([cr, np.unwrap(th1), np.unwrap(np.arctan2(end[1], end[0]))])
    # rates: la n(th_a) w_a + lb n(th_b) w_b + lc n(th_c) w_c = 0, w_a = crank omega cos
    rates = np.empty((3, points))
    rates[0] = crank * omega * np.cos(phase)
    for k in range(points):
        n0, n1, n2 = (np.array([-np.sin(x), np.cos(x)]) for x in theta3[:, k])
        rates[1:, k] = np.linalg.solve(np.column_stack([lb * n1, lc * n2]),
                                       -la * n0 * rates[0, k])
    theta, dtheta = _held(chain.n_links, points, hold)
    theta[i - 3:i], dtheta[i - 3:i] = theta3, rates
    return WitnessMotion(omega=float(omega), theta=theta, dtheta=dtheta)


def _averages(model: Model, p: NDArray[np.float64],
              motions: list[WitnessMotion]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(E_avg, K_avg)``, each ``(members, n)``: node averages along each motion."""
    n, points = motions[0].theta.shape
    f = model.energies.map(points)
    E, K = np.empty((len(motions), n)), np.empty((len(motions), n))
    for k, m in enumerate(motions):
        out = f.call({"q": m.q, "dq": m.dq, "p": p})
        E[k] = [float(np.mean(np.asarray(out[f"E{j}"]))) for j in range(1, n + 1)]
        K[k] = [float(np.mean(np.asarray(out[f"K{j}"]))) for j in range(1, n + 1)]
    return E, K


def _witness(family: str, pair: tuple[int, int], parameter: tuple[str, NDArray[np.float64]],
             averages: tuple[NDArray[np.float64], NDArray[np.float64]],
             motions: list[WitnessMotion], growth: tuple[float, str]) -> ChainWitness:
    """``pair`` numerator and denominator, ``growth`` the constant and the reason."""
    (num, den), (name, values), (E, K), (constant, reason) = pair, parameter, averages, growth
    return ChainWitness(family=family, interface=min(num, den), numerator=num, denominator=den,
                        parameter=name, values=values,
                        omega=np.array([m.omega for m in motions]), E_avg=E, K_avg=K,
                        constant=float(constant), reason=reason,
                        points=int(motions[0].theta.shape[1]))


def spin_witness(
    arm: ArmParams | ChainParams | None = None,
    interface: int = 1,
    omegas: ArrayLike = DEFAULT_SPIN_RATES,
    *,
    hold: float = -np.pi / 2,
    points: int = 64,
    model: Model | None = None,
) -> ChainWitness:
    """Links ``1..i`` still, link ``i + 1`` spinning: ``avg(E_{i+1}) / avg(E_i)`` grows.

    Parameters
    ----------
    arm : ArmParams or ChainParams, optional
        The arm (default: the paper's two-link arm).
    interface : int
        Interface ``i`` in ``1..n-1``.
    omegas : array_like
        Spin rates [rad/s], each > 0, increasing for a growing ratio.
    hold : float
        Absolute angle of the still links and the spin's start [rad].
    points : int
        Trapezoid nodes per period (>= 3).
    model : Model, optional
        A built model of the arm's links (chain or two-link).

    Returns
    -------
    ChainWitness
    """
    chain = as_chain(arm)
    i = _interface(chain, interface, 1)
    w = _rates("omegas", omegas)
    hold = v.finite("hold", hold)
    points = v.integer("points", points, 3, 1 << 16)
    motions = [spin_motion(chain, i, om, hold=hold, points=points) for om in w]
    E, K = _averages(_model_for(chain, model), chain.to_vector(), motions)
    link = chain.links[i]
    constant = 0.5 * (link.m * link.lc**2 + link.I) / float(E[0, i - 1])
    reason = (f"links 1..{i} still and link {i + 1} spinning at omega: K{i} = 0 and V{i} is "
              f"constant while avg(K{i + 1}) = 1/2 (m{i + 1} lc{i + 1}^2 + I{i + 1}) omega^2 "
              "grows without bound")
    return _witness("spin", (i + 1, i), ("omega", w), (E, K), motions, (constant, reason))


def bend_witness(
    arm: ArmParams | ChainParams | None = None,
    interface: int = 2,
    bends: ArrayLike = DEFAULT_BENDS,
    *,
    omega_scale: float = 1.0,
    points: int = 64,
    model: Model | None = None,
) -> ChainWitness:
    """Links ``i - 1``, ``i`` bent about their straight posture: ``avg(E_i) / avg(E_{i+1})``.

    Parameters
    ----------
    arm : ChainParams
        A chain of 3 or more links.
    interface : int
        Interface ``i`` in ``2..n-1``.
    bends : array_like
        Bend amplitudes ``beta`` at joint ``i`` [rad], each in ``(0, 1]``,
        decreasing for a growing ratio.
    omega_scale : float
        ``omega = omega_scale / beta^3`` [rad/s], > 0.
    points : int
        Trapezoid nodes per period (>= 8).
    model : Model, optional
        A built model of the chain.

    Returns
    -------
    ChainWitness
    """
    chain = as_chain(arm)
    i = _interface(chain, interface, 2)
    beta = _rates("bends", bends, 1.0)
    scale = v.positive("omega_scale", omega_scale)
    points = v.integer("points", points, 8, 1 << 16)
    motions = [bend_motion(chain, i, b, omega=scale / b**3, points=points) for b in beta]
    E, K = _averages(_model_for(chain, model), chain.to_vector(), motions)
    li, lo = chain.links[i - 1], chain.links[i]
    constant = 4 * (li.m * (li.l - li.lc) ** 2 + li.I) / (lo.m * li.l**2)
    reason = (f"links {i - 1} and {i} oscillate against each other about their straight "
              f"posture (a bend beta at joint {i}), link {i + 1} held: joint {i + 1} moves only "
              f"at second order, so avg(K{i + 1}) ~ beta^4 omega^2 while avg(K{i}) ~ beta^2 "
              f"omega^2, and with omega = {scale:g} / beta^3 the ratio tends to "
              f"{constant:.6g} / beta^2")
    return _witness("bend", (i, i + 1), ("beta", beta), (E, K), motions, (constant, reason))


def four_bar_witness(
    arm: ArmParams | ChainParams | None = None,
    interface: int = 3,
    omegas: ArrayLike = DEFAULT_CRANK_RATES,
    *,
    crank: float = 0.1,
    points: int = 64,
    model: Model | None = None,
) -> ChainWitness:
    """The four-bar of links ``i - 2, i - 1, i`` with joint ``i + 1`` pinned: ``K_{i+1} = 0``.

    Parameters
    ----------
    arm : ChainParams
        A chain of 4 or more links.
    interface : int
        Interface ``i`` in ``3..n-1``.
    omegas : array_like
        Crank rates [rad/s], each > 0, increasing for a growing ratio.
    crank : float
        Crank amplitude [rad] in ``(0, 1]``; the loop must close along the cycle.
    points : int
        Trapezoid nodes per period (>= 8).
    model : Model, optional
        A built model of the chain.

    Returns
    -------
    ChainWitness
    """
    chain = as_chain(arm)
    i = _interface(chain, interface, 3)
    w = _rates("omegas", omegas)
    crank = v.positive("crank", crank, 1.0)
    points = v.integer("points", points, 8, 1 << 16)
    motions = [four_bar_motion(chain, i, om, crank=crank, points=points) for om in w]
    E, K = _averages(_model_for(chain, model), chain.to_vector(), motions)
    constant = float(K[0, i - 1]) / w[0] ** 2 / float(E[0, i])
    reason = (f"links {i - 2}, {i - 1}, {i} with joints {i - 2} and {i + 1} fixed form a "
              f"four-bar linkage (one degree of freedom): they move while link {i + 1} rests, "
              f"K{i + 1} = 0 and avg(E{i}) / avg(E{i + 1}) = (avg(K{i}) + avg(V{i})) / "
              f"V{i + 1} grows like omega^2")
    return _witness("four-bar", (i, i + 1), ("omega", w), (E, K), motions, (constant, reason))


def interface_witnesses(
    arm: ArmParams | ChainParams | None,
    interface: int,
    *,
    proximal_over_distal: bool,
    model: Model | None = None,
) -> tuple[ChainWitness, ...]:
    """The witness families of one ratio at interface ``i`` (empty when it is bounded).

    Parameters
    ----------
    arm : ArmParams or ChainParams
        The arm.
    interface : int
        Interface ``i`` in ``1..n-1``.
    proximal_over_distal : bool
        ``avg(E_i) / avg(E_{i+1})`` (``gamma_{i+1,i}``: bend for ``i >= 2``, and
        four-bar for ``i >= 3``; none for ``i = 1``, where it is bounded) instead of
        ``avg(E_{i+1}) / avg(E_i)`` (``gamma_{i,i+1}``: spin).
    model : Model, optional
        A built model of the arm.

    Returns
    -------
    tuple of ChainWitness
    """
    chain = as_chain(arm)
    i = _interface(chain, interface, 1)
    model = _model_for(chain, model)
    if not proximal_over_distal:
        return (spin_witness(chain, i, model=model),)
    out: list[ChainWitness] = []
    if i >= 3:
        out.append(four_bar_witness(chain, i, model=model))
    if i >= 2:
        out.append(bend_witness(chain, i, model=model))
    return tuple(out)
