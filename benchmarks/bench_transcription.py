"""The efficiency optimum by another transcription: Hermite-Simpson collocation (CasADi Opti).

Usage::

    python benchmarks/bench_transcription.py [--drives electrical,mechanical,...]
        [--intervals 50,100,200,400] [--auto]

For each drive the package's optimum (the default search, with ECD, 4
harmonics; with ``--auto`` the ``harmonics = "auto"`` continuation of the
main job) is the start of :func:`ecd_opt.efficiency.collocation.solve_collocation`
on meshes of ``--intervals`` intervals. Reported per mesh: the collocation's
``eta`` (its own Simpson rule), its relative difference to the package's
verified ``eta``, the period, the torque peaks, the share of the torque power
above the base harmonics, Ipopt's iterations and the seconds; and, as a
check of the collocation's own integral, the ``eta`` of its motion fitted by
24 harmonics and evaluated by the package's exact fine-grid integral.

Drives: ``mechanical`` (the default, no losses), ``electrical`` (the
electrical default: R = 1, k = 0.1, gear = 50), ``direct`` (R = 0.1, k = 1,
gear = 1), ``regen`` (the electrical default with regen = 0.3), ``copper``
(R = 5, k = 1, gear = 1: copper loss dominates).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from ecd_opt.config.core import Config
from ecd_opt.efficiency.collocation import CollocationOptions, solve_collocation
from ecd_opt.efficiency.ladder import rung_config
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.errors import ConvergenceWarning
from ecd_opt.evaluate import Evaluator
from ecd_opt.fourier import FourierTrajectory
from ecd_opt.job import run_job
from ecd_opt.model import build_arm_model

GAMMA_21 = 1.64 / 0.75
DRIVES = {
    "mechanical": {},
    "electrical": {"model": "electrical"},
    "direct": {"model": "electrical", "R": 0.1, "k": 1.0, "gear": 1.0},
    "regen": {"model": "electrical", "regen": 0.3},
    "copper": {"model": "electrical", "R": 5.0, "k": 1.0, "gear": 1.0},
}


def refit_eta(cfg, coll, harmonics, model):
    """``eta`` of the collocation motion fitted by ``harmonics`` harmonics (the package's
    evaluator, exact fine-grid integral)."""
    cm = rung_config(cfg, harmonics)
    ev = Evaluator.from_config(cm, model=model, fine_factor=cm.solve.fine_factor)
    bm = ev.averages.bmap
    qA, qB = cm.task.joint_endpoints(cm.arm)
    B0, _, _ = bm.basis.rows(2 * np.pi * coll.t / coll.T)
    nj = bm.basis.n_joint
    part = bm.S @ np.r_[qA, qB]
    A = np.vstack([B0 @ bm.Ns[i * nj:(i + 1) * nj] for i in range(2)])
    b = np.concatenate([coll.q[i] - B0 @ part[i * nj:(i + 1) * nj] for i in range(2)])
    z, *_ = np.linalg.lstsq(A, b, rcond=None)
    return ev.evaluate(FourierTrajectory.from_free(bm, z, coll.T, qA, qB)).eta


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drives", default="electrical,direct,mechanical")
    ap.add_argument("--intervals", default="50,100,200,400")
    ap.add_argument("--auto", action="store_true", help='start from harmonics = "auto"')
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", ConvergenceWarning)
    model = build_arm_model()
    for name in args.drives.split(","):
        tables = {"drive": DRIVES[name], "solve": {"gamma": GAMMA_21}}
        t = time.perf_counter()
        if args.auto:
            tables["fourier"] = {"harmonics": "auto"}
            job = run_job(Config.from_dict(tables), model=model)
            res, cfg = job.with_ecd, job.config
            what = f"auto, {res.harmonics} harmonics ({job.harmonics.message})"
        else:
            cfg = Config.from_dict(tables)
            res = EfficiencyProblem.build(cfg, model=model).solve(GAMMA_21)
            what = "4 harmonics"
        secs = time.perf_counter() - t
        print(f"\n{name} drive: the package's optimum ({what}): eta = {res.eta:.6f} "
              f"(verified: {res.success}), T = {res.T:.4f} s, peak torque "
              f"{res.tau_peak[0]:.3g}, {res.tau_peak[1]:.3g} N m, {secs:.1f} s")
        print("| intervals | eta (collocation) | vs package | eta of its 24-harmonic refit | "
              "T [s] | peak torque [N m] | above base | iterations | s |")
        print("|---|---|---|---|---|---|---|---|---|")
        for K in (int(k) for k in args.intervals.split(",")):
            c = solve_collocation(cfg, GAMMA_21, res.trajectory,
                                  CollocationOptions(intervals=K), model=model)
            refit = refit_eta(cfg, c, 24, model) if c.success and c.eta < 10 else float("nan")
            ok = "" if c.success else f" ({c.message})"
            print(f"| {K} | {c.eta:.6g}{ok} | {(c.eta - res.eta) / res.eta:+.2e} | "
                  f"{refit:.6f} | {c.T:.4f} | {c.tau_peak[0]:.4g}, {c.tau_peak[1]:.4g} | "
                  f"{100 * c.torque_high_share:.2g}% | {c.stats['iterations']} | "
                  f"{c.stats['seconds']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
