"""Measured joint samples: the CSV reader and the periodic Fourier fit.

Notation
--------
``K`` samples ``(t_k, q_k)``: times ``t`` [s], strictly increasing, and the
angles of ``n`` joints ``q`` [rad] (shape ``(n, K)``); optionally measured
joint torques ``tau`` [N m] (``(n, K)``). ``S = t_{K-1} - t_0`` is the span
and ``dt`` the median sample interval: the samples hold ``S + dt`` seconds,
``(S + dt) / T`` cycles of a period ``T``.

The fit is, per joint ``i``,
``q_i(t) = a_i0 + sum_{j=1}^m a_ij cos(j w (t - t0)) + b_ij sin(j w (t - t0))``
with ``w = 2 pi / T`` [rad/s] and ``t0`` the time of the posture A (default:
the first sample), in the coefficient layout of
:class:`~ecd_opt.fourier.FourierTrajectory` (``a_i0..a_im, b_i1..b_im`` per
joint). ``B`` is the posture at ``t0 + t_b``, ``t_b = f T`` with ``f`` the
task's ``tb_fraction``. ``RSS_i`` is joint ``i``'s residual sum of squares.

Method
------
For a period ``T`` the coefficients are the linear least-squares fit. An
unknown period (between ``18 dt`` and ``S + dt``, or in ``period_range``) is
found in three steps: candidates from the spectrum (the samples resampled at
``dt``, each joint scaled by its standard deviation, zero-padded to 8 times
their length; the peaks of the harmonic sum ``H(f) = sum_{j <= 4} P(j f)`` of
the power ``P``, which peaks at a motion's fundamental, and the whole record
``1 / (S + dt)``); each polished by a scan of the least-squares residual of
``m_s = min(4, max_harmonics)`` harmonics around it; then the best candidate
by the criterion below, refined by Gauss-Newton on ``T`` with the
coefficients eliminated (variable projection, Golub & Pereyra 1973, with
Kaufman's Jacobian), to machine precision on exact samples. The number
of harmonics ``m`` (and among the candidates the period) minimises the
Bayesian information criterion (Schwarz 1978)

``BIC(T, m) = K sum_i ln(max(RSS_i / K, floor_i)) + n (2m + 1) ln K``

where ``floor_i = (1e-12 r_i)^2`` with ``r_i`` joint ``i``'s peak-to-peak
range (a residual below it is round-off, not signal), over ``m = 1`` to
``min(max_harmonics, (T / dt - 1) / 2, 64)`` (each period holds at least
``2m + 1`` samples). A period found must leave each joint's residual
within 5% of its standard deviation (:data:`EXPLAINED`), else no period is
said to be found; a period equal to the whole record (the samples hold one
cycle exactly) must leave no more than 3 times (:data:`NOISE_RATIO`) the
noise estimated from the samples' second differences
(``std(q_{k+1} - 2 q_k + q_{k-1}) / sqrt(6)``), else the record does not
close up: it holds less than one cycle.

The samples file (CSV) is read by :func:`read_samples`
(:mod:`ecd_opt.sample_file`); the numerics live in the private
``ecd_opt._harmonic_fit``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _harmonic_fit as hf
from . import _validate as v
from .errors import InputError
from .fourier import FourierTrajectory
from .result import ResultContract
from .sample_file import Samples, parse_samples, read_samples
from .status import SolveStatus

__all__ = ["Samples", "SampleFit", "read_samples", "parse_samples", "fit_samples",
           "EXPLAINED", "ROUND_OFF", "NOISE_RATIO"]

logger = logging.getLogger(__name__)

#: an estimated period must leave each joint's residual RMS within this share of its std
EXPLAINED = 0.05
#: residuals below this share of a joint's range count as round-off in the criterion
ROUND_OFF = 1e-12
#: a period that is the whole record may leave at most this many times the noise estimate
NOISE_RATIO = 3.0
#: harmonics of the period grid search
_SEARCH_HARMONICS = 4


@dataclass(frozen=True, repr=False)
class SampleFit(ResultContract):
    """A periodic Fourier series fitted to samples (notation in the module docstring).

    Attributes
    ----------
    T : float
        Period [s].
    period_estimated : bool
        ``T`` was estimated (else given).
    harmonics : int
        ``m``.
    criterion : str
        How ``m`` was chosen: ``"bic"``, or ``"given"``.
    bic : tuple of (int, float)
        ``(m, BIC)`` of every ``m`` tried at ``T``.
    a, b : ndarray (n, m + 1), (n, m)
        Cosine and sine coefficients [rad], ``a_i0`` first.
    t0 : float
        Time of the posture A on the samples' clock [s].
    tb_fraction : float
        ``t_b / T``.
    residual_rms, residual_max : ndarray (n,)
        RMS and largest absolute residual of each joint at the samples [rad].
    samples : int
        ``K``.
    cycles : float
        ``(S + dt) / T``: cycles the samples hold.
    qA, qB : ndarray (n,)
        The fit's postures at ``t0`` and ``t0 + t_b`` [rad].
    dqA, dqB : ndarray (n,)
        The fit's joint speeds there [rad/s].
    rest_tol : ndarray (n,)
        Speed below which a joint counts as at rest [rad/s]: ``rest_fraction``
        times its peak speed over the cycle.
    at_rest_A, at_rest_B : bool
        Every joint's speed at A (at B) is within ``rest_tol``.
    seconds : float
        Wall time of the fit [s].
    t, q : ndarray
        The samples fitted (not written by :meth:`to_dict`).
    """

    T: float
    period_estimated: bool
    harmonics: int
    criterion: str
    bic: tuple[tuple[int, float], ...]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    t0: float
    tb_fraction: float
    residual_rms: NDArray[np.float64]
    residual_max: NDArray[np.float64]
    samples: int
    cycles: float
    qA: NDArray[np.float64]
    qB: NDArray[np.float64]
    dqA: NDArray[np.float64]
    dqB: NDArray[np.float64]
    rest_tol: NDArray[np.float64]
    at_rest_A: bool
    at_rest_B: bool
    seconds: float = 0.0
    t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0), compare=False)
    q: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)), compare=False)

    _headline: ClassVar[tuple[str, ...]] = ("T", "harmonics", "residual_rms", "cycles",
                                            "at_rest_A", "at_rest_B")
    _json_exclude: ClassVar[tuple[str, ...]] = ("t", "q")
    _json_properties: ClassVar[tuple[str, ...]] = ("c",)

    @property
    def success(self) -> bool:
        """The coefficients and residuals are finite."""
        return bool(np.all(np.isfinite(self.a)) and np.all(np.isfinite(self.b))
                    and np.all(np.isfinite(self.residual_rms)))

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when :attr:`success`, else ``FAILED``."""
        return SolveStatus.SOLVED if self.success else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """How the period and the harmonics were chosen."""
        how = "estimated" if self.period_estimated else "given"
        crit = "by BIC" if self.criterion == "bic" else "given"
        return (f"period {how}, {self.harmonics} harmonics {crit}, {self.samples} samples "
                f"over {self.cycles:.3g} cycles")

    @property
    def stats(self) -> dict[str, Any]:
        """``seconds``, ``samples``, ``cycles``."""
        return {"seconds": self.seconds, "samples": self.samples, "cycles": self.cycles}

    @property
    def joints(self) -> int:
        """``n``."""
        return int(self.a.shape[0])

    @property
    def c(self) -> NDArray[np.float64]:
        """Full coefficients, joint after joint (``a_i0..a_im, b_i1..b_im``) [rad]."""
        return np.concatenate([np.concatenate([self.a[i], self.b[i]])
                               for i in range(self.joints)])

    @property
    def trajectory(self) -> FourierTrajectory:
        """The fit as a :class:`~ecd_opt.fourier.FourierTrajectory` of its ``n`` joints (time
        from ``t0``; padded with zero coefficients to 2 harmonics when ``m = 1``)."""
        n = self.joints
        if not 2 <= n <= v.JOINTS_MAX:
            raise InputError(f"the arm models have 2 to {v.JOINTS_MAX} joints, the samples {n}")
        m = max(self.harmonics, 2)
        a = np.zeros((n, m + 1))
        b = np.zeros((n, m))
        a[:, : self.harmonics + 1] = self.a
        b[:, : self.harmonics] = self.b
        return FourierTrajectory(a=a, b=b, T=self.T)

    def evaluate(self, t: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """The fit's angles [rad], speeds [rad/s] and accelerations [rad/s^2] at times ``t``
        on the samples' clock, each ``(n, len(t))``."""
        return hf.evaluate(self.a, self.b, self.T, np.asarray(t, dtype=float) - self.t0)

    def residuals(self) -> NDArray[np.float64]:
        """Samples minus fit at the samples [rad], ``(n, K)``."""
        return self.q - self.evaluate(self.t)[0]

    def summary(self) -> str:
        """A short human-readable report."""
        n = self.joints
        rms = ", ".join(f"{x:.3g}" for x in self.residual_rms)
        peak = ", ".join(f"{x:.3g}" for x in self.residual_max)

        def state(name: str, q: NDArray[np.float64], dq: NDArray[np.float64],
                  rest: bool) -> str:
            qs = ", ".join(f"{x:.6g}" for x in q)
            ds = ", ".join(f"{x:.3g}" for x in dq)
            return (f"{name} q = ({qs}) rad, dq = ({ds}) rad/s: "
                    f"{'at rest' if rest else 'moving'}")

        how = "estimated" if self.period_estimated else "given"
        crit = "BIC" if self.criterion == "bic" else "given"
        return "\n".join([
            f"fit of {self.samples} samples of {n} joints ({self.cycles:.4g} cycles)",
            f"T                 {self.T:.9g} s ({how})",
            f"harmonics         {self.harmonics} ({crit})",
            f"residual RMS      {rms} rad (per joint)",
            f"residual max      {peak} rad",
            state(f"A (t = {self.t0:.6g} s)", self.qA, self.dqA, self.at_rest_A),
            state(f"B (t_b = {self.tb_fraction * self.T:.6g} s)", self.qB, self.dqB,
                  self.at_rest_B),
        ])

    def plot(self, *, tau: ArrayLike | None = None,
             tau_model: ArrayLike | None = None) -> dict[str, Any]:
        """``fit``: the samples, the fit and the residuals per joint; with ``tau`` and
        ``tau_model`` (``(n, K)`` [N m] at the samples) also ``torque_mismatch``.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
        """
        from .plotting import plot_sample_fit, plot_torque_mismatch

        tt = np.linspace(self.t[0], self.t[-1], max(2000, 4 * self.t.size))
        figs = {"fit": plot_sample_fit(self.t, self.q, tt, self.evaluate(tt)[0],
                                       self.residuals(), T=self.T, t0=self.t0)}
        if tau is not None and tau_model is not None:
            figs["torque_mismatch"] = plot_torque_mismatch(self.t, tau, tau_model)
        return figs


def fit_samples(
    t: ArrayLike,
    q: ArrayLike,
    *,
    T: float | None = None,
    harmonics: int | None = None,
    max_harmonics: int = 20,
    t0: float | None = None,
    tb_fraction: float = 0.5,
    period_range: tuple[float, float] | None = None,
    rest_fraction: float = 0.01,
) -> SampleFit:
    """Fit a periodic Fourier series to samples of one or more cycles (module docstring).

    Parameters
    ----------
    t : array_like (K,)
        Sample times [s], strictly increasing (any spacing).
    q : array_like (n, K)
        Joint angles [rad], one row per joint (a ``(K, n)`` array of columns
        is accepted too).
    T : float, optional
        The period [s]; estimated when absent. The samples must hold at least
        one: ``S + dt >= T``.
    harmonics : int, optional
        ``m``; chosen by BIC when absent.
    max_harmonics : int
        Largest ``m`` the criterion tries (1 to 64).
    t0 : float, optional
        Time of the posture A [s] (default: the first sample).
    tb_fraction : float
        ``t_b / T`` of the posture B, in ``(0, 1)`` (the task's ``tb_fraction``).
    period_range : (float, float), optional
        Periods searched [s] (default from ``(S + dt) / 50`` to ``S + dt``).
    rest_fraction : float
        A joint is at rest where its speed is within this share of its peak
        speed over the cycle.

    Returns
    -------
    SampleFit

    Raises
    ------
    InputError
        Bad arrays (shape, non-finite values, ``t`` not increasing), less
        than one cycle of the given ``T``, too few samples for the harmonics,
        or no period found.
    """
    start = time.perf_counter()
    tt, Q = _arrays(t, q)
    dt = float(np.median(np.diff(tt)))
    span = float(tt[-1] - tt[0] + dt)
    origin = float(tt[0]) if t0 is None else v.finite("t0", t0)
    f = v.in_open("tb_fraction", tb_fraction, 0.0, 1.0)
    rest = v.in_closed("rest_fraction", rest_fraction, 0.0, 1.0)
    m_cap = v.integer("max_harmonics", max_harmonics, 1, 64)
    m_fixed = None if harmonics is None else v.integer("harmonics", harmonics, 1, 64)
    tau = tt - origin
    w = 1.0 / (np.var(Q, axis=1) + 1e-300)  # joints weighed by their variance
    floor = (ROUND_OFF * np.maximum(np.ptp(Q, axis=1), 1e-12)) ** 2
    lo, hi = (0.0, math.inf) if T is not None else _period_range(period_range, span, dt)
    if T is not None:
        T_fit = v.period("T", T)
        if span < T_fit * (1 - 1e-9):
            raise InputError(
                f"samples: they span {span:.6g} s (t = {tt[0]:.6g} .. {tt[-1]:.6g} s and one "
                f"sample interval), less than one cycle of T = {T_fit:.6g} s")
        T_best = T_fit
        _, m_best, table = _choose(tau, Q, T_fit, dt, floor, m_fixed, m_cap)
    else:  # the best candidate by BIC, then T refined on every sample until m settles
        m_s = min(_SEARCH_HARMONICS, m_cap)
        scored = [(_choose(tau, Q, T_c, dt, floor, m_fixed, m_cap), T_c)
                  for T_c in hf.candidates(tau, Q, w, lo, hi, m_s, span, dt)]
        (_, m_best, table), T_best = min(scored, key=lambda x: x[0][0])
        for _ in range(4):
            T_best = hf.refine_period(tau, Q, w, m_best, T_best, lo, hi)
            _, m_new, table = _choose(tau, Q, T_best, dt, floor, m_fixed, m_cap)
            if m_new == m_best:
                break
            m_best = m_new
    coef, rss = hf.fit(tau, Q, m_best, T_best)
    a, b = coef[:, : m_best + 1], coef[:, m_best + 1:]
    res = Q - hf.evaluate(a, b, T_best, tau)[0]
    rms = np.sqrt(np.mean(res**2, axis=1))
    if T is None:
        _check_estimate(Q, rms, T_best, lo, hi)
    return _make_fit(a, b, T_best, T is None, m_best, "given" if m_fixed else "bic", table,
                     origin, f, res, span, tt, Q, rest, time.perf_counter() - start)


def _choose(tau: NDArray[np.float64], Q: NDArray[np.float64], T: float, dt: float,
            floor: NDArray[np.float64], m_fixed: int | None, m_cap: int
            ) -> tuple[float, int, list[tuple[int, float]]]:
    """The harmonics at period ``T``: ``(BIC, m, table of (m, BIC))``, ``m`` given or best."""
    ms = ([m_fixed] if m_fixed is not None
          else range(1, hf.max_harmonics(T, dt, tau.size, m_cap) + 1))
    table = hf.bic_table(tau, Q, T, dt, floor, ms)
    bic, m = min((b, m) for m, b in table)
    return bic, m, table


def _check_estimate(Q: NDArray[np.float64], rms: NDArray[np.float64], T: float, lo: float,
                    hi: float) -> None:
    """An estimated period must explain the motion (:data:`EXPLAINED`); one at the top of
    the range (the record is one cycle) must leave no more than the noise (:data:`NOISE_RATIO`
    times the estimate from second differences), else the record does not close up."""
    std = np.std(Q, axis=1)
    eps = ROUND_OFF * np.ptp(Q, axis=1)
    bad = np.flatnonzero(rms > EXPLAINED * std + eps)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"samples: no period found between {lo:.4g} and {hi:.4g} s (the best, "
            f"T = {T:.6g} s, leaves a residual of {rms[i] / std[i]:.0%} of q{i + 1}'s "
            f"spread): the samples may hold less than one cycle; give the period")
    if T < hi * (1 - 1e-6):
        return
    noise = np.std(np.diff(Q, 2, axis=1), axis=1) / math.sqrt(6.0)
    bad = np.flatnonzero(rms > NOISE_RATIO * noise + eps)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"samples: the best period is the whole record, T = {T:.6g} s, but the record does "
            f"not close up (the fit of q{i + 1} leaves {rms[i]:.3g} rad, the noise is about "
            f"{noise[i]:.2g} rad): the samples hold less than one cycle, or give the period")


