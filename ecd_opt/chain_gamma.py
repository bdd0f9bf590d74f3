"""The sup-ratios ``gamma`` at every interface of a chain: finite or unbounded, and why.

Notation
--------
A chain of ``n`` links, ``E_k = K_k + V_k`` the energy of link ``k`` [J],
``theta_k = q_1 + ... + q_k`` its absolute angle [rad]. Interface ``i``
(``1 <= i <= n - 1``) joins links ``i`` and ``i + 1``; its two ratios are

- ``gamma_{i+1,i} = sup avg(E_i) / avg(E_{i+1})`` (proximal over distal; for two
  links ``gamma_21``), and
- ``gamma_{i,i+1} = sup avg(E_{i+1}) / avg(E_i)`` (distal over proximal,
  ``gamma_12``),

the sup over periodic motions. What is proved (``docs/gamma_and_variation.md``)
and checked here numerically, for every interface:

- ``gamma_{i,i+1}`` is unbounded: links ``1..i`` still, link ``i + 1`` spinning
  (:func:`ecd_opt.chain_witness.spin_witness`).
- ``gamma_{2,1}`` is finite: ``avg(E_1) / avg(E_2) <= max_t E_1 / E_2 <= max(max_q
  V_1 / V_2, sup K_1 / K_2)`` and joint 2 moves at first order with ``q_1'``, so
  ``K_1 / K_2 <= kappa = (m_1 lc_1^2 + I_1) (m_2 lc_2^2 + I_2) / (m_2 l_1^2 I_2)``
  (the largest eigenvalue of ``D_1`` against ``D_2``, reached with the elbow
  straight or folded). Both bounds are approached (at rest at the best static
  extremal; by fast small oscillations at ``q_2 = 0``), so ``gamma_{2,1} =
  max(max_q V_1 / V_2, kappa)``.
- ``gamma_{i+1,i}`` for ``i >= 2`` is unbounded: bending links ``i - 1`` and
  ``i`` about their straight posture moves joint ``i + 1`` only at second order
  (:func:`~ecd_opt.chain_witness.bend_witness`, ratio ``~ C / beta^2``); for
  ``i >= 3`` links ``i - 2, i - 1, i`` also form a four-bar linkage with joint
  ``i + 1`` pinned, ``K_{i+1} = 0`` (:func:`~ecd_opt.chain_witness.four_bar_witness`).

Every ratio also gets the multi-start NLP over the box of
:mod:`ecd_opt.pair_ratio` (for an unbounded ratio it ends on the box, and the
witnesses beat it) and the static extremals of its interface
(:mod:`ecd_opt.variation.chain_variation`).
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from ._io import to_jsonable
from ._links import as_chain
from .chain_witness import ChainWitness, WitnessMotion, interface_witnesses
from .config.core import Config, resolve_config
from .config.gamma import GammaSettings, t_bounds
from .errors import InputError
from .gamma import kinetic_bound_21
from .model import Model, build_chain_model
from .pair_ratio import PairRatioProblem, PairSupResult
from .params import ArmParams, ChainParams
from .result import ResultContract, raise_or_warn
from .status import SolveStatus
from .variation.chain_variation import (
    ChainStaticExtremal,
    build_chain_second_variation,
    chain_static_extremals,
)

__all__ = ["ChainGammaResult", "InterfaceRatio", "solve_chain_gamma", "kinetic_bound_21",
           "kinetic_motion"]

_LOG = logging.getLogger(__name__)

#: relative slack of the NLP over a finite sup (its quadrature equals the bound's)
SUP_RTOL = 1e-9
#: an NLP within this (relative) of a static sup found it
FOUND_RTOL = 1e-6
#: static extremals listed per interface by the summary (largest E_i / E_{i+1} first)
SUMMARY_EXTREMALS = 4


def kinetic_motion(arm: ArmParams | ChainParams, amplitude: float, *, omega: float,
                   hold: float = -np.pi / 2, points: int = 64) -> WitnessMotion:
    """A fast small oscillation whose ``avg(E_1) / avg(E_2)`` tends to :func:`kinetic_bound_21`.

    ``q_1 = hold + amplitude sin(omega t)``, ``q_2 = -r amplitude sin(omega t)`` with ``r =
    (D_2)_12 / (D_2)_22`` at ``q_2 = 0``; the links beyond 2 in line with link 2. As
    ``amplitude -> 0`` with ``amplitude omega -> inf`` the ratio tends to ``kappa``.

    Parameters
    ----------
    arm : ArmParams or ChainParams
        The arm.
    amplitude : float
        Amplitude of ``q_1`` [rad], in ``(0, 1]``.
    omega : float
        Angular frequency [rad/s], > 0.
    hold : float
        Mean of ``q_1`` [rad].
    points : int
        Trapezoid nodes (>= 8).

    Returns
    -------
    WitnessMotion
    """
    chain = as_chain(arm)
    amplitude = v.positive("amplitude", amplitude, 1.0)
    omega = v.positive("omega", omega)
    points = v.integer("points", points, 8, 1 << 16)
    one, two = chain.links[:2]
    r = (two.m * (two.lc**2 + one.l * two.lc) + two.I) / (two.m * two.lc**2 + two.I)
    phase = 2 * np.pi * np.arange(points) / points
    s, c = np.sin(phase), np.cos(phase)
    n = chain.n_links
    theta = np.full((n, points), v.finite("hold", hold) + amplitude * s)
    dtheta = np.tile(amplitude * omega * c, (n, 1))
    theta[1:] -= r * amplitude * s
    dtheta[1:] -= r * amplitude * omega * c
    return WitnessMotion(omega=omega, theta=theta, dtheta=dtheta)


@dataclass(frozen=True)
class InterfaceRatio:
    """One ratio ``gamma_{b,a} = sup avg(E_a) / avg(E_b)`` of an interface.

    Attributes
    ----------
    interface : int
        Interface ``i``.
    numerator, denominator : int
        ``a`` and ``b``.
    finite : bool
        Whether the sup is finite.
    sup : float
        The sup [-] (``inf`` when unbounded).
    attained : {"static", "fast motions", "unbounded"}
        At rest at ``posture``; approached by fast small oscillations (the kinetic
        bound, not attained); or not at all.
    posture : ndarray (n,)
        The best static extremal of this ratio [rad] (joints beyond ``i + 1`` do
        not enter and are 0).
    static_sup : float
        ``max_q V_a / V_b``, at ``posture`` [-].
    kinetic_bound : float or None
        ``kappa`` of :func:`kinetic_bound_21` (``gamma_{2,1}`` only).
    nlp : PairSupResult
        The multi-start NLP over the box.
    witnesses : tuple of ChainWitness
        The families whose ratio grows without bound (empty when finite).
    reason : str
        Why, in words.
    """

    interface: int
    numerator: int
    denominator: int
    finite: bool
    sup: float
    attained: str
    posture: NDArray[np.float64]
    static_sup: float
    kinetic_bound: float | None
    nlp: PairSupResult = field(repr=False)
    witnesses: tuple[ChainWitness, ...] = field(repr=False)
    reason: str = ""

    @property
    def label(self) -> str:
        """``gamma_{b}{a}`` (``gamma_21`` is ``sup avg(E1) / avg(E2)``)."""
        return f"gamma_{self.denominator}{self.numerator}"

    @property
    def consistent(self) -> bool:
        """The numbers agree with the verdict: a finite sup is not exceeded by the NLP
        (and is found by it when static); an unbounded one has growing witnesses that
        beat the NLP's box."""
        r = self.nlp.ratio
        if self.finite:
            found = self.attained != "static" or r >= self.sup * (1 - FOUND_RTOL)
            return bool(r <= self.sup * (1 + SUP_RTOL) and found)
        return bool(self.witnesses) and all(
            w.unbounded and float(np.max(w.ratio)) > r for w in self.witnesses)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``sup`` is ``null`` when unbounded)."""
        return dict(to_jsonable({
            "label": self.label, "interface": self.interface, "numerator": self.numerator,
            "denominator": self.denominator, "finite": self.finite, "sup": self.sup,
            "attained": self.attained, "posture": self.posture, "static_sup": self.static_sup,
            "kinetic_bound": self.kinetic_bound, "reason": self.reason,
            "consistent": self.consistent, "nlp": self.nlp.to_dict(),
            "witnesses": [w.to_dict() for w in self.witnesses]}))


@dataclass(frozen=True, repr=False)
class ChainGammaResult(ResultContract):
    """Every interface's two ratios, with their static extremals.

    Attributes
    ----------
    n_links : int
        Links ``n``.
    rows : tuple of InterfaceRatio
        Per interface ``i = 1..n-1`` (or those asked for), ``gamma_{i+1,i}`` then
        ``gamma_{i,i+1}``.
    extremals : tuple of tuple of ChainStaticExtremal
        The static extremals of each interface in ``rows`` (sorted by
        ``E_i / E_{i+1}``, largest first).
    seconds : float
        Wall time [s].
    seed : int
        Seed of the NLP starts.
    """

    n_links: int
    rows: tuple[InterfaceRatio, ...]
    extremals: tuple[tuple[ChainStaticExtremal, ...], ...] = field(repr=False)
    seconds: float = 0.0
    seed: int = 0

    _headline: ClassVar[tuple[str, ...]] = ("n_links", "finite_labels", "seconds")
    _json_exclude: ClassVar[tuple[str, ...]] = ("rows", "extremals")
    _json_properties: ClassVar[tuple[str, ...]] = ("table", "static_extremals",
                                                   "finite_labels")

    @property
    def success(self) -> bool:
        """Every NLP converged and every row is :attr:`InterfaceRatio.consistent`."""
        return all(r.nlp.success and r.consistent for r in self.rows)

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` on success, else ``FAILED``."""
        return SolveStatus.SOLVED if self.success else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """In words."""
        bad = [r.label for r in self.rows if not (r.nlp.success and r.consistent)]
        if bad:
            return f"not confirmed numerically: {', '.join(bad)}"
        finite = ", ".join(self.finite_labels) or "none"
        return f"finite: {finite}; every other ratio is unbounded (witnesses)"

    @property
    def stats(self) -> dict[str, Any]:
        """``seconds`` and the NLP iterations."""
        return {"seconds": self.seconds, "iterations": sum(r.nlp.iterations for r in self.rows)}

    @property
    def finite_labels(self) -> list[str]:
        """Labels of the finite ratios."""
        return [r.label for r in self.rows if r.finite]

    @property
    def table(self) -> list[dict[str, Any]]:
        """One dict per row (:meth:`InterfaceRatio.to_dict`)."""
        return [r.to_dict() for r in self.rows]

    @property
    def static_extremals(self) -> list[list[dict[str, Any]]]:
        """Per interface of ``rows``, its static extremals as dicts."""
        return [[e.to_dict() for e in ex] for ex in self.extremals]

    def row(self, numerator: int, denominator: int) -> InterfaceRatio:
        """The row of ``avg(E_numerator) / avg(E_denominator)``."""
        for r in self.rows:
            if (r.numerator, r.denominator) == (numerator, denominator):
                return r
        raise InputError(f"no row E{numerator}/E{denominator} in this result")

    def summary(self) -> str:
        """The table: pair, sup, where, finite or unbounded."""
        lines = [f"gamma per interface of a chain of {self.n_links} links "
                 "(gamma_ba = sup avg(E_a) / avg(E_b) over periodic motions)",
                 f"  {'gamma':8s} {'ratio':6s} {'sup':>12s}  {'NLP (box)':>12s}  where / witness"]
        for r in self.rows:
            where = _where(r)
            sup = f"{r.sup:12.9g}" if r.finite else f"{'unbounded':>12s}"
            lines.append(f"  {r.label:8s} {f'E{r.numerator}/E{r.denominator}':6s} {sup}  "
                         f"{r.nlp.ratio:12.6g}  {where}")
        lines.append("static extremals (grad (V_{i+1}/V_i) = 0; joints beyond i + 1 do not "
                     "enter):")
        for ex in self.extremals:
            for e in ex[:SUMMARY_EXTREMALS]:
                lines.append(f"  interface {e.interface}: q = {_posture(e.q, e.active_joints)}"
                             f"  E{e.interface}/E{e.interface + 1} = {e.ratio:.9g}  "
                             f"{e.kind} of V{e.interface + 1}/V{e.interface}")
            if len(ex) > SUMMARY_EXTREMALS:
                lines.append(f"  interface {ex[0].interface}: ... and {len(ex) - SUMMARY_EXTREMALS}"
                             " more (all in --json)")
        lines.append(self.message)
        return "\n".join(lines)


