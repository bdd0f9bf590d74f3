"""The efficiency NLP on each node count: ``N 2^level`` nodes, built once, kept.

Notation
--------
``N`` the configured quadrature nodes; *level* ``k`` the NLP on ``N 2^k``
nodes (``k = 0 .. solve.max_refinements``). *Rows*: the optional
constraint families an NLP carries (``"torque"``, ``"speed"``,
``"position"``; :data:`ecd_opt.efficiency._epigraph.LIMIT_ROWS`), decided by
the limits of the config a solve uses (:func:`limit_rows`). Unused rows
with infinite bounds would still cost Ipopt a third of its time per
iteration, so each row set is its own NLP.

The base level is built with the problem; the refined levels and other row
sets when a solve first needs them, and kept for every later solve. Levels
above 0 use Ipopt's warm-start options (``mu_init = 1e-5``): they are solved
from a coarser optimum.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..averages import CycleAverages, build_cycle_averages
from ..config.core import Config
from ..config.ecd import EcdSettings
from ..model import Model
from ._chain_epigraph import build_chain_epigraph_nlp
from ._epigraph import EpigraphNlp, build_epigraph_nlp

__all__ = ["NlpLevels", "limit_rows"]

logger = logging.getLogger(__name__)


def limit_rows(config: Config) -> frozenset[str]:
    """The optional NLP row families the limits of ``config`` need.

    ``"torque"`` with ``solve.tau_max``, ``"speed"`` with ``solve.speed_max``,
    ``"position"`` with ``solve.q_min``, ``q_max`` or ``keep_elbow``.
    """
    st = config.solve
    rows = set()
    if st.tau_max is not None:
        rows.add("torque")
    if st.speed_max is not None:
        rows.add("speed")
    if st.q_min is not None or st.q_max is not None or st.keep_elbow:
        rows.add("position")
    return frozenset(rows)


@dataclass(frozen=True)
class NlpLevels:
    """The built NLPs of one problem structure, by level and row set.

    Attributes
    ----------
    model : ArmModel or ChainModel
        The arm's Functions (a chain's NLPs are those of
        :mod:`ecd_opt.efficiency._chain_epigraph`).
    averages : CycleAverages
        The base nodes' Functions (level 0).
    harmonics : int
        Fourier harmonics ``m``.
    tb_fraction : float
        ``t_b / T``.
    ipopt_options : dict
        Ipopt options of every level (levels above 0 add the warm-start ones).
    codesign : bool
        Whether the parallel springs are decision variables.
    build_rows : frozenset of str
        The rows of the build config (:attr:`base`).
    booking : EcdSettings
        The ``[ecd]`` energy booking of the refined levels' averages (as the base's).
    free_postures : bool
        A chain's postures at A and B are unknowns (:mod:`ecd_opt.efficiency.postures`).
    """

    model: Model
    averages: CycleAverages
    harmonics: int
    tb_fraction: float
    ipopt_options: dict[str, Any]
    codesign: bool
    build_rows: frozenset[str]
    booking: EcdSettings = field(default_factory=EcdSettings)
    free_postures: bool = False
    _nlps: dict[tuple[int, frozenset[str]], EpigraphNlp] = field(
        default_factory=dict, repr=False, compare=False)

    @property
    def base(self) -> EpigraphNlp:
        """The NLP on the base nodes with the build config's rows."""
        return self.at(0, self.build_rows)

    def at(self, level: int, rows: frozenset[str]) -> EpigraphNlp:
        """The NLP on ``N 2^level`` nodes with ``rows`` (built on first use)."""
        key = (int(level), rows)
        nlp = self._nlps.get(key)
        if nlp is not None:
            return nlp
        opts = dict(self.ipopt_options)
        if level == 0:
            avg = self.averages
        else:
            opts.setdefault("mu_init", 1e-5)
            opts.setdefault("warm_start_init_point", "yes")
            points = self.averages.points * 2**level
            logger.info("building the efficiency NLP at N = %d nodes", points)
            avg = build_cycle_averages(self.model, harmonics=self.harmonics, points=points,
                                       tb_fraction=self.tb_fraction, booking=self.booking)
        if self.model.n_links != 2:
            nlp = build_chain_epigraph_nlp(avg, ipopt_options=opts, families=rows,
                                           free_postures=self.free_postures,
                                           springs=self.codesign)
        else:
            nlp = build_epigraph_nlp(avg, ipopt_options=opts, springs=self.codesign,
                                     families=rows)
        self._nlps[key] = nlp
        return nlp

    def level_of(self, nlp: EpigraphNlp) -> int:
        """Refinement level of one of these NLPs (from its node count)."""
        return int(round(np.log2(nlp.points / self.averages.points)))
