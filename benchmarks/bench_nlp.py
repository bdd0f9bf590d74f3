"""Ipopt (exact Hessian) against scipy's SLSQP (exact CasADi gradients).

Same NLP, same starts: the epigraph efficiency problem of
:mod:`ecd_opt.efficiency._epigraph` on the default config (N = 64 nodes, ECD class and
second-law constraints with gamma = gamma_21). SLSQP gets the objective,
constraints and their exact Jacobians from the same CasADi expressions.
Reports the median seconds per start and the best node ``eta`` of each.

Run: ``python benchmarks/bench_nlp.py [--starts 8]``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import casadi as ca
import numpy as np
from scipy.optimize import minimize

from ecd_opt.config.core import Config
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.starts import StartPlan, gather_starts

GAMMA_21 = 1.64 / 0.75


def slsqp_functions(prob: EfficiencyProblem, par: np.ndarray):
    """Objective, gradient, constraints and Jacobian of the built NLP as numpy callables."""
    nlp = prob.nlp
    solver = nlp.solver.solver
    x = ca.SX.sym("x", nlp.nx)
    p = ca.SX.sym("p", par.size)
    fg = solver.oracle()  # the NLP Function (x, p) -> (f, g)
    f_sx, g_sx = fg(x, p)
    f_fun = ca.Function("f", [x, p], [f_sx, ca.gradient(f_sx, x)])
    g_fun = ca.Function("g", [x, p], [g_sx, ca.jacobian(g_sx, x)])

    def f(xv: np.ndarray) -> tuple[float, np.ndarray]:
        fv, gv = f_fun(xv, par)
        return float(fv), np.asarray(gv).ravel()

    def g(xv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        gv, jv = g_fun(xv, par)
        return np.asarray(gv).ravel(), np.asarray(ca.densify(jv))

    return f, g


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--maxiter", type=int, default=500)
    ap.add_argument("--no-ecd", action="store_true", help="drop the ECD and second-law rows")
    args = ap.parse_args(argv)
    cfg = Config()
    prob = EfficiencyProblem.build(cfg)
    nlp = prob.nlp
    par_ecd = not args.no_ecd
    inst = prob.instance(GAMMA_21, config=cfg, ecd=par_ecd)
    par = inst.par
    starts = gather_starts(inst, StartPlan(args.starts, cfg.solve.seed, (), "none", 1),
                           prob.screener).points  # the local ones
    N = nlp.points

    ipopt_t, ipopt_eta, ipopt_ok = [], [], []
    for z0, T0 in starts:
        t = time.perf_counter()
        o = inst.solve_at(nlp, z0, T0)
        ipopt_t.append(time.perf_counter() - t)
        ipopt_ok.append(o.success)
        ipopt_eta.append(1.0 / o.f if o.success else np.nan)

    f, g = slsqp_functions(prob, par)
    ep, ecd, sec = (nlp.rows[k] for k in ("epigraph", "ecd_class", "second_law"))

    def ineq(xv: np.ndarray) -> np.ndarray:  # SLSQP: c(x) >= 0
        gv, _ = g(xv)
        if args.no_ecd:
            return gv[ep]
        return np.concatenate([gv[ep], gv[ecd] - cfg.solve.phi_min, -gv[sec]])

    def ineq_jac(xv: np.ndarray) -> np.ndarray:
        _, jv = g(xv)
        if args.no_ecd:
            return jv[ep]
        return np.vstack([jv[ep], jv[ecd], -jv[sec]])

    bounds = list(zip(np.r_[inst.lo, np.zeros(2 * N)], np.r_[inst.hi, np.full(2 * N, np.inf)]))
    sl_t, sl_eta, sl_ok, sl_msg = [], [], [], []
    for z0, T0 in starts:
        x0 = np.concatenate([z0, [T0], nlp.slack_start(z0, T0, par)])
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = minimize(f, x0, jac=True, method="SLSQP", bounds=bounds,
                         constraints=[{"type": "ineq", "fun": ineq, "jac": ineq_jac}],
                         options={"maxiter": args.maxiter, "ftol": 1e-10})
        sl_t.append(time.perf_counter() - t)
        viol = float(np.min(ineq(r.x)))
        ok = bool(r.success) and viol > -1e-6
        sl_ok.append(ok)
        sl_eta.append(1.0 / r.fun if ok else np.nan)
        sl_msg.append(f"{r.message} (nit {r.nit}, eta {1.0 / r.fun:.6f}, min slack {viol:.1e})")

    med_i, med_s = float(np.median(ipopt_t)), float(np.median(sl_t))
    best_i, best_s = np.nanmax(ipopt_eta), np.nanmax(sl_eta) if any(sl_ok) else np.nan
    what = "without ECD" if args.no_ecd else "with ECD, gamma = gamma_21"
    print(f"efficiency NLP ({what}), N = {N} nodes, nx = {nlp.nx}, ng = {nlp.ng}, "
          f"{len(starts)} starts")
    print(f"{'':10s}{'median s/start':>16s}{'converged':>11s}{'best eta (nodes)':>18s}")
    print(f"{'Ipopt':10s}{med_i:16.3f}{sum(ipopt_ok):>11d}{best_i:18.6f}")
    print(f"{'SLSQP':10s}{med_s:16.3f}{sum(sl_ok):>11d}{best_s:18.6f}")
    print(f"speed-up per start: {med_s / med_i:.1f}x")
    for k, m in enumerate(sl_msg):
        print(f"  SLSQP start {k}: {m}")


if __name__ == "__main__":
    main()
