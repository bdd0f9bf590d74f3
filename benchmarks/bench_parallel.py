"""Benchmark: sweep and dataset throughput on the serial, processes and Dask backends.

Notation
--------
A sweep of ``P`` points (a grid over ``arm.m2`` and ``task.force`` on the
default task, each point the main job: ``gamma_21`` and the efficiency
optimum with and without ECD, verified) and a classification dataset of
``S`` samples (``phi12_avg``, ``E1_avg``, ``E2_avg``), each run on every
requested backend in the same process run; the wall time includes
starting the workers and their one-off builds (NLPs, the compiled batch
kernel), which is what a user waits for; ``--warm`` also times the same
sweep again on the same workers, whose NLPs are then built. Throughput ratios are reported
against the first backend listed, and every run is checked to give the
same ``eta`` (sweep) or bytes (dataset) as the first.

Run::

    python benchmarks/bench_parallel.py sweep --points 64            # the issue's sweep
    python benchmarks/bench_parallel.py sweep --points 8 --starts 2 --screen random \
        --screen-budget 500 --warm                                    # a reduced one
    python benchmarks/bench_parallel.py dataset --samples 10000000   # the 10M dataset
    python benchmarks/bench_parallel.py dataset --samples 2000000 --backends processes,local

Timings are only comparable within one run on a quiet machine. Before and
after the runs the script measures the *parallel capacity*: the speed-up of
``--workers`` processes over one on pure-Python work at that moment (close
to the core count on a quiet machine, near 1 on a saturated one); read the
backend ratios against it.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import numpy as np

from ecd_opt.classify.dataset import make_dataset
from ecd_opt.config.core import Config
from ecd_opt.parallel import Backend, open_executor
from ecd_opt.sweep.runner import run_sweep


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def parallel_capacity(workers: int, n: int = 3_000_000) -> float:
    """Speed-up of ``workers`` processes over one on pure-Python work, measured now.

    On a quiet machine with ``workers`` free cores this is close to
    ``workers``; on a shared one it says how much parallelism there was to
    be had while the benchmark ran.
    """
    t0 = time.perf_counter()
    for _ in range(2 * workers):
        _spin(n)
    one = time.perf_counter() - t0
    with open_executor("processes", workers) as ex:
        list(ex.map(_spin, [10] * workers))  # start the workers first
        t0 = time.perf_counter()
        list(ex.map(_spin, [n] * (2 * workers)))
        many = time.perf_counter() - t0
    return one / many


def sweep_config(points: int, starts: int, screen: str | None = None,
                 budget: int | None = None) -> Config:
    """A ``points``-point grid: ``arm.m2`` values times four downward forces."""
    forces = [[0.0, -f] for f in (2.0, 5.0, 8.0, 12.0)]
    n_m2 = max(1, points // len(forces))
    m2 = [round(0.5 + 0.1 * i, 3) for i in range(n_m2)]
    solve: dict[str, Any] = {"starts": starts}
    if screen is not None:
        solve["screen"] = screen
    if budget is not None:
        solve["screen_budget"] = budget
    return Config.from_dict({"solve": solve,
                             "sweep": {"arm.m2": m2, "task.force": forces[:points // n_m2]}})


def bench_sweep(args: argparse.Namespace) -> dict[str, Any]:
    cfg = sweep_config(args.points, args.starts, args.screen, args.screen_budget)
    out: dict[str, Any] = {"points": cfg.sweep.size, "starts": args.starts, "runs": {}}
    ref = None
    for name in args.backends.split(","):
        be = Backend(name, None if name == "serial" else args.workers)
        t0 = time.perf_counter()
        with open_executor(be) as ex:
            res = run_sweep(cfg, backend=be, executor=ex)
            wall = time.perf_counter() - t0
            warm = None
            if args.warm:  # the same sweep again: workers keep their built NLPs
                t1 = time.perf_counter()
                again = run_sweep(cfg, backend=be, executor=ex)
                warm = time.perf_counter() - t1
                assert [r["eta"] for r in again.rows] == [r["eta"] for r in res.rows]
        eta = [r["eta"] for r in res.rows]
        ref = eta if ref is None else ref
        out["runs"][name] = {"seconds": wall, "points_per_s": res.stats["points"] / wall,
                             "warm_seconds": warm, "failed": res.failed,
                             "same_eta_as_first": eta == ref, "workers": be.n_workers}
        print(f"sweep {name:10s} {wall:8.1f} s  {res.stats['points'] / wall:.3f} points/s  "
              + (f"warm {warm:8.1f} s  " if warm is not None else "")
              + f"failed {res.failed}  same eta {eta == ref}", flush=True)
    return out


def bench_dataset(args: argparse.Namespace) -> dict[str, Any]:
    cfg = Config.from_dict({"classify": {"samples": args.samples}})
    out: dict[str, Any] = {"samples": args.samples, "runs": {}}
    ref = None
    for name in args.backends.split(","):
        t0 = time.perf_counter()
        if name == "default":
            data = make_dataset(cfg)
        else:
            with open_executor(Backend(name, None if name == "serial" else args.workers)) as ex:
                data = make_dataset(cfg, executor=ex)
        wall = time.perf_counter() - t0
        ref = data.phi12_avg if ref is None else ref
        same = bool(np.array_equal(data.phi12_avg, ref))
        out["runs"][name] = {"seconds": wall, "samples_per_s": args.samples / wall,
                             "same_as_first": same}
        print(f"dataset {name:10s} {wall:8.1f} s  {args.samples / wall:.3g} samples/s  "
              f"same {same}", flush=True)
        del data
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=("sweep", "dataset"))
    ap.add_argument("--points", type=int, default=64, help="sweep points (multiple of 4)")
    ap.add_argument("--starts", type=int, default=8, help="multi-start count per solve")
    ap.add_argument("--screen", choices=("de", "random", "none"), default=None,
                    help="sweep: solve.screen (default: the config default)")
    ap.add_argument("--screen-budget", type=int, default=None, help="sweep: solve.screen_budget")
    ap.add_argument("--samples", type=int, default=10_000_000, help="dataset samples")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--backends", default=None,
                    help="comma-separated; default serial,processes,local (sweep) or "
                         "processes,local (dataset); 'default' is the dataset's threaded path")
    ap.add_argument("--warm", action="store_true",
                    help="sweep: also time a second run on the same workers (NLPs built)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers to FILE")
    args = ap.parse_args()
    if args.backends is None:
        args.backends = "serial,processes,local" if args.what == "sweep" else "processes,local"
    cap0 = parallel_capacity(args.workers)
    print(f"parallel capacity before: {cap0:.2f}x with {args.workers} processes", flush=True)
    res = bench_sweep(args) if args.what == "sweep" else bench_dataset(args)
    cap1 = parallel_capacity(args.workers)
    print(f"parallel capacity after: {cap1:.2f}x with {args.workers} processes")
    res["parallel_capacity"] = [cap0, cap1]
    runs = list(res["runs"].items())
    first_name, first = runs[0]
    for name, r in runs[1:]:
        print(f"{name} / {first_name} throughput: {first['seconds'] / r['seconds']:.2f}x"
              + (f" (warm workers: {first['warm_seconds'] / r['warm_seconds']:.2f}x)"
                 if r.get("warm_seconds") else ""))
    res["cpu_count"] = os.cpu_count()
    res["loadavg_after"] = os.getloadavg()
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