def _make_fit(a: NDArray[np.float64], b: NDArray[np.float64], T: float, estimated: bool,
              m: int, criterion: str, table: list[tuple[int, float]], t0: float, f: float,
              res: NDArray[np.float64], span: float, t: NDArray[np.float64],
              Q: NDArray[np.float64], rest: float, seconds: float) -> SampleFit:
    qs, dqs, _ = hf.evaluate(a, b, T, np.array([0.0, f * T]))
    grid = np.linspace(0.0, T, max(64 * m, 256), endpoint=False)
    peak = np.max(np.abs(hf.evaluate(a, b, T, grid)[1]), axis=1)
    tol = rest * peak
    fit = SampleFit(
        T=float(T), period_estimated=estimated, harmonics=m, criterion=criterion,
        bic=tuple(table), a=a, b=b, t0=t0, tb_fraction=f,
        residual_rms=np.sqrt(np.mean(res**2, axis=1)), residual_max=np.max(np.abs(res), axis=1),
        samples=int(t.size), cycles=span / T, qA=qs[:, 0], qB=qs[:, 1], dqA=dqs[:, 0],
        dqB=dqs[:, 1], rest_tol=tol, at_rest_A=bool(np.all(np.abs(dqs[:, 0]) <= tol)),
        at_rest_B=bool(np.all(np.abs(dqs[:, 1]) <= tol)), seconds=seconds, t=t, q=Q)
    logger.debug("samples: %s", fit.message)
    return fit


