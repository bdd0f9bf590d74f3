"""The paper's explicit quadratic decision polynomial ``f(X)``.

Notation
--------
``X = (x_1 .. x_n)`` the features (for the sign classification ``X = (z,
T)``, ``n = 11``). The polynomial, in the paper's order (``docs/conventions.md``
section 7)::

    f(X) = L0 + sum_i L1_i x_i + sum_i L2_i x_i^2 + sum_{i<j} L3_ij x_i x_j

with ``L3`` listed row by row: ``(1, 2), (1, 3), .., (1, n), (2, 3), ..,
(n-1, n)``. Equivalently ``f = L0 + L1 . x + x^T A x`` with the symmetric
``A_ii = L2_i``, ``A_ij = A_ji = L3_ij / 2``. A fit made on standardised
features ``u = (x - mean) / scale`` is converted to ``X`` exactly
(:meth:`QuadraticPolynomial.from_standardized`), so ``f(X)`` needs ``L0 ..
L3`` alone.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._io import write_json
from ..errors import InputError

__all__ = ["QuadraticPolynomial", "quadratic_features", "pair_indices"]

#: rows per block when evaluating ``f`` on many samples
_BLOCK = 65536


def pair_indices(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Index pairs ``(i, j)``, ``i < j``, in the paper's order of ``L3``."""
    i, j = np.triu_indices(n, 1)
    return i, j


def quadratic_features(U: ArrayLike) -> NDArray[np.float64]:
    """``[u, u^2, u_i u_j (i < j)]`` of each row, in the order of ``L1, L2, L3``."""
    Ua = np.asarray(U, dtype=float)
    i, j = pair_indices(Ua.shape[1])
    return np.hstack([Ua, Ua * Ua, Ua[:, i] * Ua[:, j]])


