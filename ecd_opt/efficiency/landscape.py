"""The landscape of local optima: converged starts clustered into distinct optima.

Notation
--------
``c`` full Fourier coefficients [rad] and ``T`` period [s] of a converged
start; ``eta`` [-] efficiency on the fine grid, ``eta_nodes`` at the NLP's
nodes; ``phi12_avg`` [W], ``E1_avg``, ``E2_avg`` [J] cycle averages;
``tau_peak`` [N m] the fine-grid peaks of ``|tau_i|``.

Two converged starts are one local optimum when their ``T`` agree to
``T_RTOL`` (relative) and their coefficients to ``C_ATOL`` (max abs). Each
distinct optimum records how many starts reached it and whether its motion
passes the straight-arm configuration (an *elbow flip*: ``q2`` takes both
signs over the cycle).

:func:`survey` is the landscape stage of the efficiency solve: the
converged starts of the local stage clustered, each distinct optimum
checked on the fine grid, as :class:`Entry` rows (best node ``eta`` first).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._repr import RoundedRepr
from .instance import Candidate, SolveInstance
from .local import LocalSolves
from .verification import VerificationReport

__all__ = ["LocalOptimum", "Entry", "cluster", "merge", "survey", "with_refined", "T_RTOL",
           "C_ATOL"]

#: relative tolerance on T [-] of one optimum
T_RTOL = 1e-3
#: absolute tolerance on the coefficients [rad] of one optimum
C_ATOL = 1e-3


@dataclass(frozen=True, repr=False)
class LocalOptimum(RoundedRepr):
    """One distinct local optimum of the efficiency NLP (fine-grid figures).

    Attributes
    ----------
    eta, eta_nodes : float
        Efficiency on the fine grid and at the nodes [-].
    T : float
        Period [s].
    phi12_avg, E1_avg, E2_avg, energy_ratio : float
        Averages [W], [J], [J] and ``E1_avg / E2_avg`` [-].
    count : int
        Converged starts that reached it.
    elbow_flip : bool
        ``q2`` changes sign over the cycle (the arm passes straight).
    tau_peak : tuple of float
        Peaks of ``|tau_1|``, ``|tau_2|`` [N m].
    verified : bool
        The fine-grid check passed at the base nodes.
    starts : tuple of int
        Indices of the starts that reached it.
    z : ndarray
        Free coefficients [rad] of its best start.
    failures : tuple of str
        The fine-grid checks it failed (empty when verified).
    """

    eta: float
    eta_nodes: float
    T: float
    phi12_avg: float
    E1_avg: float
    E2_avg: float
    energy_ratio: float
    count: int
    elbow_flip: bool
    tau_peak: tuple[float, ...]
    verified: bool
    starts: tuple[int, ...]
    z: NDArray[np.float64]
    failures: tuple[str, ...] = ()

    @classmethod
    def from_report(cls, rep: VerificationReport, z: NDArray[np.float64], T: float,
                    starts: tuple[int, ...]) -> LocalOptimum:
        """A landscape entry from the fine-grid check ``rep`` of one optimum ``(z, T)``."""
        e = rep.evaluation
        return cls(
            eta=e.eta, eta_nodes=rep.eta_nodes, T=T, phi12_avg=e.phi12_avg, E1_avg=e.E1_avg,
            E2_avg=e.E2_avg, energy_ratio=e.E1_avg / e.E2_avg, count=len(starts),
            elbow_flip=bool(rep.q_range[1][0] < 0.0 < rep.q_range[1][1]),
            tau_peak=rep.max_abs_tau, verified=rep.passed, starts=starts,
            z=np.asarray(z, float), failures=rep.failures)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (without ``z``)."""
        return {"eta": self.eta, "eta_nodes": self.eta_nodes, "T": self.T,
                "phi12_avg": self.phi12_avg, "E1_avg": self.E1_avg, "E2_avg": self.E2_avg,
                "energy_ratio": self.energy_ratio, "count": self.count,
                "elbow_flip": self.elbow_flip, "tau_peak": list(self.tau_peak),
                "verified": self.verified, "starts": list(self.starts),
                "failures": list(self.failures)}


def cluster(c: Sequence[NDArray[np.float64]], T: Sequence[float], score: Sequence[float],
            *, T_rtol: float = T_RTOL, c_atol: float = C_ATOL) -> list[list[int]]:
    """Group points ``(c_k, T_k)`` into optima; groups best first (highest ``score``).

    Each group lists its members best first; a point joins the first group
    whose best member is within the tolerances.
    """
    order = np.argsort(-np.asarray(score, float), kind="stable")
    groups: list[list[int]] = []
    for k in order:
        for g in groups:
            j = g[0]
            if (abs(T[k] - T[j]) <= T_rtol * max(abs(T[j]), 1e-300)
                    and float(np.max(np.abs(c[k] - c[j]))) <= c_atol):
                g.append(int(k))
                break
        else:
            groups.append([int(k)])
    return groups


def merge(*landscapes: Sequence[LocalOptimum]) -> tuple[LocalOptimum, ...]:
    """One landscape from several (optima with equal ``T`` and ``eta`` counted once), best first."""
    out: list[LocalOptimum] = []
    for opt in sorted((o for ls in landscapes for o in ls), key=sort_key):
        if not any(abs(o.T - opt.T) <= T_RTOL * o.T and abs(o.eta - opt.eta) <= 1e-6 * o.eta
                   for o in out):
            out.append(opt)
    return tuple(out)


def sort_key(o: LocalOptimum) -> tuple[bool, float]:
    """Verified optima first, then by decreasing ``eta``."""
    return (not o.verified, -o.eta if np.isfinite(o.eta) else np.inf)


@dataclass(frozen=True)
class Entry:
    """One distinct optimum of a solve's landscape.

    Attributes
    ----------
    start : int
        Index of its best start (lowest node ``E_in``).
    report : VerificationReport
        The fine-grid check of that start's motion.
    optimum : LocalOptimum
        Its landscape figures.
    """

    start: int
    report: VerificationReport
    optimum: LocalOptimum


def survey(inst: SolveInstance, local: LocalSolves) -> tuple[Entry, ...]:
    """Distinct optima of the converged starts (best node ``eta`` first), each verified."""
    nlp, outcomes = local.nlp, local.outcomes
    good = [k for k, o in enumerate(outcomes) if o.success]
    zs = [nlp.split(outcomes[k].x)[0] for k in good]
    evs = [inst.evaluator_for(nlp, outcomes[k].x) for k in good]
    cs = [e.averages.bmap.coefficients(z, e.qA, e.qB) for z, e in zip(zs, evs)]
    Ts = [nlp.split(outcomes[k].x)[1] for k in good]
    groups = cluster(cs, Ts, [-outcomes[k].f for k in good])
    entries = []
    for g in groups:
        k = good[g[0]]
        rep = inst.verify(nlp, outcomes[k])
        entries.append(Entry(start=k, report=rep, optimum=LocalOptimum.from_report(
            rep, zs[g[0]], Ts[g[0]], tuple(good[i] for i in g))))
    return tuple(entries)


def with_refined(entries: Sequence[Entry], refined: Mapping[int, Candidate]
                 ) -> tuple[Entry, ...]:
    """``entries`` with the figures of the refined re-solves (by entry index) in place."""
    out = list(entries)
    for j, cand in refined.items():
        e = out[j]
        z_r, T_r, _ = cand.nlp.split(cand.outcome.x)
        out[j] = Entry(start=e.start, report=cand.report, optimum=LocalOptimum.from_report(
            cand.report, z_r, T_r, e.optimum.starts))
    return tuple(out)