def _posture(q: NDArray[np.float64], active: int) -> str:
    parts = [f"{x:.6f}" for x in q[:active]] + ["*"] * (q.size - active)
    return "(" + ", ".join(parts) + ")"


def _where(r: InterfaceRatio) -> str:
    if r.attained == "static":
        return f"finite, static at q = {_posture(r.posture, r.interface + 1)}"
    if r.attained == "fast motions":
        return (f"finite, approached by fast small oscillations at q{2} = 0 (kinetic bound "
                f"{r.kinetic_bound:.9g}; static sup {r.static_sup:.9g})")
    w = r.witnesses[0]
    grow = f"{w.constant:.4g} {w.law}"
    return (f"unbounded: {w.family} witness, ratio {w.ratio[0]:.4g} -> {w.ratio[-1]:.4g} "
            f"(~ {grow})")


def _row(i: int, proximal: bool, nlp: PairSupResult,
         extremals: tuple[ChainStaticExtremal, ...],
         witnesses: tuple[ChainWitness, ...], kappa: float) -> InterfaceRatio:
    """The row of ``gamma_{i+1,i}`` (``proximal``) or ``gamma_{i,i+1}``."""
    if proximal:
        best = max(extremals, key=lambda e: e.ratio)
        static_sup, a, b = best.ratio, i, i + 1
    else:
        best = min(extremals, key=lambda e: e.ratio)
        static_sup, a, b = 1.0 / best.ratio, i + 1, i
    finite = proximal and i == 1
    if finite:
        sup = max(static_sup, kappa)
        attained = "static" if static_sup >= kappa else "fast motions"
        reason = (f"joint 2 moves at first order with link 1 (speed l1 |q1'|), so K1/K2 <= "
                  f"kappa = {kappa:.9g}; avg(E1)/avg(E2) <= max(max V1/V2, kappa) = "
                  f"max({static_sup:.9g}, {kappa:.9g})")
    else:
        sup, attained = float("inf"), "unbounded"
        reason = "; ".join(w.reason for w in witnesses)
    return InterfaceRatio(interface=i, numerator=a, denominator=b, finite=finite, sup=sup,
                          attained=attained, posture=best.q, static_sup=static_sup,
                          kinetic_bound=kappa if finite else None, nlp=nlp,
                          witnesses=witnesses, reason=reason)


