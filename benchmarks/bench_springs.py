"""Benchmark: parallel-spring co-design against the rigid arm on the same task.

Notation
--------
``eta`` [-] efficiency, ``E_in`` [J] input energy per cycle (fine grid); the
*saving* is ``1 - E_in(springs) / E_in(rigid)`` of the two optima (with the
ECD constraints, ``gamma = gamma_21``). Both solves use the same multi-start
(``--starts``) on the same config; the co-design solve additionally starts
from the rigid optimum (zero stiffness is feasible, so it never loses).
Times are wall seconds of the multi-start measured in the same run; compare
the ratio, not the absolute numbers.

Run::

    python benchmarks/bench_springs.py                        # default electrical drive
    python benchmarks/bench_springs.py --viscous 0.05 --coulomb 0.1
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import warnings

from ecd_opt.config import Config, DriveParams, SpringSettings
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.errors import ConvergenceWarning

GAMMA_21 = 1.64 / 0.75


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--k-max", type=float, default=50.0, help="stiffness_max [N m/rad]")
    ap.add_argument("--viscous", type=float, default=0.0, help="b [N m s/rad], both joints")
    ap.add_argument("--coulomb", type=float, default=0.0, help="c [N m], both joints")
    args = ap.parse_args()
    drive = DriveParams(model="electrical", viscous=args.viscous, coulomb=args.coulomb)
    base = dataclasses.replace(Config(), drive=drive)
    warnings.simplefilter("ignore", ConvergenceWarning)
    rigid_p = EfficiencyProblem.build(base)
    t = time.perf_counter()
    rigid = rigid_p.solve(GAMMA_21, starts=args.starts)
    t_rigid = time.perf_counter() - t
    cfg = dataclasses.replace(base, springs=SpringSettings(stiffness_max=(args.k_max,) * 2))
    co_p = EfficiencyProblem.build(cfg)
    t = time.perf_counter()
    co_same = co_p.solve(GAMMA_21, starts=args.starts)
    t_co = time.perf_counter() - t
    co = co_p.solve(GAMMA_21, starts=args.starts, initial=[(rigid.z, rigid.T)])
    best = max((r for r in (co_same, co) if r.success), key=lambda r: r.eta, default=co)
    print(f"drive: electrical (R = 1, k = 0.1, n = 50, regen = 0), viscous {args.viscous}, "
          f"coulomb {args.coulomb}; stiffness_max {args.k_max}; starts {args.starts}")
    print(f"rigid      : {rigid.status.value:10s} eta {rigid.eta:.6g}  E_in {rigid.E_in:.6g} J  "
          f"T {rigid.T:.4g} s  time {t_rigid:.2f} s")
    print(f"co-design  : {best.status.value:10s} eta {best.eta:.6g}  E_in {best.E_in:.6g} J  "
          f"T {best.T:.4g} s  time {t_co:.2f} s (same starts as rigid)")
    print(f"spring     : k = {best.spring[0]:.4g}, {best.spring[1]:.4g} N m/rad, "
          f"k q0 = {best.spring[2]:.4g}, {best.spring[3]:.4g} N m")
    s_r, s_c = rigid.stats["seconds"], co_same.stats["seconds"]
    print(f"saving     : {100 * (1 - best.E_in / rigid.E_in):.4g}% of E_in")
    print(f"time ratio co-design / rigid: wall {t_co / t_rigid:.2f} (with refinements), "
          f"Ipopt multi-start {s_c / s_r:.2f} ({s_c:.2f} s / {s_r:.2f} s); iterations per start "
          f"{sum(x.iterations for x in co_same.starts) / len(co_same.starts):.0f} vs "
          f"{sum(x.iterations for x in rigid.starts) / len(rigid.starts):.0f}; refinements "
          f"{co_same.stats['refinements']} vs {rigid.stats['refinements']}")


if __name__ == "__main__":
    main()
