"""Figures of the sign classification of ``avg(phi12)``.

Notation
--------
``f(X)`` the decision polynomial of a test sample, ``y`` its true label
(``+1``: ``phi12_avg > 0``), ``eps`` the tolerance band half width;
coverage and accuracy as in :mod:`ecd_opt.classify.band`. Without ``ax`` a new
:class:`matplotlib.figure.Figure` is made (not registered with pyplot, so
nothing needs closing); save it with ``ax.figure.savefig``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

__all__ = ["plot_decision_band", "plot_band_metrics"]


def plot_decision_band(f: ArrayLike, y: ArrayLike, eps: float, ax: Any = None) -> Any:
    """``f(X)`` of test samples against their index, the band ``|f| <= eps`` shaded.

    Like the paper's Fig. 2: samples with ``phi12_avg > 0`` are drawn as
    upward triangles, the others as downward ones; points in the band are
    the abstentions, points on the wrong side of it the errors.

    Parameters
    ----------
    f : array_like
        Decision values of the samples.
    y : array_like
        True labels in ``{+1, -1}``.
    eps : float
        Band half width.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes.
    """
    if ax is None:
        ax = Figure(figsize=(7.0, 3.6)).subplots()
    fa = np.asarray(f, dtype=float)
    ya = np.asarray(y)
    idx = np.arange(fa.size)
    ax.axhspan(-eps, eps, color="0.85", label=rf"band $|f| \leq \epsilon = {eps:g}$")
    ax.axhline(0.0, color="0.4", lw=0.8)
    pos = ya > 0
    ax.scatter(idx[pos], fa[pos], marker="^", color="tab:red", s=22,
               label=r"true $\overline{\phi}_{12} > 0$")
    ax.scatter(idx[~pos], fa[~pos], marker="v", color="tab:blue", s=22,
               label=r"true $\overline{\phi}_{12} < 0$")
    ax.set_xlabel("test sample")
    ax.set_ylabel(r"$f(X)$")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_band_metrics(eps: ArrayLike, coverage: ArrayLike, accuracy: ArrayLike,
                      ax: Any = None) -> Any:
    """Coverage and accuracy on the covered share against ``eps``, values printed.

    Parameters
    ----------
    eps : array_like (K,)
        Half-widths of the tolerance band.
    coverage, accuracy : array_like (K,)
        Share of test samples not abstained, and the accuracy on them (NaN:
        nothing covered), per ``eps`` [-].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The axes.
    """
    if ax is None:
        ax = Figure(figsize=(5.0, 3.6)).subplots()
    eps = np.asarray(eps, float)
    cov = np.asarray(coverage, float)
    acc = np.asarray(accuracy, float)
    ax.plot(eps, cov, "o-", label="coverage")
    ax.plot(eps, acc, "s-", label="accuracy (covered)")
    for e, a, c in zip(eps, acc, cov):  # accuracies crowd near 1: print them
        if np.isfinite(a):
            ax.annotate(f"{a:.4f}", (e, a), textcoords="offset points", xytext=(0, -14),
                        ha="center", fontsize="x-small")
        ax.annotate(f"{c:.3f}", (e, c), textcoords="offset points",
                    xytext=(6, 4), fontsize="x-small")
    ax.set_xlabel(r"$\epsilon$")
    ax.set_ylabel("share of test samples")
    ax.set_ylim(0.0, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return ax
