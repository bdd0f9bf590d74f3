"""How sure a solve's answer is: the certainty statement of its landscape.

Notation
--------
A *basin* is a distinct local optimum of the landscape
(:mod:`ecd_opt.efficiency.landscape`) with fine-grid efficiency ``eta`` [-];
``k`` the starts that reached the best verified one, ``m`` the converged
starts, ``gap = (eta_best - eta_2) / eta_best`` [-] how far the best
verified runner-up is below it. A second screen
(:mod:`ecd_opt.efficiency.second_search`) runs when the first screen's
candidates end in different basins; its starts have origin
``"second_screen"``.

:func:`assess` says how sure the answer is (:class:`Certainty`): ``high``
when the screen's candidates agreed (no second search) and the best basin
(with those tied with it) was reached by at least two starts with no
verified runner-up within :data:`CLOSE_RTOL`; ``low`` when it was reached
by one start only with a runner-up within :data:`CLOSE_RTOL`, or when only
the second search found it (the first missed it; a third might find
another); ``medium`` otherwise (a second search that reached the best
basin again included: the landscape has competing basins, and a narrow
better one may have escaped both).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..result import StartRecord
from .landscape import LocalOptimum
from .tolerance import EtaTolerance

__all__ = ["Certainty", "assess", "carried", "CLOSE_RTOL", "LEVELS", "SECOND_ORIGINS"]

#: a verified runner-up this close to the best (relative) competes with it [-]
CLOSE_RTOL = 0.05
#: the levels of :attr:`Certainty.level`, surest last
LEVELS = ("low", "medium", "high")
#: origins of a second search's starts (:mod:`ecd_opt.efficiency.second_search`)
SECOND_ORIGINS = ("screen_reserve", "second_screen")


@dataclass(frozen=True)
class Certainty:
    """How sure the answer of one solve is.

    Attributes
    ----------
    level : {"low", "medium", "high"}
        See the module notes.
    best_count : int
        Starts that reached the best verified basin or one tied with it (``k``).
    converged : int
        Converged starts (``m``).
    runner_up_gap : float or None
        ``(eta_best - eta_2) / eta_best`` of the best verified runner-up not
        tied with the best [-] (``None``: none).
    close : int
        Verified basins not tied with the best within :data:`CLOSE_RTOL` of it.
    screens : int
        Screens whose candidates were solved (more than 1 after a disagreement).
    second_screen : str or None
        What the searches after the first did: ``"confirmed"`` (a start
        reached the best basin the first search had), ``"better"`` (they
        found the best basin, the first had not), ``"other"`` (they did not
        reach it); ``None`` without them.
    cross_seeded : bool
        The answer is a re-solve from the other solve's optimum of the pair
        (:func:`ecd_opt.efficiency.pair.cross_seed`); the counts are those of
        this solve's own search.
    """

    level: str
    best_count: int
    converged: int
    runner_up_gap: float | None
    close: int
    screens: int
    second_screen: str | None
    cross_seeded: bool = False

    def statement(self) -> str:
        """One line: the level, ``k`` of ``m``, the runner-up and the second screen."""
        parts = [f"certainty {self.level}: best basin reached by {self.best_count} of "
                 f"{self.converged} converged starts"]
        if self.runner_up_gap is not None:
            parts.append(f"runner-up {self.runner_up_gap:.2%} below"
                         + (f" ({self.close} within {CLOSE_RTOL:.0%})" if self.close else ""))
        if self.second_screen is not None:
            more = f"{self.screens - 1} more screen" + ("s" if self.screens > 2 else "")
            parts.append({"confirmed": f"{more} reached it again",
                          "better": f"{more} found it (the first missed it)",
                          "other": f"{more} did not reach it"}[self.second_screen])
        if self.cross_seeded:
            parts.append("the answer came from the other solve's optimum (cross-seeding)")
        return "; ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (with the :meth:`statement`)."""
        return {**dataclasses.asdict(self), "statement": self.statement()}


def assess(optima: Sequence[LocalOptimum], records: Sequence[StartRecord], tol: EtaTolerance,
           more_screens: int = 0) -> Certainty:
    """How sure the answer is, from the landscape ``optima`` and the ``records`` of the starts.

    Parameters
    ----------
    optima : sequence of LocalOptimum
        The landscape (any order).
    records : sequence of StartRecord
        Every start (its ``origin`` tells the second screen's starts).
    tol : EtaTolerance
        Two optima tied within it are one answer: their starts count together,
        and neither competes with the other.
    more_screens : int
        Screens of the searches after the first.
    """
    ok = sorted((o for o in optima if o.verified and np.isfinite(o.eta)), key=lambda o: -o.eta)
    converged = sum(1 for r in records if r.success)
    screens = 1 + more_screens
    if not ok:
        return Certainty("low", 0, converged, None, 0, screens, None)
    best = ok[0]
    tied = [o for o in ok if tol.tied(best.eta, o.eta)]
    rest = [o for o in ok if not tol.tied(best.eta, o.eta)]
    gap = (best.eta - rest[0].eta) / best.eta if rest else None
    close = sum(1 for o in rest if o.eta >= best.eta * (1.0 - CLOSE_RTOL))
    reached = {k for o in tied for k in o.starts}
    second = {r.index for r in records if r.origin in SECOND_ORIGINS}
    outcome = None
    if more_screens:
        if reached & second and reached - second:
            outcome = "confirmed"
        elif reached & second:
            outcome = "better"
        else:
            outcome = "other"
    k = len(reached)
    if outcome == "better" or (k <= 1 and close):
        level = "low"
    elif k >= 2 and not close and outcome is None:
        level = "high"
    else:
        level = "medium"
    return Certainty(level, k, converged, gap, close, screens, outcome)


def carried(old: Certainty | None, new: Certainty | None, tied: bool) -> Certainty | None:
    """The certainty of an answer adopted from a re-solve (cross-seeding) over ``old``'s.

    ``old``'s counts (its search's), marked cross-seeded; its level at most
    ``medium`` unless the adopted answer is ``tied`` with the old one (the
    same answer within the tolerance).
    """
    if old is None:
        return new
    level = old.level if tied or old.level == "low" else "medium"
    return dataclasses.replace(old, level=level, cross_seeded=True)
