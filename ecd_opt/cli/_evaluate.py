"""``ecd-opt evaluate``: cycle averages of one trajectory file, or of measured samples.

``--trajectory`` takes a trajectory JSON (``T`` and ``z``, or ``T``, ``a``
and ``b``) or the ``result.json`` of ``ecd-opt solve`` (``--which`` picks
the optimum; its stored config is used unless ``--config`` is given). A
trajectory JSON may be of a chain of ``n`` links (``--config`` with ``[arm]
links`` or ``urdf`` and the postures in ``[task]``): ``a`` and ``b`` then
have ``n`` rows, and ``z`` is of the chain's boundary map; the summary
lists every link's average energy and every interface's average power.
``--samples`` takes a CSV of measured joint angles (columns ``t, q1 .. qn``
for the arm's ``n`` joints and optionally ``tau1 .. taun``,
:mod:`ecd_opt.samples`): a periodic Fourier series is fitted (``--period``,
``--harmonics`` fix what is otherwise estimated) and evaluated as a motion
(:mod:`ecd_opt.measured`; a chain's postures at A and B are the fit's).

The parallel spring evaluated with: a fixed ``[springs]`` spring of
``--config`` when one is given; else the spring stored with the optimum of
a ``result.json`` (the co-designed one of a co-design solve); else, with
``[springs]`` co-design bounds, the exact best spring of this motion within
them (:func:`ecd_opt.efficiency.springs.best_spring`); else none.

With ``--out DIR`` it writes ``evaluation.json`` (what ``--json`` prints),
``trajectory.npz`` (the fine-grid series of ``ecd-opt solve``, and for
samples the samples with the fit there) and, unless ``--no-plots``, the
cycle figures, ``cycle.gif`` and ``cycle.html`` of ``ecd-opt solve`` (for
samples also ``fit.png`` and, with torques, ``torque_mismatch.png``). The
folder is checked before the work, locked, and replaced as a whole at the
end (:func:`ecd_opt._rundir.run_folder`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _validate as v
from .._io import write_json, write_npz
from .._rundir import run_folder
from ..config.core import Config
from ..efficiency.postures import free_postures
from ..errors import InputError, SolverError
from ..evaluate import CycleEvaluation, Evaluator
from ..fourier import FourierTrajectory
from ..series import CYCLE_FIGURES
from ..stored_result import (
    OPTIMA,
    is_result_document,
    read_json_file,
    stored_config,
    stored_spring,
    stored_trajectory,
)
from ..trajectory_file import parse_trajectory
from ._common import (
    add_config_argument,
    add_json_argument,
    config_from,
    emit,
    emit_json,
    require_finite,
)

NAME = "evaluate"
HELP = "cycle averages, efficiency and checks of one trajectory or of measured samples"
#: the printed averages that must be finite numbers for a result (``eta = W_out / E_in`` may
#: be infinite: a motion that takes no energy in)
REQUIRED_FINITE = ("T", "E1_avg", "E2_avg", "phi12_avg", "work_net", "work_pos", "E_in",
                   "E_avg", "phi_avg")
#: every file a run with ``--out`` may write
OUTPUT_NAMES = ("evaluation.json", "trajectory.npz", *(f"{n}.png" for n in CYCLE_FIGURES),
                "cycle.gif", "cycle.html", "fit.png", "torque_mismatch.png")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``evaluate``."""
    add_config_argument(parser)
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--trajectory", metavar="FILE",
                      help="JSON with T and z, or T, a and b; or a result.json of solve")
    what.add_argument("--samples", metavar="FILE",
                      help="CSV of measured samples: t, q1 .. qn [, tau1 .. taun]")
    parser.add_argument("--which", choices=OPTIMA, default=None,
                        help="optimum of a result.json (default: with_ecd)")
    parser.add_argument("--period", metavar="T", default=None,
                        help="period of the samples [s] (default: estimated)")
    parser.add_argument("--harmonics", metavar="M", default=None,
                        help="harmonics of the fit (default: chosen by BIC)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="write evaluation.json, trajectory.npz and the figures here")
    parser.add_argument("--no-plots", action="store_true", help="with --out: no figures")
    add_json_argument(parser)


@dataclass
class _Outcome:
    """What a run computed: the evaluation, its JSON document, its text, the extra arrays."""

    evaluation: CycleEvaluation
    document: dict[str, Any]
    text: str
    arrays: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)  # name -> callable drawing them
    success: bool = True


def run(args: argparse.Namespace) -> int:
    """Evaluate the trajectory file or the samples, write the files, print the result."""
    if args.samples is not None:
        work = _samples_work(args)
    else:
        if args.period is not None or args.harmonics is not None:
            raise InputError("--period and --harmonics apply only to --samples")
        work = _trajectory_work(args)
    if args.no_plots and args.out is None:
        raise InputError("--no-plots applies only with --out")
    if args.out is None:
        outcome = work()
        paths: list[Path] = []
    else:
        with run_folder(args.out, known=OUTPUT_NAMES, command="evaluate") as stage:
            outcome = work()
            paths = _write(stage, outcome, plots=not args.no_plots)
    if args.json:
        emit_json(outcome.document)
    else:
        emit(outcome.text)
        if paths:
            emit(f"wrote {len(paths)} files to {args.out}/")
    return 0 if outcome.success else 1


