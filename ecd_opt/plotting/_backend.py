"""A usable matplotlib backend before matplotlib is imported (private).

``MPLBACKEND`` names matplotlib's backend; an unknown name makes ``import
matplotlib`` itself raise, so every figure of the package (``.plot()`` of a
result, from Python) would fail. :func:`ensure_backend` imports matplotlib
without the variable, then applies it when it is a valid backend, and
otherwise falls back to Agg (files only, which is all this package draws)
with a warning, as the ``ecd-opt`` command does. The variable itself is left
as the user set it.
"""

from __future__ import annotations

import os
import sys
import warnings

__all__ = ["ensure_backend"]

_ENV = "MPLBACKEND"


def ensure_backend() -> None:
    """Import matplotlib; an unusable ``MPLBACKEND`` falls back to Agg with a ``UserWarning``.

    Nothing happens when matplotlib is already imported (its import has
    then accepted the variable).
    """
    if "matplotlib" in sys.modules:
        return
    wanted = os.environ.pop(_ENV, None)
    try:
        import matplotlib
    finally:
        if wanted is not None:
            os.environ[_ENV] = wanted
    if not wanted:
        return
    from matplotlib import rcsetup

    try:
        backend = rcsetup.validate_backend(wanted)
    except ValueError:
        warnings.warn(f"{_ENV}={wanted!r} is not a matplotlib backend; ecd_opt draws with "
                      "Agg (files only)", UserWarning, stacklevel=3)
        matplotlib.use("Agg")
        return
    matplotlib.rcParams["backend"] = backend
