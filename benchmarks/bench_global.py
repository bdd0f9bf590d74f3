"""Does the default solve find the global optimum? A suite against a long search.

For each problem of :data:`SUITE` (mechanical and electrical drives, copper
loss ``R`` from 0.1 to 5 ohm, ``regen`` 0 and 0.5, three tasks, forces up to
20 N, ``tb_fraction`` 0.3 and 0.7, 3 and 6 harmonics) the default solve
(the steps of ``ecd-opt solve`` with ``gamma = gamma_21``,
:func:`ecd_opt.efficiency.pair.solve_pair`: with ECD, without ECD, cross-seeding) runs for
each of ``--seeds`` seeds.
A run *hits* when its verified ``eta`` is within ``1e-3`` relative of the
reference, with and without ECD.

The reference is the best verified ``eta`` of a long search: two long screens
(differential evolution with 40,000 evaluations and 8 polished candidates;
4,000 wide random candidates with 8 polished; 2 local starts each), each over
``|z| <= 0.5`` and over the whole box ``|z| <= z_max``, plus every default run
(the best anything found). It is cached in
``benchmarks/global_reference.json``; ``--recompute`` rebuilds it.

Run: ``python benchmarks/bench_global.py [--seeds 5] [--problems a,b] [--recompute]
[--ecd-only]``; ``--ecd-only`` runs the solve with ECD alone (no relaxed solve, no
cross-seeding), the harder test of the screen: ``--seeds 20 --ecd-only --problems
el-R1,el-R0.1,el-regen0.5,el-gearing,el-task2-F10`` is the comparison in
``docs/efficiency.md``.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ecd_opt.config.core import Config
from ecd_opt.efficiency.pair import solve_pair
from ecd_opt.efficiency.problem import EfficiencyProblem, EfficiencyResult
from ecd_opt.errors import ConvergenceWarning

GAMMA_21 = 1.64 / 0.75
HIT_RTOL = 1e-3
CACHE = Path(__file__).with_name("global_reference.json")
EL = {"model": "electrical", "R": 1.0, "k": 1.0, "gear": 1.0, "regen": 0.0}
TASK2 = {"A": [0.6, -1.0], "B": [1.2, 0.2]}
TASK3 = {"A": [-0.4, -1.2], "B": [0.9, -0.5]}

#: name -> config tables (on top of the defaults)
SUITE: dict[str, dict[str, Any]] = {
    "mech-default": {},
    "mech-F20": {"task": {"force": [0.0, -20.0]}},
    "mech-task2": {"task": TASK2},
    "mech-task3-F1": {"task": {**TASK3, "force": [0.0, -1.0]}},
    "mech-task3-Fx": {"task": {**TASK3, "force": [-5.0, 0.0]}},
    "mech-tb0.3": {"task": {"tb_fraction": 0.3}},
    "mech-tb0.7": {"task": {"tb_fraction": 0.7}},
    "mech-m3": {"fourier": {"harmonics": 3}},
    "mech-m6": {"fourier": {"harmonics": 6}},
    "el-R1": {"efficiency": EL},
    "el-R0.1": {"efficiency": {**EL, "R": 0.1}},
    "el-R5": {"efficiency": {**EL, "R": 5.0}},
    "el-regen0.5": {"efficiency": {**EL, "regen": 0.5}},
    "el-gearing": {"efficiency": {"model": "electrical"}},
    "el-task2-F10": {"efficiency": EL, "task": {**TASK2, "force": [0.0, -10.0]}},
}


def config_of(tables: dict[str, Any], **solve: Any) -> Config:
    data = {k: dict(v) for k, v in tables.items()}
    data["solve"] = {"gamma": GAMMA_21, **data.get("solve", {}), **solve}
    return Config.from_dict(data)


def best_eta(results: list[EfficiencyResult]) -> float:
    etas = [r.eta for r in results if r.success]
    return max(etas) if etas else float("nan")


def default_run(prob: EfficiencyProblem, cfg: Config,
                ecd_only: bool = False) -> tuple[EfficiencyResult, ...]:
    if ecd_only:
        ecd = prob.solve(GAMMA_21, config=cfg, ecd=True)
        return ecd, ecd
    pair = solve_pair(cfg, GAMMA_21, model=prob.model, problem=prob)
    return pair.with_ecd, pair.without_ecd


def long_search(prob: EfficiencyProblem, tables: dict[str, Any]) -> dict[str, float]:
    out = {}
    for ecd in (True, False):
        runs = []
        for box in (0.5, None):  # the old screened box and the whole NLP box
            runs += [
                prob.solve(GAMMA_21, config=config_of(tables, screen="de", screen_budget=40000,
                                                      polish=8, screen_z=box, seed=100),
                           ecd=ecd, starts=2),
                prob.solve(GAMMA_21, config=config_of(tables, screen="random",
                                                      screen_budget=4000, polish=8,
                                                      screen_z=box, seed=101),
                           ecd=ecd, starts=2),
            ]
        out["ecd" if ecd else "free"] = best_eta(runs)
    return out


def suite_arguments(doc: str, suite: dict[str, Any]) -> argparse.ArgumentParser:
    """The options every suite script takes: ``--seeds``, ``--problems``, ``--recompute``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--problems", default=",".join(suite))
    ap.add_argument("--recompute", action="store_true", help="redo the long search")
    return ap


