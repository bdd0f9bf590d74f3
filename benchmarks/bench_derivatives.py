"""The efficiency NLP's derivatives from one node's states against CasADi's own.

For the default config at ``N`` nodes (64, the base level, and 256, the
second refinement) the epigraph NLP is built twice: with
``node_derivatives=True`` (the Lagrangian's Hessian and the constraint
Jacobian are one node's derivatives in its states ``y = (q, q', q'', T)``,
mapped over the nodes and pulled back by the basis:
:mod:`ecd_opt.efficiency._derivatives`) and with ``False`` (CasADi
differentiates the graph unrolled over the nodes). Reports, for each, the
seconds to build the solver, the milliseconds per evaluation of
``nlp_hess_l`` and ``nlp_jac_g`` at the same random points, their ratio
(CasADi's / the node's: above 1 the node's is faster), and the largest
relative difference of the two Hessians and Jacobians.

Run: ``python benchmarks/bench_derivatives.py [--points 64,256] [--repeat 50]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from ecd_opt.averages import build_cycle_averages
from ecd_opt.config.core import Config
from ecd_opt.efficiency._epigraph import build_epigraph_nlp
from ecd_opt.efficiency.problem import EfficiencyProblem, limit_rows

GAMMA_21 = 1.64 / 0.75


def _ms(fn: Callable[..., object], args: tuple[object, ...], repeat: int) -> float:
    fn(*args)
    t = time.perf_counter()
    for _ in range(repeat):
        fn(*args)
    return (time.perf_counter() - t) / repeat * 1e3


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", default="64,256")
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args(argv)
    cfg = Config()
    prob = EfficiencyProblem.build(cfg)
    par = prob.parameters(cfg, GAMMA_21)
    rng = np.random.default_rng(0)
    print("N     derivatives  build s  hess ms  jac ms   hess ratio  jac ratio  max rel diff")
    for N in (int(n) for n in args.points.split(",")):
        avg = build_cycle_averages(prob.model, harmonics=cfg.fourier.harmonics, points=N,
                                   tb_fraction=cfg.task.tb_fraction)
        built = {}
        for node in (False, True):
            t = time.perf_counter()
            nlp = build_epigraph_nlp(avg, ipopt_options=prob.ipopt_options,
                                     families=limit_rows(cfg), node_derivatives=node)
            built[node] = (nlp, time.perf_counter() - t)
        nlp0 = built[False][0]
        nf = nlp0.n_free
        x = np.concatenate([rng.uniform(-0.1, 0.1, nf), [3.0], rng.random(nlp0.nx - nf - 1)])
        lam = rng.normal(size=nlp0.ng)
        out = {}
        for node, (nlp, secs) in built.items():
            h = nlp.solver.solver.get_function("nlp_hess_l")
            j = nlp.solver.solver.get_function("nlp_jac_g")
            out[node] = (secs, _ms(h, (x, par, 1.0, lam), args.repeat),
                         _ms(j, (x, par), args.repeat),
                         np.asarray(h(x, par, 1.0, lam).full()),
                         np.asarray(j(x, par)[1].full()))
        diff = max(np.max(np.abs(out[True][k] - out[False][k])) / np.max(np.abs(out[False][k]))
                   for k in (3, 4))
        for node in (False, True):
            secs, hm, jm = out[node][:3]
            ratio = "" if not node else (f"{out[False][1] / hm:10.2f}  "
                                         f"{out[False][2] / jm:9.2f}  {diff:.1e}")
            print(f"{N:<5d} {'node' if node else 'casadi':<12s} {secs:7.2f}  {hm:7.2f}  "
                  f"{jm:6.2f}   {ratio}")


if __name__ == "__main__":
    main()
