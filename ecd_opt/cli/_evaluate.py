"""``ecd-opt evaluate``: cycle averages of one trajectory file."""

from __future__ import annotations

import argparse

from ..evaluate import Evaluator
from ..trajectory_file import read_trajectory
from ._common import (
    add_config_argument,
    add_json_argument,
    config_from,
    emit,
    emit_json,
    require_finite,
)

NAME = "evaluate"
HELP = "cycle averages, efficiency and checks of one trajectory"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``evaluate``."""
    add_config_argument(parser)
    parser.add_argument("--trajectory", metavar="FILE", required=True,
                        help="JSON with T and z, or T, a and b")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Evaluate the trajectory file and print the result."""
    ev = Evaluator.from_config(config_from(args))
    traj = read_trajectory(args.trajectory, ev.averages.bmap, ev.qA, ev.qB)
    res = ev.evaluate(traj)
    require_finite(res.to_dict())  # an overflowed quantity is never a result: exit 1
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
    return 0
