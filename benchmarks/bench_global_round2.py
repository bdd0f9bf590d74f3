"""Does the default solve find the global optimum beyond the first suite? Three hard classes.

The problems of :data:`SUITE` are the classes the default missed on some
seeds after the first suite (``benchmarks/bench_global.py``) was all hits:

- ``lowm-*`` (*low harmonics across the workspace*): an electrical drive of
  low copper loss (``R`` 0.1 and 0.3 ohm, ``k = gear = 1``) with half
  regeneration, 3 harmonics and a task from ``A = (1.6, -0.5)`` to
  ``B = (-1.2, 0.9)`` (1.68 m and 1.50 m from the shoulder, the reach being
  1.8 m): the best motions need large coefficients of the highest harmonic;
- ``far-gearing`` (*seeds that disagree*): the default electrical drive
  (``[drive] model = "electrical"``, gear 50) on the same far task, whose
  best optima lie within 3% of each other;
- ``el-elbow-tb0.4`` (*seeds that disagree*): the electrical drive
  ``R = k = gear = 1``, ``regen = 0`` with ``solve.keep_elbow = true`` and
  ``task.tb_fraction = 0.4``.

Each runs the default solve (:func:`ecd_opt.efficiency.pair.solve_pair`: with
ECD, without, cross-seeded) for each of ``--seeds`` seeds; a run *hits* when
its verified ``eta`` is within ``1e-3`` relative of the reference, the best
verified ``eta`` of the long search of ``bench_global.py`` (DE with 40,000
evaluations and 4,000 uniform candidates, 8 polished each, over ``|z| <= 0.5``
and the whole box) and of every run, cached in
``benchmarks/global_reference_round2.json`` (``--recompute`` rebuilds it).

Run: ``python benchmarks/bench_global_round2.py [--seeds 5] [--problems a,b]
[--recompute]``.
"""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from bench_global import (
    config_of,
    default_run,
    long_search,
    print_table,
    score,
    suite_arguments,
)

from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.errors import ConvergenceWarning

CACHE = Path(__file__).with_name("global_reference_round2.json")
EL = {"model": "electrical", "R": 1.0, "k": 1.0, "gear": 1.0, "regen": 0.0}
FAR = {"A": [1.6, -0.5], "B": [-1.2, 0.9]}

#: name -> config tables (on top of the defaults)
SUITE: dict[str, dict[str, Any]] = {
    "lowm-R0.3": {"efficiency": {**EL, "R": 0.3, "regen": 0.5}, "fourier": {"harmonics": 3},
                  "task": FAR},
    "lowm-R0.1": {"efficiency": {**EL, "R": 0.1, "regen": 0.5}, "fourier": {"harmonics": 3},
                  "task": FAR},
    "far-gearing": {"efficiency": {"model": "electrical"}, "task": FAR},
    "el-elbow-tb0.4": {"efficiency": EL, "task": {"tb_fraction": 0.4},
                       "solve": {"keep_elbow": True}},
}


def main() -> None:
    args = suite_arguments(__doc__, SUITE).parse_args()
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
        found: dict[str, list[float]] = {"ecd": [], "free": []}
        sure: list[str] = []
        secs = []
        for seed in range(args.seeds):
            t = time.perf_counter()
            ecd, free = default_run(prob, config_of(tables, seed=seed))
            secs.append(time.perf_counter() - t)
            for key, r in (("ecd", ecd), ("free", free)):
                found[key].append(r.eta if r.success else float("nan"))
            cert = getattr(ecd, "certainty", None)
            sure.append("-" if cert is None else cert.level)
        hits = score(ref, found)
        rows.append((name, ref["ecd"], hits["ecd"], min(found["ecd"]), ref["free"],
                     hits["free"], min(found["free"]), float(np.median(secs)), ",".join(sure)))
        print(f"{name:15s} ref eta {ref['ecd']:.6g} / {ref['free']:.6g}  hits "
              f"{hits['ecd']}/{args.seeds} {hits['free']}/{args.seeds}  found "
              f"{[round(e, 6) for e in found['ecd']]} / {[round(e, 6) for e in found['free']]}"
              f"  median {np.median(secs):.1f} s  certainty {','.join(sure)}", flush=True)
        CACHE.write_text(json.dumps(cache, indent=1, sort_keys=True) + "\n")
    print_table(rows, args.seeds, "certainty (ECD)")


if __name__ == "__main__":
    main()