@dataclass(frozen=True)
class _Builder:
    """Models and settings shared by the rows of one solve (private)."""

    chain: ChainParams
    settings: GammaSettings
    harmonics: int
    points: int
    models: dict[int, Model] = field(default_factory=dict)

    def model(self, k: int) -> Model:
        if k not in self.models:
            self.models[k] = build_chain_model(k)
        return self.models[k]

    def interface(self, i: int, strict: bool) -> tuple[list[InterfaceRatio],
                                                       tuple[ChainStaticExtremal, ...]]:
        n = self.chain.n_links
        sv = build_chain_second_variation(self.model(n), i)
        extremals = tuple(chain_static_extremals(self.chain, sv))
        if not extremals:  # pragma: no cover - 2^(i+1) closed-form points always exist
            raise InputError(f"interface {i}: no static extremal found")
        kappa = kinetic_bound_21(self.chain)
        rows = []
        for proximal in (True, False):
            a, b = (i, i + 1) if proximal else (i + 1, i)
            problem = PairRatioProblem.build(a, b, harmonics=self.harmonics, points=self.points,
                                             model=self.model(i + 1))
            nlp = problem.solve(self.chain, settings=self.settings, strict=strict)
            wit = () if proximal and i == 1 else interface_witnesses(
                self.chain, i, proximal_over_distal=proximal, model=self.model(n))
            rows.append(_row(i, proximal, nlp, extremals, wit, kappa))
            _LOG.info("E%d/E%d: NLP %.9g, %s", a, b, nlp.ratio, rows[-1].attained)
        return rows, extremals


