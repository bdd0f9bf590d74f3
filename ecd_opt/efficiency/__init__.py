"""The efficiency NLP: the most efficient cyclic A -> B -> A motion.

Notation
--------
``z`` free Fourier coefficients [rad], ``T`` period [s], ``eta = W_out /
E_in`` efficiency [-], ``phi12_avg`` [W] average inter-link power, ``gamma``
the second-law weight.

Modules: :mod:`.problem` (the problem object, its multi-start and the
facade), :mod:`._epigraph` (the exact epigraph NLP given to Ipopt),
:mod:`.verification` (the fine-grid check of an answer), :mod:`.springs`
(the exact best parallel spring of a motion and the spring report).
"""

from .problem import (
    EfficiencyProblem,
    EfficiencyResult,
    StartOutcome,
    check_efficiency_task,
    solve_efficiency,
)
from .springs import InnerSpringResult, SpringReport, best_spring, spring_report
from .verification import VerificationReport, verify_solution

__all__ = ["EfficiencyProblem", "EfficiencyResult", "InnerSpringResult", "SpringReport",
           "StartOutcome", "VerificationReport", "best_spring", "check_efficiency_task",
           "solve_efficiency", "spring_report", "verify_solution"]
