"""Seeded random samples of the features and their cycle averages.

Notation
--------
``X = (z, T)`` the paper's features (``n_free`` free Fourier coefficients
[rad], then the period ``T`` [s]), sampled uniformly: every ``z_j`` in
``classify.z_range``, ``T`` in ``classify.T_range`` (``docs/conventions.md`` section 7).
Each sample carries ``phi12_avg`` [W], ``E1_avg`` and ``E2_avg`` [J] from
the batch evaluator (:mod:`ecd_opt.batch`) and the label ``y =
sign(phi12_avg)`` (``+1`` where ``phi12_avg > 0``, else ``-1``). The last
``n_test`` rows are the held-out test samples (the rows are i.i.d., so this
split is random).

The samples come from ``numpy.random.default_rng(seed)`` in one call, so the
same seed gives the same bytes whatever the chunk size of the evaluator.
On a parallel backend (:mod:`ecd_opt.parallel`) the rows are cut into
blocks of :data:`BLOCK_ROWS`; each worker regenerates its block's rows by
advancing the same PCG64 stream to the block's first draw
(:func:`sample_block`), so the dataset is bitwise the serial one on every
backend, for any worker count and completion order, and only a seed and a
row range cross the wire.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from .._cache import cached
from .._io import atomic_write, dumps
from ..batch import BatchEvaluator
from ..config.classify import ClassifySettings
from ..config.core import Config
from ..errors import InputError
from ..fourier import BoundaryMap, FourierBasis
from ..model import shared_arm_model
from ..parallel import SerialExecutor, run_tasks

__all__ = ["PhiDataset", "sample_features", "sample_block", "make_dataset", "load_dataset",
           "BlockTask", "BlockResult", "dataset_block", "shared_batch_evaluator"]

_ARRAYS = ("X", "phi12_avg", "E1_avg", "E2_avg")

#: rows per task of a parallel dataset
BLOCK_ROWS = 1 << 18


def sample_features(settings: ClassifySettings, n_free: int) -> NDArray[np.float64]:
    """``settings.samples`` uniform samples ``X = (z, T)``, shape ``(samples, n_free + 1)``.

    Parameters
    ----------
    settings : ClassifySettings
        ``samples``, ``seed``, ``z_range`` [rad] and ``T_range`` [s].
    n_free : int
        Number of free coefficients ``z``.

    Returns
    -------
    ndarray (samples, n_free + 1)
        Uniform samples, ``T`` [s] in the last column.
    """
    n_free = v.integer("n_free", n_free, 1)
    rng = np.random.default_rng(settings.seed)
    X = rng.random((settings.samples, n_free + 1))
    (zlo, zhi), (tlo, thi) = settings.z_range, settings.T_range
    X[:, :n_free] *= zhi - zlo
    X[:, :n_free] += zlo
    X[:, n_free] *= thi - tlo
    X[:, n_free] += tlo
    return X


def sample_block(settings: ClassifySettings, n_free: int, start: int,
                 stop: int) -> NDArray[np.float64]:
    """Rows ``[start, stop)`` of :func:`sample_features`, bitwise, without the others.

    ``default_rng(seed)`` is PCG64, which draws one 64-bit output per
    float64; advancing it by ``start * (n_free + 1)`` outputs lands on the
    first draw of row ``start``.
    """
    n_free = v.integer("n_free", n_free, 1)
    start = v.integer("start", start, 0, settings.samples)
    stop = v.integer("stop", stop, start, settings.samples)
    bitgen = np.random.PCG64(settings.seed)
    bitgen.advance(start * (n_free + 1))
    X = np.random.Generator(bitgen).random((stop - start, n_free + 1))
    (zlo, zhi), (tlo, thi) = settings.z_range, settings.T_range
    X[:, :n_free] *= zhi - zlo
    X[:, :n_free] += zlo
    X[:, n_free] *= thi - tlo
    X[:, n_free] += tlo
    return X


@dataclass(frozen=True)
class PhiDataset:
    """Samples and their cycle averages.

    Attributes
    ----------
    X : ndarray (samples, n_features)
        Features ``(z, T)`` [rad, s].
    phi12_avg : ndarray (samples,)
        Average inter-link power [W].
    E1_avg, E2_avg : ndarray (samples,)
        Average link energies [J].
    feature_names : tuple of str
        Names of the columns of ``X``.
    n_test : int
        The last ``n_test`` rows are held out.
    config : dict
        The full configuration that made the data (:meth:`Config.to_dict`).
    stats : dict
        ``sample_seconds``, ``evaluate_seconds``, ``compiled`` (whether the
        evaluator ran compiled C), ``threads``, ``points``.
    """

    X: NDArray[np.float64]
    phi12_avg: NDArray[np.float64]
    E1_avg: NDArray[np.float64]
    E2_avg: NDArray[np.float64]
    feature_names: tuple[str, ...]
    n_test: int
    config: dict[str, Any]
    stats: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.X.shape[0])

    @property
    def labels(self) -> NDArray[np.int8]:
        """``+1`` where ``phi12_avg > 0``, else ``-1``."""
        return np.where(self.phi12_avg > 0.0, 1, -1).astype(np.int8)

    @property
    def n_train(self) -> int:
        """Training rows (the first ones)."""
        return self.samples - self.n_test

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an uncompressed ``.npz`` atomically (arrays, feature names, config JSON)."""
        meta = {"feature_names": list(self.feature_names), "n_test": self.n_test,
                "config": self.config, "stats": self.stats}
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        return atomic_write(path, lambda fh: np.savez(
            fh, **arrays, feature_names=np.array(self.feature_names),
            config=np.array(dumps(meta))))


