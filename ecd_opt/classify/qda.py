"""Quadratic discriminant analysis: Gaussian class densities fitted with numpy.

Notation
--------
Classes ``y = +1`` and ``y = -1`` with priors ``pi_+``, ``pi_-`` (class
shares), means ``mu_+``, ``mu_-`` and covariances ``S_+``, ``S_-`` of the
features ``X``. The decision function is the log-posterior ratio

``f(X) = log p(+1 | X) - log p(-1 | X) = log(pi_+ / pi_-)
- 1/2 log det S_+ + 1/2 log det S_- - 1/2 (X - mu_+)^T S_+^{-1} (X - mu_+)
+ 1/2 (X - mu_-)^T S_-^{-1} (X - mu_-)``,

a quadratic polynomial in ``X`` (:class:`~ecd_opt.classify.polynomial.QuadraticPolynomial`),
positive where ``+1`` is the more probable class. The statistics are
standardised (``u = (X - mean) / scale`` per feature) before the linear
algebra, and the polynomial is converted back to the units of ``X``.
Covariances are the unbiased sample covariances.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..status import SolveStatus
from .polynomial import QuadraticPolynomial

__all__ = ["QDAModel", "fit_qda", "check_labels"]


def check_labels(X: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """Validate a design matrix ``X`` (m, n) and labels ``y`` in ``{+1, -1}``."""
    Xa = np.asarray(X, dtype=float)
    ya = np.asarray(y)
    if Xa.ndim != 2 or Xa.shape[0] == 0 or Xa.shape[1] == 0:
        raise InputError(f"X must be a non-empty 2-D array (samples x features), got {Xa.shape}")
    if ya.shape != (Xa.shape[0],):
        raise InputError(f"y must have one label per row of X ({Xa.shape[0]}), got {ya.shape}")
    if not np.all((ya == 1) | (ya == -1)):
        raise InputError("y must contain only the labels +1 and -1")
    if not np.all(np.isfinite(Xa)):
        raise InputError("X must contain only finite numbers")
    return Xa, ya.astype(np.int8)


@dataclass(frozen=True)
class QDAModel:
    """A fitted quadratic discriminant (closed form: always ``success``).

    Attributes
    ----------
    success, status, message
        The result contract; the fit is closed form.
    stats : dict
        ``n_pos``, ``n_neg`` (training samples per class).
    priors : ndarray (2,)
        ``(pi_+, pi_-)``.
    means : ndarray (2, n)
        ``mu_+``, ``mu_-`` in the units of ``X``.
    covariances : ndarray (2, n, n)
        ``S_+``, ``S_-`` in the units of ``X``.
    polynomial : QuadraticPolynomial
        ``f(X)``, the log-posterior ratio.
    mean, scale : ndarray (n,)
        The standardisation used for the fit.
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    priors: NDArray[np.float64]
    means: NDArray[np.float64]
    covariances: NDArray[np.float64]
    polynomial: QuadraticPolynomial
    mean: NDArray[np.float64] = field(repr=False)
    scale: NDArray[np.float64] = field(repr=False)

    kind = "qda"

    def decision_function(self, X: ArrayLike) -> NDArray[np.float64]:
        """``f(X)`` of each row, from the explicit polynomial."""
        return self.polynomial(X)

    def log_posterior_ratio(self, X: ArrayLike) -> NDArray[np.float64]:
        """``log p(+1|X) - log p(-1|X)`` from the Gaussian densities directly."""
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        out = np.log(self.priors[0] / self.priors[1]) * np.ones(Xa.shape[0])
        for k, sign in ((0, 1.0), (1, -1.0)):
            L = np.linalg.cholesky(self.covariances[k])
            r = np.linalg.solve(L, (Xa - self.means[k]).T)
            logdet = 2.0 * np.sum(np.log(np.diag(L)))
            out += sign * (-0.5 * np.sum(r * r, axis=0) - 0.5 * logdet)
        return out

    def summary(self) -> str:
        """A few readable lines."""
        return (f"QDA on {self.stats['n_pos'] + self.stats['n_neg']} samples "
                f"({self.stats['n_pos']} with phi12_avg > 0), priors {self.priors[0]:.4f} / "
                f"{self.priors[1]:.4f}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the polynomial plus the class statistics)."""
        return {
            "model": self.kind, "success": self.success, "status": self.status.value,
            "message": self.message, "stats": dict(self.stats),
            "priors": self.priors.tolist(), "means": self.means.tolist(),
            "covariances": self.covariances.tolist(),
            "standardization": {"mean": self.mean.tolist(), "scale": self.scale.tolist()},
            **self.polynomial.to_dict(),
        }


def fit_qda(
    X: ArrayLike, y: ArrayLike, *, feature_names: tuple[str, ...] | None = None
) -> QDAModel:
    """Fit Gaussian class densities to ``X`` (m, n) with labels ``y`` in ``{+1, -1}``.

    Parameters
    ----------
    X : array_like (m, n)
        Training features.
    y : array_like (m,)
        Labels in ``{+1, -1}``.
    feature_names : tuple of str, optional
        Names of the features (default ``x1 .. xn``).

    Returns
    -------
    QDAModel
        Class means, covariances, priors and the exported polynomial.

    Raises
    ------
    InputError
        When a class has fewer than ``n + 1`` samples or a singular
        covariance (a constant or collinear feature), or for bad ``X``/``y``.
    """
    Xa, ya = check_labels(X, y)
    m, n = Xa.shape
    names = tuple(feature_names) if feature_names is not None else tuple(
        f"x{i + 1}" for i in range(n))
    if len(names) != n:
        raise InputError(f"feature_names must have {n} entries, got {len(names)}")
    mean = Xa.mean(axis=0)
    scale = Xa.std(axis=0)
    if np.any(scale == 0.0):
        bad = ", ".join(names[i] for i in np.flatnonzero(scale == 0.0))
        raise InputError(f"feature(s) {bad} are constant: no covariance can be fitted")
    counts, means, covs = [], [], []
    for label in (1, -1):
        mask = ya == label
        k = int(np.count_nonzero(mask))
        if k < n + 1:
            raise InputError(
                f"class phi12_avg {'>' if label > 0 else '<='} 0 has {k} samples; fitting its "
                f"covariance needs at least n_features + 1 = {n + 1}; raise classify.samples "
                "(--samples)"
            )
        U = (Xa[mask] - mean) / scale
        mu = U.mean(axis=0)
        U -= mu
        counts.append(k)
        means.append(mu)
        covs.append(U.T @ U / (k - 1))
    priors = np.array(counts, dtype=float) / m
    b, A = np.zeros(n), np.zeros((n, n))
    c = float(np.log(priors[0] / priors[1]))
    for k, sign in ((0, 1.0), (1, -1.0)):
        try:
            L = np.linalg.cholesky(covs[k])
        except np.linalg.LinAlgError:
            raise InputError(
                f"the covariance of class {'+1' if k == 0 else '-1'} is singular "
                "(collinear features): the quadratic discriminant is undefined"
            ) from None
        P = np.linalg.solve(L.T, np.linalg.solve(L, np.eye(n)))
        P = 0.5 * (P + P.T)
        mu = means[k]
        logdet = 2.0 * float(np.sum(np.log(np.diag(L))))
        A += sign * (-0.5 * P)
        b += sign * (P @ mu)
        c += sign * (-0.5 * float(mu @ P @ mu) - 0.5 * logdet)
    poly = QuadraticPolynomial.from_standardized(c, b, A, mean, scale, names)
    means_x = np.array([mean + scale * mu for mu in means])
    covs_x = np.array([scale[:, None] * S * scale[None, :] for S in covs])
    return QDAModel(
        success=True, status=SolveStatus.SOLVED, message="closed-form fit",
        stats={"n_pos": counts[0], "n_neg": counts[1]}, priors=priors, means=means_x,
        covariances=covs_x, polynomial=poly, mean=mean, scale=scale,
    )