def _arrays(t: ArrayLike, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 4:
        raise InputError(f"t must be a 1-d array of at least 4 times, got shape {tt.shape}")
    Q = np.asarray(q, dtype=float)
    if Q.ndim == 1:
        Q = Q[None, :]
    if Q.ndim != 2 or tt.size not in Q.shape:
        raise InputError(f"q must have shape (joints, {tt.size}), got {Q.shape}")
    if Q.shape[1] != tt.size:
        Q = Q.T
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(Q))):
        raise InputError("t and q must contain only finite numbers")
    bad = np.flatnonzero(np.diff(tt) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(f"t must increase strictly: t[{k}] = {float(tt[k])!r} s after "
                         f"t[{k - 1}] = {float(tt[k - 1])!r} s")
    return tt, np.ascontiguousarray(Q)


def _period_range(period_range: tuple[float, float] | None, span: float,
                  dt: float) -> tuple[float, float]:
    """The periods searched [s]: ``period_range``, else ``18 dt`` to ``S + dt``."""
    if period_range is None:
        return min(2 * (2 * _SEARCH_HARMONICS + 1) * dt, span), span
    lo, hi = v.vector("period_range", period_range, 2)
    lo, hi = v.period("period_range[0]", lo), v.period("period_range[1]", hi)
    if not lo < hi:
        raise InputError(f"period_range must be (lo, hi) with lo < hi, got ({lo}, {hi})")
    if lo > span * (1 + 1e-9):
        raise InputError(f"samples: they span {span:.6g} s, less than one cycle of the "
                         f"shortest period searched ({lo:.6g} s)")
    return lo, min(hi, span)
