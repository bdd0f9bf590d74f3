"""Helpers shared by the sub-commands: config option, output."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator, Mapping
from typing import Any

from .._io import dumps
from ..config.core import Config, load_config
from ..errors import NonFiniteResultError


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """``--config FILE``."""
    parser.add_argument("--config", metavar="FILE", help="TOML config (default: embedded)")


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json``."""
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def config_from(args: argparse.Namespace) -> Config:
    """The config named by ``--config`` (or the default)."""
    return load_config(args.config)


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
    elif isinstance(obj, float) and not math.isfinite(obj):
        yield name


def require_finite(result: Mapping[str, Any]) -> None:
    """Raise :class:`NonFiniteResultError` naming every inf/NaN number of ``result``."""
    bad = list(_nonfinite(result, ""))
    if bad:
        raise NonFiniteResultError(
            f"{', '.join(bad[:4])}{' ...' if len(bad) > 4 else ''} not finite (overflow); "
            "the input is outside the range where the computation is accurate")
