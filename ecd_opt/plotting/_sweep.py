"""Figures of a design sweep: ``eta`` against each swept key, a heat map of two.

Notation
--------
Rows as in :mod:`ecd_opt.sweep.table`: ``eta`` [-] the verified efficiency
optimum with the ECD constraints, ``eta_free`` [-] without them (``None``
where the optimum is not verified). A key whose values are all numbers is
drawn on a numeric axis; any other (a vector such as ``task.force``) on
one tick per value, in grid order. Without ``ax`` a new
:class:`matplotlib.figure.Figure` is made (not registered with pyplot).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_sweep_eta", "plot_sweep_heatmap"]

_MAX_LEGEND_GROUPS = 6


def _label(x: Any) -> str:
    return x if isinstance(x, str) else json.dumps(x)


def _unique(values: Sequence[Any]) -> list[Any]:
    seen: dict[str, Any] = {}
    for x in values:
        seen.setdefault(_label(x), x)
    return list(seen.values())


def _axis(values: Sequence[Any]) -> tuple[dict[str, float], list[Any] | None]:
    """Position of each value and, for a categorical axis, the tick values."""
    uniq = _unique(values)
    if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in uniq):
        return {_label(x): float(x) for x in uniq}, None
    return {_label(x): float(i) for i, x in enumerate(uniq)}, uniq


def _value(row: dict[str, Any], name: str) -> float:
    x = row.get(name)
    return float("nan") if x is None else float(x)


def plot_sweep_eta(rows: Sequence[dict[str, Any]], key: str, keys: Sequence[str] | None = None,
                   ax: Any = None) -> Any:
    """``eta`` (with ECD, solid) and ``eta_free`` (without, dashed) against ``key``.

    Points that share the values of the other swept ``keys`` are joined by
    one line (labelled when there are at most six such groups).

    Parameters
    ----------
    rows : sequence of dict
        Sweep rows (one per point) with the swept keys, ``eta`` and ``eta_free``.
    key : str
        The swept key on the x axis.
    keys : sequence of str, optional
        All swept keys (groups of the others are joined by one line).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.

    Returns
    -------
    matplotlib.axes.Axes
        The axes.
    """
    if ax is None:
        ax = Figure(figsize=(6.0, 4.0)).subplots()
    others = [k for k in (keys or [key]) if k != key]
    pos, ticks = _axis([r[key] for r in rows])
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(", ".join(f"{k} = {_label(r[k])}" for k in others), []).append(r)
    show = len(groups) <= _MAX_LEGEND_GROUPS
    for n, (name, members) in enumerate(groups.items()):
        members = sorted(members, key=lambda r: pos[_label(r[key])])
        x = [pos[_label(r[key])] for r in members]
        color = f"C{n % 10}"
        tag = f" ({name})" if name and show else ""
        ax.plot(x, [_value(r, "eta") for r in members], "o-", color=color,
                label=f"with ECD{tag}" if show or n == 0 else None)
        ax.plot(x, [_value(r, "eta_free") for r in members], "x--", color=color,
                label=f"without ECD{tag}" if show or n == 0 else None)
    if ticks is not None:
        ax.set_xticks([pos[_label(t)] for t in ticks], [_label(t) for t in ticks])
    ax.set_xlabel(key)
    ax.set_ylabel(r"efficiency $\eta$")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize="small")
    return ax


def plot_sweep_heatmap(rows: Sequence[dict[str, Any]], key_x: str, key_y: str,
                       value: str = "eta", ax: Any = None) -> Any:
    """Heat map of ``value`` over two swept keys (the best over any other keys).

    Cells without a verified optimum are blank; each cell prints its value.

    Parameters
    ----------
    rows : sequence of dict
        Sweep rows (one per point).
    key_x, key_y : str
        The swept keys of the two axes.
    value : str
        The row field shown (default ``eta``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into.

    Returns
    -------
    matplotlib.axes.Axes
        The axes.
    """
    if ax is None:
        ax = Figure(figsize=(6.0, 4.6)).subplots()
    xs = _unique([r[key_x] for r in rows])
    ys = _unique([r[key_y] for r in rows])
    ix = {_label(x): i for i, x in enumerate(xs)}
    iy = {_label(y): i for i, y in enumerate(ys)}
    grid = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        v = _value(r, value)
        j, i = iy[_label(r[key_y])], ix[_label(r[key_x])]
        if np.isfinite(v) and not v <= grid[j, i]:
            grid[j, i] = v
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    ax.figure.colorbar(im, ax=ax, label=value)
    for j in range(len(ys)):
        for i in range(len(xs)):
            if np.isfinite(grid[j, i]):
                ax.text(i, j, f"{grid[j, i]:.4g}", ha="center", va="center", fontsize="x-small",
                        color="w")
    ax.set_xticks(range(len(xs)), [_label(x) for x in xs])
    ax.set_yticks(range(len(ys)), [_label(y) for y in ys])
    ax.set_xlabel(key_x)
    ax.set_ylabel(key_y)
    ax.set_title(f"{value} (best over other swept keys)" if value == "eta" else value,
                 fontsize="small")
    return ax