def score(ref: dict[str, float], found: dict[str, list[float]]) -> dict[str, int]:
    """Raise the reference ``ref`` to the best ``found`` and count the runs within
    :data:`HIT_RTOL` of it (``ecd``: with ECD; ``free``: without, which an ECD motion
    also is)."""
    for key in ("ecd", "free"):  # the reference is the best anything found
        ref[key] = float(np.nanmax([ref[key], *found[key]]))
    ref["free"] = max(ref["free"], ref["ecd"])
    return {key: sum(e >= ref[key] * (1 - HIT_RTOL) for e in found[key])
            for key in ("ecd", "free")}


def print_table(rows: list[tuple[Any, ...]], seeds: int, last: str) -> None:
    """The markdown table of ``rows`` ``(name, ref, hits, worst, ref, hits, worst, median
    s, last)`` with ECD and without; ``last`` names the last column."""
    print()
    print(f"| problem | ref eta (ECD) | hits | worst | ref eta (free) | hits | worst | "
          f"median s | {last} |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        tail = f"{r[8]:.1f}" if isinstance(r[8], float) else str(r[8])
        print(f"| {r[0]} | {r[1]:.6g} | {r[2]}/{seeds} | {r[3]:.6g} | {r[4]:.6g} | "
              f"{r[5]}/{seeds} | {r[6]:.6g} | {r[7]:.1f} | {tail} |")


def main() -> None:
    ap = suite_arguments(__doc__, SUITE)
    ap.add_argument("--ecd-only", action="store_true",
                    help="only the solve with ECD (its hits are reported in both columns)")
    args = ap.parse_args()
    warnings.simplefilter("ignore", ConvergenceWarning)
    cache = json.loads(CACHE.read_text()) if CACHE.exists() else {}
    rows = []
    for name in args.problems.split(","):
        tables = SUITE[name]
        prob = EfficiencyProblem.build(config_of(tables))
        if args.recompute or name not in cache:
            t = time.perf_counter()
            cache[name] = long_search(prob, tables)
            cache[name]["seconds"] = time.perf_counter() - t
        ref = cache[name]
        ref["free"] = max(ref["free"], ref["ecd"])  # an ECD motion is also a relaxed one
        hits = {"ecd": 0, "free": 0}
        found: dict[str, list[float]] = {"ecd": [], "free": []}
        secs, cpu = [], []
        for seed in range(args.seeds):
            t, c = time.perf_counter(), time.process_time()
            ecd, free = default_run(prob, config_of(tables, seed=seed), args.ecd_only)
            secs.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
            for key, r in (("ecd", ecd), ("free", free)):
                found[key].append(r.eta if r.success else float("nan"))
        for key in ("ecd", "free"):  # the reference is the best anything found
            if not args.ecd_only or key == "ecd":
                ref[key] = float(np.nanmax([ref[key], *found[key]]))
        ref["free"] = max(ref["free"], ref["ecd"])
        for key in ("ecd", "free"):
            target = ref["ecd"] if args.ecd_only else ref[key]
            hits[key] = sum(e >= target * (1 - HIT_RTOL) for e in found[key])
        rows.append((name, ref["ecd"], hits["ecd"], min(found["ecd"]), ref["free"],
                     hits["free"], min(found["free"]), float(np.median(secs)),
                     float(np.median(cpu))))
        print(f"{name:15s} ref eta {ref['ecd']:.6g} / {ref['free']:.6g}  hits "
              f"{hits['ecd']}/{args.seeds} {hits['free']}/{args.seeds}  worst "
              f"{min(found['ecd']):.6g} / {min(found['free']):.6g}  median "
              f"{np.median(secs):.1f} s wall {np.median(cpu):.1f} s CPU", flush=True)
        CACHE.write_text(json.dumps(cache, indent=1, sort_keys=True) + "\n")
    print_table(rows, args.seeds, "CPU s")


if __name__ == "__main__":
    main()
