"""Benchmark: the main job (``run_job``) on chains of 2, 3, 4 and 6 links, in one run.

Notation
--------
``n`` links, ``m = 4`` harmonics (``5 n`` free coefficients and the period),
``N = 64`` base nodes refined up to ``256`` when the fine-grid check asks for it.
The job is gamma (given here, ``--gamma``, so every arm pays the same: none),
the optimum with and without ECD, cross-seeded and verified on the fine grid; no
figures. The ratio is the chain's wall time over the two-link default's (issue
target for ``n = 3``: at most 3x).

The two-link arm is the embedded default; ``--three-link`` solves the 3-link arm of
``examples/three_link.toml`` with its postures at A and B fixed by ``phi_A``, ``phi_B``;
every other chain is a uniform arm of total length 1.2 m and mass 3 kg with postures at
A and B given (as ``benchmarks/bench_chain_batch.py``). Each job is built and solved
from scratch (``build`` is the problem's build, ``job`` all of ``run_job``).

Run::

    python benchmarks/bench_chain_solve.py                  # n = 2, 3 (example), 4, 6
    python benchmarks/bench_chain_solve.py --links 2 3 --starts 2
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from ecd_opt.config.core import Config, load_config
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.errors import ConvergenceWarning
from ecd_opt.job import run_job
from ecd_opt.task import chain_tip

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "three_link.toml"
#: the task of the 3-link example (its TOML has only the arm): the tip from below the
#: shoulder's height to above it, link 3's absolute angle fixed at A and B
EXAMPLE_TASK = {"A": [0.9, -0.5], "B": [0.9, 0.4], "force": [0.0, -5.0],
                "phi_A": -0.5, "phi_B": 0.5}


def chain_config(n: int, starts: int, gamma: float) -> Config:
    """The arm of ``n`` links (see the module notes) with ``starts`` local starts."""
    solve = {"starts": starts, "gamma": gamma, "workers": 1}
    if n == 2:
        return Config(solve=solve)
    if n == 3:
        return load_config(EXAMPLE).updated(task=EXAMPLE_TASK, solve=solve)
    length, mass = 1.2 / n, 3.0 / n
    links = [{"m": mass, "I": mass * length**2 / 12, "l": length, "lc": length / 2}] * n
    qA = np.r_[-0.6, np.full(n - 1, 0.3)]
    qB = np.r_[0.2, np.full(n - 1, 0.25)]
    lengths = [length] * n
    task = {"A": chain_tip(qA, lengths).tolist(), "B": chain_tip(qB, lengths).tolist(),
            "qA": qA.tolist(), "qB": qB.tolist(), "force": [0.0, -5.0]}
    return Config.from_dict({"arm": {"links": links}, "task": task, "solve": solve})


def run_one(n: int, starts: int, gamma: float) -> dict[str, float]:
    """Build the problem and run the job once; seconds and figures."""
    cfg = chain_config(n, starts, gamma)
    t0 = time.perf_counter()
    prob = EfficiencyProblem.build(cfg)
    build = time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = run_job(cfg, problem=prob)
    total = time.perf_counter() - t0
    r = res.with_ecd
    return {"n": n, "build": build, "job": total, "success": float(res.success),
            "eta": r.eta, "points": float(r.stats.get("points", 0)),
            "iterations": float(r.stats.get("iterations", 0)), "starts": starts}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--links", type=int, nargs="+", default=[2, 3, 4, 6])
    ap.add_argument("--starts", type=int, default=4, help="local starts (n <= 4)")
    ap.add_argument("--starts-6", type=int, default=1, help="local starts of n = 6")
    ap.add_argument("--gamma", type=float, default=3.0, help="second-law weight [-]")
    args = ap.parse_args(argv)
    rows = []
    for n in args.links:
        starts = args.starts_6 if n >= 6 else args.starts
        row = run_one(n, starts, args.gamma)
        rows.append(row)
        print(f"n = {n}: build {row['build']:.1f} s, job {row['job']:.1f} s, "
              f"{'verified' if row['success'] else 'NOT verified'}, eta {row['eta']:.6g}, "
              f"N = {row['points']:.0f}, {row['iterations']:.0f} iterations (best start), "
              f"{starts} starts", flush=True)
    two = next((r for r in rows if r["n"] == 2), None)
    if two is not None:
        for r in rows:
            print(f"n = {r['n']}: {r['job'] / two['job']:.2f}x the two-link job")
    return 0


if __name__ == "__main__":
    sys.exit(main())
