"""Sign classification of ``avg(phi12)``: dataset, quadratic fit, banded metrics.

Notation
--------
``X = (z, T)`` the paper's features, ``y = sign(phi12_avg)`` the label
(``+1``: ``phi12_avg > 0`` [W]), ``f(X)`` the fitted quadratic decision
polynomial (a log-odds: QDA's log-posterior ratio or the logistic score),
``eps`` the tolerance band half width (``docs/conventions.md`` section 7). The first
``n_train`` samples fit the model; the held-out ``n_test`` give the metrics.

:func:`classify_phi12` runs the whole pipeline; ``seconds`` in its result is
the wall time of building the evaluator, making the dataset and fitting.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from .._memory import check_fits
from ..batch import BatchEvaluator
from ..config.classify import CLASSIFIER_MODELS
from ..config.core import Config, require_two_links, resolve_config
from ..errors import InputError
from ..result import ResultContract
from ..status import SolveStatus
from .band import BandMetrics, band_metrics
from .dataset import PhiDataset, make_dataset
from .logistic import LogisticModel, fit_logistic
from .polynomial import QuadraticPolynomial
from .qda import QDAModel, fit_qda

__all__ = ["ClassificationResult", "classify_phi12", "fit_classifier"]

#: test points shown in the paper-like figure of ``f(X)``
FIGURE_POINTS = 100


@dataclass(frozen=True, repr=False)
class ClassificationResult(ResultContract):
    """Outcome of :func:`classify_phi12`.

    Attributes
    ----------
    success, status, message
        The fit's outcome (QDA is closed form; the logistic fit reports
        L-BFGS-B's message).
    stats : dict
        Timings [s] (``build_seconds``, ``sample_seconds``,
        ``evaluate_seconds``, ``fit_seconds``, ``metrics_seconds``),
        ``compiled``, ``threads``, ``points``, ``positive_share`` (share of
        samples with ``phi12_avg > 0``) and the fit's own stats.
    model : {"qda", "logistic"}
        Which quadratic was fitted.
    polynomial : QuadraticPolynomial
        ``f(X)`` in the units of ``X``.
    per_eps : tuple of BandMetrics
        Held-out metrics per ``eps``.
    samples, n_train, n_test : int
        Sample counts.
    seconds : float
        Wall time of evaluator, dataset and fit [s].
    test_f, test_y : ndarray
        ``f`` and the true label of the held-out samples.
    fitted : QDAModel or LogisticModel
        The fitted model.
    dataset : PhiDataset
        The samples (omitted from :meth:`to_dict`).
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    model: str
    polynomial: QuadraticPolynomial
    per_eps: tuple[BandMetrics, ...]
    samples: int
    n_train: int
    n_test: int
    seconds: float
    test_f: NDArray[np.float64]
    test_y: NDArray[np.int8]
    fitted: QDAModel | LogisticModel
    dataset: PhiDataset

    _headline: ClassVar[tuple[str, ...]] = ("model", "samples", "n_train", "n_test",
                                            "accuracy", "seconds")
    _json_exclude: ClassVar[tuple[str, ...]] = ("polynomial", "test_f", "test_y", "fitted",
                                                "dataset")

    @property
    def accuracy(self) -> float | None:
        """Held-out accuracy at the smallest ``eps`` (``None`` when nothing is covered)."""
        return min(self.per_eps, key=lambda m: m.eps).accuracy if self.per_eps else None

    def plot(self, ax: Any = None) -> Any:
        """The paper-like decision-band figure (:meth:`plot_band`)."""
        return self.plot_band(ax=ax)

    def summary(self) -> str:
        """A short readable report."""
        lines = [
            f"{self.model} on {self.n_train} samples, {self.n_test} held out "
            f"({self.stats['positive_share']:.4f} with phi12_avg > 0): {self.status.value} "
            f"({self.message}); {self.seconds:.2f} s "
            f"({'compiled' if self.stats['compiled'] else 'virtual machine'})",
            "    eps  coverage  accuracy   tp      fp      tn      fn      abstained",
        ]
        for m in self.per_eps:
            acc = f"{m.accuracy:.5f}" if m.accuracy is not None else "   -   "
            lines.append(f"  {m.eps:5.2f}  {m.coverage:.5f}   {acc}  {m.true_pos:<7d} "
                         f"{m.false_pos:<7d} {m.true_neg:<7d} {m.false_neg:<7d} {m.abstained}")
        return "\n".join(lines)

    def plot_band(self, eps: float | None = None, ax: Any = None, points: int = FIGURE_POINTS
                  ) -> Any:
        """Paper-like figure of ``f(X)`` of the first ``points`` test samples (see plotting)."""
        from ..plotting import plot_decision_band

        e = max(m.eps for m in self.per_eps) if eps is None else eps
        return plot_decision_band(self.test_f[:points], self.test_y[:points], e, ax=ax)

    def plot_metrics(self, ax: Any = None) -> Any:
        """Coverage and accuracy against ``eps`` (see plotting)."""
        from ..plotting import plot_band_metrics

        m = self.per_eps
        return plot_band_metrics([x.eps for x in m], [x.coverage for x in m],
                                 [float("nan") if x.accuracy is None else x.accuracy for x in m],
                                 ax=ax)


#: float64 arrays of length ``samples`` (or wider) alive at once, per feature column: the
#: features, their standardised copy and the outputs (E1, E2, phi12), labels and ``f``
_COPIES = 3


