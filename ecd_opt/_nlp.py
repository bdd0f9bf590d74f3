"""The single wrapper around ``casadi.nlpsol`` (private).

Every NLP of the package (the gamma sup-ratio, the efficiency optimum) is
built and solved through :class:`NlpSolver`: built once from symbolic
``x``, ``p``, ``f``, ``g``; solved many times with new ``x0``, ``p`` and
bounds; the outcome is an :class:`NlpOutcome` with Ipopt's own status.

Ipopt is silent by default, and its final point is projected onto the
variable bounds (``honor_original_bounds = yes``: since Ipopt 3.14 it is
otherwise returned up to ``bound_relax_factor`` = 1e-8 relative outside
them, e.g. a spring stiffness of ``5.00000005`` for ``stiffness_max = 5``).
Extra Ipopt options pass through as
``ipopt_options`` (keys without the ``ipopt.`` prefix). Unknown options
raise :class:`~ecd_opt.errors.InputError` at construction.

CasADi's own warnings during a solve (``nlp_f failed: NaN detected``...)
are captured and logged at INFO level instead of reaching stderr. CasADi
turns a Ctrl-C inside Ipopt into the status ``NonIpopt_Exception_Thrown``
and returns; :meth:`NlpSolver.solve` raises ``KeyboardInterrupt`` again so
that an interrupt stops the run.
"""

from __future__ import annotations

import contextlib
import io
import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _interrupt
from .errors import InputError
from .status import SolveStatus, status_from_ipopt

#: ``calc_lam_p`` / ``no_nlp_grad``: the multipliers of the parameters are never read, and
#: the gradient of the Lagrangian CasADi builds for them took 0.3 s of the 0.5 s it takes to
#: build the 256-node efficiency NLP
_DEFAULTS: dict[str, Any] = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                             "ipopt.honor_original_bounds": "yes", "calc_lam_p": False,
                             "no_nlp_grad": True}

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class NlpOutcome:
    """Result of one Ipopt solve.

    ``success`` is Ipopt's own verdict (True also for the acceptable level,
    see ``status``); ``message`` is Ipopt's ``return_status``.
    """

    success: bool
    status: SolveStatus
    message: str
    x: NDArray[np.float64]
    f: float
    g: NDArray[np.float64]
    lam_x: NDArray[np.float64]
    lam_g: NDArray[np.float64]
    iterations: int
    seconds: float
    stats: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class NlpSolver:
    """An Ipopt solver built once.

    Parameters
    ----------
    x, p : casadi.SX
        Decision variables and parameters (``p`` may be empty).
    f : casadi.SX
        Objective to minimise.
    g : casadi.SX
        Constraint expressions (may be empty).
    ipopt_options : mapping, optional
        Ipopt options without the ``ipopt.`` prefix (``max_iter``, ``tol``...).
    name : str
        Solver name.
    """

    solver: ca.Function
    nx: int
    np_: int
    ng: int

    @classmethod
    def build(
        cls,
        x: ca.SX,
        p: ca.SX,
        f: ca.SX,
        g: ca.SX,
        *,
        ipopt_options: Mapping[str, Any] | None = None,
        name: str = "nlp",
        hess_lag: ca.Function | None = None,
        jac_g: ca.Function | None = None,
    ) -> NlpSolver:
        """Build the solver (exact Hessian, MUMPS, silent).

        ``hess_lag`` is the exact Hessian of the Lagrangian as a Function
        ``(x, p, lam_f, lam_g) -> upper triangle`` and ``jac_g`` the
        constraint Jacobian ``(x, p) -> (g, dg/dx)`` when the caller builds
        them (default: CasADi differentiates ``f`` and ``g``).
        """
        opts: dict[str, Any] = dict(_DEFAULTS)
        if hess_lag is not None:
            opts["hess_lag"] = hess_lag
        if jac_g is not None:
            opts["jac_g"] = jac_g
        for k, val in (ipopt_options or {}).items():
            opts[k if k.startswith("ipopt.") else f"ipopt.{k}"] = val
        try:
            solver = ca.nlpsol(name, "ipopt", {"x": x, "p": p, "f": f, "g": g}, opts)
        except RuntimeError as exc:
            names = sorted(ipopt_options or {})
            raise InputError(f"invalid Ipopt option in {names}: {exc}") from None
        return cls(solver=solver, nx=int(x.numel()), np_=int(p.numel()), ng=int(g.numel()))

    def solve(
        self,
        x0: ArrayLike,
        *,
        p: ArrayLike | None = None,
        lbx: ArrayLike | float = -np.inf,
        ubx: ArrayLike | float = np.inf,
        lbg: ArrayLike | float = -np.inf,
        ubg: ArrayLike | float = np.inf,
        lam_x0: ArrayLike | None = None,
        lam_g0: ArrayLike | None = None,
    ) -> NlpOutcome:
        """Solve from ``x0``; warm-start multipliers are optional."""
        args: dict[str, Any] = {"x0": np.asarray(x0, float), "lbx": lbx, "ubx": ubx,
                                "lbg": lbg, "ubg": ubg}
        if self.np_:
            args["p"] = np.zeros(0) if p is None else np.asarray(p, float)
        if lam_x0 is not None:
            args["lam_x0"] = np.asarray(lam_x0, float)
        if lam_g0 is not None:
            args["lam_g0"] = np.asarray(lam_g0, float)
        t0 = time.perf_counter()
        captured = io.StringIO()
        with contextlib.redirect_stderr(captured):  # CasADi writes its warnings to sys.stderr
            sol = self.solver(**args)
        seconds = time.perf_counter() - t0
        text = captured.getvalue()
        for line in text.splitlines():
            _log.info("casadi: %s", line)
        st = self.solver.stats()
        message = str(st.get("return_status", "unknown"))
        if message == "NonIpopt_Exception_Thrown" and "KeyboardInterrupt" in text:
            raise KeyboardInterrupt
        _interrupt.check()  # a Ctrl-C that CasADi turned into another failure
        status = status_from_ipopt(message)
        f = float(sol["f"])
        success = bool(st.get("success", False)) and np.isfinite(f)
        wanted = ("iter_count", "return_status", "unified_return_status", "n_call_nlp_f")
        keep: dict[str, Any] = {k: st[k] for k in wanted if k in st}
        return NlpOutcome(
            success=success, status=status, message=message,
            x=np.asarray(sol["x"]).ravel(), f=f, g=np.asarray(sol["g"]).ravel(),
            lam_x=np.asarray(sol["lam_x"]).ravel(), lam_g=np.asarray(sol["lam_g"]).ravel(),
            iterations=int(st.get("iter_count", -1)), seconds=seconds, stats=keep,
        )
