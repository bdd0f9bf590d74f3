"""Benchmark: batch evaluator vs a plain vectorised-numpy implementation.

Notation
--------
``X = (z, T)`` samples (``m = 4`` harmonics: 10 free coefficients and the
period), ``N = 64`` quadrature nodes; both implementations compute
``phi12_avg``, ``E1_avg``, ``E2_avg`` per sample by the periodic trapezoid
rule. The numpy baseline uses the textbook closed forms of ``M``, ``C``,
``G`` (``docs/conventions.md`` section 2), Fourier-basis products through BLAS and
whole-array arithmetic over ``(chunk, N)`` blocks; its best chunk size is
taken.

Run::

    python benchmarks/bench_batch.py            # samples/s and the ratio
    python benchmarks/bench_batch.py --pipeline # also the 2M dataset + QDA fit

The pipeline run reports wall time and the peak resident memory of this
process (``resource.getrusage``).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

from ecd_opt.batch import BatchEvaluator
from ecd_opt.config.core import Config
from ecd_opt.evaluate import Evaluator


def numpy_averages(X: np.ndarray, cfg: Config, ev: Evaluator) -> np.ndarray:
    """``(phi12_avg, E1_avg, E2_avg)`` of the rows of ``X`` with numpy only."""
    a, av = cfg.arm, ev.averages
    c = av.bmap.coefficients(X[:, :-1], ev.qA, ev.qB)
    w = 2 * np.pi / X[:, -1:]
    _, B0, B1, B2 = av.basis.nodes(av.points)
    nj = av.basis.n_joint
    C1, C2 = c[:, :nj], c[:, nj:]
    q1, q2 = C1 @ B0.T, C2 @ B0.T
    d1, d2 = w * (C1 @ B1.T), w * (C2 @ B1.T)
    a1, a2 = w**2 * (C1 @ B2.T), w**2 * (C2 @ B2.T)
    Fx, Fy = cfg.task.force
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    c12, s12 = c1 * c2 - s1 * s2, s1 * c2 + c1 * s2
    k1 = a.m1 * a.lc1**2 + a.I1
    M22 = a.m2 * a.lc2**2 + a.I2
    M12 = M22 + a.m2 * a.l1 * a.lc2 * c2
    M11 = k1 + a.m2 * (a.l1**2 + a.lc2**2) + a.I2 + 2 * a.m2 * a.l1 * a.lc2 * c2
    h = a.m2 * a.l1 * a.lc2 * s2
    G1 = (a.m1 * a.lc1 + a.m2 * a.l1) * a.g * c1 + a.m2 * a.g * a.lc2 * c12
    JtF1 = Fx * (-a.l1 * s1 - a.l2 * s12) + Fy * (a.l1 * c1 + a.l2 * c12)
    tau1 = M11 * a1 + M12 * a2 - h * (2 * d1 * d2 + d2 * d2) + G1 - JtF1
    dE1 = k1 * d1 * a1 + a.m1 * a.g * a.lc1 * c1 * d1
    E1 = 0.5 * k1 * d1**2 + a.m1 * a.g * (a.H + a.lc1 * s1)
    E2 = (0.5 * ((M11 - k1) * d1**2 + 2 * M12 * d1 * d2 + M22 * d2**2)
          + a.m2 * a.g * (a.H + a.l1 * s1 + a.lc2 * s12))
    return np.column_stack([(dE1 - tau1 * d1).mean(1), E1.mean(1), E2.mean(1)])


def _samples(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.5, 0.5, (n, 10)), rng.uniform(0.5, 5.0, n)])


def _rate(fn, X: np.ndarray, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(X)
        best = min(best, time.perf_counter() - t0)
    return X.shape[0] / best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=400_000, help="batch evaluator samples")
    ap.add_argument("--numpy-samples", type=int, default=60_000, help="numpy samples")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pipeline", action="store_true", help="also time the 2M dataset + fit")
    args = ap.parse_args(argv)
    cfg = Config()
    assert cfg.quadrature.points == 64 and cfg.fourier.harmonics == 4
    ev = Evaluator.from_config(cfg)
    t0 = time.perf_counter()
    be = BatchEvaluator.from_config(cfg)
    t_build = time.perf_counter() - t0
    vm = BatchEvaluator.from_config(cfg, compile=False)
    jit = BatchEvaluator.from_config(cfg, backend="jit")
    X = _samples(args.samples)
    Xn = X[: args.numpy_samples]
    # compiled code first: OpenBLAS worker threads spin for a while after each numpy
    # matrix product and would take the second core from the evaluator's threads
    r_batch = _rate(be.evaluate_array, X, args.repeats)
    r_jit = _rate(jit.evaluate_array, X, args.repeats)
    r_vm = _rate(vm.evaluate_array, Xn, 1)
    check = np.max(np.abs(be.evaluate_array(Xn[:2000]) - numpy_averages(Xn[:2000], cfg, ev))
                   / np.maximum(1.0, np.abs(numpy_averages(Xn[:2000], cfg, ev))))
    r_np = 0.0
    for chunk in (1024, 4096, 16384):
        def blocks(A: np.ndarray, k: int = chunk) -> None:
            for s in range(0, A.shape[0], k):
                numpy_averages(A[s : s + k], cfg, ev)
        r = _rate(blocks, Xn, args.repeats)
        print(f"numpy chunk {chunk:6d}: {r:12,.0f} samples/s")
        r_np = max(r_np, r)
    print(f"N = {be.points}, m = 4, threads = {be.threads}, backend = {be.backend}")
    print(f"build + compile          : {t_build:8.2f} s")
    print(f"batch evaluator          : {r_batch:12,.0f} samples/s")
    print(f"batch, CasADi JIT ({jit.backend:4s}) : {r_jit:12,.0f} samples/s")
    print(f"batch, virtual machine   : {r_vm:12,.0f} samples/s")
    print(f"numpy vectorised (best)  : {r_np:12,.0f} samples/s")
    print(f"ratio batch / numpy      : {r_batch / r_np:8.1f}x")
    print(f"max rel. difference      : {check:.2e}")
    if args.pipeline:
        from ecd_opt.classify.pipeline import classify_phi12

        t0 = time.perf_counter()
        res = classify_phi12(cfg)
        wall = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"pipeline 2M dataset + fit: {res.seconds:8.2f} s (wall {wall:.2f} s), "
              f"peak RSS {peak:,.0f} MB")
        print(res.summary())
    return 0


if __name__ == "__main__":
    sys.exit(main())
