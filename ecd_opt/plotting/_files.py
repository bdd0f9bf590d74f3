"""Saving figures: atomically, then closed (so long runs do not pile up figures)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from .._io import save_figure

__all__ = ["save_and_close"]


def save_and_close(obj: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """Save the figure of ``obj`` (an Axes or a Figure) atomically and close it.

    Parameters
    ----------
    obj : matplotlib.axes.Axes or matplotlib.figure.Figure
        What to save (an Axes saves its whole figure).
    path : path-like
        Target file; the format follows the suffix.
    **kwargs
        Passed to :meth:`matplotlib.figure.Figure.savefig` (e.g. ``dpi``).

    Returns
    -------
    Path
        ``path``.
    """
    fig = obj if isinstance(obj, Figure) else obj.figure
    root = fig if isinstance(fig, Figure) else fig.figure
    try:
        return save_figure(root, path, **kwargs)
    finally:
        plt.close(root)