def _trajectory_work(args: argparse.Namespace) -> Any:
    """Read the trajectory (input errors now) and return the evaluation to run."""
    data = read_json_file(args.trajectory, "trajectory file")
    if is_result_document(data):
        config = (config_from(args, chains=True) if args.config is not None
                  else stored_config(data, args.trajectory))
        traj = stored_trajectory(data, args.which or "with_ecd", args.trajectory,
                                 joints=config.n_links)
        postures = None
        if free_postures(config):  # the optimum's own postures at A and B
            q, _, _ = traj.evaluate([0.0, config.task.tb_fraction * traj.T])
            postures = (q[:, 0], q[:, 1])
        ev = Evaluator.from_config(config, fine_factor=config.solve.fine_factor,
                                   postures=postures)
    else:
        if args.which is not None:
            raise InputError("--which applies only to a result.json of ecd-opt solve")
        ev = Evaluator.from_config(config_from(args, chains=True))
        traj = parse_trajectory(data, ev.averages.bmap, ev.qA, ev.qB)

    def work() -> _Outcome:
        res = ev.evaluate(traj, spring=_spring(ev, traj, data, args))
        # an overflowed quantity is never a result: exit 1 (to_dict makes NaN null)
        require_finite({k: getattr(res, k) for k in REQUIRED_FINITE})
        return _Outcome(evaluation=res, document=_document(res, ev.config), text=res.summary())

    return work


def _samples_work(args: argparse.Namespace) -> Any:
    """Read the samples CSV (input errors now) and return the fit and evaluation to run."""
    from ..measured import evaluate_samples
    from ..samples import fit_samples, read_samples

    if args.which is not None:
        raise InputError("--which applies only to a result.json of ecd-opt solve")
    period = None if args.period is None else v.period("--period", _number(args.period))
    harmonics = (None if args.harmonics is None
                 else v.integer("--harmonics", _number(args.harmonics), 1, 64))
    config = config_from(args, chains=True)
    samples = read_samples(args.samples, joints=config.n_links)

    def work() -> _Outcome:
        fit = fit_samples(samples.t, samples.q, T=period, harmonics=harmonics,
                          tb_fraction=config.task.tb_fraction)
        spring = None
        if config.springs.mode == "codesign":
            from ..efficiency.springs import best_spring
            from ..measured import motion_config

            ev = Evaluator.from_config(motion_config(fit, config))
            best = best_spring(ev, fit.trajectory)
            if not best.success:
                raise SolverError(f"the best spring of this motion was not found: "
                                  f"{best.message}")
            spring = best.spring
        res = evaluate_samples(fit, config, tau=samples.tau, spring=spring)
        e = res.evaluation
        require_finite({k: getattr(e, k) for k in REQUIRED_FINITE})
        assert e.config is not None
        doc = _document(e, e.config)
        doc["fit"] = fit.to_dict()
        doc["torque"] = None if res.torque is None else res.torque.to_dict()
        q_fit = fit.evaluate(fit.t)[0]
        arrays = {"samples_t": fit.t, "samples_q": fit.q, "samples_q_fit": q_fit}
        if res.tau is not None and res.tau_model is not None:
            arrays.update(samples_tau=res.tau, samples_tau_model=res.tau_model)
        return _Outcome(evaluation=e, document=doc, text=res.summary(), arrays=arrays,
                        figures={"fit": res}, success=res.success)

    return work


def _document(res: CycleEvaluation, config: Config) -> dict[str, Any]:
    """``evaluation.json``: the evaluation's fields, the trajectory and the config."""
    doc = res.to_dict()
    doc["trajectory"] = res.trajectory.to_dict()
    doc["config"] = config.to_dict()
    return doc


def _write(stage: Path, outcome: _Outcome, *, plots: bool) -> list[Path]:
    """The files of ``--out`` (into the stage of the run folder)."""
    series = outcome.evaluation.series()
    arrays: dict[str, Any] = {**series.as_dict(), "T": np.array(series.T), **outcome.arrays}
    paths = [write_json(stage / "evaluation.json", outcome.document),
             write_npz(stage / "trajectory.npz", **arrays)]
    if not plots:
        return paths
    from ..cycle_files import write_cycle_files
    from ..plotting import save_and_close

    paths += write_cycle_files(stage, series, W_out=outcome.evaluation.W_out, label="motion")
    measured = outcome.figures.get("fit")
    if measured is not None:
        for name, fig in measured.plot(names=("fit", "torque_mismatch")).items():
            paths.append(save_and_close(fig, stage / f"{name}.png", dpi=90))
    return paths


def _spring(ev: Evaluator, traj: FourierTrajectory, data: Any,
            args: argparse.Namespace) -> NDArray[np.float64] | None:
    """The spring to evaluate with (see the module docstring); ``None``: the config's."""
    mode = ev.config.springs.mode
    if mode == "fixed" and args.config is not None:
        return None
    if is_result_document(data):
        sp = stored_spring(data, args.which or "with_ecd", args.trajectory, joints=ev.n_links)
        if sp is not None:
            return sp
    if mode == "codesign":
        from ..efficiency.springs import best_spring

        res = best_spring(ev, traj)
        if not res.success:
            raise SolverError(f"the best spring of this motion was not found: {res.message}")
        return res.spring
    return None


def _number(text: str) -> object:
    """``text`` as an int or float when it is one (validated by the caller), else itself."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
