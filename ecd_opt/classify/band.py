"""Tolerance band of a decision function and honest held-out metrics.

Notation
--------
``f`` the decision function of a sample, ``y`` its true label in ``{+1,
-1}`` (``+1``: ``phi12_avg > 0``) and ``eps >= 0`` the band half width. The
banded prediction (``docs/conventions.md`` section 7) is ``+1`` where ``f > eps``,
``-1`` where ``f < -eps`` and ``0`` (abstain) where ``|f| <= eps``.
Per ``eps``: ``coverage`` = share of samples not abstained, ``accuracy`` =
share of correct predictions among the covered ones (``None`` when nothing
is covered), and the confusion counts ``true_pos`` (predicted ``+1``, is
``+1``), ``false_pos`` (predicted ``+1``, is ``-1``), ``true_neg``,
``false_neg`` and ``abstained``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..config.classify import DEFAULT_EPS, eps_list
from ..errors import InputError

__all__ = ["BandMetrics", "band_metrics", "predict_band"]


@dataclass(frozen=True)
class BandMetrics:
    """Metrics of the banded prediction at one ``eps`` (see the module docstring).

    Attributes
    ----------
    eps : float
        Band half width (>= 0).
    samples : int
        Held-out samples scored.
    coverage : float
        Share of samples not abstained [-].
    accuracy : float or None
        Share correct among the covered ones [-]; ``None`` when none is covered.
    true_pos, false_pos, true_neg, false_neg, abstained : int
        Confusion counts (see the module docstring).
    """

    eps: float
    samples: int
    coverage: float
    accuracy: float | None
    true_pos: int
    false_pos: int
    true_neg: int
    false_neg: int
    abstained: int

    @property
    def covered(self) -> int:
        """Samples with a prediction."""
        return self.samples - self.abstained

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``eps``, ``coverage``, ``accuracy``, ``confusion``..."""
        return {
            "eps": self.eps, "coverage": self.coverage, "accuracy": self.accuracy,
            "samples": self.samples, "covered": self.covered,
            "confusion": {"true_pos": self.true_pos, "false_pos": self.false_pos,
                          "true_neg": self.true_neg, "false_neg": self.false_neg,
                          "abstained": self.abstained},
        }


def predict_band(f: ArrayLike, eps: float = 0.0) -> NDArray[np.int8]:
    """``+1`` where ``f > eps``, ``-1`` where ``f < -eps``, ``0`` otherwise.

    Parameters
    ----------
    f : array_like
        Decision values.
    eps : float
        Band half width (>= 0).

    Returns
    -------
    ndarray of int8
        ``+1``, ``-1`` or ``0`` (abstain) per value.
    """
    e = eps_list("eps", [eps])[0]
    fa = np.asarray(f, dtype=float)
    out = np.zeros(fa.shape, dtype=np.int8)
    out[fa > e] = 1
    out[fa < -e] = -1
    return out


def band_metrics(
    f: ArrayLike, y: ArrayLike, eps: Sequence[float] = DEFAULT_EPS
) -> tuple[BandMetrics, ...]:
    """Coverage, accuracy and confusion counts of the banded prediction per ``eps``.

    Parameters
    ----------
    f : array_like (n,)
        Decision values of the samples.
    y : array_like (n,)
        True labels in ``{+1, -1}``.
    eps : sequence of float
        Band half widths, each finite and >= 0.

    Returns
    -------
    tuple of BandMetrics
        One per ``eps``, in the given order.

    Raises
    ------
    InputError
        For a negative or non-finite ``eps``, labels other than ``+1``/``-1``
        or mismatched lengths.
    """
    eps_t = eps_list("eps", eps)
    fa = np.asarray(f, dtype=float).reshape(-1)
    ya = np.asarray(y).reshape(-1)
    if fa.shape != ya.shape:
        raise InputError(f"f and y must have the same length, got {fa.size} and {ya.size}")
    if not np.all((ya == 1) | (ya == -1)):
        raise InputError("y must contain only the labels +1 and -1")
    if not np.all(np.isfinite(fa)):
        raise InputError("f must contain only finite numbers")
    pos = ya == 1
    out = []
    for e in eps_t:
        up, down = fa > e, fa < -e
        tp = int(np.count_nonzero(up & pos))
        fp = int(np.count_nonzero(up & ~pos))
        tn = int(np.count_nonzero(down & ~pos))
        fn = int(np.count_nonzero(down & pos))
        covered = tp + fp + tn + fn
        n = int(fa.size)
        out.append(BandMetrics(
            eps=e, samples=n, coverage=covered / n if n else 0.0,
            accuracy=(tp + tn) / covered if covered else None,
            true_pos=tp, false_pos=fp, true_neg=tn, false_neg=fn, abstained=n - covered,
        ))
    return tuple(out)
