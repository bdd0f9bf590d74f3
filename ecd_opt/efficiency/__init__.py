"""The efficiency NLP: the most efficient cyclic A -> B -> A motion.

Notation
--------
``z`` free Fourier coefficients [rad], ``T`` period [s], ``eta = W_out /
E_in`` efficiency [-], ``phi12_avg`` [W] average inter-link power, ``gamma``
the second-law weight.

Modules, in the order of a solve: :mod:`.problem` (the problem object,
whose ``solve`` runs the stages, and the facade), :mod:`.levels` (the NLP
on each node count), :mod:`.instance` (one solve's data and primitives),
:mod:`.starts` (given, padded, screened and local starts; the global phase
is :mod:`.screen`), :mod:`.local` (Ipopt from each start),
:mod:`.landscape` (the distinct optima), :mod:`.refine` (select and refine),
:mod:`.result` (the answer), :mod:`.verification` (the fine-grid check,
on the problem's energy scale), :mod:`.near_free` (near-free motions and
what bounds their ``eta``);
then :mod:`.pair` (the optima with and without ECD, cross-seeded),
:mod:`.ladder` and :mod:`.continuation` (more harmonics: the levels, their
nodes, the continuation of the pair and the probe of the next level, the
regularity verdict), :mod:`.collocation` (the same problem by direct
collocation, an independent check),
:mod:`._epigraph` (the exact epigraph NLP given to Ipopt), :mod:`.fixed_period`
(``eta`` re-optimised at fixed periods), :mod:`.limits` (why a torque or
speed limit failed), :mod:`.springs` (the exact best parallel spring of a
motion and the spring report).
"""

from .collocation import CollocationOptions, CollocationResult, solve_collocation
from .continuation import HarmonicContinuation, continue_pair, probe_next_level
from .fixed_period import EtaAlongPeriod, eta_along_period
from .limits import LimitDiagnosis, diagnose_limits
from .near_free import NearFree, near_free
from .pair import SolvedPair, solve_pair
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
__all__ += ["SolvedPair", "solve_pair", "NearFree", "near_free"]
__all__ += ["HarmonicContinuation", "continue_pair", "probe_next_level"]
__all__ += ["CollocationOptions", "CollocationResult", "solve_collocation"]
