"""Discriminatively trained quadratic: logistic regression on quadratic features.

Notation
--------
``u = (X - mean) / scale`` the standardised features, ``phi(u) = [1, u,
u^2, u_i u_j (i < j)]`` the quadratic features
(:func:`~ecd_opt.classify.polynomial.quadratic_features`),
``w`` the weights, ``s = w . phi(u)`` the score (a log-odds) and ``y`` in
``{+1, -1}`` the labels. The fit minimises the mean logistic loss

``L(w) = mean(log(1 + exp(-y s))) + l2 / 2 |w_{1:}|^2``

(the intercept is not penalised) with scipy's L-BFGS-B and the exact
gradient. ``f(X) = s`` is a quadratic polynomial in ``X`` with the same
meaning as the QDA's log-posterior ratio, exported in the same form.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize
import scipy.special
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..errors import ConvergenceWarning, InputError, SolverError
from ..status import SolveStatus
from .polynomial import QuadraticPolynomial, pair_indices, quadratic_features
from .qda import check_labels

__all__ = ["LogisticModel", "fit_logistic"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LogisticModel:
    """A fitted logistic quadratic.

    Attributes
    ----------
    success, status, message
        L-BFGS-B's outcome (``message`` in its own words).
    stats : dict
        ``iterations``, ``function_evaluations``, ``loss`` (final mean
        loss), ``n_train`` (samples used), ``l2``.
    polynomial : QuadraticPolynomial
        ``f(X)``, the fitted log-odds, in the units of ``X``.
    weights : ndarray
        ``w`` on the standardised quadratic features.
    mean, scale : ndarray (n,)
        The standardisation.
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    polynomial: QuadraticPolynomial
    weights: NDArray[np.float64]
    mean: NDArray[np.float64]
    scale: NDArray[np.float64]

    kind = "logistic"

    def decision_function(self, X: ArrayLike) -> NDArray[np.float64]:
        """``f(X)`` of each row, from the explicit polynomial."""
        return self.polynomial(X)

    def summary(self) -> str:
        """A few readable lines."""
        return (f"logistic quadratic on {self.stats['n_train']} samples: {self.status.value} "
                f"({self.message}), {self.stats['iterations']} iterations, "
                f"loss {self.stats['loss']:.6g}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the polynomial plus the fit's outcome)."""
        return {
            "model": self.kind, "success": self.success, "status": self.status.value,
            "message": self.message, "stats": dict(self.stats),
            "standardization": {"mean": self.mean.tolist(), "scale": self.scale.tolist()},
            **self.polynomial.to_dict(),
        }


def fit_logistic(
    X: ArrayLike,
    y: ArrayLike,
    *,
    feature_names: tuple[str, ...] | None = None,
    l2: float = 1e-6,
    max_iter: int = 2000,
    gtol: float = 1e-7,
    strict: bool = False,
) -> LogisticModel:
    """Fit ``P(y = +1 | X) = expit(f(X))`` with a quadratic ``f``.

    Parameters
    ----------
    X : array_like (m, n)
        Training features.
    y : array_like (m,)
        Labels in ``{+1, -1}``; both classes must be present.
    feature_names : tuple of str, optional
        Names of the features (default ``x1 .. xn``).
    l2 : float
        Ridge weight on the non-intercept weights, >= 0 (keeps ``w`` finite
        on separable data).
    max_iter : int
        L-BFGS-B iteration limit (>= 1).
    gtol : float
        Projected-gradient tolerance of L-BFGS-B, > 0.
    strict : bool
        Raise :class:`SolverError` instead of warning when not converged.

    Returns
    -------
    LogisticModel
        The fitted model with its polynomial ``f`` and the optimiser's status.
    """
    Xa, ya = check_labels(X, y)
    m, n = Xa.shape
    names = tuple(feature_names) if feature_names is not None else tuple(
        f"x{i + 1}" for i in range(n))
    if len(names) != n:
        raise InputError(f"feature_names must have {n} entries, got {len(names)}")
    lam = v.nonnegative("l2", l2)
    max_iter = v.integer("max_iter", max_iter, 1)
    gtol = v.positive("gtol", gtol)
    for label in (1, -1):
        if not np.any(ya == label):
            raise InputError(f"class {label:+d} has no samples: logistic regression needs both")
    mean = Xa.mean(axis=0)
    scale = Xa.std(axis=0)
    if np.any(scale == 0.0):
        bad = ", ".join(names[i] for i in np.flatnonzero(scale == 0.0))
        raise InputError(f"feature(s) {bad} are constant: they cannot be standardised")
    Phi = quadratic_features((Xa - mean) / scale)
    yf = ya.astype(float)
    penal = np.ones(Phi.shape[1] + 1)
    penal[0] = 0.0

    def loss_grad(w: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        s = w[0] + Phi @ w[1:]
        ys = yf * s
        loss = -float(np.mean(scipy.special.log_expit(ys))) + 0.5 * lam * float(w[1:] @ w[1:])
        r = -yf * scipy.special.expit(-ys) / m
        g = np.empty_like(w)
        g[0] = r.sum()
        g[1:] = Phi.T @ r
        return loss, g + lam * penal * w

    res = scipy.optimize.minimize(
        loss_grad, np.zeros(Phi.shape[1] + 1), jac=True, method="L-BFGS-B",
        options={"maxiter": max_iter, "gtol": gtol, "ftol": 1e-15, "maxcor": 20},
    )
    w = np.asarray(res.x, dtype=float)
    message = str(res.message)
    if res.success:
        status = SolveStatus.SOLVED
    elif res.status == 1:
        status = SolveStatus.MAX_ITERATIONS
    else:
        status = SolveStatus.FAILED
    if not res.success:
        text = f"logistic fit did not converge: {message}"
        if strict:
            raise SolverError(text)
        warnings.warn(text, ConvergenceWarning, stacklevel=2)
    _log.info("logistic fit: %s after %d iterations", message, res.nit)
    i, j = pair_indices(n)
    A = np.diag(w[1 + n : 1 + 2 * n])
    A[i, j] = 0.5 * w[1 + 2 * n :]
    A[j, i] = 0.5 * w[1 + 2 * n :]
    poly = QuadraticPolynomial.from_standardized(w[0], w[1 : 1 + n], A, mean, scale, names)
    stats = {"iterations": int(res.nit), "function_evaluations": int(res.nfev),
             "loss": float(res.fun), "n_train": m, "l2": lam}
    return LogisticModel(success=bool(res.success), status=status, message=message,
                         stats=stats, polynomial=poly, weights=w, mean=mean, scale=scale)
