"""Solver status shared by every result of ecd_opt.

Every solver result carries ``success`` (bool), ``status`` (a
:class:`SolveStatus`) and ``message`` (the solver's own words, e.g. Ipopt's
``return_status``).
"""

from __future__ import annotations

from enum import Enum

__all__ = ["SolveStatus", "status_from_ipopt"]


class SolveStatus(str, Enum):
    """Outcome of a solve, independent of the solver used."""

    SOLVED = "solved"
    """Converged to the requested tolerance."""
    ACCEPTABLE = "acceptable"
    """Converged only to Ipopt's acceptable level (counted as success)."""
    INFEASIBLE = "infeasible"
    """The solver concluded the constraints cannot be satisfied."""
    MAX_ITERATIONS = "max_iterations"
    """Iteration or time limit reached."""
    UNVERIFIED = "unverified"
    """The solver converged but the independent fine-grid check failed."""
    FAILED = "failed"
    """Any other failure (restoration failure, NaN, invalid option ...)."""
    NOT_APPLICABLE = "not_applicable"
    """The test's premise does not hold (e.g. Jacobi's test off an extremal): no verdict."""


_IPOPT = {
    "Solve_Succeeded": SolveStatus.SOLVED,
    "Solved_To_Acceptable_Level": SolveStatus.ACCEPTABLE,
    "Infeasible_Problem_Detected": SolveStatus.INFEASIBLE,
    "Maximum_Iterations_Exceeded": SolveStatus.MAX_ITERATIONS,
    "Maximum_CpuTime_Exceeded": SolveStatus.MAX_ITERATIONS,
    "Maximum_WallTime_Exceeded": SolveStatus.MAX_ITERATIONS,
}


def status_from_ipopt(return_status: str) -> SolveStatus:
    """Map Ipopt's ``return_status`` string to a :class:`SolveStatus`."""
    return _IPOPT.get(return_status, SolveStatus.FAILED)
