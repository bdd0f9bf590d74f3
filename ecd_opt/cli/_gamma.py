"""``ecd-opt gamma``: the sup-ratio ``gamma_21`` and the ``gamma_12`` witness."""

from __future__ import annotations

import argparse

from .._io import save_figure
from .._rundir import check_figure_path
from ..gamma import solve_gamma
from ..model import build_arm_model
from ..witness import gamma12_witness
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json

NAME = "gamma"
HELP = "gamma_21 = sup avg(E1)/avg(E2) by multi-start Ipopt, and the gamma_12 witness"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``gamma``."""
    add_config_argument(parser)
    parser.add_argument("--task-constrained", action="store_true",
                        help="trajectories through the task's A and B (default: free)")
    parser.add_argument("--starts", type=int, default=None, metavar="K",
                        help="number of Ipopt starts (default: [gamma] starts, 8)")
    parser.add_argument("--seed", type=int, default=None, metavar="S",
                        help="seed of the starts (default: [gamma] seed, 0)")
    parser.add_argument("--plot", metavar="FILE", default=None,
                        help="save the gamma_12 witness ratio against the spin rate")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Solve, print, return 0 (or 1 when no start converged)."""
    config = config_from(args)
    if args.plot is not None:
        check_figure_path(args.plot)
    model = build_arm_model()
    res = solve_gamma(config, task_constrained=args.task_constrained, starts=args.starts,
                      seed=args.seed, model=model)
    wit = gamma12_witness(config.arm, model=model)
    if args.plot:
        ax = wit.plot()
        save_figure(ax.figure, args.plot)
    if args.json:
        emit_json({**res.to_dict(), "gamma_12_witness": wit.to_dict()})
    else:
        emit(res.summary())
        emit(wit.summary())
    return 0 if res.success else 1
