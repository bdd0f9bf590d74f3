"""``ecd-opt variation``: second variation and Jacobi test at a static point."""

from __future__ import annotations

import argparse

import numpy as np

from .._io import save_figure
from .._rundir import check_figure_path
from ..errors import InputError
from ..variation.static_point import DEFAULT_HORIZON, analyse_static_point
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json

NAME = "variation"
HELP = "P, Q, Euler-Lagrange residual and Jacobi's condition at a static point"


def _point(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        q1, q2 = (float(x) for x in parts)
    except ValueError:
        raise InputError(f"--at must be two numbers 'q1,q2' in rad, got {text!r}") from None
    if not (np.isfinite(q1) and np.isfinite(q2)):
        raise InputError(f"--at must be two finite numbers 'q1,q2' in rad, got {text!r}")
    return q1, q2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``variation``."""
    add_config_argument(parser)
    parser.add_argument("--at", metavar="q1,q2", default=None,
                        help="static point [rad] (default: the static extremal of largest "
                             "E1/E2, with the list of all static extremals)")
    parser.add_argument("--horizon", type=float, default=DEFAULT_HORIZON, metavar="T",
                        help=f"Jacobi interval [0, T] in s (default {DEFAULT_HORIZON})")
    parser.add_argument("--plot", metavar="FILE", default=None, help="save det h(t)")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Analyse and print; 0 on success, 1 if the integration failed."""
    config = config_from(args)
    q = None if args.at is None else _point(args.at)
    if args.plot is not None:
        check_figure_path(args.plot)
    res = analyse_static_point(q, config.arm, horizon=args.horizon)
    if args.plot:
        ax = res.plot()
        save_figure(ax.figure, args.plot)
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
    return 0 if res.jacobi.success else 1
