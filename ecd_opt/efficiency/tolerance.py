"""The one tolerance of every statement comparing two efficiencies.

Notation
--------
``eta`` [-] a fine-grid efficiency of a verified optimum; ``eta_rtol`` [-]
the fine-grid check's bound on ``|eta_nodes - eta_fine| / eta_fine``
(``solve.eta_rtol``); ``tol`` [-] Ipopt's convergence tolerance
(``solve.tol``). The *statement tolerance* is the relative bound::

    rtol = eta_rtol + tol,        bound(eta_a, eta_b) = rtol max(|eta_a|, |eta_b|).

Why: an optimum is the maximiser of ``eta`` at the NLP's nodes, which the
check accepts when it differs from the fine-grid ``eta`` by up to
``eta_rtol``; the fine-grid maximum may lie that far above the reported
value without any solve being wrong, and Ipopt stops once the optimality
error is below ``tol``. Two optima whose ``eta`` differ by less than
``bound`` are therefore *tied*: no statement may rank them (a price of the
second law inside it is "no measurable price", an ECD row whose removal
gains less does not "bind"). Adopting a better motion needs no tolerance:
any verified motion above the reported one becomes the answer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..config.solve import SolveSettings

__all__ = ["EtaTolerance", "eta_tolerance"]


@dataclass(frozen=True)
class EtaTolerance:
    """The statement tolerance of the module notes.

    Attributes
    ----------
    rtol : float
        Relative bound ``eta_rtol + tol`` [-].
    eta_rtol, tol : float
        Its two parts: the fine-grid check's bound and Ipopt's tolerance [-].
    """

    rtol: float
    eta_rtol: float
    tol: float

    def bound(self, *etas: float) -> float:
        """``rtol max |eta|`` over the given efficiencies [-] (NaN-free ones)."""
        vals = [abs(float(e)) for e in etas if e == e]
        return self.rtol * max(vals, default=0.0)

    def tied(self, a: float, b: float) -> bool:
        """``|a - b| <= bound(a, b)``: neither efficiency is measurably above the other."""
        return abs(float(a) - float(b)) <= self.bound(a, b)

    def above(self, a: float, b: float) -> bool:
        """``a - b > bound(a, b)``: ``a`` is measurably above ``b``."""
        return float(a) - float(b) > self.bound(a, b)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{rtol, eta_rtol, tol, rule}``."""
        return {"rtol": self.rtol, "eta_rtol": self.eta_rtol, "tol": self.tol,
                "rule": "two efficiencies are tied when |eta_a - eta_b| <= "
                        "rtol max(|eta_a|, |eta_b|), rtol = solve.eta_rtol + solve.tol"}


def eta_tolerance(solve: SolveSettings) -> EtaTolerance:
    """The statement tolerance of the ``[solve]`` settings (module notes).

    Parameters
    ----------
    solve : SolveSettings
        Gives ``eta_rtol`` and ``tol``.

    Returns
    -------
    EtaTolerance
    """
    e, t = float(solve.eta_rtol), float(solve.tol)
    return EtaTolerance(rtol=e + t, eta_rtol=e, tol=t)
