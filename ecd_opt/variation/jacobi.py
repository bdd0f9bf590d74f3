"""Jacobi's sufficient condition: conjugate points of ``-(P h')' + Q h = 0``.

Notation
--------
``t`` time [s] on ``[a, b]``; ``P(t), Q(t)`` the ``n x n`` coefficients of the
second variation (:mod:`ecd_opt.variation.second_variation`), optionally with the cross term
``R(t)``: the Jacobi system is then ``(P h' + R^T h)' = R h' + Q h`` (with
``R = 0`` it is ``-(P h')' + Q h = 0``). ``h(t)`` is the ``n x n`` matrix
solution with ``h(a) = 0``, ``h'(a) = I``; a *conjugate point* is a
``t > a`` with ``det h(t) = 0``.

The system is integrated in canonical first-order form ``h' = P^-1 (y -
R^T h)``, ``y' = R h' + Q h`` (``y = P h' + R^T h``, no derivative of ``P``
needed) with :func:`scipy.integrate.solve_ivp` and an event on
``det h / (t - a)^n`` (its ``n``-th root, keeping the sign, so that the
root finder resolves zeros of any multiplicity), which is ``det h'(a) = 1``
at ``a`` and changes sign at conjugate points of odd multiplicity. A
conjugate point of even multiplicity (``P = I``, ``Q = -I`` in two
dimensions: ``det h = sin(t)^2``) keeps the sign; it is found as a zero of
the scale-free ``sigma_min(h) / sigma_max([h; y])`` (an interior local
minimum on a grid of the dense solution, zoomed into and refined by
golden-section search, below 1e-7); so are two simple zeros closer than
one integrator step.

Every ``segment`` [s] the pair ``(h, y)`` is right-multiplied by
``R_qr^-1`` from a QR factorisation of ``[h; y]`` with positive diagonal:
zeros and the sign of ``det h`` are kept, overflow of the sinh-like
solutions is not; ``log|det h|`` is accumulated.

Closed form for constant ``P``, ``Q`` (``R = 0``): with ``P^-1 Q = V diag(l)
V^-1``, ``h(t) = V diag(s_k(t - a)) V^-1`` where ``s_k(t) = sinh(sqrt(l_k)
t) / sqrt(l_k)``, so ``det h = prod_k s_k``, and the first conjugate point
is ``a + pi / sqrt(-l)`` for the most negative real eigenvalue ``l < 0``
(none if there is none).

Verdict (Jacobi's sufficient condition): ``weak minimum`` if ``P`` is
positive definite along the extremal and ``(a, b]`` holds no conjugate point;
``weak maximum`` likewise with ``P`` negative definite; ``not a minimum`` /
``not a maximum`` when a conjugate point lies in ``(a, b)`` (Jacobi's
necessary condition fails); ``neither`` when ``P`` is indefinite (Legendre's
condition fails); ``inconclusive`` when ``P`` is singular somewhere.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike, NDArray

from .. import _validate as v
from ..errors import InputError
from ..result import ResultContract, raise_or_warn
from ..status import SolveStatus

__all__ = ["JacobiResult", "ClosedFormJacobi", "jacobi_test", "closed_form_jacobi"]

Coefficient = ArrayLike | Callable[[float], ArrayLike]

#: relative eigenvalue size treated as zero (definiteness of P)
_SINGULAR = 1e-10
#: grid points per segment on which a zero of det h without sign change is searched
_TOUCH_GRID = 129
#: only grid minima of sigma_min(h) / sigma_max([h; y]) below this are refined
_TOUCH_SCREEN = 0.05
#: finer grids around the first such minimum (to separate close zeros)
_TOUCH_ZOOM = 2
#: golden-section tolerance, relative to max(1, t) [s]
_TOUCH_XTOL = 1e-12
#: a refined minimum below this is a conjugate point (the integrator's error is ~1e-10)
_TOUCH_TOL = 1e-7
#: a touching zero this close (relative) to the sign-change event is the same point
_TOUCH_SAME = 1e-9


@dataclass(frozen=True)
class ClosedFormJacobi:
    """Closed-form answer for constant ``P``, ``Q``.

    Attributes
    ----------
    eigenvalues : ndarray
        Eigenvalues ``l_k`` of ``P^-1 Q`` [1/s^2] (complex when ``P`` is
        indefinite).
    conjugate_point : float or None
        First ``t > a`` with ``det h = 0`` [s], ``a + pi / sqrt(-l_min)``, or
        ``None`` when ``P^-1 Q`` has no negative real eigenvalue.
    a : float
        Start of the interval [s].
    """

    eigenvalues: NDArray[Any]
    conjugate_point: float | None
    a: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (complex eigenvalues as ``[re, im]`` pairs)."""
        return {"eigenvalues": _eig_json(self.eigenvalues),
                "conjugate_point": self.conjugate_point, "a": self.a}

    def det_h(self, t: ArrayLike) -> NDArray[np.float64]:
        """``det h(t) = prod_k s_k(t - a)`` (real part)."""
        tau = np.asarray(t, dtype=float) - self.a
        out = np.ones_like(tau, dtype=complex)
        for lam in self.eigenvalues:
            mu = np.sqrt(complex(lam))
            out = out * (tau if abs(mu) < 1e-14 else np.sinh(mu * tau) / mu)
        return np.real(out)


