"""The sup of one energy ratio ``avg(E_a) / avg(E_b)`` of a chain, as a multi-start NLP.

Notation
--------
A chain of ``n`` links; ``a, b`` two adjacent links (``|a - b| = 1``), ``k =
max(a, b)``. ``E_a`` and ``E_b`` depend only on the joints ``1..k`` and on the
parameters of links ``1..k``, ``H``, ``g`` (:mod:`ecd_opt._links`): the NLP runs
on the chain of the first ``k`` links. Its motions are Fourier series of those
``k`` joints, ``q_j(t) = a_j0 + sum_m a_jm cos(m w t) + b_jm sin(m w t)``, ``w =
2 pi / T`` [rad/s]; ``c`` the coefficients (layout of :mod:`ecd_opt.fourier`);
``avg(V)`` the periodic trapezoid rule on ``N`` nodes. The decision is ``x = (c,
T)`` in the box ``|c| <= coefficient_bound``, ``T`` in ``[T_min, T_max]`` [s];
Ipopt maximises ``avg(E_a) / avg(E_b)`` with exact Hessians, the chain vector an
NLP parameter, from seeded random starts (as :mod:`ecd_opt.gamma` for two links).
The optimum is *static* when every harmonic amplitude is below
:data:`ecd_opt.gamma.STATIC_TOL` [rad]. For a ratio without a finite sup the
optimum sits on the box (``active_bounds``) and grows with it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from ._links import as_chain, leading_links
from ._nlp import NlpSolver
from ._nodes import node_states
from .config.gamma import GammaSettings
from .errors import InputError
from .fourier import FourierBasis
from .gamma import STATIC_TOL
from .model import Model, build_chain_model
from .params import MAX_LINKS, ArmParams, ChainParams
from .result import ResultContract, StartRecord, raise_or_warn
from .status import SolveStatus

__all__ = ["PairRatioProblem", "PairSupResult"]

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True, repr=False)
class PairSupResult(ResultContract):
    """Best of a multi-start sup of ``avg(E_a) / avg(E_b)`` over the box.

    Attributes
    ----------
    success, status, message : bool, SolveStatus, str
        Of the best start (``success`` when some start converged).
    iterations : int
        Ipopt iterations summed over the starts.
    seconds : float
        Wall time of the solves [s].
    numerator, denominator : int
        ``a`` and ``b``.
    ratio : float
        The sup found over the box [-].
    E_num_avg, E_den_avg : float
        ``avg(E_a)``, ``avg(E_b)`` at the optimiser [J].
    T : float
        Period at the optimiser [s] (immaterial when ``static``).
    static : bool
        Every harmonic amplitude below ``STATIC_TOL`` [rad].
    harmonic_amplitude : float
        Largest harmonic amplitude at the optimiser [rad].
    q_static : ndarray (k,)
        Mean angles of joints ``1..k`` wrapped into ``[-pi, pi)`` [rad].
    coefficients : ndarray
        Fourier coefficients of joints ``1..k`` at the optimiser [rad].
    best_index : int
        Index of the best start.
    starts : tuple of StartRecord
        Every start's outcome (``ratio`` is this pair's).
    seed : int
        Seed of the starts.
    active_bounds : tuple of str
        Variables at a bound (``T_min``, ``T_max``, ``c[j]``); empty when static.
    """

    success: bool
    status: SolveStatus
    message: str
    iterations: int
    seconds: float
    numerator: int
    denominator: int
    ratio: float
    E_num_avg: float
    E_den_avg: float
    T: float
    static: bool
    harmonic_amplitude: float
    q_static: NDArray[np.float64]
    coefficients: NDArray[np.float64] = field(repr=False)
    best_index: int = 0
    starts: tuple[StartRecord, ...] = ()
    seed: int = 0
    active_bounds: tuple[str, ...] = ()

    _headline: ClassVar[tuple[str, ...]] = ("numerator", "denominator", "ratio", "static",
                                            "q_static", "T", "active_bounds")
    _json_properties: ClassVar[tuple[str, ...]] = ("n_failed",)

    @property
    def n_failed(self) -> int:
        """Starts Ipopt did not solve."""
        return sum(not s.success for s in self.starts)

    @property
    def stats(self) -> dict[str, Any]:
        """``iterations``, ``seconds``, ``starts``, ``n_failed``."""
        return {"iterations": self.iterations, "seconds": self.seconds,
                "starts": len(self.starts), "n_failed": self.n_failed}


def _ratio_of(s: StartRecord) -> float:
    r = s.ratio
    return float(r) if r is not None and np.isfinite(r) else -np.inf


@dataclass(frozen=True)
class PairRatioProblem:
    """The NLP ``sup avg(E_a) / avg(E_b)``, built once; :meth:`solve` runs a multi-start.

    Use :meth:`build`.
    """

    solver: NlpSolver
    averages: ca.Function
    basis: FourierBasis
    points: int
    numerator: int
    denominator: int

    @property
    def links(self) -> int:
        """``k = max(a, b)``: the joints of the motion."""
        return max(self.numerator, self.denominator)

    @classmethod
    def build(
        cls,
        numerator: int,
        denominator: int,
        *,
        harmonics: int = 4,
        points: int = 64,
        model: Model | None = None,
        ipopt_options: dict[str, Any] | None = None,
    ) -> PairRatioProblem:
        """Build the NLP.

        Parameters
        ----------
        numerator, denominator : int
            Adjacent links ``a``, ``b`` (1-based, ``|a - b| = 1``, at most 6).
        harmonics : int
            Fourier harmonics ``m`` (>= 2).
        points : int
            Quadrature nodes ``N`` (>= 4 m + 1).
        model : Model, optional
            A built model of ``max(a, b)`` links.
        ipopt_options : dict, optional
            Extra Ipopt options (keys without the ``ipopt.`` prefix).
        """
        a = v.integer("numerator", numerator, 1, MAX_LINKS)
        b = v.integer("denominator", denominator, 1, MAX_LINKS)
        if abs(a - b) != 1:
            raise InputError(f"numerator, denominator: adjacent links (|a - b| = 1), got "
                             f"{a} and {b}")
        k = max(a, b)
        model = build_chain_model(k) if model is None else model
        if model.n_links != k:
            raise InputError(f"model: a model of {k} links is needed, got {model.n_links}")
        basis = FourierBasis(harmonics, k)
        points = v.integer("quadrature.points", points, 4 * basis.harmonics + 1, 1 << 16)
        c = ca.SX.sym("c", basis.n_coeffs)
        T = ca.SX.sym("T")
        p = ca.SX.sym("p", 4 * k + 2)
        q, dq, _ = node_states(basis, points, c, T)
        out = model.energies.map(points).call({"q": q, "dq": dq, "p": p})
        Ea, Eb = ca.sum2(out[f"E{a}"]) / points, ca.sum2(out[f"E{b}"]) / points
        avg = ca.Function("pair_averages", [c, T, p], [Ea, Eb], ["c", "T", "p"],
                          ["E_num_avg", "E_den_avg"])
        opts = {"max_iter": 300, "tol": 1e-10}
        opts.update(ipopt_options or {})
        solver = NlpSolver.build(ca.vertcat(c, T), p, -Ea / Eb, ca.SX(0, 1),
                                 ipopt_options=opts, name=f"sup_E{a}_E{b}")
        return cls(solver=solver, averages=avg, basis=basis, points=points, numerator=a,
                   denominator=b)

    def parameters(self, arm: ArmParams | ChainParams | None) -> NDArray[np.float64]:
        """The vector of the first ``k`` links of ``arm`` (which has at least ``k``)."""
        chain = as_chain(arm)
        if chain.n_links < self.links:
            raise InputError(f"arm: E{self.numerator}/E{self.denominator} needs {self.links} "
                             f"links, the arm has {chain.n_links}")
        return leading_links(chain.to_vector(), self.links)

    def start_points(self, settings: GammaSettings) -> NDArray[np.float64]:
        """``starts x nx`` starting points from ``default_rng(seed)``: mean angles uniform in
        ``[-pi, pi)``, harmonics in ``[-amplitude, amplitude]``, ``T`` in its bounds."""
        rng = np.random.default_rng(settings.seed)
        nj, k = self.basis.n_joint, self.links
        X = rng.uniform(-settings.amplitude, settings.amplitude, (settings.starts, nj * k))
        X[:, nj * np.arange(k)] = rng.uniform(-np.pi, np.pi, (settings.starts, k))
        T0 = rng.uniform(settings.T_min, settings.T_max, (settings.starts, 1))
        return np.hstack([X, T0])

    def solve(
        self,
        arm: ArmParams | ChainParams | None = None,
        *,
        settings: GammaSettings | None = None,
        strict: bool = False,
    ) -> PairSupResult:
        """Run the multi-start and return the best start with every outcome.

        Parameters
        ----------
        arm : ArmParams or ChainParams, optional
            The arm, at least ``k`` links (default: the paper's two-link arm).
        settings : GammaSettings, optional
            Starts, seed, ``T`` bounds, start amplitude and coefficient box.
        strict : bool
            Raise :class:`~ecd_opt.errors.SolverError` instead of warning when no
            start converges.
        """
        settings = GammaSettings() if settings is None else settings
        p = self.parameters(arm)
        nx = self.solver.nx
        lbx = np.full(nx, -settings.coefficient_bound)
        ubx = np.full(nx, settings.coefficient_bound)
        lbx[-1], ubx[-1] = settings.T_min, settings.T_max
        starts: list[StartRecord] = []
        for k, x0 in enumerate(self.start_points(settings)):
            out = self.solver.solve(x0, p=p, lbx=lbx, ubx=ubx)
            x = np.clip(out.x, lbx, ubx)
            Ea, Eb = (float(e) for e in self.averages(x[:-1], x[-1], p))
            ratio = Ea / Eb if np.isfinite(Ea / Eb) else float("nan")
            starts.append(StartRecord(index=k, success=bool(out.success), status=out.status,
                                      message=out.message, ratio=float(ratio), T=float(x[-1]),
                                      iterations=out.iterations, seconds=out.seconds, x=x))
            _LOG.debug("E%d/E%d start %d: %s ratio %.9g", self.numerator, self.denominator, k,
                       out.message, ratio)
        return self._best(starts, p, settings, strict)

    def _best(self, starts: list[StartRecord], p: NDArray[np.float64],
              settings: GammaSettings, strict: bool) -> PairSupResult:
        ok = [s for s in starts if s.success and np.isfinite(_ratio_of(s))]
        pool = ok or [s for s in starts if np.isfinite(_ratio_of(s))] or starts
        best = max(pool, key=_ratio_of)
        x = np.asarray(best.x, dtype=float)
        c = x[:-1]
        Ea, Eb = (float(e) for e in self.averages(c, x[-1], p))
        nj, k = self.basis.n_joint, self.links
        C = c.reshape(k, nj)
        amp = float(np.max(np.abs(C[:, 1:])))
        q0 = (C[:, 0] + np.pi) % (2 * np.pi) - np.pi
        static = amp < STATIC_TOL
        if not ok:
            raise_or_warn(f"sup E{self.numerator}/E{self.denominator}: none of {len(starts)} "
                          f"starts converged (best: {best.message})", strict, stacklevel=4)
        return PairSupResult(
            success=bool(ok), status=best.status, message=best.message,
            iterations=sum(s.iterations for s in starts),
            seconds=sum(s.seconds for s in starts), numerator=self.numerator,
            denominator=self.denominator, ratio=Ea / Eb, E_num_avg=Ea, E_den_avg=Eb,
            T=best.T, static=static, harmonic_amplitude=amp, q_static=q0, coefficients=c,
            best_index=best.index, starts=tuple(starts), seed=settings.seed,
            active_bounds=() if static else _active_bounds(x, settings),
        )


def _active_bounds(x: NDArray[np.float64], settings: GammaSettings) -> tuple[str, ...]:
    tol = 1e-6
    bound = settings.coefficient_bound
    out = [f"c[{k}]" for k, xk in enumerate(x[:-1]) if abs(abs(xk) - bound) <= tol * bound]
    if x[-1] <= settings.T_min * (1 + tol):
        out.append("T_min")
    if x[-1] >= settings.T_max * (1 - tol):
        out.append("T_max")
    return tuple(out)
