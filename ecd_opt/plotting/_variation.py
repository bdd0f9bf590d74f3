"""Figures of the gamma / second-variation analysis.

Notation
--------
``det h(t)`` the determinant of the Jacobi matrix solution (zero at a
conjugate point); ``omega`` the spin rate of link 2 [rad/s] of the
``gamma_12`` witness and ``avg(E2)/avg(E1)`` its ratio.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

__all__ = ["plot_det_h", "plot_witness", "plot_gamma_starts"]


def _axes(ax: Any) -> Any:
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    return ax


def plot_det_h(t: ArrayLike, det_sign: ArrayLike, log_abs_det: ArrayLike, *,
               conjugate_point: float | None = None, verdict: str = "",
               ax: Any = None) -> Any:
    """``det h(t)`` over the horizon, conjugate point marked.

    The curve is ``sign(det h) log10(1 + |det h|)``: zero exactly where
    ``det h`` is, readable over the exponential growth of the sinh-like case.
    :meth:`ecd_opt.variation.jacobi.JacobiResult.plot` hands its samples over.

    Parameters
    ----------
    t : array_like (K,)
        Times [s] of the samples.
    det_sign, log_abs_det : array_like (K,)
        ``sign(det h)`` and ``log |det h|`` at those times (finite where
        ``det h`` itself overflows).
    conjugate_point : float, optional
        The first ``t`` where ``det h = 0`` [s].
    verdict : str
        Shown in the title.
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib Axes
    """
    ax = _axes(ax)
    t = np.asarray(t, float)
    # sign(det h) log10(1 + |det h|): monotone in det h, zero exactly at its zeros, and
    # finite even when det h itself overflows (sinh-like growth)
    y = np.asarray(det_sign, float) * np.logaddexp(0.0, np.asarray(log_abs_det, float)) \
        / np.log(10.0)
    ax.plot(t, y, color="C0", label=r"$\mathrm{sign}(\det h)\,\log_{10}(1 + |\det h|)$")
    ax.axhline(0.0, color="0.5", lw=0.8)
    if conjugate_point is not None:
        ax.axvline(conjugate_point, color="C3", ls="--",
                   label=f"conjugate point t = {conjugate_point:.4g} s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\det h$ (signed $\log_{10}(1 + |\cdot|)$)")
    ax.set_title(f"Jacobi test: {verdict}")
    ax.legend(loc="best")
    return ax


def plot_witness(omega: ArrayLike, ratio: ArrayLike, q1_hold: float, ax: Any = None) -> Any:
    """``avg(E2)/avg(E1)`` of the ``gamma_12`` witness against the spin rate (log-log).

    Parameters
    ----------
    omega : array_like (K,)
        Spin rates of link 2 [rad/s].
    ratio : array_like (K,)
        ``avg(E2)/avg(E1)`` of each witness motion [-].
    q1_hold : float
        The angle link 1 is held at [rad].
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib Axes
    """
    ax = _axes(ax)
    omega, ratio = np.asarray(omega, float), np.asarray(ratio, float)
    order = np.argsort(omega)
    ax.loglog(omega[order], ratio[order], "o-", color="C1")
    ax.set_xlabel(r"spin rate of link 2, $\omega$ [rad/s]")
    ax.set_ylabel(r"$\overline{E}_2 / \overline{E}_1$")
    ax.set_title(rf"$\gamma_{{12}}$ witness (link 1 held at $q_1$ = {q1_hold:.3g} rad)")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_gamma_starts(index: ArrayLike, ratio: ArrayLike, success: ArrayLike, gamma_21: float,
                      ax: Any = None) -> Any:
    """``avg(E1)/avg(E2)`` reached by each start of the gamma multi-start, ``gamma_21`` marked.

    Parameters
    ----------
    index : array_like (K,)
        Start numbers.
    ratio : array_like (K,)
        ``avg(E1)/avg(E2)`` each start reached [-] (NaN: none).
    success : array_like of bool (K,)
        Whether each start converged.
    gamma_21 : float
        The sup [-].
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib Axes
    """
    ax = _axes(ax)
    idx = np.asarray(index, dtype=float)
    ratio = np.asarray(ratio, dtype=float)
    ok = np.asarray(success, dtype=bool)
    ax.plot(idx[ok], ratio[ok], "o", color="C0", label="converged")
    ax.plot(idx[~ok], ratio[~ok], "x", color="C3", label="not converged")
    ax.axhline(gamma_21, color="0.4", ls="--", label=rf"$\gamma_{{21}}$ = {gamma_21:.6g}")
    ax.set_xlabel("start")
    ax.set_ylabel(r"$\overline{E}_1 / \overline{E}_2$")
    ax.set_title(r"$\gamma_{21}$ multi-start")
    ax.legend(loc="best")
    return ax
