"""Second variation of the energy-ratio functional and Jacobi's condition.

Notation
--------
``F(q, q') = E2 / E1`` (two links) or ``E_{i+1} / E_i`` at interface ``i`` of a
chain; ``P = 1/2 F_q'q'``, ``Q = 1/2 (F_qq - d/dt F_qq')``; the Jacobi system
``-(P h')' + Q h = 0``.

Modules: :mod:`.second_variation` (``P``, ``Q``, static extremals of two links),
:mod:`.jacobi` (conjugate-point test, ``n x n``), :mod:`.static_point` (the
analysis of one static point of two links), :mod:`.chain_variation` and
:mod:`.chain_point` (the same for an interface of a chain in ``n`` joints).
"""

from .chain_point import ChainPointAnalysis, analyse_chain_static_point
from .chain_variation import (
    ChainSecondVariation,
    ChainStaticExtremal,
    build_chain_second_variation,
    chain_static_extremals,
)
from .jacobi import ClosedFormJacobi, JacobiResult, closed_form_jacobi, jacobi_test
from .second_variation import (
    SecondVariation,
    StaticExtremal,
    build_second_variation,
    static_extremals,
)
from .static_point import StaticPointAnalysis, analyse_static_point

__all__ = ["ChainPointAnalysis", "ChainSecondVariation", "ChainStaticExtremal",
           "ClosedFormJacobi", "JacobiResult", "SecondVariation", "StaticExtremal",
           "StaticPointAnalysis", "analyse_chain_static_point", "analyse_static_point",
           "build_chain_second_variation", "build_second_variation", "chain_static_extremals",
           "closed_form_jacobi", "jacobi_test", "static_extremals"]