def solve_chain_gamma(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    interfaces: list[int] | None = None,
    starts: int | None = None,
    seed: int | None = None,
    T_bounds: tuple[float, float] | None = None,
    strict: bool = False,
) -> ChainGammaResult:
    """Both ratios of every interface of the config's arm (two links or a chain).

    Parameters
    ----------
    config : Config, path-like or None
        Arm, Fourier harmonics, quadrature nodes and the ``[gamma]`` table (starts,
        seed, ``T`` bounds, start amplitude, coefficient box) of the NLPs.
    interfaces : list of int, optional
        Interfaces ``i`` in ``1..n-1`` to analyse (default: all).
    starts, seed : int, optional
        Override ``config.gamma.starts`` / ``seed``.
    T_bounds : (float, float), optional
        Override ``(T_min, T_max)`` [s].
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` when an NLP does not converge or
        a row is not confirmed (default: warn).

    Returns
    -------
    ChainGammaResult
    """
    t0 = time.perf_counter()
    config = resolve_config(config)
    chain = as_chain(config.arm)
    n = chain.n_links
    base = config.gamma
    lo, hi = (base.T_min, base.T_max) if T_bounds is None else t_bounds("T_bounds", T_bounds)
    settings = GammaSettings(starts=base.starts if starts is None else starts,
                             seed=base.seed if seed is None else seed, T_min=lo, T_max=hi,
                             amplitude=base.amplitude, coefficient_bound=base.coefficient_bound)
    wanted = list(range(1, n)) if interfaces is None else sorted(
        {v.integer(f"interfaces[{k}]", i, 1, n - 1) for k, i in enumerate(interfaces)})
    if not wanted:
        raise InputError(f"interfaces: give at least one of 1..{n - 1}")
    builder = _Builder(chain=chain, settings=settings, harmonics=config.fourier.harmonics,
                       points=config.quadrature.points)
    rows: list[InterfaceRatio] = []
    extremals = []
    for i in wanted:
        r, e = builder.interface(i, strict)
        rows += r
        extremals.append(e)
    out = ChainGammaResult(n_links=n, rows=tuple(rows), extremals=tuple(extremals),
                           seconds=time.perf_counter() - t0, seed=settings.seed)
    if not out.success:
        raise_or_warn(f"chain gamma: {out.message}", strict)
    return out
