"""Fourier-series joint trajectories and the exact elimination of the task.

Notation
--------
``q_i(t) = a_i0 + sum_{j=1}^m a_ij cos(j w t) + b_ij sin(j w t)`` with
``w = 2 pi / T`` [rad/s] and phase ``theta = w t``. The coefficients of one
joint are laid out ``(a_i0, a_i1..a_im, b_i1..b_im)`` (``2m + 1`` numbers);
the full vector ``c`` stacks joint 1, joint 2, ... joint ``n`` (``n (2m + 1)``
numbers; ``n = 2`` for the two-link arm, 2 to 6 for a chain).

The ``4 n`` boundary constraints ``q(0) = qA``, ``dq(0) = 0``,
``q(t_b) = qB``, ``dq(t_b) = 0`` with ``t_b = f T`` are linear in ``c`` and,
written in the phase, independent of ``T``. They are eliminated exactly as an
affine map ``c = S (qA, qB) + N_s z`` with ``z`` the free coefficients
(``n (2m + 1) - 4 n`` numbers). The dependent coefficients are
``(a_i0, a_i1, b_i1, b_i2)``, which for ``f = 1/2`` gives the closed form of
``docs/conventions.md`` section 5 (``z_i = (a_i2..a_im, b_i3..b_im)``); at fractions
where that choice is singular (``f = 1/4, 3/4``) a pivoted QR picks another.
The paper's feature vector is ``X = (z, T)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from ._repr import RoundedRepr
from .errors import InputError

__all__ = ["FourierBasis", "BoundaryMap", "FourierTrajectory", "JOINTS_MAX"]

_COND_MAX = 1e8


#: joints of a chain: 2 (the two-link arm) to 6
JOINTS_MAX = 6


@dataclass(frozen=True)
class FourierBasis:
    """The real Fourier basis with ``harmonics`` harmonics (m >= 2) of ``joints`` joints."""

    harmonics: int = 4
    joints: int = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, "harmonics", v.integer("fourier.harmonics", self.harmonics, 2, 64))
        object.__setattr__(self, "joints", v.integer("joints", self.joints, 2, JOINTS_MAX))

    @property
    def n_joint(self) -> int:
        """Coefficients per joint, ``2m + 1``."""
        return 2 * self.harmonics + 1

    @property
    def n_coeffs(self) -> int:
        """Coefficients of all joints, ``n (2m + 1)``."""
        return self.joints * self.n_joint

    def names(self) -> list[str]:
        """Coefficient names in layout order (``a10 .. a1m, b11 .. b1m, a20 ..``)."""
        m = self.harmonics
        out: list[str] = []
        for i in range(1, self.joints + 1):
            out += [f"a{i}{j}" for j in range(m + 1)] + [f"b{i}{j}" for j in range(1, m + 1)]
        return out

    def rows(self, theta: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Basis rows at phases ``theta``: position and first two phase derivatives.

        Returns three arrays of shape ``(len(theta), 2m + 1)``: ``B0`` with
        ``q = B0 c_i``, ``B1`` with ``dq/dtheta = B1 c_i`` and ``B2`` with
        ``d^2q/dtheta^2 = B2 c_i``.
        """
        th = np.atleast_1d(np.asarray(theta, dtype=float))[:, None]
        j = np.arange(1, self.harmonics + 1)[None, :]
        c, s = np.cos(j * th), np.sin(j * th)
        one, zero = np.ones_like(th), np.zeros_like(th)
        B0 = np.hstack([one, c, s])
        B1 = np.hstack([zero, -j * s, j * c])
        B2 = np.hstack([zero, -(j**2) * c, -(j**2) * s])
        return B0, B1, B2

    def nodes(self, points: int) -> tuple[NDArray[np.float64], ...]:
        """Phases ``2 pi k / N`` and the basis rows there (see :meth:`rows`)."""
        theta = 2.0 * np.pi * np.arange(points) / points
        return (theta, *self.rows(theta))


