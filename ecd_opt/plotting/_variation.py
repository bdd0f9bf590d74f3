"""Figures of the gamma / second-variation analysis.

Notation
--------
``det h(t)`` the determinant of the Jacobi matrix solution (zero at a
conjugate point); ``omega`` the spin rate of link 2 [rad/s] of the
``gamma_12`` witness and ``avg(E2)/avg(E1)`` its ratio.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import matplotlib.pyplot as plt
import numpy as np

if TYPE_CHECKING:
    from ..gamma import GammaResult
    from ..variation.jacobi import JacobiResult
    from ..witness import Gamma12Witness

__all__ = ["plot_det_h", "plot_witness", "plot_gamma_starts"]


def _axes(ax: Any) -> Any:
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    return ax


def plot_det_h(result: JacobiResult, ax: Any = None) -> Any:
    """``det h(t)`` over the horizon, conjugate point marked.

    The curve is ``sign(det h) log10(1 + |det h|)``: zero exactly where
    ``det h`` is, readable over the exponential growth of the sinh-like case.

    Parameters
    ----------
    result : JacobiResult
        From :func:`ecd_opt.variation.jacobi.jacobi_test`.
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib Axes
    """
    ax = _axes(ax)
    t = result.t
    # sign(det h) log10(1 + |det h|): monotone in det h, zero exactly at its zeros, and
    # finite even when det h itself overflows (sinh-like growth)
    y = result.det_sign * np.logaddexp(0.0, result.log_abs_det) / np.log(10.0)
    ax.plot(t, y, color="C0", label=r"$\mathrm{sign}(\det h)\,\log_{10}(1 + |\det h|)$")
    ax.axhline(0.0, color="0.5", lw=0.8)
    if result.conjugate_point is not None:
        ax.axvline(result.conjugate_point, color="C3", ls="--",
                   label=f"conjugate point t = {result.conjugate_point:.4g} s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\det h$ (signed $\log_{10}(1 + |\cdot|)$)")
    ax.set_title(f"Jacobi test: {result.verdict}")
    ax.legend(loc="best")
    return ax


def plot_witness(witness: Gamma12Witness, ax: Any = None) -> Any:
    """``avg(E2)/avg(E1)`` of the ``gamma_12`` witness against the spin rate (log-log).

    Parameters
    ----------
    witness : Gamma12Witness
        From :func:`ecd_opt.witness.gamma12_witness`.
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib Axes
    """
    ax = _axes(ax)
    order = np.argsort(witness.omega)
    ax.loglog(witness.omega[order], witness.ratio[order], "o-", color="C1")
    ax.set_xlabel(r"spin rate of link 2, $\omega$ [rad/s]")
    ax.set_ylabel(r"$\overline{E}_2 / \overline{E}_1$")
    ax.set_title(rf"$\gamma_{{12}}$ witness (link 1 held at $q_1$ = {witness.q1_hold:.3g} rad)")
    ax.grid(True, which="both", alpha=0.3)
    return ax


def plot_gamma_starts(result: GammaResult, ax: Any = None) -> Any:
    """``avg(E1)/avg(E2)`` reached by each start of the gamma multi-start, ``gamma_21`` marked.

    Parameters
    ----------
    result : GammaResult
        From :func:`ecd_opt.gamma.solve_gamma`.
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).

    Returns
    -------
    matplotlib Axes
    """
    ax = _axes(ax)
    idx = np.array([s.index for s in result.starts], dtype=float)
    ratio = np.array([np.nan if s.ratio is None else s.ratio for s in result.starts])
    ok = np.array([s.success for s in result.starts], dtype=bool)
    ax.plot(idx[ok], ratio[ok], "o", color="C0", label="converged")
    ax.plot(idx[~ok], ratio[~ok], "x", color="C3", label="not converged")
    ax.axhline(result.gamma_21, color="0.4", ls="--",
               label=rf"$\gamma_{{21}}$ = {result.gamma_21:.6g}")
    ax.set_xlabel("start")
    ax.set_ylabel(r"$\overline{E}_1 / \overline{E}_2$")
    ax.set_title(r"$\gamma_{21}$ multi-start")
    ax.legend(loc="best")
    return ax
