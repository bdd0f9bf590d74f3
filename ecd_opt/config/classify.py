"""Settings of the sign classification of ``avg(phi12)``: the ``[classify]`` table.

Notation
--------
``X = (z, T)`` the paper's features: ``z`` the free Fourier coefficients
[rad] and ``T`` the period [s]; ``phi12_avg`` the cycle-averaged inter-link
power [W], whose sign is the class label ``y = +1`` (``phi12_avg > 0``) or
``y = -1``; ``f(X)`` the quadratic decision function, ``eps`` the half
width of the tolerance band ``|f| <= eps`` in which the classifier
abstains (``docs/conventions.md`` section 7).

This module imports nothing from :mod:`ecd_opt.config.core` so that the config
can hold a :class:`ClassifySettings` table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from .. import _validate as v
from .._repr import RoundedRepr
from ..errors import InputError

__all__ = ["ClassifySettings", "CLASSIFIER_MODELS", "DEFAULT_EPS"]

CLASSIFIER_MODELS: tuple[str, ...] = ("qda", "logistic")
#: default tolerance band half widths of the metrics
DEFAULT_EPS: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0, 4.0)
#: largest band half width (a log-odds of 1e6 is beyond any fitted ``f``)
EPS_MAX = 1e6


def eps_list(name: str, value: Any) -> tuple[float, ...]:
    """Return ``value`` as a non-empty tuple of finite ``eps >= 0``."""
    if v.is_number(value) or isinstance(value, bool):
        value = (value,)
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
        raise InputError(f"{name} must be a non-empty list of numbers >= 0, got {value!r}")
    return tuple(v.nonnegative(f"{name}[{i}]", x, EPS_MAX) for i, x in enumerate(value))


@dataclass(frozen=True, repr=False)
class ClassifySettings(RoundedRepr):
    """``[classify]``: sampling, split, model and band of the classification.

    Parameters
    ----------
    samples : int
        Number of random samples ``X`` (>= 10), training plus test. The
        ``qda`` fit needs ``n_features + 1`` training samples in each class,
        so at least ``2 (n_features + 1) / (1 - test_fraction)`` (30 for the
        default 4 harmonics); the dataset must fit in memory (about
        ``24 (n_features + 4)`` bytes per sample). Both are checked before
        any work.
    seed : int
        Seed of the sampling (>= 0); the same seed gives the same bytes.
    z_range : pair of float
        Interval ``[lo, hi]`` [rad] of every free coefficient, ``lo < hi``,
        within ``[-1e3, 1e3]``.
    T_range : pair of float
        Interval ``[lo, hi]`` [s] of the period, ``lo < hi``, within
        ``[1e-3, 1e4]``.
    test_fraction : float
        Share of the samples held out for the metrics, in ``(0, 1)``.
    eps : list of float
        Tolerance band half widths ``0 <= eps <= 1e6`` of the metrics [-]
        (units of ``f``, a log-odds).
    model : {"qda", "logistic"}
        Gaussian quadratic discriminant (the paper's) or logistic
        regression on the quadratic features.
    logistic_samples : int
        At most this many training samples are used by the logistic fit
        (>= 100); its quadratic feature matrix has ``n (n_features + 1)
        (n_features + 2) / 2`` entries, so this bounds its memory.
    chunk : int
        Samples per call of the batch evaluator (256 to 1,048,576).
    compile : bool
        Compile the batch evaluator to C when a compiler is present (else,
        or when ``false``, the CasADi virtual machine runs it).
    """

    samples: int = 2_000_000
    seed: int = 0
    z_range: tuple[float, float] = (-0.5, 0.5)
    T_range: tuple[float, float] = (0.5, 5.0)
    test_fraction: float = 0.2
    eps: tuple[float, ...] = DEFAULT_EPS
    model: Literal["qda", "logistic"] = "qda"
    logistic_samples: int = 500_000
    chunk: int = 16384
    compile: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "samples", v.integer("classify.samples", self.samples, 10))
        object.__setattr__(self, "seed", v.integer("classify.seed", self.seed, 0))
        object.__setattr__(
            self, "z_range", v.pair("classify.z_range", self.z_range, increasing=True,
                           within=(-v.COEFFICIENT_MAX, v.COEFFICIENT_MAX)))
        object.__setattr__(
            self, "T_range", v.pair("classify.T_range", self.T_range, above=0.0, increasing=True,
                           within=(v.PERIOD_MIN, v.PERIOD_MAX))
        )
        object.__setattr__(
            self, "test_fraction", v.in_open("classify.test_fraction", self.test_fraction, 0, 1)
        )
        object.__setattr__(self, "eps", eps_list("classify.eps", self.eps))
        if self.model not in CLASSIFIER_MODELS:
            raise InputError(
                f"classify.model must be one of {', '.join(CLASSIFIER_MODELS)}, "
                f"got {self.model!r}"
            )
        object.__setattr__(
            self, "logistic_samples",
            v.integer("classify.logistic_samples", self.logistic_samples, 100),
        )
        object.__setattr__(self, "chunk", v.integer("classify.chunk", self.chunk, 256, 1 << 20))
        if not isinstance(self.compile, bool):
            raise InputError(f"classify.compile must be true or false, got {self.compile!r}")

    @property
    def n_test(self) -> int:
        """Held-out samples, ``round(test_fraction * samples)`` clipped to ``[1, samples - 1]``."""
        return min(max(1, round(self.test_fraction * self.samples)), self.samples - 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the fields (round-trips through the constructor)."""
        return {
            "samples": self.samples, "seed": self.seed, "z_range": list(self.z_range),
            "T_range": list(self.T_range), "test_fraction": self.test_fraction,
            "eps": list(self.eps), "model": self.model,
            "logistic_samples": self.logistic_samples, "chunk": self.chunk,
            "compile": self.compile,
        }