@dataclass(frozen=True, repr=False)
class JacobiResult(ResultContract):
    """Outcome of the Jacobi test on ``[a, b]``.

    Attributes
    ----------
    success : bool
        The integrator reached ``b`` or the conjugate point (``status``
        ``SOLVED``, else ``FAILED``).
    message : str
        The integrator's own message.
    a, b : float
        The interval [s].
    conjugate_point : float or None
        First ``t`` in ``(a, b]`` with ``det h(t) = 0`` [s], or ``None``.
    P_definiteness : {"positive definite", "negative definite", "indefinite", "singular"}
        Of ``P`` along the extremal (at every sampled time).
    P_min_eigenvalue, P_max_eigenvalue : float
        Extreme eigenvalues of ``P`` over the samples.
    verdict : str
        See the module docstring.
    t : ndarray
        Sample times [s].
    det_sign : ndarray
        Sign of ``det h(t)`` (0 at ``a`` and at a conjugate point, which is
        the last sample when found).
    log_abs_det : ndarray
        ``log |det h(t)|`` (``-inf`` where ``det h = 0``).
    closed_form : ClosedFormJacobi or None
        For constant coefficients without ``R``.
    closed_form_agrees : bool or None
        Integrated and closed-form conjugate points agree (both ``None`` or
        within ``rtol``), when a closed form exists.
    """

    success: bool
    message: str
    a: float
    b: float
    conjugate_point: float | None
    P_definiteness: str
    P_min_eigenvalue: float
    P_max_eigenvalue: float
    verdict: str
    t: NDArray[np.float64] = field(repr=False)
    det_sign: NDArray[np.float64] = field(repr=False)
    log_abs_det: NDArray[np.float64] = field(repr=False)
    closed_form: ClosedFormJacobi | None = None
    closed_form_agrees: bool | None = None

    _headline: ClassVar[tuple[str, ...]] = ("a", "b", "conjugate_point", "P_definiteness",
                                            "verdict", "closed_form_agrees")
    _json_exclude: ClassVar[tuple[str, ...]] = ("t", "det_sign", "log_abs_det")

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when the integration reached its end (or the conjugate point)."""
        return SolveStatus.SOLVED if self.success else SolveStatus.FAILED

    @property
    def stats(self) -> dict[str, Any]:
        """``samples`` of ``det h``."""
        return {"samples": int(self.t.size)}

    def plot(self, ax: Any = None) -> Any:
        """``det h(t)``; see :func:`ecd_opt.plotting.plot_det_h`."""
        from ..plotting import plot_det_h

        return plot_det_h(self.t, self.det_sign, self.log_abs_det,
                          conjugate_point=self.conjugate_point, verdict=self.verdict, ax=ax)

    @property
    def det_h(self) -> NDArray[np.float64]:
        """``det h(t)`` (may overflow to ``inf`` for long intervals)."""
        with np.errstate(over="ignore"):
            return self.det_sign * np.exp(self.log_abs_det)

    def summary(self) -> str:
        """Readable report."""
        cp = "none" if self.conjugate_point is None else f"{self.conjugate_point:.9g} s"
        lines = [f"Jacobi test on [{self.a:.6g}, {self.b:.6g}] s: conjugate point {cp}",
                 f"P {self.P_definiteness} (eigenvalues in [{self.P_min_eigenvalue:.6g}, "
                 f"{self.P_max_eigenvalue:.6g}])", f"verdict: {self.verdict}"]
        if self.closed_form is not None:
            cf = self.closed_form.conjugate_point
            lines.append("closed form: conjugate point "
                         f"{'none' if cf is None else f'{cf:.9g} s'}; "
                         f"eigenvalues of P^-1 Q {_eig_json(self.closed_form.eigenvalues)}; "
                         f"agrees: {self.closed_form_agrees}")
        return "\n".join(lines)


def _eig_json(eig: NDArray[Any]) -> list[Any]:
    if np.all(np.abs(np.imag(eig)) < 1e-12 * max(1.0, float(np.max(np.abs(eig))))):
        return [float(x) for x in np.real(eig)]
    return [[float(np.real(x)), float(np.imag(x))] for x in eig]


def closed_form_jacobi(P: ArrayLike, Q: ArrayLike, a: float = 0.0) -> ClosedFormJacobi:
    """Conjugate point of ``-P h'' + Q h = 0`` for constant ``P``, ``Q``.

    Parameters
    ----------
    P, Q : array_like (n, n)
        Constant coefficients of the Jacobi system.
    a : float
        Start of the interval [s].

    Returns
    -------
    ClosedFormJacobi
        Eigenvalues of ``P^-1 Q`` and the first conjugate point (or ``None``).
    """
    Pm, Qm = _square("P", P), _square("Q", Q)
    if Pm.shape != Qm.shape:
        raise InputError(f"P and Q must have the same shape, got {Pm.shape} and {Qm.shape}")
    try:
        A = np.linalg.solve(Pm, Qm)
    except np.linalg.LinAlgError:
        raise InputError("P must be invertible for the Jacobi system") from None
    eig = np.linalg.eigvals(A)
    scale = max(1.0, float(np.max(np.abs(eig))))
    neg = [float(np.real(x)) for x in eig
           if abs(np.imag(x)) <= 1e-12 * scale and np.real(x) < 0]
    cp = None if not neg else float(a) + np.pi / np.sqrt(-min(neg))
    return ClosedFormJacobi(eigenvalues=eig, conjugate_point=cp, a=float(a))


def _square(name: str, M: ArrayLike) -> NDArray[np.float64]:
    arr = np.atleast_2d(np.asarray(M, dtype=float))
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise InputError(f"{name} must be a square matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must contain only finite numbers")
    return arr


def _as_function(name: str, M: Coefficient | None, n: int | None) -> tuple[
        Callable[[float], NDArray[np.float64]], bool]:
    if callable(M):
        f = M

        def call(t: float) -> NDArray[np.float64]:
            return _square(name, f(t))

        return call, False
    if M is None:
        if n is None:  # pragma: no cover - P is never None
            raise InputError(f"{name} is required")
        const = np.zeros((n, n))
    else:
        const = _square(name, M)
    return (lambda t: const), True


def _definiteness(eigs: list[NDArray[np.float64]]) -> tuple[str, float, float]:
    lo = float(min(np.min(e) for e in eigs))
    hi = float(max(np.max(e) for e in eigs))
    scale = max(abs(lo), abs(hi), 1e-300)
    if any(np.min(np.abs(e)) <= _SINGULAR * scale for e in eigs):
        return "singular", lo, hi
    if lo > 0:
        return "positive definite", lo, hi
    if hi < 0:
        return "negative definite", lo, hi
    return "indefinite", lo, hi


def _verdict(definiteness: str, cp: float | None, b: float) -> str:
    if definiteness == "singular":
        return "inconclusive"
    if definiteness == "indefinite":
        return "neither"
    kind = "minimum" if definiteness == "positive definite" else "maximum"
    if cp is None:
        return f"weak {kind}"
    return f"not a {kind}" if cp < b else "inconclusive"


def jacobi_test(
    P: Coefficient,
    Q: Coefficient,
    interval: tuple[float, float] | float,
    *,
    R: Coefficient | None = None,
    segment: float = 1.0,
    samples: int = 401,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    strict: bool = False,
) -> JacobiResult:
    """Integrate the Jacobi system and apply Jacobi's sufficient condition.

    Parameters
    ----------
    P, Q : array (n, n) or callable ``t -> array``
        Coefficients of ``-(P h')' + Q h = 0`` (constant or time-varying).
    interval : (a, b) or float
        The interval [s]; a single number ``T`` means ``(0, T)``. ``b > a``.
    R : array or callable, optional
        Cross term of the canonical form ``(P h' + R^T h)' = R h' + Q h``;
        with ``R`` given, ``Q`` must be ``Q0 = 1/2 F_qq`` (no ``d/dt`` term).
    segment : float
        Renormalisation interval [s], > 0.
    samples : int
        Output samples of ``det h`` on ``[a, b]`` (>= 2).
    rtol, atol : float
        Integrator tolerances.
    strict : bool
        Raise :class:`~ecd_opt.errors.SolverError` instead of warning when
        the integration fails.

    Returns
    -------
    JacobiResult
    """
    a, b = _interval(interval)
    segment = v.positive("segment", segment)
    samples = v.integer("samples", samples, 2, 1_000_000)
    Pf, p_const = _as_function("P", P, None)
    n = Pf(a).shape[0]
    Qf, q_const = _as_function("Q", Q, n)
    Rf, r_const = _as_function("R", R, n)
    if Qf(a).shape != (n, n) or Rf(a).shape != (n, n):
        raise InputError(f"P, Q and R must all be {n} x {n}")
    run = _integrate(Pf, Qf, Rf, n, a, b, segment=segment, samples=samples, rtol=rtol,
                     atol=atol)
    definiteness, lo, hi = _definiteness(run.P_eigs)
    closed, agrees = None, None
    if p_const and q_const and r_const and R is None:
        closed, agrees = _closed_form_check(Pf(a), Qf(a), a, b, run.conjugate_point)
    if not run.success:
        raise_or_warn(f"Jacobi integration failed: {run.message}", strict)
    return JacobiResult(
        success=run.success, message=run.message, a=a, b=b, conjugate_point=run.conjugate_point,
        P_definiteness=definiteness, P_min_eigenvalue=lo, P_max_eigenvalue=hi,
        verdict=_verdict(definiteness, run.conjugate_point, b), t=run.t, det_sign=run.sign,
        log_abs_det=run.logdet, closed_form=closed, closed_form_agrees=agrees,
    )


def _interval(interval: tuple[float, float] | float) -> tuple[float, float]:
    """Step 1: ``(a, b)`` from a pair or a horizon ``T`` (meaning ``(0, T)``)."""
    if np.isscalar(interval):
        return 0.0, v.positive("horizon", interval)
    try:
        a_raw, b_raw = interval  # type: ignore[misc]
    except (TypeError, ValueError):
        raise InputError(f"interval must be (a, b) or a horizon, got {interval!r}") from None
    a, b = v.finite("interval.a", a_raw), v.finite("interval.b", b_raw)
    if not b > a:
        raise InputError(f"interval must have b > a (a positive horizon), got ({a}, {b})")
    return a, b


@dataclass
class _Run:
    """What the integration of the Jacobi system found (private)."""

    t: NDArray[np.float64]
    sign: NDArray[np.float64]
    logdet: NDArray[np.float64]
    conjugate_point: float | None
    success: bool
    message: str
    P_eigs: list[NDArray[np.float64]]


def _integrate(
    Pf: Callable[[float], NDArray[np.float64]], Qf: Callable[[float], NDArray[np.float64]],
    Rf: Callable[[float], NDArray[np.float64]], n: int, a: float, b: float, *,
    segment: float, samples: int, rtol: float, atol: float,
) -> _Run:
    """Step 2: integrate ``(h, P h' + R^T h)`` from ``h(a) = 0`` segment by segment.

    Each segment ends with a QR renormalisation of ``(H, Y)`` (its log scale
    is carried in ``log |det h|``); an event stops at the first zero of
    ``det h`` (divided by ``(t - a)^n`` on the first segment, where ``h``
    starts at zero).
    """
    P_eigs: list[NDArray[np.float64]] = []

    def rhs(t: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        H, Y = x[: n * n].reshape(n, n), x[n * n:].reshape(n, n)
        Rt = Rf(t)
        dH = np.linalg.solve(Pf(t), Y - Rt.T @ H)
        dY = Rt @ dH + Qf(t) @ H
        return np.concatenate([dH.ravel(), dY.ravel()])

    t_out = np.linspace(a, b, samples)
    sign = np.ones(samples)
    sign[0] = 0.0
    logdet = np.full(samples, -np.inf)
    H0, Y0 = np.zeros((n, n)), Pf(a) + Rf(a).T @ np.zeros((n, n))
    x = np.concatenate([H0.ravel(), Y0.ravel()])
    log_scale = 0.0
    cp: float | None = None
    success, message = True, "reached the end of the interval"
    n_seg = int(np.ceil((b - a) / segment))
    edges = np.linspace(a, b, n_seg + 1)
    for k in range(n_seg):
        t0, t1 = edges[k], edges[k + 1]
        first = k == 0

        def event(t: float, xx: NDArray[np.float64], first: bool = first) -> float:
            d = float(np.linalg.det(xx[: n * n].reshape(n, n)))
            g = d / (t - a) ** n if first and t > a else (1.0 if first else d)
            # the n-th root: a zero of multiplicity m becomes one of order m / n <= 1, which
            # Brent's root finder resolves (on det itself it failed for P = I, Q = -I, n = 3)
            return float(np.sign(g) * abs(g) ** (1.0 / n))

        event.terminal = True  # type: ignore[attr-defined]
        mask = (t_out >= t0) & (t_out <= t1) & (t_out > a)
        sol = scipy.integrate.solve_ivp(rhs, (t0, t1), x, method="DOP853", rtol=rtol,
                                        atol=atol, dense_output=True, events=event)
        for t_s in np.linspace(t0, t1, 9):
            P_eigs.append(np.asarray(np.linalg.eigvals(Pf(float(t_s))).real, dtype=float))
        if sol.status == -1:
            success, message = False, str(sol.message)
            break
        ts = t_out[mask]
        if sol.t_events[0].size:
            cp = float(sol.t_events[0][0])
        touch = _touching_zero(sol, t0, cp if cp is not None else sol.t[-1], n)
        if touch is not None and (cp is None or touch < cp - _TOUCH_SAME * max(1.0, abs(cp))):
            cp = touch
        if cp is not None:
            ts = ts[ts <= cp]
        if ts.size:
            Hs = sol.sol(ts)[: n * n].T.reshape(-1, n, n)
            s, ld = np.linalg.slogdet(Hs)
            idx = np.nonzero(mask)[0][: ts.size]
            sign[idx], logdet[idx] = s, ld + log_scale
        if cp is not None:
            message = f"conjugate point at t = {cp:.9g}"
            keep = t_out < cp
            sign = np.append(sign[keep], 0.0)  # the zero itself closes the samples
            logdet = np.append(logdet[keep], -np.inf)
            t_out = np.append(t_out[keep], cp)
            break
        x, step = _renormalise(sol.y[:, -1], n)
        log_scale += step
    return _Run(t=t_out, sign=sign, logdet=logdet, conjugate_point=cp, success=success,
                message=message, P_eigs=P_eigs)


def _singularity(X: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """``sigma_min(h) / sigma_max([h; y])`` of the columns of ``X`` (scale-free, 0 iff singular)."""
    m = X.shape[1]
    H = X[: n * n].T.reshape(m, n, n)
    HY = np.concatenate([H, X[n * n:].T.reshape(m, n, n)], axis=1)
    out: NDArray[np.float64] = (np.linalg.svd(H, compute_uv=False)[:, -1]
                                / np.linalg.svd(HY, compute_uv=False)[:, 0])
    return out


def _touching_zero(sol: Any, t0: float, t1: float, n: int) -> float | None:
    """The first zero of ``det h`` in ``(t0, t1)`` that the sign-change event can miss.

    A conjugate point of even multiplicity (``P = I``, ``Q = -I``: ``h = sin(t) I``,
    ``det h = sin(t)^2``) is no sign change, nor are two simple zeros inside one step of
    the integrator. ``h`` is singular at each: the scale-free :func:`_singularity` dips
    to zero there, linearly (the crossing is transversal when ``P`` is definite). The
    first interior local minimum below ``_TOUCH_SCREEN`` on a grid of the dense solution
    is zoomed into (``_TOUCH_ZOOM`` finer grids, which separate zeros down to about
    ``1e-4`` of a segment apart) and located by golden-section search; a minimum below
    ``_TOUCH_TOL`` (far below any figure the integrator resolves) is a zero.
    """
    def g(t: NDArray[np.float64]) -> NDArray[np.float64]:
        return _singularity(sol.sol(t), n)

    lo, hi = t0, t1
    for _ in range(_TOUCH_ZOOM + 1):
        if not hi > lo:
            return None
        ts = np.linspace(lo, hi, _TOUCH_GRID)
        gs = g(ts)
        inner = (gs[1:-1] <= gs[:-2]) & (gs[1:-1] <= gs[2:]) & (gs[1:-1] < _TOUCH_SCREEN)
        hits = np.flatnonzero(inner)
        if not hits.size:
            return None
        j = int(hits[0]) + 1
        lo, hi = float(ts[j - 1]), float(ts[j + 1])
    t_min, g_min = _golden_min(lambda t: float(g(np.array([t]))[0]), lo, hi,
                               _TOUCH_XTOL * max(1.0, abs(hi)))
    return t_min if g_min < _TOUCH_TOL else None


def _golden_min(f: Callable[[float], float], lo: float, hi: float,
                xtol: float) -> tuple[float, float]:
    """Golden-section minimum of a unimodal ``f`` on ``[lo, hi]`` to absolute ``xtol``."""
    r = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = hi - r * (hi - lo), lo + r * (hi - lo)
    fc, fd = f(c), f(d)
    while hi - lo > xtol:
        if fc <= fd:
            hi, d, fd = d, c, fc
            c = hi - r * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, d, fd
            d = lo + r * (hi - lo)
            fd = f(d)
    return (c, fc) if fc <= fd else (d, fd)


def _renormalise(xe: NDArray[np.float64], n: int) -> tuple[NDArray[np.float64], float]:
    """QR of the stacked ``(H; Y)`` with a positive diagonal; returns ``Q`` and ``log |det R|``."""
    Qr, Rr = np.linalg.qr(np.vstack([xe[: n * n].reshape(n, n), xe[n * n:].reshape(n, n)]))
    d = np.sign(np.diag(Rr))
    d[d == 0] = 1.0
    Qr, Rr = Qr * d, d[:, None] * Rr
    return (np.concatenate([Qr[:n].ravel(), Qr[n:].ravel()]),
            float(np.sum(np.log(np.abs(np.diag(Rr))))))


def _closed_form_check(
    P: NDArray[np.float64], Q: NDArray[np.float64], a: float, b: float, cp: float | None,
) -> tuple[ClosedFormJacobi, bool]:
    """Step 3: the closed-form conjugate point of constant coefficients, and whether it agrees."""
    closed = closed_form_jacobi(P, Q, a)
    cf = closed.conjugate_point
    cf_in = cf if cf is not None and cf <= b else None
    agrees = (cf_in is None and cp is None) or (
        cf_in is not None and cp is not None and abs(cf_in - cp) <= 1e-6 * max(1.0, cp))
    return closed, agrees
