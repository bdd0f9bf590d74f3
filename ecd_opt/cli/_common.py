"""Helpers shared by the sub-commands: config option, output."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np

from .._io import dumps
from ..config.core import Config, load_config, require_two_links
from ..errors import NonFiniteResultError
from ..stored_result import read_json_file, stored_config


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """``--config FILE`` (TOML, or a ``result.json`` for its stored config)."""
    parser.add_argument("--config", metavar="FILE",
                        help="TOML config, or a result.json of solve (its stored config); "
                             "default: embedded")


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json``."""
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def config_from(args: argparse.Namespace, *, chains: bool = False) -> Config:
    """The config named by ``--config`` (or the default).

    A ``.json`` file is read as a ``result.json`` of ``ecd-opt solve``: its
    stored config. A chain of more than two links is refused (exit 2) unless
    ``chains`` says the command's path takes one (``ecd-opt evaluate
    --trajectory``).
    """
    if args.config is not None and str(args.config).lower().endswith(".json"):
        cfg = stored_config(read_json_file(args.config, "config file"), args.config)
    else:
        cfg = load_config(args.config)
    if not chains:  # chains: not yet past the config of the other commands
        require_two_links(cfg, f"ecd-opt {args.command}")
    return cfg


def progress_printer(args: argparse.Namespace) -> Callable[[str], None] | None:
    """A callback printing one progress line on stderr, or ``None`` under ``-q``."""
    if getattr(args, "quiet", False):
        return None

    def say(line: str) -> None:
        sys.stderr.write(f"ecd-opt {args.command}: {line}\n")
        sys.stderr.flush()

    return say


def emit(text: str) -> None:
    """Write a line of output to stdout."""
    sys.stdout.write(text.rstrip("\n") + "\n")


def emit_json(obj: object) -> None:
    """Write ``obj`` as one JSON document to stdout."""
    emit(dumps(obj))


def _nonfinite(obj: Any, name: str) -> Iterator[str]:
    if isinstance(obj, Mapping):
        for k, x in obj.items():
            yield from _nonfinite(x, f"{name}.{k}" if name else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, x in enumerate(obj):
            yield from _nonfinite(x, f"{name}[{i}]")
    elif isinstance(obj, np.ndarray) and obj.dtype.kind in "fc":
        for where in np.argwhere(~np.isfinite(obj)):
            yield f"{name}[{', '.join(str(int(j)) for j in where)}]"
    elif isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        yield name


def require_finite(result: Mapping[str, Any]) -> None:
    """Raise :class:`NonFiniteResultError` naming every inf/NaN number of ``result``.

    Give it the raw values (floats, numpy arrays): a ``to_dict()`` has already
    turned a non-finite number into ``null``.
    """
    bad = list(_nonfinite(result, ""))
    if bad:
        raise NonFiniteResultError(
            f"{', '.join(bad[:4])}{' ...' if len(bad) > 4 else ''} not finite (overflow); "
            "the input is outside the range where the computation is accurate")
