"""Helpers shared by the sub-commands: config option, output."""

from __future__ import annotations

import argparse
import sys

from .._io import dumps
from ..config.core import Config, load_config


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
