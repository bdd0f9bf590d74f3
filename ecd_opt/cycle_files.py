"""The files of one cycle: its figures as PNG, its animation as GIF and HTML.

Notation
--------
A cycle is a :class:`~ecd_opt.series.TrajectorySeries` of an arm of ``n``
links (``t`` [s], ``q`` [rad], ``dq`` [rad/s], ``tau`` [N m], powers [W]
per joint, energies [J] per link, interface powers [W], ``ee`` [m] on ``M``
samples of one period), drawn with what its config says (task points
``A``, ``B``, force, the ``n`` link lengths, limits, drive:
:meth:`~ecd_opt.series.TrajectorySeries.figure_options`). ``ecd-opt solve``
and ``ecd-opt evaluate --out`` write the same files through
:func:`write_cycle_files`; the figures come from :mod:`ecd_opt.plotting`,
imported only when they are drawn.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path

from .series import TrajectorySeries

__all__ = ["write_cycle_files", "ANIMATION_NAMES"]

#: the animation files of :func:`write_cycle_files`
ANIMATION_NAMES: tuple[str, ...] = ("cycle.gif", "cycle.html")


def write_cycle_files(out: str | os.PathLike[str], series: TrajectorySeries, *,
                      free: TrajectorySeries | None = None,
                      W_out: float | None = None, names: Collection[str] | None = None,
                      animations: bool = True, label: str = "with ECD") -> list[Path]:
    """The figures of one cycle as ``<name>.png``, ``cycle.gif`` and ``cycle.html`` in ``out``.

    Parameters
    ----------
    out : path-like
        Output folder.
    series : TrajectorySeries
        The motion drawn (any number of links: the figures and animations draw the
        whole arm, one curve per joint, link and interface).
    free : TrajectorySeries, optional
        A second motion (the optimum without ECD), overlaid on the path,
        torque-speed and energy figures.
    W_out : float, optional
        Useful work per cycle [J], a level on the input-energy figure.
    names : collection of str, optional
        The figures to draw, by file stem (default: all of
        :data:`ecd_opt.series.CYCLE_FIGURES`).
    animations : bool
        Also write ``cycle.gif`` and ``cycle.html`` (an HTML page that plays
        offline: its player's icons are inline).
    label : str
        Name of ``series`` in the legends.

    Returns
    -------
    list of Path
        The written files.
    """
    from .plotting import write_cycle_animations, write_cycle_figures

    opts = series.figure_options()
    A, B = opts.pop("A"), opts.pop("B")
    paths = write_cycle_figures(out, series.as_dict(), A, B,
                                free=None if free is None else free.as_dict(), W_out=W_out,
                                names=names, label=label, **opts)
    if not animations:
        return paths
    paths += write_cycle_animations(Path(out) / ANIMATION_NAMES[0], Path(out) / ANIMATION_NAMES[1],
                                    series.t, series.q, A=A, B=B, lengths=opts["arm"],
                                    power=series.joint_power)
    return paths
