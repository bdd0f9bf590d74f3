"""Sign-vector classification of a chain: one quadratic per interface, joint metrics.

Notation
--------
A chain of ``n`` links, interfaces ``i = 1..n-1``; ``X = (z, T)`` the
features, ``y_i = sign(avg(phi_{i,i+1}))`` the label of interface ``i``
(``+1``: the average power from link ``i + 1`` into link ``i`` is ``> 0``
[W]) and ``s = (y_1, ..., y_{n-1})`` the sign vector, the motion's ECD
class (``2^(n-1)`` classes, :mod:`ecd_opt.classify.sign_vector`). Per
interface a quadratic decision polynomial ``f_i(X)`` (a log-odds: QDA's
log-posterior ratio or the logistic score) is fitted on the first
``n_train`` samples, exactly as :func:`ecd_opt.classify.pipeline.classify_phi12`
fits ``f`` for two links, with its own tolerance band ``|f_i| <= eps``; the
held-out ``n_test`` samples give each interface's metrics and the joint ones
of the sign vector (predicted where no interface abstains).

For two links the one interface is bitwise :func:`classify_phi12`'s
classification (same samples, labels, fit and metrics).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from ..batch import BatchEvaluator
from ..config.core import Config, resolve_config
from ..errors import InputError
from ..result import ResultContract
from ..status import SolveStatus
from .band import BandMetrics, band_metrics
from .chain_dataset import ChainDataset, make_chain_dataset
from .logistic import LogisticModel
from .pipeline import FIGURE_POINTS, check_sample_size, fit_classifier
from .polynomial import QuadraticPolynomial
from .qda import QDAModel
from .sign_vector import SignVectorMetrics, sign_vector_metrics

__all__ = ["ChainClassificationResult", "InterfaceClassification", "classify_chain"]

#: classes listed by :meth:`ChainClassificationResult.summary` (the most frequent first)
SUMMARY_CLASSES = 8


@dataclass(frozen=True, repr=False)
class InterfaceClassification(ResultContract):
    """The quadratic of one interface and its held-out band metrics.

    Attributes
    ----------
    interface : int
        Interface ``i`` (links ``i`` and ``i + 1``).
    success, status, message
        The fit's outcome (QDA is closed form; the logistic fit reports L-BFGS-B's).
    stats : dict
        ``positive_share`` (share of samples with ``phi_{i,i+1}_avg > 0``) and the
        fit's own stats.
    polynomial : QuadraticPolynomial
        ``f_i(X)`` in the units of ``X``.
    per_eps : tuple of BandMetrics
        Held-out metrics per ``eps``.
    test_f, test_y : ndarray
        ``f_i`` and the true label of the held-out samples.
    fitted : QDAModel or LogisticModel
        The fitted model.
    """

    interface: int
    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    polynomial: QuadraticPolynomial
    per_eps: tuple[BandMetrics, ...]
    test_f: NDArray[np.float64] = field(repr=False)
    test_y: NDArray[np.int8] = field(repr=False)
    fitted: QDAModel | LogisticModel = field(repr=False)

    _headline: ClassVar[tuple[str, ...]] = ("interface", "name", "accuracy")
    _json_exclude: ClassVar[tuple[str, ...]] = ("polynomial", "test_f", "test_y", "fitted")
    _json_properties: ClassVar[tuple[str, ...]] = ("name",)

    @property
    def name(self) -> str:
        """``phi{i}{i+1}_avg``: the average whose sign is classified."""
        return f"phi{self.interface}{self.interface + 1}_avg"

    @property
    def accuracy(self) -> float | None:
        """Held-out accuracy at the smallest ``eps`` (``None`` when nothing is covered)."""
        return min(self.per_eps, key=lambda m: m.eps).accuracy if self.per_eps else None


@dataclass(frozen=True, repr=False)
class ChainClassificationResult(ResultContract):
    """Outcome of :func:`classify_chain`.

    Attributes
    ----------
    success, status, message
        Every interface's fit succeeded (else the first failure's status and message).
    stats : dict
        Timings [s] (``build_seconds``, ``sample_seconds``, ``evaluate_seconds``,
        ``fit_seconds``, ``metrics_seconds``), ``compiled``, ``threads``, ``points``.
    model : {"qda", "logistic"}
        Which quadratic was fitted per interface.
    n_links : int
        Links ``n``.
    interfaces : tuple of InterfaceClassification
        Per interface ``i = 1..n-1``.
    joint : tuple of SignVectorMetrics
        The sign vector's held-out coverage, accuracy and confusion table per ``eps``.
    samples, n_train, n_test : int
        Sample counts.
    seconds : float
        Wall time of evaluator, dataset and fits [s].
    dataset : ChainDataset
        The samples (omitted from :meth:`to_dict`).
    """

    success: bool
    status: SolveStatus
    message: str
    stats: dict[str, Any]
    model: str
    n_links: int
    interfaces: tuple[InterfaceClassification, ...]
    joint: tuple[SignVectorMetrics, ...]
    samples: int
    n_train: int
    n_test: int
    seconds: float
    dataset: ChainDataset = field(repr=False)

    _headline: ClassVar[tuple[str, ...]] = ("model", "n_links", "samples", "accuracy",
                                            "seconds")
    _json_exclude: ClassVar[tuple[str, ...]] = ("dataset",)
    _json_properties: ClassVar[tuple[str, ...]] = ("accuracy",)

    @property
    def accuracy(self) -> float | None:
        """Held-out sign-vector accuracy at the smallest ``eps``."""
        return min(self.joint, key=lambda m: m.eps).accuracy if self.joint else None

    def interface(self, i: int) -> InterfaceClassification:
        """The classification of interface ``i`` (1-based)."""
        for r in self.interfaces:
            if r.interface == i:
                return r
        raise InputError(f"interface must be in 1..{self.n_links - 1}, got {i!r}")

    def summary(self) -> str:
        """Per interface its band table, then the sign vector's coverage, accuracy, classes."""
        lines = [f"{self.model} per interface of a chain of {self.n_links} links on "
                 f"{self.n_train} samples, {self.n_test} held out: {self.status.value} "
                 f"({self.message}); {self.seconds:.2f} s "
                 f"({'compiled' if self.stats.get('compiled') else 'virtual machine'})"]
        for r in self.interfaces:
            lines += [f"interface {r.interface} ({r.name} > 0 in "
                      f"{r.stats['positive_share']:.4f} of the samples):",
                      *_band_table(r.per_eps)]
        k = self.n_links - 1
        lines += [f"sign vector ({1 << k} classes; covered where no interface abstains):",
                  "    eps  coverage  accuracy  covered   correct   abstained"]
        for m in self.joint:
            acc = f"{m.accuracy:.5f}" if m.accuracy is not None else "   -   "
            lines.append(f"  {m.eps:5.2f}  {m.coverage:.5f}   {acc}   {m.covered:<9d} "
                         f"{m.correct:<9d} {m.abstained}")
        if self.joint:
            m0 = min(self.joint, key=lambda m: m.eps)
            lines.append(f"classes at eps = {m0.eps:g} (true class: held-out share, covered, "
                         "accuracy on the covered):")
            per_class = m0.class_accuracy()
            order = np.argsort(-m0.frequency, kind="stable")
            for c in order[:SUMMARY_CLASSES]:
                share = m0.frequency[c] / m0.samples if m0.samples else 0.0
                a = f"{per_class[c]:.5f}" if per_class[c] is not None else "-"
                lines.append(f"  {m0.classes[c]:>{max(k, 5)}s}  {share:.5f}  "
                             f"{int(m0.confusion[c].sum()):<9d} {a}")
            if len(order) > SUMMARY_CLASSES:
                lines.append(f"  ... and {len(order) - SUMMARY_CLASSES} more (all in --json)")
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """The decision-band figure of interface 1 (:meth:`plot_band`)."""
        return self.plot_band(1, ax=ax)

    def plot_band(self, interface: int = 1, eps: float | None = None, ax: Any = None,
                  points: int = FIGURE_POINTS) -> Any:
        """``f_i(X)`` of the first ``points`` test samples with its band (see plotting)."""
        from ..plotting import plot_decision_band

        r = self.interface(interface)
        e = max(m.eps for m in r.per_eps) if eps is None else eps
        return plot_decision_band(r.test_f[:points], r.test_y[:points], e, ax=ax)


