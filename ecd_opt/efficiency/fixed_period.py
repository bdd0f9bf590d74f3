"""Efficiency against the period: the optimum re-solved over ``z`` at fixed ``T``.

Notation
--------
``z`` the free Fourier coefficients [rad], ``T`` the period [s], ``eta =
W_out / E_in`` [-]. ``eta*(T) = max_z eta(z, T)`` subject to the same
constraints as the full problem; its maximum over ``T`` is the optimum of
:meth:`EfficiencyProblem.solve`. Near that optimum ``eta*(T)`` is a flat
valley (a ridge of ``eta``): periods well apart reach almost the same
efficiency.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConvergenceWarning
from .problem import EfficiencyProblem, EfficiencyResult

__all__ = ["EtaAlongPeriod", "eta_along_period", "default_periods"]


@dataclass(frozen=True)
class EtaAlongPeriod:
    """``eta*(T)`` at a few fixed periods.

    Attributes
    ----------
    T : ndarray (K,)
        The fixed periods [s], increasing.
    eta : ndarray (K,)
        Best verified efficiency at each [-] (NaN where not verified).
    success : ndarray of bool (K,)
        Whether each fixed-``T`` optimum was verified.
    ecd : bool
        Solved with the ECD constraints.
    """

    T: NDArray[np.float64]
    eta: NDArray[np.float64]
    success: NDArray[np.bool_]
    ecd: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict ``{T, eta, success, ecd}``.

        Returns
        -------
        dict
            Lists of floats and bools.
        """
        return {"T": self.T.tolist(), "eta": [None if not np.isfinite(x) else float(x)
                                              for x in self.eta],
                "success": self.success.tolist(), "ecd": self.ecd}

    def plot(self, ax: Any = None, optimum: EfficiencyResult | None = None) -> Any:
        """``eta`` against ``T``; see :func:`ecd_opt.plotting.plot_eta_vs_T`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into.
        optimum : EfficiencyResult, optional
            The free-``T`` optimum, marked.

        Returns
        -------
        matplotlib.axes.Axes
            The axes.
        """
        from ..plotting import plot_eta_vs_T

        if optimum is not None and optimum.success:
            return plot_eta_vs_T(self.T, self.eta, T_opt=optimum.T, eta_opt=optimum.eta, ax=ax)
        return plot_eta_vs_T(self.T, self.eta, ax=ax)


def default_periods(optimum: EfficiencyResult, T_min: float, T_max: float,
                    count: int = 5) -> NDArray[np.float64]:
    """``count`` periods spread geometrically over ``[T/2, 2 T]`` of an optimum, clipped.

    Parameters
    ----------
    optimum : EfficiencyResult
        The free-``T`` optimum.
    T_min, T_max : float
        Period bounds [s].
    count : int
        Number of periods (>= 2).

    Returns
    -------
    ndarray (count,)
        Increasing periods inside ``[T_min, T_max]`` [s].
    """
    lo = max(T_min, optimum.T / 2.0)
    hi = min(T_max, optimum.T * 2.0)
    return np.geomspace(lo, hi, max(int(count), 2))


def eta_along_period(
    problem: EfficiencyProblem,
    gamma: float,
    periods: ArrayLike,
    *,
    ecd: bool = True,
    initial: Sequence[tuple[ArrayLike, float]] = (),
    starts: int = 0,
    screen: str = "none",
) -> EtaAlongPeriod:
    """Re-optimise over ``z`` at each fixed period (``T`` bounds equal).

    By default this follows the optimum: the periods are visited outward
    from the first ``initial`` period, and each solve starts from the given
    ``initial`` points and from the optimum of its neighbour already solved
    (a continuation in ``T``), without a global screen. Ask for ``starts`` and
    ``screen = "de"`` for the global ``eta*(T)`` at each period (much
    slower: one global solve per period).

    Parameters
    ----------
    problem : EfficiencyProblem
        A built problem.
    gamma : float
        Second-law weight [-] (as in the full solve).
    periods : array_like
        The fixed periods [s], each inside ``[solve.T_min, solve.T_max]``.
    ecd : bool
        Impose the ECD constraints.
    initial : sequence of (z, T)
        Extra starts (e.g. the full optimum: its ``z`` warm-starts every
        period).
    starts : int
        Own multi-starts per period (>= 0; 0 needs ``initial``).
    screen : {"none", "random", "de"}
        Global phase of each period's solve.

    Returns
    -------
    EtaAlongPeriod
        Never raises on non-convergence: failed periods have ``eta = NaN``.
    """
    Ts = np.sort(np.atleast_1d(np.asarray(periods, dtype=float)))
    eta = np.full(Ts.size, np.nan)
    ok = np.zeros(Ts.size, dtype=bool)
    given = [np.asarray(z, dtype=float) for z, _ in initial]
    if not given and starts == 0:
        starts = 1
    T_ref = float(initial[0][1]) if len(initial) else float(Ts[Ts.size // 2])
    z_at: dict[int, NDArray[np.float64]] = {}
    for k in _outward(Ts, T_ref):
        seeds = list(given)
        for j in (k - 1, k + 1):  # the neighbours already solved
            if j in z_at:
                seeds.append(z_at[j])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            res = problem.solve(gamma, ecd=ecd, starts=starts, screen=screen,
                                fixed={"T": float(Ts[k])},
                                initial=[(z, float(Ts[k])) for z in seeds])
        ok[k] = res.success
        if res.success:
            eta[k] = res.eta
            z_at[k] = np.asarray(res.z, dtype=float)
    return EtaAlongPeriod(T=Ts, eta=eta, success=ok, ecd=ecd)


def _outward(Ts: NDArray[np.float64], T_ref: float) -> list[int]:
    """Indices of ``Ts`` ordered by distance (in ``log T``) from ``T_ref``."""
    return sorted(range(Ts.size), key=lambda k: abs(np.log(Ts[k] / T_ref)))
