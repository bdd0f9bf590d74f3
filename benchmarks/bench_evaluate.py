"""Benchmark: one trajectory evaluation and a batch of 100,000 cycle averages.

Run: ``python benchmarks/bench_evaluate.py [--batch 100000]``

Measures, in one run:

1. wall time of one ``ecd-opt evaluate`` command (a fresh process: import,
   build, evaluate, print);
2. one :meth:`Evaluator.evaluate` on an already built evaluator;
3. the cycle-average Function ``of_free`` (N = 64, m = 4) over a batch of
   samples, with ``Function.map`` serial and over 2 threads, and the ratio
   against a Python loop of single calls on a subset (the baseline).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ecd_opt.evaluate import Evaluator


def best_of(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=100_000)
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        traj = Path(tmp) / "t.json"
        traj.write_text(json.dumps({"T": 2.0, "z": [0.05] * 10}))
        cli = best_of(lambda: subprocess.run(
            [sys.executable, "-m", "ecd_opt", "evaluate", "--trajectory", str(traj)],
            check=True, capture_output=True))
    print(f"ecd-opt evaluate (fresh process):     {cli:8.3f} s")

    t0 = time.perf_counter()
    ev = Evaluator.from_config()
    build = time.perf_counter() - t0
    tr = ev.trajectory(np.full(10, 0.05), 2.0)
    one = best_of(lambda: ev.evaluate(tr), repeat=10)
    print(f"Evaluator build:                      {build:8.3f} s")
    print(f"Evaluator.evaluate (one trajectory):  {one * 1e3:8.2f} ms")

    n = args.batch
    rng = np.random.default_rng(0)
    Z = rng.uniform(-0.5, 0.5, (10, n))
    T = rng.uniform(0.5, 5.0, (1, n))
    cfg = ev.config
    fixed = (ev.qAB, np.asarray(cfg.task.force), cfg.arm.to_vector(), cfg.drive.to_vector())
    f = ev.averages.of_free
    serial = f.map(n)
    threaded = f.map(n, "thread", 2)
    t_serial = best_of(lambda: serial(Z, T, *fixed), repeat=2)
    t_thread = best_of(lambda: threaded(Z, T, *fixed), repeat=2)
    k = 2000
    t_loop = best_of(lambda: [f(Z[:, i], T[0, i], *fixed) for i in range(k)], repeat=1) * n / k
    out_t = threaded(Z, T, *fixed)
    out_s = serial(Z, T, *fixed)
    agree = max(float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) for a, b in zip(out_t, out_s))
    print(f"batch of {n} cycle averages (N = {ev.averages.points}, m = 4):")
    print(f"  map serial:                         {t_serial:8.3f} s ({n / t_serial:,.0f} /s)")
    print(f"  map 2 threads:                      {t_thread:8.3f} s ({n / t_thread:,.0f} /s)")
    print(f"  loop of single calls (baseline):    {t_loop:8.3f} s (extrapolated from {k})")
    print(f"  ratio loop / map 2 threads:         {t_loop / t_thread:8.1f}x")
    print(f"  threaded vs serial max abs diff:    {agree:.1e}")


if __name__ == "__main__":
    main()
