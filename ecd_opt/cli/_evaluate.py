"""``ecd-opt evaluate``: cycle averages of one trajectory file.

``--trajectory`` takes a trajectory JSON (``T`` and ``z``, or ``T``, ``a``
and ``b``) or the ``result.json`` of ``ecd-opt solve`` (``--which`` picks
the optimum; its stored config is used unless ``--config`` is given).

The parallel spring evaluated with: a fixed ``[springs]`` spring of
``--config`` when one is given; else the spring stored with the optimum of
a ``result.json`` (the co-designed one of a co-design solve); else, with
``[springs]`` co-design bounds, the exact best spring of this motion within
them (:func:`ecd_opt.efficiency.springs.best_spring`); else none.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, SolverError
from ..evaluate import Evaluator
from ..fourier import FourierTrajectory
from ..stored_result import (
    OPTIMA,
    is_result_document,
    read_json_file,
    stored_config,
    stored_spring,
    stored_trajectory,
)
from ..trajectory_file import parse_trajectory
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
#: the printed averages that must be finite numbers for a result (``eta = W_out / E_in`` may
#: be infinite: a motion that takes no energy in)
REQUIRED_FINITE = ("T", "E1_avg", "E2_avg", "phi12_avg", "work_net", "work_pos", "E_in")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``evaluate``."""
    add_config_argument(parser)
    parser.add_argument("--trajectory", metavar="FILE", required=True,
                        help="JSON with T and z, or T, a and b; or a result.json of solve")
    parser.add_argument("--which", choices=OPTIMA, default=None,
                        help="optimum of a result.json (default: with_ecd)")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Evaluate the trajectory file and print the result."""
    data = read_json_file(args.trajectory, "trajectory file")
    if is_result_document(data):
        config = (config_from(args) if args.config is not None
                  else stored_config(data, args.trajectory))
        ev = Evaluator.from_config(config, fine_factor=config.solve.fine_factor)
        traj = stored_trajectory(data, args.which or "with_ecd", args.trajectory)
    else:
        if args.which is not None:
            raise InputError("--which applies only to a result.json of ecd-opt solve")
        ev = Evaluator.from_config(config_from(args))
        traj = parse_trajectory(data, ev.averages.bmap, ev.qA, ev.qB)
    res = ev.evaluate(traj, spring=_spring(ev, traj, data, args))
    # an overflowed quantity is never a result: exit 1 (the raw numbers: to_dict makes NaN null)
    require_finite({k: getattr(res, k) for k in REQUIRED_FINITE})
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
    return 0


def _spring(ev: Evaluator, traj: FourierTrajectory, data: Any,
            args: argparse.Namespace) -> NDArray[np.float64] | None:
    """The spring to evaluate with (see the module docstring); ``None``: the config's."""
    mode = ev.config.springs.mode
    if mode == "fixed" and args.config is not None:
        return None
    if is_result_document(data):
        sp = stored_spring(data, args.which or "with_ecd", args.trajectory)
        if sp is not None:
            return sp
    if mode == "codesign":
        from ..efficiency.springs import best_spring

        res = best_spring(ev, traj)
        if not res.success:
            raise SolverError(f"the best spring of this motion was not found: {res.message}")
        return res.spring
    return None
