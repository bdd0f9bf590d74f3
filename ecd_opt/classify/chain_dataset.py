"""Seeded random samples of a chain's features and every interface average.

Notation
--------
A chain of ``n`` links; ``X = (z, T)`` the features (``n_free`` free Fourier
coefficients [rad], then the period ``T`` [s]), sampled exactly as for two
links (:func:`ecd_opt.classify.dataset.sample_features`: every ``z_j`` in
``classify.z_range``, ``T`` in ``classify.T_range``, one call of
``numpy.random.default_rng(seed)``). Each sample carries the ``n - 1``
interface averages ``phi_avg[:, i - 1] = avg(phi_{i,i+1})`` [W] (from link
``i + 1`` into link ``i``) and the ``n`` link energies ``E_avg`` [J] of the
batch evaluator (:mod:`ecd_opt.batch`). Its *sign vector* is ``s_i =
sign(phi_avg[:, i - 1])`` (``+1`` where the average is ``> 0``, else ``-1``),
one of ``2^(n-1)`` classes. The last ``n_test`` rows are held out.

For two links the features and ``phi_avg[:, 0]`` are bitwise those of
:func:`ecd_opt.classify.dataset.make_dataset` (same sampler, same evaluator).
On a parallel backend the rows are evaluated in blocks
(:func:`ecd_opt.classify.dataset.dataset_block`), bitwise the serial dataset.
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
from .._io import atomic_write, dumps
from ..batch import BatchEvaluator
from ..config.core import Config
from ..errors import InputError
from ..fourier import BoundaryMap, FourierBasis
from ..parallel import SerialExecutor, run_tasks
from .dataset import BLOCK_ROWS, BlockTask, dataset_block, sample_features

__all__ = ["ChainDataset", "make_chain_dataset", "load_chain_dataset", "chain_feature_names"]


@dataclass(frozen=True)
class ChainDataset:
    """Samples of a chain and their cycle averages.

    Attributes
    ----------
    X : ndarray (samples, n_features)
        Features ``(z, T)`` [rad, s].
    phi_avg : ndarray (samples, n_links - 1)
        Average interface powers [W], column ``i - 1`` that of ``phi_{i,i+1}``.
    E_avg : ndarray (samples, n_links)
        Average link energies [J].
    feature_names : tuple of str
        Names of the columns of ``X``.
    n_test : int
        The last ``n_test`` rows are held out.
    config : dict
        The full configuration that made the data (:meth:`Config.to_dict`).
    stats : dict
        ``sample_seconds``, ``evaluate_seconds``, ``compiled``, ``threads``,
        ``points`` (and ``blocks`` on a parallel backend).
    """

    X: NDArray[np.float64]
    phi_avg: NDArray[np.float64]
    E_avg: NDArray[np.float64]
    feature_names: tuple[str, ...]
    n_test: int
    config: dict[str, Any]
    stats: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.X.shape[0])

    @property
    def n_links(self) -> int:
        """Links of the chain."""
        return int(self.E_avg.shape[1])

    @property
    def n_train(self) -> int:
        """Training rows (the first ones)."""
        return self.samples - self.n_test

    @property
    def sign_vectors(self) -> NDArray[np.int8]:
        """``(samples, n_links - 1)`` labels: ``+1`` where ``phi_avg > 0``, else ``-1``."""
        return np.where(self.phi_avg > 0.0, 1, -1).astype(np.int8)

    def labels(self, interface: int) -> NDArray[np.int8]:
        """The labels ``sign(avg(phi_{i,i+1}))`` of interface ``i`` (1-based)."""
        i = v.integer("interface", interface, 1, self.n_links - 1)
        return np.where(self.phi_avg[:, i - 1] > 0.0, 1, -1).astype(np.int8)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write an uncompressed ``.npz`` atomically (``X``, ``phi_avg``, ``E_avg``, meta)."""
        meta = {"feature_names": list(self.feature_names), "n_test": self.n_test,
                "config": self.config, "stats": self.stats}
        return atomic_write(path, lambda fh: np.savez(
            fh, X=self.X, phi_avg=self.phi_avg, E_avg=self.E_avg,
            feature_names=np.array(self.feature_names), config=np.array(dumps(meta))))


