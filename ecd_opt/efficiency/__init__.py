"""The efficiency NLP: the most efficient cyclic A -> B -> A motion.

Notation
--------
``z`` free Fourier coefficients [rad], ``T`` period [s], ``eta = W_out /
E_in`` efficiency [-], ``phi12_avg`` [W] average inter-link power, ``gamma``
the second-law weight.

Modules: :mod:`.problem` (the problem object, its multi-start and the
facade), :mod:`._epigraph` (the exact epigraph NLP given to Ipopt),
:mod:`.verification` (the fine-grid check of an answer), :mod:`.fixed_period`
(``eta`` re-optimised at fixed periods), :mod:`.limits` (why a torque or
speed limit failed), :mod:`.springs` (the exact best parallel spring of a
motion and the spring report).
"""

from .fixed_period import EtaAlongPeriod, eta_along_period
from .limits import LimitDiagnosis, diagnose_limits
from .problem import (
    EfficiencyProblem,
    EfficiencyResult,
    StartOutcome,
    check_efficiency_task,
    solve_efficiency,
)
from .springs import InnerSpringResult, SpringReport, best_spring, spring_report
from .verification import VerificationReport, verify_solution

__all__ = ["EfficiencyProblem", "EfficiencyResult", "StartOutcome", "VerificationReport",
           "check_efficiency_task", "solve_efficiency", "verify_solution"]
__all__ += ["EtaAlongPeriod", "eta_along_period", "LimitDiagnosis", "diagnose_limits"]
__all__ += ["InnerSpringResult", "SpringReport", "best_spring", "spring_report"]
