"""Costs inside one efficiency solve: refinement warm starts and unused limit rows.

Usage::

    python benchmarks/bench_refine.py [--starts K] [--tau-max X]

On the default problem (gamma = gamma_21), from the default solve's own
starts (screen and local), this measures in one run:

1. Ipopt on the base nodes with only the rows the config needs against the
   NLP with every limit row family present (infinite bounds): seconds and
   iterations over all starts.
2. The refinement chain ``N -> 2N -> 4N`` from each base optimum, each
   refined solve started from the coarser point with its multipliers
   carried over (:func:`lifted_multipliers` below) against zero
   multipliers (what the package does): iterations and seconds, and the
   fine-grid ``eta`` both reach.

Ratios are within the run; absolute times depend on the machine's load.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ecd_opt.config.core import Config
from ecd_opt.efficiency._epigraph import LIMIT_ROWS, build_epigraph_nlp
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.starts import StartPlan, gather_starts
from ecd_opt.gamma import solve_gamma
from ecd_opt.model import build_arm_model


def lifted_multipliers(fine, coarse, lam_x, lam_g):
    """Multipliers of a solve of ``coarse`` spread to the finer NLP ``fine``.

    Each fine node takes those of the nearest coarse node divided by the
    ratio of node counts (the node rows' weights ``T / N`` shrink with
    ``N``); scalar rows and the bounds of ``z``, ``T``, the spring keep theirs.
    """
    N, Nc = fine.points, coarse.points
    r = N / Nc
    near = np.rint(np.arange(N) / r).astype(int) % Nc

    def per_node(v):
        return (np.asarray(v, float).reshape(Nc, 2)[near] / r).ravel()

    out_g = np.zeros(fine.ng)
    for name, sl in fine.rows.items():
        src = lam_g[coarse.rows[name]]
        out_g[sl] = per_node(src) if src.size == 2 * Nc else src
    nf = fine.n_free + 1
    out_x = np.zeros(fine.nx)
    out_x[:nf] = lam_x[:nf]
    out_x[nf:nf + 2 * N] = per_node(lam_x[nf:nf + 2 * Nc])
    return out_x, out_g


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=None, help="local starts (default: config)")
    ap.add_argument("--tau-max", type=float, default=None,
                    help="torque limit [N m] on both joints (adds the torque rows)")
    args = ap.parse_args()
    cfg = Config()
    if args.tau_max is not None:
        cfg = cfg.updated(solve={"tau_max": [args.tau_max, args.tau_max]})
    model = build_arm_model()
    gamma = solve_gamma(cfg, model=model).gamma_21
    prob = EfficiencyProblem.build(cfg, model=model)
    inst = prob.instance(gamma, config=cfg)
    par = inst.par
    n_starts = cfg.solve.starts if args.starts is None else args.starts
    starts = gather_starts(inst, StartPlan(n_starts, cfg.solve.seed, (), cfg.solve.screen, 1),
                           prob.screener).points
    base = prob.nlp
    full = build_epigraph_nlp(prob.evaluator.averages, ipopt_options=prob.ipopt_options,
                              families=LIMIT_ROWS)
    print(f"{len(starts)} starts, N = {base.points}, gamma = {gamma:.6g}")
    outcomes = []
    for label, nlp in (("rows the config needs", base), ("every limit row family", full)):
        lbx, ubx, lbg, ubg = inst.bounds(nlp)
        t0 = time.perf_counter()
        its = 0
        outs = []
        for z0, T0 in starts:
            o = nlp.solver.solve(inst.x0(nlp, z0, T0), p=par, lbx=lbx, ubx=ubx,
                                 lbg=lbg, ubg=ubg)
            its += o.iterations
            outs.append(o)
        secs = time.perf_counter() - t0
        print(f"  {label:24s}: {secs:6.2f} s, {its:5d} iterations, "
              f"{1e3 * secs / max(its, 1):.2f} ms / iteration")
        if nlp is base:
            outcomes = outs
    totals = {"lifted": [0.0, 0], "zero": [0.0, 0]}
    for o in outcomes:
        if not o.success:
            continue
        line = []
        for mode in ("lifted", "zero"):
            prev, cur, secs, its = base, o, 0.0, []
            for level in range(1, cfg.solve.max_refinements + 1):
                nlp = prob.nlp_at(level)
                z, T, _ = prev.split(cur.x)
                lam = (lifted_multipliers(nlp, prev, cur.lam_x, cur.lam_g) if mode == "lifted"
                       else None)
                cur = inst.solve_at(nlp, z, T, lam=lam)
                secs += cur.seconds
                its.append(cur.iterations)
                prev = nlp
            eta = inst.verify(prev, cur).eta_fine
            totals[mode][0] += secs
            totals[mode][1] += sum(its)
            line.append(f"{mode}: {its} it, {secs:.2f} s, eta {eta:.7f}")
        print("  refine " + "; ".join(line))
    (ls, li), (zs, zi) = totals["lifted"], totals["zero"]
    print(f"refinement total: lifted {ls:.2f} s / {li} it, zero multipliers {zs:.2f} s / "
          f"{zi} it: {zs / max(ls, 1e-12):.2f}x the time")


if __name__ == "__main__":
    main()