def load_chain_dataset(path: str | os.PathLike[str]) -> ChainDataset:
    """Read a file written by :meth:`ChainDataset.save`.

    Parameters
    ----------
    path : path-like
        The ``.npz`` file.

    Returns
    -------
    ChainDataset
        The features, averages and the config they were computed with.

    Raises
    ------
    InputError
        For a file that cannot be read or is not a chain's dataset.
    """
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as data:
            arrays = {k: np.array(data[k]) for k in ("X", "phi_avg", "E_avg")}
            meta = json.loads(str(data["config"]))
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"dataset file {str(p)!r} cannot be read: {exc}") from None
    return ChainDataset(**arrays, feature_names=tuple(meta["feature_names"]),
                        n_test=int(meta["n_test"]), config=meta["config"], stats=meta["stats"])


def chain_feature_names(config: Config) -> tuple[str, ...]:
    """Names of the features ``(z, T)`` of the config's chain (its boundary map's, then T).

    Parameters
    ----------
    config : Config
        Harmonics, links and ``t_b`` of the boundary map.

    Returns
    -------
    tuple of str
        The free coefficients' names, then ``"T"``.
    """
    bmap = BoundaryMap(FourierBasis(config.fourier.harmonics, config.n_links),
                       config.task.tb_fraction)
    return (*bmap.free_names(), "T")


def make_chain_dataset(
    config: Config,
    *,
    evaluator: BatchEvaluator | None = None,
    progress: bool = False,
    executor: Executor | None = None,
) -> ChainDataset:
    """Sample ``X`` per ``config.classify`` and evaluate every interface average.

    Parameters
    ----------
    config : Config
        Run configuration of any number of links (a chain's task needs its
        postures at A and B); ``[classify]`` gives samples, seed and ranges.
    evaluator : BatchEvaluator, optional
        A prebuilt evaluator of the same config (built here when absent).
    progress : bool
        Progress bar on a terminal while evaluating.
    executor : concurrent.futures.Executor, optional
        Evaluate in blocks of :data:`~ecd_opt.classify.dataset.BLOCK_ROWS`
        rows on this executor; bitwise the serial dataset.

    Returns
    -------
    ChainDataset
    """
    settings = config.classify
    n = config.n_links
    if executor is not None:
        return _parallel(config, executor, progress)
    ev = evaluator if evaluator is not None else BatchEvaluator.from_config(
        config, chunk=settings.chunk, compile=settings.compile)
    t0 = time.perf_counter()
    X = sample_features(settings, ev.n_features - 1)
    t1 = time.perf_counter()
    out = ev.evaluate_array(X, progress=progress)
    t2 = time.perf_counter()
    stats = {"sample_seconds": t1 - t0, "evaluate_seconds": t2 - t1, "compiled": ev.compiled,
             "threads": ev.threads, "points": ev.points}
    return ChainDataset(X=X, phi_avg=np.ascontiguousarray(out[:, :n - 1]),
                        E_avg=np.ascontiguousarray(out[:, n - 1:]),
                        feature_names=ev.feature_names, n_test=settings.n_test,
                        config=config.to_dict(), stats=stats)


def _parallel(cfg: Config, executor: Executor, progress: bool) -> ChainDataset:
    settings, n = cfg.classify, cfg.n_links
    names = chain_feature_names(cfg)
    d = cfg.to_dict()
    threads = None if isinstance(executor, SerialExecutor) else 1
    tasks = [BlockTask(config=d, start=a, stop=min(a + BLOCK_ROWS, settings.samples),
                       threads=threads) for a in range(0, settings.samples, BLOCK_ROWS)]
    t0 = time.perf_counter()
    X = sample_features(settings, len(names) - 1)
    t1 = time.perf_counter()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=settings.samples, unit="sample", unit_scale=True, desc="phi_avg")
    out = run_tasks(executor, dataset_block, tasks,
                    on_result=lambda i, r: bar.update(len(r.averages)) if bar is not None
                    else None)
    if bar is not None:
        bar.close()
    avg = np.concatenate([r.averages for r in out]) if out else np.empty((0, 2 * n - 1))
    t2 = time.perf_counter()
    stats = {"sample_seconds": t1 - t0, "evaluate_seconds": t2 - t1, "blocks": len(tasks),
             "points": cfg.quadrature.points, "threads": threads,
             "compiled": all(r.compiled for r in out) if out else None}
    return ChainDataset(X=X, phi_avg=np.ascontiguousarray(avg[:, :n - 1]),
                        E_avg=np.ascontiguousarray(avg[:, n - 1:]), feature_names=names,
                        n_test=settings.n_test, config=d, stats=stats)
