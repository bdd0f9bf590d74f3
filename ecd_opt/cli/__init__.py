"""The ``ecd-opt`` command line: a thin shell over the public functions."""

from .main import main

__all__ = ["main"]