@dataclass(frozen=True)
class BoundaryMap:
    """Exact elimination of the ``4 n`` boundary constraints: ``c = S qAB + N_s z``.

    Parameters
    ----------
    basis : FourierBasis
        The trajectory basis.
    tb_fraction : float
        ``t_b / T`` in ``(0, 1)``.

    Attributes
    ----------
    S : ndarray, shape (n_coeffs, 2 n)
        Maps ``qAB = (qA1 .. qAn, qB1 .. qBn)`` to the particular coefficients.
    Ns : ndarray, shape (n_coeffs, n_free)
        Selects the free coefficients into ``c``; columns are unit vectors
        of the free indices corrected by the dependent ones.
    free_index : tuple of int
        Positions in ``c`` of the free coefficients ``z``.
    """

    basis: FourierBasis = field(default_factory=FourierBasis)
    tb_fraction: float = 0.5
    S: NDArray[np.float64] = field(init=False, repr=False)
    Ns: NDArray[np.float64] = field(init=False, repr=False)
    A_eq: NDArray[np.float64] = field(init=False, repr=False)
    free_index: tuple[int, ...] = field(init=False)

    def __post_init__(self) -> None:
        f = v.in_open("task.tb_fraction", self.tb_fraction, 0.0, 1.0)
        object.__setattr__(self, "tb_fraction", f)
        nj, m = self.basis.n_joint, self.basis.harmonics
        B0a, B1a, _ = self.basis.rows([0.0])
        B0b, B1b, _ = self.basis.rows([2.0 * np.pi * f])
        Aj = np.vstack([B0a, B1a, B0b, B1b])  # rows: q(0), dq(0), q(tb), dq(tb)
        preferred = [0, 1, m + 1, m + 2]  # a0, a1, b1, b2
        if np.linalg.cond(Aj[:, preferred]) < _COND_MAX:
            dep = preferred
        else:
            _, _, piv = scipy.linalg.qr(Aj, pivoting=True)
            dep = sorted(int(i) for i in piv[:4])
            if np.linalg.cond(Aj[:, dep]) >= _COND_MAX:  # pragma: no cover - Aj has rank 4
                raise InputError(f"task.tb_fraction = {f} gives singular boundary constraints")
        free = [i for i in range(nj) if i not in dep]
        inv = np.linalg.inv(Aj[:, dep])
        # per joint: c_dep = inv (d - Aj_free c_free), d = (qA, 0, qB, 0)
        Sj = np.zeros((nj, 2))
        Sj[dep, :] = inv[:, [0, 2]]
        Nj = np.zeros((nj, len(free)))
        Nj[free, :] = np.eye(len(free))
        Nj[dep, :] = -inv @ Aj[:, free]
        joints = self.basis.joints
        n, nf = self.basis.n_coeffs, joints * len(free)
        S = np.zeros((n, 2 * joints))
        Ns = np.zeros((n, nf))
        A_eq = np.zeros((4 * joints, n))
        for i in range(joints):
            rows = slice(i * nj, (i + 1) * nj)
            S[rows, [i, joints + i]] = Sj
            Ns[rows, i * len(free) : (i + 1) * len(free)] = Nj
            A_eq[4 * i : 4 * i + 4, rows] = Aj
        object.__setattr__(self, "S", S)
        object.__setattr__(self, "Ns", Ns)
        object.__setattr__(self, "A_eq", A_eq)
        object.__setattr__(self, "free_index",
                           tuple(i * nj + k for i in range(joints) for k in free))

    @property
    def joints(self) -> int:
        """Number of joints ``n``."""
        return self.basis.joints

    @property
    def n_free(self) -> int:
        """Number of free coefficients, ``n (2m + 1) - 4 n``."""
        return len(self.free_index)

    @property
    def n_features(self) -> int:
        """Length of the paper's feature vector ``X = (z, T)``."""
        return self.n_free + 1

    def free_names(self) -> list[str]:
        """Names of the free coefficients, in the order of ``z``."""
        names = self.basis.names()
        return [names[i] for i in self.free_index]

    def free_harmonics(self) -> NDArray[np.int64]:
        """Harmonic (1 to ``m``) of each free coefficient, in the order of ``z``."""
        m, nj = self.basis.harmonics, self.basis.n_joint
        k = np.asarray(self.free_index) % nj  # a_0, a_1..a_m, b_1..b_m within a joint
        return np.where(k <= m, k, k - m).astype(np.int64)

    def coefficients(self, z: ArrayLike, qA: ArrayLike, qB: ArrayLike) -> NDArray[np.float64]:
        """Full coefficients ``c`` from free ones ``z`` (last axis) and the end points."""
        z = np.asarray(z, dtype=float)
        if z.shape[-1] != self.n_free:
            raise InputError(f"z must have {self.n_free} entries, got {z.shape[-1]}")
        qab = np.concatenate([np.asarray(qA, float), np.asarray(qB, float)])
        return z @ self.Ns.T + self.S @ qab

    def free(self, c: ArrayLike) -> NDArray[np.float64]:
        """Free coefficients ``z`` of a full coefficient vector (last axis)."""
        return np.asarray(c, dtype=float)[..., list(self.free_index)]

    def residual(self, c: ArrayLike, qA: ArrayLike, qB: ArrayLike) -> NDArray[np.float64]:
        """Residual of the ``4 n`` boundary constraints, phase-form (``dq`` as ``dq/dtheta``)."""
        a, b = np.asarray(qA, dtype=float), np.asarray(qB, dtype=float)
        d = np.array([x for i in range(self.joints) for x in (a[i], 0.0, b[i], 0.0)])
        return self.A_eq @ np.asarray(c, dtype=float) - d

    def features(self, z: ArrayLike, T: float) -> NDArray[np.float64]:
        """The paper's feature vector ``X = (z, T)``."""
        return np.append(np.asarray(z, dtype=float), float(T))

    def split_features(self, X: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Split ``X`` (last axis ``n_features``) into ``z`` and ``T``."""
        X = np.asarray(X, dtype=float)
        if X.shape[-1] != self.n_features:
            raise InputError(f"X must have {self.n_features} features, got {X.shape[-1]}")
        return X[..., :-1], X[..., -1]


@dataclass(frozen=True, repr=False)
class FourierTrajectory(RoundedRepr):
    """A periodic joint trajectory given by full Fourier coefficients.

    Parameters
    ----------
    a : array, shape (n, m + 1)
        Cosine coefficients ``a_ij`` [rad], ``a_i0`` first, one row per joint
        (``n = 2`` to 6).
    b : array, shape (n, m)
        Sine coefficients ``b_ij`` [rad], ``b_i1`` first.
    T : float
        Period [s], > 0.
    """

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    T: float

    def __post_init__(self) -> None:
        a = np.asarray(self.a, dtype=float) if _is_numeric(self.a) else None
        if (a is None or a.ndim != 2 or not 2 <= a.shape[0] <= JOINTS_MAX
                or a.shape[1] < 3):
            raise InputError(f"a must be 2 to {JOINTS_MAX} rows (one per joint) of m + 1 "
                             "finite numbers (m >= 2 harmonics)")
        n, m = a.shape[0], a.shape[1] - 1
        object.__setattr__(self, "a", v.array("a", a, (n, m + 1)))
        object.__setattr__(self, "b", v.array("b", self.b, (n, m)))
        object.__setattr__(self, "T", v.positive("T", self.T))

    @property
    def harmonics(self) -> int:
        """Number of harmonics ``m``."""
        return self.b.shape[1]

    @property
    def joints(self) -> int:
        """Number of joints ``n``."""
        return self.a.shape[0]

    @property
    def basis(self) -> FourierBasis:
        """The matching :class:`FourierBasis`."""
        return FourierBasis(self.harmonics, self.joints)

    @property
    def c(self) -> NDArray[np.float64]:
        """Full coefficient vector in the layout of the module docstring."""
        return np.concatenate([np.concatenate([self.a[i], self.b[i]])
                               for i in range(self.joints)])

    @classmethod
    def from_coefficients(cls, c: ArrayLike, T: float, joints: int = 2) -> FourierTrajectory:
        """Build from a full coefficient vector ``c`` of ``joints`` joints."""
        c = np.asarray(c, dtype=float)
        n = v.integer("joints", joints, 2, JOINTS_MAX)
        if c.ndim != 1 or c.size % n or (c.size // n) % 2 == 0 or c.size < 5 * n:
            raise InputError(f"c must have {n} (2m + 1) entries with m >= 2, got {c.size}")
        nj = c.size // n
        m = (nj - 1) // 2
        cj = c.reshape(n, nj)
        return cls(a=cj[:, : m + 1], b=cj[:, m + 1 :], T=T)

    @classmethod
    def from_free(
        cls, bmap: BoundaryMap, z: ArrayLike, T: float, qA: ArrayLike, qB: ArrayLike
    ) -> FourierTrajectory:
        """Build from free coefficients ``z`` through a :class:`BoundaryMap`."""
        return cls.from_coefficients(bmap.coefficients(z, qA, qB), T, bmap.joints)

    def evaluate(self, t: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Joint angles, velocities, accelerations at times ``t`` [s], each ``(n, len(t))``."""
        w = 2.0 * np.pi / self.T
        B0, B1, B2 = self.basis.rows(w * np.atleast_1d(np.asarray(t, dtype=float)))
        cj = self.c.reshape(self.joints, -1)
        return (B0 @ cj.T).T, w * (B1 @ cj.T).T, w**2 * (B2 @ cj.T).T

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict ``{"T", "a", "b"}``."""
        return {"T": self.T, "a": self.a.tolist(), "b": self.b.tolist()}


def _is_numeric(x: Any) -> bool:
    try:
        np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return False
    return True
