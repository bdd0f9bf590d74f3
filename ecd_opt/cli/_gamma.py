"""``ecd-opt gamma``: the sup-ratios; two links: ``gamma_21`` and the ``gamma_12`` witness,
a chain: the table of both ratios at every interface."""

from __future__ import annotations

import argparse

from .._io import save_figure
from .._rundir import check_figure_path
from ..chain_gamma import solve_chain_gamma
from ..config.core import Config
from ..errors import InputError
from ..gamma import solve_gamma
from ..model import build_arm_model
from ..witness import gamma12_witness
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json

NAME = "gamma"
HELP = ("gamma_21 = sup avg(E1)/avg(E2) by multi-start Ipopt, and the gamma_12 witness; "
        "on a chain both ratios of every interface (finite or unbounded, with witnesses)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``gamma``."""
    add_config_argument(parser)
    parser.add_argument("--task-constrained", action="store_true",
                        help="trajectories through the task's A and B (default: free; "
                             "two links only)")
    parser.add_argument("--starts", type=int, default=None, metavar="K",
                        help="number of Ipopt starts (default: [gamma] starts, 8)")
    parser.add_argument("--seed", type=int, default=None, metavar="S",
                        help="seed of the starts (default: [gamma] seed, 0)")
    parser.add_argument("--interface", type=int, nargs="+", default=None, metavar="I",
                        help="chain: the interfaces i (links i, i+1) to analyse "
                             "(default: all)")
    parser.add_argument("--plot", metavar="FILE", default=None,
                        help="save the gamma_12 witness ratio against the spin rate "
                             "(two links)")
    add_json_argument(parser)


def _run_chain(args: argparse.Namespace, config: Config) -> int:
    if args.task_constrained:
        raise InputError("--task-constrained: the task-constrained gamma is for two links "
                         f"only, the arm has {config.n_links}")
    if args.plot is not None:
        raise InputError("--plot: the witness figure is for two links only (on a chain the "
                         "table lists every witness)")
    res = solve_chain_gamma(config, interfaces=args.interface, starts=args.starts,
                            seed=args.seed)
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
    return 0 if res.success else 1


def run(args: argparse.Namespace) -> int:
    """Solve, print, return 0 (or 1 when no start converged or a row is not confirmed)."""
    config = config_from(args, chains=True)
    if config.n_links > 2:
        return _run_chain(args, config)
    if args.interface is not None and list(args.interface) != [1]:
        raise InputError(f"--interface: two links have the one interface 1, got "
                         f"{args.interface}")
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
