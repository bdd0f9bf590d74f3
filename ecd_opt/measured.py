"""A measured motion as any motion: its ECD quantities, efficiency and model mismatch.

Notation
--------
As in :mod:`ecd_opt.samples`: ``K`` samples ``(t_k, q_k)`` of the ``n``
joints of the arm (two, or a chain's), the fitted period ``T`` [s],
harmonics ``m``, postures ``A`` (at ``t0``) and ``B`` (at ``t0 + t_b``)
[rad]. ``tau`` [N m] are measured joint torques at the samples,
``tau_model`` the drive's joint torque along the fit at the same times
(:meth:`ecd_opt.evaluate.Evaluator.motor_series`: the rigid-body inverse
dynamics ``M(q) ddq + C(q, dq) dq + G(q) - J^T F_ext`` plus rotor inertia,
friction and spring of the configured drive; the rigid-body torque alone
when the drive has none). ``d = tau - tau_model``.

:func:`evaluate_samples` evaluates the fit through the same
:class:`~ecd_opt.evaluate.Evaluator` as any trajectory: the config's arm,
force and drive, with the task taken from the motion (``A`` and ``B`` the
end-effector points of the fit's postures, the elbow branch of ``A``; a
chain's postures themselves as ``task.qA``, ``task.qB``; ``tb_fraction`` of
the fit), ``fourier.harmonics = max(m, 2)`` and at least
``4 m + 2`` quadrature nodes. ``W_out = -F . (p_ee(t_b) - p_ee(0))`` and
``eta = W_out / E_in`` then mean what they mean for an optimum.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config.core import Config
from .errors import InputError
from .evaluate import CycleEvaluation, Evaluator
from .model import Model
from .params import two_link_arm
from .result import ResultContract
from .samples import SampleFit
from .series import TrajectorySeries
from .status import SolveStatus
from .task import chain_tip, forward_kinematics

__all__ = ["evaluate_samples", "motion_config", "MeasuredEvaluation", "TorqueMismatch"]


@dataclass(frozen=True, repr=False)
class TorqueMismatch(ResultContract):
    """Measured joint torques against the model's along the fit (units [N m]).

    Attributes
    ----------
    rms, peak, mean : ndarray (n,)
        RMS, largest absolute value and mean of ``d = tau - tau_model`` per joint.
    rms_model : ndarray (n,)
        RMS of ``tau_model`` per joint (the scale of the motion's torques).
    relative : ndarray (n,)
        ``rms / rms_model`` [-].
    samples : int
        ``K``.
    """

    rms: NDArray[np.float64]
    peak: NDArray[np.float64]
    mean: NDArray[np.float64]
    rms_model: NDArray[np.float64]
    relative: NDArray[np.float64]
    samples: int

    _headline: ClassVar[tuple[str, ...]] = ("rms", "peak", "relative")

    @property
    def success(self) -> bool:
        """The differences are finite."""
        return bool(np.all(np.isfinite(self.rms)))

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when :attr:`success`, else ``FAILED``."""
        return SolveStatus.SOLVED if self.success else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """What was compared."""
        return (f"measured joint torques against the model's inverse dynamics at "
                f"{self.samples} samples")

    @property
    def stats(self) -> dict[str, Any]:
        """``samples``."""
        return {"samples": self.samples}

    def summary(self) -> str:
        """Per joint: RMS, peak and mean difference, and the RMS relative to the model's."""
        lines = ["measured torque - model torque (inverse dynamics along the fit):"]
        for i in range(self.rms.size):
            lines.append(f"  joint {i + 1}: RMS {self.rms[i]:.4g} N m "
                         f"({self.relative[i]:.2%} of the model's RMS {self.rms_model[i]:.4g}),"
                         f" peak {self.peak[i]:.4g}, mean {self.mean[i]:+.4g} N m")
        return "\n".join(lines)


def torque_mismatch(tau: ArrayLike, tau_model: ArrayLike) -> TorqueMismatch:
    """The :class:`TorqueMismatch` of measured ``tau`` against ``tau_model`` (both ``(n, K)``)."""
    M = np.atleast_2d(np.asarray(tau, dtype=float))
    P = np.atleast_2d(np.asarray(tau_model, dtype=float))
    if M.shape != P.shape:
        raise InputError(f"tau must have shape {P.shape} (joints, samples), got {M.shape}")
    if not np.all(np.isfinite(M)):
        raise InputError("tau must contain only finite numbers")
    d = M - P
    rms = np.sqrt(np.mean(d**2, axis=1))
    rms_model = np.sqrt(np.mean(P**2, axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(rms_model > 0, rms / rms_model, np.inf)
    return TorqueMismatch(rms=rms, peak=np.max(np.abs(d), axis=1), mean=np.mean(d, axis=1),
                          rms_model=rms_model, relative=rel, samples=int(M.shape[1]))


@dataclass(frozen=True, repr=False)
class MeasuredEvaluation(ResultContract):
    """The fit of measured samples, its evaluation as a motion, and the torque mismatch.

    Attributes
    ----------
    fit : SampleFit
        The periodic fit (period, harmonics, residuals, postures A and B).
    evaluation : CycleEvaluation
        Every ECD quantity and the efficiency of the fitted motion.
    torque : TorqueMismatch or None
        With measured torques: their difference to the model's.
    tau : ndarray (2, K) or None
        The measured torques (not written by :meth:`to_dict`).
    tau_model : ndarray (2, K) or None
        The model's joint torques at the samples (not written by :meth:`to_dict`).
    """

    fit: SampleFit
    evaluation: CycleEvaluation
    torque: TorqueMismatch | None = None
    tau: NDArray[np.float64] | None = field(default=None, compare=False)
    tau_model: NDArray[np.float64] | None = field(default=None, compare=False)

    _headline: ClassVar[tuple[str, ...]] = ("T", "harmonics", "phi12_avg", "E_in", "eta")
    _json_exclude: ClassVar[tuple[str, ...]] = ("tau", "tau_model")

    @property
    def success(self) -> bool:
        """The fit and the evaluation are finite."""
        return bool(self.fit.success and self.evaluation.success)

    @property
    def status(self) -> SolveStatus:
        """``SOLVED`` when :attr:`success`, else ``FAILED``."""
        return SolveStatus.SOLVED if self.success else SolveStatus.FAILED

    @property
    def message(self) -> str:
        """The fit's message."""
        return self.fit.message

    @property
    def stats(self) -> dict[str, Any]:
        """The fit's and the evaluation's."""
        return {"fit": self.fit.stats, "evaluation": self.evaluation.stats}

    # headline figures, for the repr
    T = property(lambda self: self.fit.T, doc="Period [s].")
    harmonics = property(lambda self: self.fit.harmonics, doc="Harmonics of the fit.")
    phi12_avg = property(lambda self: self.evaluation.phi12_avg, doc="avg(phi12) [W].")
    E_in = property(lambda self: self.evaluation.E_in, doc="Input energy per cycle [J].")
    eta = property(lambda self: self.evaluation.eta, doc="Efficiency [-].")

    @property
    def config(self) -> Config | None:
        """The config the motion was evaluated with (its task is the motion's)."""
        return self.evaluation.config

    def summary(self) -> str:
        """The fit, the evaluation and (with torques) the mismatch."""
        parts = [self.fit.summary(), "", self.evaluation.summary()]
        if self.torque is not None:
            parts += ["", self.torque.summary()]
        return "\n".join(parts)

    def series(self, points: int | None = None) -> TrajectorySeries:
        """Fine-grid time series of the fitted motion (:meth:`CycleEvaluation.series`)."""
        return self.evaluation.series(points)

    def plot(self, names: Collection[str] | None = None) -> dict[str, Any]:
        """The cycle figures of the fitted motion (:meth:`CycleEvaluation.plot`), ``fit`` and,
        with torques, ``torque_mismatch`` (:meth:`ecd_opt.samples.SampleFit.plot`)."""
        own = {"fit", "torque_mismatch"}
        cycle = None if names is None else set(names) - own
        figs = {} if cycle is not None and not cycle else self.evaluation.plot(cycle)
        if names is None or own & set(names):
            extra = self.fit.plot(tau=self.tau, tau_model=self.tau_model)
            figs.update({k: f for k, f in extra.items() if names is None or k in names})
        return figs


def motion_config(fit: SampleFit, config: Config | None = None) -> Config:
    """``config`` with the task, harmonics and nodes of the fitted motion (module docstring).

    A chain of ``n > 2`` links takes the fit's postures as ``task.qA``, ``task.qB``
    (their tips as ``A``, ``B``).

    Raises
    ------
    InputError
        When the fit's joints are not the arm's, or its postures give no task
        (``A`` and ``B`` the same point, or a stretched, singular arm).
    """
    cfg = Config() if config is None else config
    n = cfg.n_links
    if fit.joints != n:
        raise InputError(f"the arm has {n} joints, the samples {fit.joints}")
    m = max(fit.harmonics, 2)
    if n == 2:
        arm = two_link_arm(cfg.arm, "evaluate_samples")
        A = forward_kinematics(fit.qA, arm)
        B = forward_kinematics(fit.qB, arm)
        task: dict[str, Any] = {"A": tuple(A), "B": tuple(B),
                                "elbow": 1 if fit.qA[1] >= 0 else -1}
    else:
        lengths = cfg.arm.to_vector()[2 * n:3 * n]
        task = {"A": tuple(chain_tip(fit.qA, lengths)), "B": tuple(chain_tip(fit.qB, lengths)),
                "qA": tuple(fit.qA), "qB": tuple(fit.qB), "phi_A": None, "phi_B": None}
    try:
        out = cfg.updated(
            task={**task, "tb_fraction": fit.tb_fraction},
            fourier={"harmonics": m},
            quadrature={"points": max(cfg.quadrature.points, 4 * m + 2)})
        out.task.joint_endpoints(out.arm)
    except InputError as exc:
        raise InputError(f"the samples' postures at t0 and t0 + t_b give no task: {exc}"
                         ) from None
    return out


def evaluate_samples(
    fit: SampleFit,
    config: Config | None = None,
    *,
    tau: ArrayLike | None = None,
    spring: ArrayLike | None = None,
    model: Model | None = None,
) -> MeasuredEvaluation:
    """Evaluate a fitted measured motion like any motion; compare measured torques.

    Parameters
    ----------
    fit : SampleFit
        From :func:`ecd_opt.samples.fit_samples`, of the arm's ``n`` joints.
    config : Config, optional
        Arm (two links or a chain), force, drive, fixed spring and verification
        grid (default: the embedded default); the task is the motion's
        (:func:`motion_config`).
    tau : array_like (n, K), optional
        Measured joint torques [N m] at the fit's samples.
    spring : array_like (2 n,), optional
        ``(ks1..ksn, kq1..kqn)`` to evaluate with instead of the config's.
    model : ArmModel or ChainModel, optional
        Reuse a built model of the arm.

    Returns
    -------
    MeasuredEvaluation
    """
    cfg = motion_config(fit, config)
    ev = Evaluator.from_config(cfg, model=model, fine_factor=cfg.solve.fine_factor)
    # the motion's own end postures (inverse kinematics could differ by full turns)
    ev = dataclasses.replace(ev, qA=np.array(fit.qA, dtype=float),
                             qB=np.array(fit.qB, dtype=float))
    traj = fit.trajectory
    evaluation = ev.evaluate(traj, spring=spring)
    if tau is None:
        return MeasuredEvaluation(fit=fit, evaluation=evaluation)
    series = ev.motor_series(traj, fit.t - fit.t0,
                             drive_vector=ev.drive_vector(spring))
    model_tau = np.asarray(series["motor_torque"], dtype=float)
    mismatch = torque_mismatch(tau, model_tau)
    return MeasuredEvaluation(fit=fit, evaluation=evaluation, torque=mismatch,
                              tau=np.atleast_2d(np.asarray(tau, dtype=float)),
                              tau_model=model_tau)