@dataclass(frozen=True)
class QuadraticPolynomial:
    """``f(X) = L0 + L1 . x + sum L2_i x_i^2 + sum_{i<j} L3_ij x_i x_j``.

    Parameters
    ----------
    L0 : float
        Constant term.
    L1, L2 : array (n,)
        Linear and square coefficients.
    L3 : array (n (n - 1) / 2,)
        Cross coefficients in the order of :func:`pair_indices`.
    feature_names : tuple of str
        Names of ``x_1 .. x_n`` (units: ``z`` [rad], ``T`` [s]).
    """

    L0: float
    L1: NDArray[np.float64]
    L2: NDArray[np.float64]
    L3: NDArray[np.float64]
    feature_names: tuple[str, ...]

    def __post_init__(self) -> None:
        n = len(self.feature_names)
        if n < 1:
            raise InputError("feature_names must name at least one feature")
        object.__setattr__(self, "feature_names", tuple(str(s) for s in self.feature_names))
        object.__setattr__(self, "L0", _finite_float("L0", self.L0))
        for name, size in (("L1", n), ("L2", n), ("L3", n * (n - 1) // 2)):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if arr.shape != (size,) or not np.all(np.isfinite(arr)):
                raise InputError(f"{name} must hold {size} finite numbers for {n} features, "
                                 f"got shape {arr.shape}")
            object.__setattr__(self, name, arr)

    @property
    def n_features(self) -> int:
        """Number of features ``n``."""
        return len(self.feature_names)

    @property
    def matrix(self) -> NDArray[np.float64]:
        """The symmetric ``A`` with ``x^T A x = sum L2_i x_i^2 + sum L3_ij x_i x_j``."""
        n = self.n_features
        A = np.diag(self.L2)
        i, j = pair_indices(n)
        A[i, j] = 0.5 * self.L3
        A[j, i] = 0.5 * self.L3
        return A

    def __call__(self, X: ArrayLike) -> NDArray[np.float64]:
        """``f`` of each row of ``X`` (shape ``(m, n)``; one sample ``(n,)`` gives ``(1,)``)."""
        Xa = np.atleast_2d(np.asarray(X, dtype=float))
        if Xa.shape[1] != self.n_features:
            raise InputError(f"X must have {self.n_features} features, got {Xa.shape[1]}")
        A = self.matrix
        out = np.empty(Xa.shape[0])
        for s in range(0, Xa.shape[0], _BLOCK):
            x = Xa[s : s + _BLOCK]
            out[s : s + _BLOCK] = self.L0 + x @ self.L1 + np.einsum("ij,ij->i", x @ A, x)
        return out

    @classmethod
    def from_quadratic_form(
        cls, c: float, b: ArrayLike, A: ArrayLike, feature_names: tuple[str, ...]
    ) -> QuadraticPolynomial:
        """From ``f = c + b . x + x^T A x`` (``A`` is symmetrised first)."""
        Aa = np.asarray(A, dtype=float)
        Aa = 0.5 * (Aa + Aa.T)
        i, j = pair_indices(Aa.shape[0])
        return cls(L0=float(c), L1=np.asarray(b, dtype=float), L2=np.diag(Aa).copy(),
                   L3=2.0 * Aa[i, j], feature_names=feature_names)

    @classmethod
    def from_standardized(
        cls, c: float, b: ArrayLike, A: ArrayLike, mean: ArrayLike, scale: ArrayLike,
        feature_names: tuple[str, ...],
    ) -> QuadraticPolynomial:
        """From ``g(u) = c + b . u + u^T A u``, ``u = (x - mean) / scale``, in units of ``x``."""
        m = np.asarray(mean, dtype=float)
        d = 1.0 / np.asarray(scale, dtype=float)
        Au = np.asarray(A, dtype=float)
        bu = np.asarray(b, dtype=float)
        Ax = d[:, None] * (0.5 * (Au + Au.T)) * d[None, :]
        bx = d * bu - 2.0 * Ax @ m
        cx = float(c) - float(bu @ (d * m)) + float(m @ Ax @ m)
        return cls.from_quadratic_form(cx, bx, Ax, feature_names)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``feature_names``, ``L0``, ``L1``, ``L2``, ``L3``, ``L3_pairs``."""
        i, j = pair_indices(self.n_features)
        names = self.feature_names
        return {
            "feature_names": list(names), "L0": self.L0, "L1": self.L1.tolist(),
            "L2": self.L2.tolist(), "L3": self.L3.tolist(),
            "L3_pairs": [[names[a], names[b]] for a, b in zip(i, j)],
        }

    @classmethod
    def from_dict(cls, data: Any) -> QuadraticPolynomial:
        """Inverse of :meth:`to_dict` (extra keys are ignored)."""
        if not isinstance(data, dict):
            raise InputError("polynomial must be a JSON object with L0, L1, L2, L3")
        missing = [k for k in ("feature_names", "L0", "L1", "L2", "L3") if k not in data]
        if missing:
            raise InputError(f"polynomial is missing key(s): {', '.join(missing)}")
        try:
            return cls(L0=data["L0"], L1=np.asarray(data["L1"], dtype=float),
                       L2=np.asarray(data["L2"], dtype=float),
                       L3=np.asarray(data["L3"], dtype=float),
                       feature_names=tuple(data["feature_names"]))
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"polynomial: {exc}") from None

    def save(self, path: str | os.PathLike[str], **extra: Any) -> Path:
        """Write :meth:`to_dict` (plus ``extra`` keys) as JSON, atomically."""
        return write_json(path, {**extra, **self.to_dict()})

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> QuadraticPolynomial:
        """Read a JSON file written by :meth:`save`."""
        p = Path(path)
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except OSError as exc:
            raise InputError(f"model file {str(p)!r} cannot be read: {exc.strerror}") from None
        except json.JSONDecodeError as exc:
            raise InputError(f"model file {str(p)!r} is not valid JSON: {exc}") from None
        return cls.from_dict(data)


def _finite_float(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a finite number, got {value!r}") from None
    if not np.isfinite(x):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return x
