"""Exceptions and warnings of ecd_opt.

Every error caused by bad input is an :class:`InputError`, a subclass of
:class:`ValueError`, whose message names the offending field and the allowed
range. Solver non-convergence is not an exception by default: results carry
``success``/``status``/``message`` and a :class:`ConvergenceWarning` is
issued; ``strict=True`` turns it into a :class:`SolverError`.
"""

from __future__ import annotations

__all__ = ["EcdOptError", "InputError", "SolverError", "NonFiniteResultError",
           "ConvergenceWarning"]


class EcdOptError(Exception):
    """Base class of all ecd_opt exceptions."""


class InputError(EcdOptError, ValueError):
    """Invalid user input: the message names the field and its allowed range."""


class SolverError(EcdOptError, RuntimeError):
    """A numerical solver did not converge and ``strict=True`` was requested."""


class NonFiniteResultError(EcdOptError, ArithmeticError):
    """A computed quantity overflowed (inf or NaN): never reported as a result."""


class ConvergenceWarning(UserWarning):
    """A numerical solver returned without a verified solution."""
