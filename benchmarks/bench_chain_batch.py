"""Benchmark: the batch evaluator of chains of 2, 3, 4 and 6 links, per link pair.

Notation
--------
``X = (z, T)`` samples, ``m = 4`` harmonics (``5 n`` free coefficients and the
period), ``N = 64`` quadrature nodes; per sample the ``n - 1`` interface
averages and ``n`` link energies (two links: ``phi12_avg, E1_avg, E2_avg``).
The rate per link pair is ``samples/s x (n - 1)``: the interfaces whose sign
is classified per second. Issue target: within 2x of the two-link rate
(ratio >= 0.5).

The two-link arm is the embedded default (its own graph and unrolled
kernel); a chain of ``n`` links is a uniform arm of total length 1.2 m and
mass 3 kg with postures at A and B given. Kernels are compiled into a fresh
temporary cache, so ``build`` includes the compile; all arms are timed in one
run, alternating over ``--repeats`` rounds, best of each.

Run::

    python benchmarks/bench_chain_batch.py                 # SIMD kernels, all cores
    python benchmarks/bench_chain_batch.py --threads 1
    python benchmarks/bench_chain_batch.py --backend jit --samples 100000
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

from ecd_opt.batch import BatchEvaluator
from ecd_opt.config.core import Config
from ecd_opt.task import chain_tip


def chain_config(n: int) -> Config:
    """A uniform chain of ``n`` links (1.2 m, 3 kg) moving between two bent postures."""
    if n == 2:
        return Config()
    length, mass = 1.2 / n, 3.0 / n
    links = [{"m": mass, "I": mass * length**2 / 12, "l": length, "lc": length / 2}] * n
    qA = np.r_[-0.6, np.full(n - 1, 0.3)]
    qB = np.r_[0.2, np.full(n - 1, 0.25)]
    lengths = [length] * n
    task = {"A": chain_tip(qA, lengths).tolist(), "B": chain_tip(qB, lengths).tolist(),
            "qA": qA.tolist(), "qB": qB.tolist()}
    return Config.from_dict({"arm": {"links": links}, "task": task})


def _samples(n_free: int, rows: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.5, 0.5, (rows, n_free)),
                            rng.uniform(0.5, 5.0, rows)])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--links", type=int, nargs="+", default=[2, 3, 4, 6])
    ap.add_argument("--samples", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None, help="default: all cores")
    ap.add_argument("--backend", default="auto", choices=["auto", "simd", "jit", "vm"])
    args = ap.parse_args(argv)
    if 2 not in args.links:
        ap.error("--links must include 2 (the reference rate)")
    os.environ["ECD_OPT_CACHE_DIR"] = tempfile.mkdtemp(prefix="ecd_opt_bench_kernels_")
    evs, build, data = {}, {}, {}
    for n in args.links:
        t0 = time.perf_counter()
        evs[n] = BatchEvaluator.from_config(chain_config(n), backend=args.backend,
                                            threads=args.threads)
        build[n] = time.perf_counter() - t0
        data[n] = _samples(evs[n].n_features - 1, args.samples)
        evs[n].evaluate_array(data[n][:4096])  # warm up
    best = dict.fromkeys(args.links, np.inf)
    for _ in range(args.repeats):  # alternate, so a drift of the machine hits every arm
        for n in args.links:
            t0 = time.perf_counter()
            evs[n].evaluate_array(data[n])
            best[n] = min(best[n], time.perf_counter() - t0)
    ref = args.samples / best[2]
    ev2 = evs[2]
    print(f"N = {ev2.points}, m = 4, threads = {ev2.threads}, {args.samples:,} samples, "
          f"best of {args.repeats}")
    print("| links | backend | build s | samples / s | link pairs / s | per pair / two-link |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n in args.links:
        rate = args.samples / best[n]
        print(f"| {n} | {evs[n].backend} | {build[n]:.1f} | {rate:,.0f} | "
              f"{rate * (n - 1):,.0f} | {rate * (n - 1) / ref:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
