"""Figures of measured samples: the periodic fit and the torque mismatch.

Notation
--------
``t`` [s] (K,) sample times; ``q`` [rad] (n, K) measured joint angles;
``t_fit`` [s] and ``q_fit`` [rad] (n, M) the fitted Fourier series on a
dense grid; ``residual`` [rad] (n, K) samples minus fit; ``tau`` [N m]
(n, K) measured joint torques and ``tau_model`` [N m] (n, K) the model's
inverse dynamics along the fit at the same times.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ._arm import legend_outside

__all__ = ["plot_sample_fit", "plot_torque_mismatch"]


def plot_sample_fit(t: ArrayLike, q: ArrayLike, t_fit: ArrayLike, q_fit: ArrayLike,
                    residual: ArrayLike, *, T: float | None = None,
                    t0: float | None = None) -> Figure:
    """Samples and fit of each joint (left) and the residual in mrad (right).

    Parameters
    ----------
    t, q : array_like
        The samples (``(K,)`` [s], ``(n, K)`` [rad]).
    t_fit, q_fit : array_like
        The fit on a dense grid (``(M,)`` [s], ``(n, M)`` [rad]).
    residual : array_like (n, K)
        Samples minus fit [rad].
    T : float, optional
        Period [s], in the title.
    t0 : float, optional
        Time of the posture A [s]: cycle starts ``t0 + k T`` are marked.

    Returns
    -------
    matplotlib.figure.Figure
        ``n`` rows of two axes.
    """
    tt, Q = np.asarray(t, float), np.atleast_2d(np.asarray(q, float))
    tf, Qf = np.asarray(t_fit, float), np.atleast_2d(np.asarray(q_fit, float))
    R = np.atleast_2d(np.asarray(residual, float))
    n = Q.shape[0]
    fig, axs = plt.subplots(n, 2, figsize=(11, 2.6 * n + 0.6), sharex=True, squeeze=False,
                            layout="constrained", width_ratios=(3, 2))
    starts: Any = ()
    if T is not None and t0 is not None:
        k0, k1 = np.floor((tt[0] - t0) / T), np.ceil((tt[-1] - t0) / T)
        starts = [t0 + k * T for k in np.arange(k0, k1 + 1) if tt[0] <= t0 + k * T <= tt[-1]]
    for i in range(n):
        ax, ar = axs[i]
        ax.plot(tt, Q[i], ".", ms=2.5, color="0.45", label="samples")
        ax.plot(tf, Qf[i], color="tab:blue", lw=1.2, label="fit")
        for k, s in enumerate(starts):
            ax.axvline(s, color="tab:green", lw=0.6, ls=":",
                       label="posture A (cycle start)" if k == 0 else None)
        ax.set_ylabel(f"q{i + 1} [rad]")
        ar.plot(tt, 1e3 * R[i], ".", ms=2.5, color="tab:red")
        ar.axhline(0.0, color="0.6", lw=0.6)
        rms = float(np.sqrt(np.mean(R[i] ** 2)))
        ar.set_ylabel(f"q{i + 1} residual [mrad]")
        ar.set_title(f"RMS {1e3 * rms:.3g} mrad", fontsize="small")
        if i == 0:
            legend_outside(ax, loc="lower left", bbox_to_anchor=(0.0, 1.02), ncols=3)
    axs[-1, 0].set_xlabel("t [s]")
    axs[-1, 1].set_xlabel("t [s]")
    title = "measured samples and periodic fit"
    fig.suptitle(title if T is None else f"{title} (T = {T:.6g} s)")
    return fig


def plot_torque_mismatch(t: ArrayLike, tau: ArrayLike, tau_model: ArrayLike) -> Figure:
    """Measured joint torques against the model's along the fit, per joint.

    Parameters
    ----------
    t : array_like (K,)
        Sample times [s].
    tau, tau_model : array_like (n, K)
        Measured and model torques [N m].

    Returns
    -------
    matplotlib.figure.Figure
        One axes per joint; the title gives the RMS and the peak difference.
    """
    tt = np.asarray(t, float)
    M, P = np.atleast_2d(np.asarray(tau, float)), np.atleast_2d(np.asarray(tau_model, float))
    n = M.shape[0]
    fig, axs = plt.subplots(n, 1, figsize=(8, 2.6 * n + 0.4), sharex=True, squeeze=False,
                            layout="constrained")
    for i in range(n):
        ax = axs[i, 0]
        d = M[i] - P[i]
        ax.plot(tt, M[i], ".", ms=2.5, color="0.45", label="measured")
        ax.plot(tt, P[i], color="tab:blue", lw=1.2, label="model (inverse dynamics)")
        ax.set_ylabel(f"tau{i + 1} [N m]")
        ax.set_title(f"joint {i + 1}: difference RMS {np.sqrt(np.mean(d**2)):.3g} N m, "
                     f"peak {np.max(np.abs(d)):.3g} N m", fontsize="small")
        legend_outside(ax)
    axs[-1, 0].set_xlabel("t [s]")
    return fig
