"""Time symmetry of a cyclic motion about the time ``t_b`` of the end point ``B``.

Notation
--------
``q_i(t) = a_i0 + sum_j a_ij cos(j w t) + b_ij sin(j w t)`` (:mod:`ecd_opt.fourier`),
``t_b = f T`` and ``theta_b = 2 pi f``. About ``t_b`` each joint splits into an
even and an odd part in ``s = t - t_b``::

    q_i(t_b + s) = a_i0 + sum_j e_ij cos(j w s) + o_ij sin(j w s),
    e_ij = a_ij cos(j theta_b) + b_ij sin(j theta_b),
    o_ij = b_ij cos(j theta_b) - a_ij sin(j theta_b).

The motion is *time-symmetric* about ``t_b``, ``q(t_b - s) = q(t_b + s)`` for
all ``s`` (for ``f = 1/2``: ``q(T - t) = q(t)``), exactly when every odd
coefficient ``o_ij`` vanishes (for ``f = 1/2``: every ``b_ij``). Its
*asymmetry* is the largest over the joints of the odd part's share of the
varying motion, ``sqrt(sum_j o_ij^2 / sum_j (e_ij^2 + o_ij^2))`` [-]; a cycle
counts as time-symmetric when it is at most :data:`SYMMETRY_RTOL`.

The theorem behind it: along a time-symmetric cycle ``q'`` is odd and
``q''`` even about ``t_b``, so the rigid torque ``tau = M(q) q'' + C(q, q') q'
+ G(q) - J(q)^T F`` is even (``C(q, q') q'`` is quadratic in ``q'``), and so
is a parallel spring's torque ``k (q - q0)``; every joint power ``tau_k q_k'``
is then odd and its cycle average vanishes. Hence every interface average
``avg phi_{i,i+1} = -avg sum_{k<=i} tau_k q_k'`` is exactly zero (for two
links: ``phi12_avg = 0``): such a motion meets the ECD class bound
``phi12_avg >= 0`` with equality *by symmetry*, not because the bound shapes
the optimum. (Joint friction ``b q'`` is odd; it is booked to the drive, not
to the links, and does not enter ``phi``.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from .errors import InputError

__all__ = ["TimeSymmetry", "time_symmetry", "symmetrized", "SYMMETRY_RTOL"]

#: largest asymmetry [-] of a cycle that counts as time-symmetric: an odd part of 1e-5 of
#: the motion moves an interface average by about that share of the joint powers' scale
SYMMETRY_RTOL = 1e-5


@dataclass(frozen=True)
class TimeSymmetry:
    """How far a cycle is from time symmetry about ``t_b`` (see the module notes).

    Attributes
    ----------
    asymmetry : float
        Largest over the joints of the odd part's share of the varying motion [-].
    per_joint : tuple of float
        That share per joint [-].
    odd_amplitude : float
        Largest RMS of a joint's odd part [rad].
    symmetric : bool
        ``asymmetry <= rtol``.
    rtol : float
        The tolerance used.
    """

    asymmetry: float
    per_joint: tuple[float, ...]
    odd_amplitude: float
    symmetric: bool
    rtol: float


def _split(c: ArrayLike, harmonics: int, tb_fraction: float
           ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(a0, e, o)`` per joint: rows of the constant, even and odd coefficients."""
    m = v.integer("harmonics", harmonics, 1, 64)
    f = v.in_closed("tb_fraction", tb_fraction, 0.0, 1.0)
    c = np.asarray(c, dtype=float).ravel()
    n_joint = 2 * m + 1
    if c.size == 0 or c.size % n_joint:
        raise InputError(f"c: {c.size} coefficients are not a whole number of joints of "
                         f"2 m + 1 = {n_joint} (m = {m} harmonics)")
    rows = c.reshape(-1, n_joint)
    a0, a, b = rows[:, 0], rows[:, 1:m + 1], rows[:, m + 1:]
    j = np.arange(1, m + 1)
    cs, sn = np.cos(2 * np.pi * f * j), np.sin(2 * np.pi * f * j)
    return a0, a * cs + b * sn, b * cs - a * sn


def time_symmetry(c: ArrayLike, harmonics: int, tb_fraction: float = 0.5, *,
                  rtol: float = SYMMETRY_RTOL) -> TimeSymmetry:
    """The asymmetry of the cycle ``c`` about ``t_b = tb_fraction T``.

    Parameters
    ----------
    c : array_like
        Full Fourier coefficients [rad], joint after joint
        (``(a_i0, a_i1..a_im, b_i1..b_im)`` each).
    harmonics : int
        ``m``.
    tb_fraction : float
        ``t_b / T`` in ``[0, 1]``.
    rtol : float
        Largest asymmetry that counts as symmetric (default :data:`SYMMETRY_RTOL`).

    Returns
    -------
    TimeSymmetry
    """
    _, e, o = _split(c, harmonics, tb_fraction)
    odd = np.sum(o**2, axis=1)
    total = odd + np.sum(e**2, axis=1)
    share = np.sqrt(np.divide(odd, total, out=np.zeros_like(odd), where=total > 0))
    asym = float(np.max(share))
    tol = v.nonnegative("rtol", rtol, 1.0)
    return TimeSymmetry(asymmetry=asym, per_joint=tuple(float(x) for x in share),
                        odd_amplitude=float(np.sqrt(np.max(odd) / 2.0)),
                        symmetric=asym <= tol, rtol=tol)


def symmetrized(c: ArrayLike, harmonics: int, tb_fraction: float = 0.5) -> NDArray[np.float64]:
    """The coefficients of the cycle's even part about ``t_b`` (its odd part removed).

    The result is time-symmetric about ``t_b``; it keeps ``q(t_b)`` and, where the
    cycle is at rest at ``t_b``, its rest there.
    """
    a0, e, _ = _split(c, harmonics, tb_fraction)
    m = e.shape[1]
    j = np.arange(1, m + 1)
    theta = 2 * np.pi * tb_fraction * j
    a = e * np.cos(theta)  # e cos(j w (t - t_b)) = e cos(j theta_b) cos(j w t) + ...
    b = e * np.sin(theta)
    return np.concatenate([a0[:, None], a, b], axis=1).ravel()
