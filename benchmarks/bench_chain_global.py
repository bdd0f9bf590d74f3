"""Does the default solve find the global optimum of a three-link chain? Hit rates, 5 seeds.

Notation
--------
A three-link arm (the chain of ``examples/three_link.toml``: 2.0, 1.5, 0.8 kg;
0.6, 0.5, 0.35 m), ``m = 4`` harmonics (``15`` free coefficients and ``T``,
plus ``6`` posture angles when the postures at ``A`` and ``B`` are free),
``gamma = gamma_21`` of the arm, interface bounds ``phi_min = 0`` (the
``++`` class). ``eta`` [-] is the verified efficiency ``W_out / E_in``.

For each problem of :data:`SUITE` (postures fixed by the tip's orientation
``phi_A``, ``phi_B`` or free; a mechanical and an electrical drive; two tasks
and forces; a joint-speed limit) the default solve (:func:`ecd_opt.efficiency.pair.solve_pair`:
with ECD, without ECD, cross-seeding) runs for each of ``--seeds`` seeds. A run
*hits* when its verified ``eta`` is within ``1e-3`` relative of the reference,
with and without ECD.

The reference is the best verified ``eta`` of a long search (differential
evolution with 8x the default budget and 8 polished candidates; uniform random
candidates with 8 polished; 2 local starts each) plus every default run (the
best anything found), cached in ``benchmarks/chain_global_reference.json``;
``--recompute`` rebuilds it.

Run: ``python benchmarks/bench_chain_global.py [--seeds 5] [--problems a,b] [--recompute]``.
"""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from bench_global import best_eta, print_table, score, suite_arguments

from ecd_opt.config.core import Config, load_config
from ecd_opt.efficiency.pair import solve_pair
from ecd_opt.efficiency.problem import EfficiencyProblem, default_gamma
from ecd_opt.errors import ConvergenceWarning

CACHE = Path(__file__).with_name("chain_global_reference.json")
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "three_link.toml"
EL = {"model": "electrical", "R": 1.0, "k": 1.0, "gear": 1.0, "regen": 0.0}
#: the tip from below the shoulder's height to above it
TASK1 = {"A": [0.9, -0.5], "B": [0.9, 0.4], "force": [0.0, -5.0]}
#: a far task across the front of the workspace, pushing forward
TASK2 = {"A": [0.4, -1.0], "B": [1.2, 0.1], "force": [-3.0, -3.0]}
FIXED = {"phi_A": -0.5, "phi_B": 0.5}

#: name -> config tables (on top of the example arm and the defaults)
SUITE: dict[str, dict[str, Any]] = {
    "mech-fixed": {"task": {**TASK1, **FIXED}},
    "mech-free": {"task": TASK1},
    "mech-free-task2": {"task": TASK2},
    "mech-free-speed": {"task": TASK1, "solve": {"speed_max": [4.0, 4.0, 4.0]}},
    "el-fixed": {"task": {**TASK1, **FIXED}, "drive": EL},
    "el-free": {"task": TASK1, "drive": EL},
}


def config_of(tables: dict[str, Any], gamma: float | None = None, **solve: Any) -> Config:
    """The example arm with ``tables`` and ``solve`` overrides (``gamma`` given)."""
    data = {k: dict(v) for k, v in tables.items()}
    data["solve"] = {**data.get("solve", {}), **solve}
    if gamma is not None:
        data["solve"]["gamma"] = gamma
    return load_config(EXAMPLE).updated(**data)


def long_search(prob: EfficiencyProblem, tables: dict[str, Any], gamma: float,
                budget: int) -> dict[str, float]:
    """The best verified ``eta`` of two long screens, with ECD and without."""
    out = {}
    for ecd in (True, False):
        runs = [
            prob.solve(gamma, config=config_of(tables, gamma, screen="de",
                                               screen_budget=8 * budget, polish=8, seed=100),
                       ecd=ecd, starts=2),
            prob.solve(gamma, config=config_of(tables, gamma, screen="random",
                                               screen_budget=budget, polish=8, seed=101),
                       ecd=ecd, starts=2),
        ]
        out["ecd" if ecd else "free"] = best_eta(runs)
    return out


def main() -> None:
    args = suite_arguments(__doc__, SUITE).parse_args()
    warnings.simplefilter("ignore", ConvergenceWarning)
    cache = json.loads(CACHE.read_text()) if CACHE.exists() else {}
    rows = []
    for name in args.problems.split(","):
        tables = SUITE[name]
        base = config_of(tables)
        prob = EfficiencyProblem.build(base)
        ref = cache.get(name, {})
        if "gamma" not in ref:
            ref["gamma"] = default_gamma(base)
        gamma = ref["gamma"]
        if args.recompute or "ecd" not in ref:
            t = time.perf_counter()
            ref.update(long_search(prob, tables, gamma, base.solve.screen_budget))
            ref["seconds"] = time.perf_counter() - t
        cache[name] = ref
        found: dict[str, list[float]] = {"ecd": [], "free": []}
        secs = []
        for seed in range(args.seeds):
            t = time.perf_counter()
            pair = solve_pair(config_of(tables, gamma, seed=seed), gamma, model=prob.model,
                              problem=prob)
            secs.append(time.perf_counter() - t)
            for key, r in (("ecd", pair.with_ecd), ("free", pair.without_ecd)):
                found[key].append(r.eta if r.success else float("nan"))
        hits = score(ref, found)
        rows.append((name, ref["ecd"], hits["ecd"], np.nanmin(found["ecd"]), ref["free"],
                     hits["free"], np.nanmin(found["free"]), float(np.median(secs)),
                     f"{gamma:.4g}"))
        print(f"{name:16s} gamma {gamma:.4g} ref eta {ref['ecd']:.6g} / {ref['free']:.6g}  "
              f"hits {hits['ecd']}/{args.seeds} {hits['free']}/{args.seeds}  worst "
              f"{rows[-1][3]:.6g} / {rows[-1][6]:.6g}  median {rows[-1][7]:.1f} s",
              flush=True)
        CACHE.write_text(json.dumps(cache, indent=1, sort_keys=True) + "\n")
    print_table(rows, args.seeds, "gamma_21")


if __name__ == "__main__":
    main()