def check_sample_size(cfg: Config) -> None:
    """Check ``classify.samples`` before any work: enough for the fit, not too many for memory.

    The quadratic discriminant fits a covariance per class, which needs at
    least ``n_features + 1`` training samples in each class; the whole
    dataset (``samples x (n_features + 2 n_links)`` doubles, with copies: the
    features, the ``2 n_links - 1`` averages, labels and ``f``) must fit in
    the available memory. ``n_features = n_links (2 m + 1) - 4 n_links + 1``
    (11 for two links and ``m = 4``).

    Raises
    ------
    InputError
        Naming ``classify.samples`` (``--samples``) and the bound.
    """
    st = cfg.classify
    m, n = cfg.fourier.harmonics, cfg.n_links
    n_features = n * (2 * m + 1) - 4 * n + 1
    n_train = st.samples - st.n_test
    if st.model == "qda" and n_train < 2 * (n_features + 1):
        need = -(-2 * (n_features + 1) // (1 - st.test_fraction))
        raise InputError(
            f"classify.samples (--samples) = {st.samples} leaves {n_train} training samples; "
            f"the qda fit needs at least n_features + 1 = {n_features + 1} in each class, "
            f"so samples >= {int(need)} (many more for a useful fit)")
    check_fits("classify.samples (--samples)", st.samples,
               float(st.samples) * (n_features + 2 * n) * 8 * _COPIES)


def fit_classifier(
    X: NDArray[np.float64], y: NDArray[np.int8], *, model: str = "qda",
    feature_names: tuple[str, ...] | None = None, max_samples: int | None = None,
    strict: bool = False,
) -> QDAModel | LogisticModel:
    """Fit the quadratic ``model`` (``"qda"`` or ``"logistic"``) to ``X``, ``y``.

    ``max_samples`` caps the rows the logistic fit uses (the first ones).

    Parameters
    ----------
    X : ndarray (m, n)
        Training features.
    y : ndarray of int8 (m,)
        Labels in ``{+1, -1}``.
    model : {"qda", "logistic"}
        Which quadratic to fit.
    feature_names : tuple of str, optional
        Names of the features.
    max_samples : int, optional
        Row cap of the logistic fit.
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` if the logistic fit does not
        converge.

    Returns
    -------
    QDAModel or LogisticModel
        The fitted model (its ``polynomial`` is the paper's ``f(X)``).
    """
    if model not in CLASSIFIER_MODELS:
        raise InputError(f"classify.model must be one of {', '.join(CLASSIFIER_MODELS)}, "
                         f"got {model!r}")
    if model == "qda":
        return fit_qda(X, y, feature_names=feature_names)
    k = X.shape[0] if max_samples is None else min(max_samples, X.shape[0])
    return fit_logistic(X[:k], y[:k], feature_names=feature_names, strict=strict)


def classify_phi12(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    samples: int | None = None,
    seed: int | None = None,
    eps: Sequence[float] | None = None,
    model: Literal["qda", "logistic"] | None = None,
    evaluator: BatchEvaluator | None = None,
    progress: bool = False,
    strict: bool = False,
    executor: Executor | None = None,
) -> ClassificationResult:
    """Make the dataset, fit the quadratic and measure it on held-out samples.

    Parameters
    ----------
    config : Config, path-like or None
        Run configuration (a config, a TOML file, or ``None`` for the
        embedded default); ``[classify]`` gives the defaults of the keywords
        below.
    samples, seed, eps, model
        Override ``config.classify``.
    evaluator : BatchEvaluator, optional
        A prebuilt evaluator of the same config.
    progress : bool
        Progress bar on a terminal while evaluating.
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` if the logistic fit does
        not converge.
    executor : concurrent.futures.Executor, optional
        Evaluate the dataset in blocks on this executor
        (:func:`ecd_opt.parallel.open_executor`); bitwise the serial dataset.

    Returns
    -------
    ClassificationResult
        Polynomial, held-out metrics per ``eps``, the dataset and timings.
    """
    t0 = time.perf_counter()
    cfg = resolve_config(config, table="classify", samples=samples, seed=seed,
                         eps=None if eps is None else list(eps), model=model)
    require_two_links(cfg, "classify_phi12")
    settings = cfg.classify
    check_sample_size(cfg)
    ev = None
    if executor is None:
        ev = evaluator if evaluator is not None else BatchEvaluator.from_config(
            cfg, chunk=settings.chunk, compile=settings.compile)
    t1 = time.perf_counter()
    data = make_dataset(cfg, evaluator=ev, progress=progress, executor=executor)
    t2 = time.perf_counter()
    y = data.labels
    n_train = data.n_train
    fitted = fit_classifier(data.X[:n_train], y[:n_train], model=settings.model,
                            feature_names=data.feature_names,
                            max_samples=settings.logistic_samples, strict=strict)
    t3 = time.perf_counter()
    test_f = fitted.polynomial(data.X[n_train:])
    test_y = y[n_train:]
    per_eps = band_metrics(test_f, test_y, settings.eps)
    t4 = time.perf_counter()
    stats = {
        "build_seconds": t1 - t0, **data.stats, "fit_seconds": t3 - t2,
        "metrics_seconds": t4 - t3, "positive_share": float(np.mean(y > 0)),
        "fit": dict(fitted.stats),
    }
    return ClassificationResult(
        success=fitted.success, status=fitted.status, message=fitted.message, stats=stats,
        model=settings.model, polynomial=fitted.polynomial, per_eps=per_eps,
        samples=data.samples, n_train=n_train, n_test=data.n_test, seconds=t3 - t0,
        test_f=test_f, test_y=test_y, fitted=fitted, dataset=data,
    )
