"""Joint metrics of the sign vector of a chain's interface averages.

Notation
--------
A chain of ``n`` links has ``k = n - 1`` interfaces; its motion's ECD class is
the *sign vector* ``s = (s_1, ..., s_k)``, ``s_i = sign(avg(phi_{i,i+1}))``
(``+1`` where the average is ``> 0``, else ``-1``), one of ``2^k`` classes.
A class is written as a string of ``+`` and ``-`` (``"+-"``: ``phi12_avg >
0``, ``phi23_avg <= 0``); classes are numbered by :func:`class_codes`, bit
``k - i`` set when ``s_i = -1``, so class 0 is ``"++...+"`` and the last
``"--...-"``.

Each interface ``i`` has its own decision function ``f_i`` (a log-odds, so
one ``eps`` has the same meaning at every interface) and its own tolerance
band: it predicts ``+1`` where ``f_i > eps``, ``-1`` where ``f_i < -eps`` and
abstains where ``|f_i| <= eps`` (:func:`ecd_opt.classify.band.predict_band`).
The sign vector is predicted where every interface predicts (*covered*) and
abstained where any interface abstains, so ``coverage + abstained / samples
= 1``; ``accuracy`` is the share of covered samples whose whole sign vector
is right. The confusion table counts the covered samples per (true class,
predicted class); ``frequency`` counts every sample per true class.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..config.classify import eps_list
from ..errors import InputError
from .band import predict_band

__all__ = ["SignVectorMetrics", "class_codes", "class_names", "sign_vector_metrics"]


def class_names(interfaces: int) -> tuple[str, ...]:
    """The ``2^k`` classes as ``+``/``-`` strings, in the order of :func:`class_codes`.

    Parameters
    ----------
    interfaces : int
        ``k = n - 1`` (>= 1).

    Returns
    -------
    tuple of str
        ``("++", "+-", "-+", "--")`` for ``k = 2``.
    """
    k = int(interfaces)
    if k < 1:
        raise InputError(f"interfaces must be >= 1, got {interfaces!r}")
    return tuple("".join("-" if (c >> (k - 1 - i)) & 1 else "+" for i in range(k))
                 for c in range(1 << k))


def class_codes(signs: ArrayLike) -> NDArray[np.int64]:
    """Class number of each row of ``signs`` (``(m, k)`` entries in ``{+1, -1}``).

    Bit ``k - i`` (counting from 0 at the right) is set when ``s_i = -1``, so
    ``(+1, ..., +1)`` is 0 and the code indexes :func:`class_names`.

    Parameters
    ----------
    signs : array_like (m, k)
        Sign vectors, one per row (any negative entry counts as ``-1``).

    Returns
    -------
    ndarray of int64 (m,)
        The class numbers in ``[0, 2^k)``.
    """
    s = np.asarray(signs)
    if s.ndim != 2 or s.shape[1] < 1:
        raise InputError(f"signs must have shape (m, k) with k >= 1, got {s.shape}")
    k = s.shape[1]
    weights = 1 << np.arange(k - 1, -1, -1, dtype=np.int64)
    return np.asarray((s < 0).astype(np.int64) @ weights, dtype=np.int64)


@dataclass(frozen=True)
class SignVectorMetrics:
    """Joint metrics of the banded sign vector at one ``eps`` (see the module notes).

    Attributes
    ----------
    eps : float
        Band half width of every interface (>= 0).
    samples : int
        Held-out samples scored.
    covered : int
        Samples where every interface predicts.
    correct : int
        Covered samples whose whole sign vector is right.
    coverage : float
        ``covered / samples`` [-].
    accuracy : float or None
        ``correct / covered`` [-]; ``None`` when nothing is covered.
    classes : tuple of str
        The ``2^k`` classes (:func:`class_names`).
    confusion : ndarray of int64 (2^k, 2^k)
        Covered samples per true class (row) and predicted class (column).
    frequency : ndarray of int64 (2^k,)
        All samples per true class.
    """

    eps: float
    samples: int
    covered: int
    correct: int
    coverage: float
    accuracy: float | None
    classes: tuple[str, ...]
    confusion: NDArray[np.int64]
    frequency: NDArray[np.int64]

    @property
    def abstained(self) -> int:
        """Samples where at least one interface abstains."""
        return self.samples - self.covered

    def class_accuracy(self) -> list[float | None]:
        """Per true class: share of its covered samples predicted right (``None``: none covered)."""
        covered = self.confusion.sum(axis=1)
        diag = np.diag(self.confusion)
        return [float(d / c) if c else None for d, c in zip(diag, covered)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``eps``, ``coverage``, ``accuracy``, counts, the tables."""
        return {
            "eps": self.eps, "coverage": self.coverage, "accuracy": self.accuracy,
            "samples": self.samples, "covered": self.covered, "correct": self.correct,
            "abstained": self.abstained, "classes": list(self.classes),
            "frequency": [int(x) for x in self.frequency],
            "confusion": [[int(x) for x in row] for row in self.confusion],
            "class_accuracy": self.class_accuracy(),
        }


def sign_vector_metrics(
    f: ArrayLike, signs: ArrayLike, eps: Sequence[float],
) -> tuple[SignVectorMetrics, ...]:
    """Joint coverage, accuracy and the confusion table of the sign vector, per ``eps``.

    Parameters
    ----------
    f : array_like (m, k)
        Decision values, column ``i - 1`` that of interface ``i``.
    signs : array_like (m, k)
        True labels in ``{+1, -1}``.
    eps : sequence of float
        Band half widths (>= 0), shared by the interfaces.

    Returns
    -------
    tuple of SignVectorMetrics
        One per ``eps``, in the given order.

    Raises
    ------
    InputError
        For shapes that differ or are not ``(m, k)``, labels outside
        ``{+1, -1}``, or a bad ``eps``.
    """
    F = np.asarray(f, dtype=float)
    Y = np.asarray(signs)
    if F.ndim != 2 or F.shape != Y.shape or F.shape[1] < 1:
        raise InputError(f"f and signs must have the same shape (m, k), got {F.shape} "
                         f"and {Y.shape}")
    if not np.all((Y == 1) | (Y == -1)):
        raise InputError("signs must be +1 or -1")
    eps_values = eps_list("eps", list(eps))
    m, k = F.shape
    names = class_names(k)
    n_cls = len(names)
    true = class_codes(Y)
    frequency = np.bincount(true, minlength=n_cls).astype(np.int64)
    out = []
    for e in eps_values:
        pred = np.column_stack([predict_band(F[:, i], e) for i in range(k)])
        covered = np.all(pred != 0, axis=1)
        n_cov = int(covered.sum())
        code = class_codes(np.where(pred[covered] < 0, -1, 1).reshape(n_cov, k))
        confusion = np.zeros((n_cls, n_cls), dtype=np.int64)
        np.add.at(confusion, (true[covered], code), 1)
        correct = int(np.trace(confusion))
        out.append(SignVectorMetrics(
            eps=float(e), samples=m, covered=n_cov, correct=correct,
            coverage=n_cov / m if m else 0.0,
            accuracy=correct / n_cov if n_cov else None, classes=names,
            confusion=confusion, frequency=frequency))
    return tuple(out)
