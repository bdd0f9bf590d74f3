"""``ecd-opt variation``: second variation and Jacobi test at a static point (two links or,
with ``--interface``, one interface of a chain)."""

from __future__ import annotations

import argparse
import re

import numpy as np

from .._io import save_figure
from .._rundir import check_figure_path
from ..errors import InputError
from ..variation.chain_point import ChainPointAnalysis, analyse_chain_static_point
from ..variation.static_point import DEFAULT_HORIZON, StaticPointAnalysis, analyse_static_point
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json

NAME = "variation"
HELP = "P, Q, Euler-Lagrange residual and Jacobi's condition at a static point"


#: largest accepted joint angle magnitude [rad] of ``--at``
ANGLE_MAX = 1e3
#: an argument that starts with "-" but is a number or a list "q1,q2,..." (a negative angle)
_NEGATIVE_NUMBERS = re.compile(r"^-(\d|\.\d)[\d.eE+-]*(,[-+]?[\d.eE+-]*)*$")


def _point(values: list[str], n: int = 2) -> tuple[float, ...]:
    """``--at q1 .. qn`` or ``--at q1,..,qn`` -> ``(q1, .., qn)`` [rad]."""
    parts = [p for text in values for p in text.split(",") if p.strip()]
    shown = " ".join(values)
    names = " ".join(f"q{k + 1}" for k in range(n))
    try:
        if len(parts) != n:
            raise ValueError
        q = tuple(float(x) for x in parts)
    except ValueError:
        raise InputError(f"--at must be {n} numbers '{names}' (or '{names.replace(' ', ',')}')"
                         f" in rad, got {shown!r}") from None
    if not all(np.isfinite(q)) or max(abs(x) for x in q) > ANGLE_MAX:
        raise InputError(f"--at must be {n} finite numbers in [-{ANGLE_MAX:g}, {ANGLE_MAX:g}] "
                         f"rad, got {shown!r}")
    return q


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``variation``."""
    add_config_argument(parser)
    parser.add_argument("--at", metavar="Q", nargs="+", default=None,
                        help="static point 'q1 q2 ...' (or 'q1,q2,...') [rad], one angle per "
                             "joint, negative angles allowed (default: the static extremal of "
                             "largest E_i/E_(i+1), with the list of all static extremals)")
    # argparse takes "-1.57,0" for an option unless it matches the parser's number pattern
    parser._negative_number_matcher = _NEGATIVE_NUMBERS
    parser.add_argument("--interface", "--pair", type=int, default=1, metavar="I",
                        help="the interface i (links i and i+1) whose ratio E_(i+1)/E_i is "
                             "the integrand (default 1; two links: 1)")
    parser.add_argument("--horizon", type=float, default=DEFAULT_HORIZON, metavar="T",
                        help=f"Jacobi interval [0, T] in s (default {DEFAULT_HORIZON})")
    parser.add_argument("--plot", metavar="FILE", default=None, help="save det h(t)")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Analyse and print; 0 on success, 1 if the integration failed or ``--at`` is not a
    static extremal (then one line says that the test does not apply)."""
    config = config_from(args, chains=True)
    n = config.n_links
    if not 1 <= args.interface <= n - 1:
        raise InputError(f"--interface must be in 1..{n - 1} for {n} links, got "
                         f"{args.interface}")
    q = None if args.at is None else _point(args.at, n)
    if args.plot is not None:
        check_figure_path(args.plot)
    res: StaticPointAnalysis | ChainPointAnalysis
    if n == 2:
        res = analyse_static_point(q, config.arm, horizon=args.horizon)
    else:
        res = analyse_chain_static_point(q, config.arm, interface=args.interface,
                                         horizon=args.horizon)
    if args.plot:
        ax = res.plot()
        save_figure(ax.figure, args.plot)
    if args.json:
        emit_json(res.to_dict())
    elif not res.is_extremal:
        emit(f"ecd-opt variation: {res.message}")
    else:
        emit(res.summary())
    return 0 if res.success else 1
