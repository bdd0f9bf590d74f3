"""The config of a command that takes a chain as well as the two-link arm (private).

:func:`ecd_opt.cli._common.config_from` refuses chains for the commands not yet
generalized; ``gamma`` and ``variation`` read their config here instead (the
same sources: a TOML file, a ``result.json`` of ``solve``, or the default).
"""

from __future__ import annotations

import argparse

from ..config.core import Config, load_config
from ..stored_result import read_json_file, stored_config

__all__ = ["config_of_any_arm"]


def config_of_any_arm(args: argparse.Namespace) -> Config:
    """The config named by ``--config`` (or the default), two links or a chain."""
    if args.config is not None and str(args.config).lower().endswith(".json"):
        return stored_config(read_json_file(args.config, "config file"), args.config)
    return load_config(args.config)