def load_dataset(path: str | os.PathLike[str]) -> PhiDataset:
    """Read a file written by :meth:`PhiDataset.save`.

    Parameters
    ----------
    path : path-like
        The ``.npz`` file.

    Returns
    -------
    PhiDataset
        The features, averages and the config they were computed with.
    """
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as data:
            arrays = {k: np.array(data[k]) for k in _ARRAYS}
            meta = json.loads(str(data["config"]))
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"dataset file {str(p)!r} cannot be read: {exc}") from None
    return PhiDataset(**arrays, feature_names=tuple(meta["feature_names"]),
                      n_test=int(meta["n_test"]), config=meta["config"], stats=meta["stats"])


def make_dataset(
    config: Config | None = None,
    *,
    samples: int | None = None,
    seed: int | None = None,
    evaluator: BatchEvaluator | None = None,
    progress: bool = False,
    executor: Executor | None = None,
) -> PhiDataset:
    """Sample ``X`` per ``config.classify`` and evaluate the averages.

    Parameters
    ----------
    config : Config, optional
        Run configuration (arm, task, quadrature, ``[classify]``).
    samples, seed : int, optional
        Override ``config.classify.samples`` / ``seed``.
    evaluator : BatchEvaluator, optional
        A prebuilt evaluator of the same config (built here when absent).
    progress : bool
        Progress bar on a terminal while evaluating.
    executor : concurrent.futures.Executor, optional
        Evaluate in blocks of :data:`BLOCK_ROWS` rows on this executor
        (:func:`ecd_opt.parallel.open_executor`), merged in sample order;
        the result is bitwise the serial one.

    Returns
    -------
    PhiDataset
        Features ``X``, the averages and the labels' source ``phi12_avg``.
    """
    cfg = Config() if config is None else config
    changes: dict[str, Any] = {}
    if samples is not None:
        changes["samples"] = samples
    if seed is not None:
        changes["seed"] = seed
    settings = dataclasses.replace(cfg.classify, **changes) if changes else cfg.classify
    cfg = dataclasses.replace(cfg, classify=settings)
    if executor is not None:
        return _parallel_dataset(cfg, executor, progress)
    ev = evaluator if evaluator is not None else BatchEvaluator.from_config(
        cfg, chunk=settings.chunk, compile=settings.compile)
    t0 = time.perf_counter()
    X = sample_features(settings, ev.n_features - 1)
    t1 = time.perf_counter()
    avg = ev.evaluate(X, progress=progress)
    t2 = time.perf_counter()
    stats = {"sample_seconds": t1 - t0, "evaluate_seconds": t2 - t1, "compiled": ev.compiled,
             "threads": ev.threads, "points": ev.points}
    return PhiDataset(X=X, phi12_avg=avg.phi12_avg, E1_avg=avg.E1_avg, E2_avg=avg.E2_avg,
                      feature_names=ev.feature_names, n_test=settings.n_test,
                      config=cfg.to_dict(), stats=stats)