def _band_table(per_eps: Sequence[BandMetrics]) -> list[str]:
    lines = ["    eps  coverage  accuracy   tp      fp      tn      fn      abstained"]
    for m in per_eps:
        acc = f"{m.accuracy:.5f}" if m.accuracy is not None else "   -   "
        lines.append(f"  {m.eps:5.2f}  {m.coverage:.5f}   {acc}  {m.true_pos:<7d} "
                     f"{m.false_pos:<7d} {m.true_neg:<7d} {m.false_neg:<7d} {m.abstained}")
    return lines


def classify_chain(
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
) -> ChainClassificationResult:
    """Sample ``(z, T)``, fit one quadratic per interface, measure the sign vector.

    Parameters
    ----------
    config : Config, path-like or None
        Run configuration of 2 to 6 links (a chain's task needs its postures at
        A and B); ``[classify]`` gives the defaults of the keywords below.
    samples, seed, eps, model
        Override ``config.classify``.
    evaluator : BatchEvaluator, optional
        A prebuilt evaluator of the same config.
    progress : bool
        Progress bar on a terminal while evaluating.
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` if a logistic fit does not converge.
    executor : concurrent.futures.Executor, optional
        Evaluate the dataset in blocks on this executor; bitwise the serial dataset.

    Returns
    -------
    ChainClassificationResult
        Per interface the polynomial and its band metrics, the sign vector's
        coverage, accuracy and confusion table per ``eps``, the dataset, timings.

    Raises
    ------
    InputError
        For settings out of range (``classify.samples`` too small for the fit or
        too large for memory, a bad ``eps`` or model) or a chain's task without
        postures.
    """
    t0 = time.perf_counter()
    cfg = resolve_config(config, table="classify", samples=samples, seed=seed,
                         eps=None if eps is None else list(eps), model=model)
    settings = cfg.classify
    check_sample_size(cfg)
    ev = None
    if executor is None:
        ev = evaluator if evaluator is not None else BatchEvaluator.from_config(
            cfg, chunk=settings.chunk, compile=settings.compile)
    t1 = time.perf_counter()
    data = make_chain_dataset(cfg, evaluator=ev, progress=progress, executor=executor)
    t2 = time.perf_counter()
    n_train, k = data.n_train, cfg.n_links - 1
    Y = data.sign_vectors
    fits = [fit_classifier(data.X[:n_train], Y[:n_train, i], model=settings.model,
                           feature_names=data.feature_names,
                           max_samples=settings.logistic_samples, strict=strict)
            for i in range(k)]
    t3 = time.perf_counter()
    X_test = data.X[n_train:]
    F = np.column_stack([m.polynomial(X_test) for m in fits])
    Y_test = Y[n_train:]
    rows = tuple(
        InterfaceClassification(
            interface=i + 1, success=m.success, status=m.status, message=m.message,
            stats={"positive_share": float(np.mean(Y[:, i] > 0)), "fit": dict(m.stats)},
            polynomial=m.polynomial, per_eps=band_metrics(F[:, i], Y_test[:, i], settings.eps),
            test_f=np.ascontiguousarray(F[:, i]), test_y=np.ascontiguousarray(Y_test[:, i]),
            fitted=m)
        for i, m in enumerate(fits))
    joint = sign_vector_metrics(F, Y_test, settings.eps)
    t4 = time.perf_counter()
    failed = [r for r in rows if not r.success]
    first = failed[0] if failed else rows[0]
    stats = {"build_seconds": t1 - t0, **data.stats, "fit_seconds": t3 - t2,
             "metrics_seconds": t4 - t3}
    return ChainClassificationResult(
        success=not failed, status=first.status,
        message=(f"interface {first.interface}: {first.message}" if failed
                 else "; ".join(f"interface {r.interface}: {r.message}" for r in rows)),
        stats=stats, model=settings.model, n_links=cfg.n_links, interfaces=rows, joint=joint,
        samples=data.samples, n_train=n_train, n_test=data.n_test, seconds=t3 - t0,
        dataset=data)
