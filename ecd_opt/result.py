"""The one result contract of ecd_opt, and the start record shared by the multi-starts.

Notation
--------
Every result (``JobResult``, ``EfficiencyResult``, ``GammaResult``,
``ClassificationResult``, ``JacobiResult``, ``StaticPointAnalysis``,
``VerificationReport``, ``CycleEvaluation``, ``Gamma12Witness``,
:class:`StartRecord`) has

- ``success`` (bool), ``status`` (:class:`~ecd_opt.status.SolveStatus`),
  ``message`` (the solver's own words, or a plain sentence for a closed-form
  computation) and ``stats`` (a dict: ``seconds``, ``iterations`` where
  they apply, plus what the computation measured);
- ``to_dict()``: a JSON-ready dict made by one converter
  (:func:`ecd_opt._io.to_jsonable`; non-finite floats become ``null``) whose
  keys are the attribute names;
- ``summary()``: a readable report; ``repr()``: at most ten lines, the
  status and the headline numbers;
- ``plot(ax=None)`` where a figure exists (it delegates to
  :mod:`ecd_opt.plotting`, imported only then).

Solvers warn with :class:`~ecd_opt.errors.ConvergenceWarning` on
non-convergence and raise :class:`~ecd_opt.errors.SolverError` instead when
called with ``strict=True`` (:func:`raise_or_warn`). This is the contract of
``scipy.optimize.OptimizeResult`` and python-control's
``OptimalControlResult``, with typed fields.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar, cast

import numpy as np
from numpy.typing import NDArray

from ._io import to_jsonable
from ._repr import rounded
from .errors import ConvergenceWarning, SolverError
from .status import SolveStatus

__all__ = ["ResultContract", "StartRecord", "raise_or_warn", "REPR_LINES"]

#: most lines of any result's repr
REPR_LINES = 10
#: the attributes every result has besides ``stats``
_CORE: tuple[str, ...] = ("success", "status", "message")


def raise_or_warn(message: str, strict: bool, *, stacklevel: int = 3) -> None:
    """Raise :class:`SolverError` when ``strict``, else warn with :class:`ConvergenceWarning`."""
    if strict:
        raise SolverError(message)
    warnings.warn(message, ConvergenceWarning, stacklevel=stacklevel)


def _short(x: Any) -> str:
    """One compact token for a repr line."""
    if isinstance(x, SolveStatus):
        return x.value
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.6g}" if math.isfinite(float(x)) else str(float(x))
    if isinstance(x, np.ndarray):
        if x.size <= 6:
            return np.array2string(x, precision=6, separator=", ").replace("\n", "")
        return f"array(shape={x.shape})"
    if isinstance(x, (tuple, list)) and len(x) > 4:
        return f"{type(x).__name__} of {len(x)}"
    s = x if isinstance(x, str) else rounded(x)
    s = " ".join(s.split())
    return s if len(s) <= 70 else s[:67] + "..."


class ResultContract:
    """Mixin giving a frozen result dataclass the common contract.

    A subclass is a ``@dataclass(frozen=True, repr=False)`` that has (as
    fields or properties) ``success``, ``status``, ``message`` and
    ``stats``, and sets

    - ``_headline``: attribute names shown by ``repr`` (a few);
    - ``_json_exclude``: fields left out of :meth:`to_dict` (large samples,
      fitted models, back references);
    - ``_json_properties``: computed attributes written by :meth:`to_dict`
      besides the fields.
    """

    _headline: ClassVar[tuple[str, ...]] = ()
    _json_exclude: ClassVar[tuple[str, ...]] = ()
    _json_properties: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; keys are the attribute names (see the module docstring)."""
        out: dict[str, Any] = {}
        for name in (*_CORE, "stats"):
            out[name] = getattr(self, name)
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.name not in self._json_exclude:
                out[f.name] = getattr(self, f.name)
        for name in self._json_properties:
            out[name] = getattr(self, name)
        return cast("dict[str, Any]", to_jsonable(out))

    def summary(self) -> str:
        """A readable report (the repr unless a subclass says more)."""
        return repr(self)

    def __repr__(self) -> str:
        success, status, message = (getattr(self, k) for k in _CORE)
        lines = [f"{type(self).__name__}(success={bool(success)}, status={_short(status)})",
                 f"  message: {_short(str(message))}"]
        shown = [(k, getattr(self, k)) for k in self._headline]
        for name, value in [(k, x) for k, x in shown if x is not None][: REPR_LINES - 2]:
            lines.append(f"  {name} = {_short(value)}")
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class StartRecord(ResultContract):
    """One start of a multi-start (gamma or efficiency): where it began and how Ipopt ended.

    Attributes
    ----------
    index : int
        Start number (0-based; extra starts given by the caller come first).
    success, status, message
        Ipopt's verdict, its :class:`SolveStatus` and ``return_status``.
    T : float
        Period at Ipopt's final iterate [s].
    iterations : int
        Ipopt iterations.
    seconds : float
        Wall time of the solve [s].
    T0 : float or None
        Starting period [s] (efficiency starts).
    eta_nodes : float or None
        Efficiency at the NLP nodes of the final iterate [-] (efficiency starts).
    ratio : float or None
        ``avg(E1) / avg(E2)`` at the final iterate [-] (gamma starts; NaN if not finite).
    x : ndarray or None
        The final decision vector (gamma starts; not written by :meth:`to_dict`).
    origin : str
        Where an efficiency start came from: ``initial`` (given by the
        caller), ``lower_harmonics`` (the lower-harmonic optimum, padded with
        zeros), ``screen`` (the global phase), ``local`` (near the straight
        line between ``A`` and ``B``), ``screen_reserve`` or
        ``second_screen`` (a further search where the first one's starts
        disagreed, :mod:`ecd_opt.efficiency.second_search`); ``local`` for
        gamma starts.
    """

    index: int
    success: bool
    status: SolveStatus
    message: str
    T: float
    iterations: int
    seconds: float
    T0: float | None = None
    eta_nodes: float | None = None
    ratio: float | None = None
    x: NDArray[np.float64] | None = field(default=None, compare=False)
    origin: str = "local"

    _headline: ClassVar[tuple[str, ...]] = ("index", "T", "eta_nodes", "ratio", "iterations")
    _json_exclude: ClassVar[tuple[str, ...]] = ("x",)

    @property
    def stats(self) -> dict[str, Any]:
        """``iterations`` and ``seconds``."""
        return {"iterations": self.iterations, "seconds": self.seconds}
