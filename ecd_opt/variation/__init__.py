"""Second variation of the energy-ratio functional and Jacobi's condition.

Notation
--------
``F(q, q') = E2 / E1``; ``P = 1/2 F_q'q'``, ``Q = 1/2 (F_qq - d/dt F_qq')``;
the Jacobi system ``-(P h')' + Q h = 0``.

Modules: :mod:`.second_variation` (``P``, ``Q``, static extremals),
:mod:`.jacobi` (conjugate-point test), :mod:`.static_point` (the analysis
of one static point).
"""

from .jacobi import ClosedFormJacobi, JacobiResult, closed_form_jacobi, jacobi_test
from .second_variation import (
    SecondVariation,
    StaticExtremal,
    build_second_variation,
    static_extremals,
)
from .static_point import StaticPointAnalysis, analyse_static_point

__all__ = ["ClosedFormJacobi", "JacobiResult", "SecondVariation", "StaticExtremal",
           "StaticPointAnalysis", "analyse_static_point", "build_second_variation",
           "closed_form_jacobi", "jacobi_test", "static_extremals"]