@dataclass(frozen=True)
class BlockTask:
    """Rows ``[start, stop)`` of a classification dataset (plain data, for a worker).

    The features of those rows are regenerated on the worker from the
    dataset's seed (:func:`sample_block`), so only the seed and the row
    range cross the wire.
    """

    config: dict[str, Any]
    start: int
    stop: int
    threads: int | None = 1


@dataclass(frozen=True)
class BlockResult:
    """The averages of one block and whether the worker's evaluator ran compiled C."""

    averages: np.ndarray  # (stop - start, 2 n - 1): batch_outputs(n), two links phi12, E1, E2
    compiled: bool


def shared_batch_evaluator(config: Config, threads: int | None) -> BatchEvaluator:
    """The batch evaluator of ``config`` (arm, task, nodes, chunk, compile) with ``threads``,
    built once per process (:mod:`ecd_opt._cache`); a chain's evaluator needs no symbolic
    model (its kernel is the Newton-Euler recursion)."""
    d = config.to_dict()
    key = ("batch", repr([d[t] for t in ("arm", "task", "fourier", "quadrature")]),
           config.classify.chunk, config.classify.compile, threads)
    return cached(key, lambda: BatchEvaluator.from_config(
        config, model=shared_arm_model() if config.n_links == 2 else None,
        chunk=config.classify.chunk,
        compile=config.classify.compile, threads=threads))


def dataset_block(task: BlockTask) -> BlockResult:
    """The averages of the task's rows, ``(stop - start, 2 n - 1)`` (a worker task).

    Columns :func:`ecd_opt.batch.batch_outputs`: ``phi12_avg, E1_avg, E2_avg`` for two links.
    """
    cfg = Config.from_dict(task.config)
    ev = shared_batch_evaluator(cfg, task.threads)
    X = sample_block(cfg.classify, ev.n_features - 1, task.start, task.stop)
    return BlockResult(averages=ev.evaluate_array(X), compiled=bool(ev.compiled))


def _parallel_dataset(cfg: Config, executor: Executor, progress: bool) -> PhiDataset:
    settings = cfg.classify
    n = settings.samples
    names = (*BoundaryMap(FourierBasis(cfg.fourier.harmonics),
                          cfg.task.tb_fraction).free_names(), "T")
    d = cfg.to_dict()
    # one thread per worker process; the serial backend's one process uses all cores
    threads = None if isinstance(executor, SerialExecutor) else 1
    tasks = [BlockTask(config=d, start=a, stop=min(a + BLOCK_ROWS, n), threads=threads)
             for a in range(0, n, BLOCK_ROWS)]
    t0 = time.perf_counter()
    X = sample_features(settings, len(names) - 1)
    t1 = time.perf_counter()
    bar = _bar(n, progress)
    out = run_tasks(executor, dataset_block, tasks,
                    on_result=lambda i, r: bar.update(len(r.averages)) if bar is not None
                    else None)
    if bar is not None:
        bar.close()
    avg = np.concatenate([r.averages for r in out]) if out else np.empty((0, 3))
    t2 = time.perf_counter()
    stats = {"sample_seconds": t1 - t0, "evaluate_seconds": t2 - t1, "blocks": len(tasks),
             "points": cfg.quadrature.points, "threads": threads,
             "compiled": all(r.compiled for r in out) if out else None}
    return PhiDataset(X=X, phi12_avg=np.ascontiguousarray(avg[:, 0]),
                      E1_avg=np.ascontiguousarray(avg[:, 1]),
                      E2_avg=np.ascontiguousarray(avg[:, 2]), feature_names=names,
                      n_test=settings.n_test, config=cfg.to_dict(), stats=stats)


def _bar(total: int, show: bool) -> Any:
    if not show:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="sample", unit_scale=True, desc="phi12_avg")
