"""``ecd-opt solve``: the main job on the configured task.

Until the efficiency NLP lands, it evaluates the built-in default trajectory
(``z = 0``, ``T = 2 s``, a cosine A -> B -> A) and says so.
"""

from __future__ import annotations

import argparse

from ..evaluate import Evaluator
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json

NAME = "solve"
HELP = "the main job on the configured task"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``solve``."""
    add_config_argument(parser)
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Evaluate the default trajectory (efficiency NLP not yet available)."""
    ev = Evaluator.from_config(config_from(args))
    res = ev.evaluate(ev.default_trajectory())
    if args.json:
        emit_json(res.to_dict())
    else:
        emit("efficiency solver not available yet: evaluating the built-in default "
             "trajectory (z = 0, T = 2 s)")
        emit(res.summary())
    return 0
