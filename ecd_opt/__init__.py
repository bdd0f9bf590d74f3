"""ecd_opt: energy cyclo-directionality analysis and efficiency optimisation
of cyclic two-link arm motions (Fathizadeh & Richter, arXiv 2410.21185).

Notation
--------
``q = (q1, q2)`` joint angles [rad]; ``T`` period [s]; ``w = 2 pi / T``;
``c`` full Fourier coefficients, ``z`` the free ones after eliminating the
8 boundary constraints, ``X = (z, T)`` the paper's features; ``E1, E2`` link
energies [J]; ``phi12`` power from link 2 into link 1 [W]; ``avg`` the cycle
average; ``eta = W_out / E_in`` the efficiency. Conventions and the
corrections to the paper: ``docs/conventions.md``.

The top level holds the curated names of :data:`__all__`, grouped by the
data flow (model, task, evaluate, gamma, variation, classify, efficiency,
job, measured samples). They are imported on first use (PEP 562), so ``import ecd_opt`` does
not load CasADi. Everything else lives in the subpackages and modules:
``ecd_opt.config``, ``ecd_opt.classify``, ``ecd_opt.efficiency``,
``ecd_opt.variation``, ``ecd_opt.result``, ``ecd_opt.plotting``...
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: public name -> module that defines it, grouped as in the data flow
_NAMES: dict[str, str] = {
    # model
    "ArmParams": "params", "build_arm_model": "model",
    # task and configuration
    "Task": "task", "Config": "config.core", "load_config": "config.core",
    # evaluate one trajectory
    "FourierTrajectory": "fourier", "Evaluator": "evaluate",
    # measured samples
    "fit_samples": "samples", "evaluate_samples": "measured",
    # gamma
    "solve_gamma": "gamma", "gamma12_witness": "witness", "solve_chain_gamma": "chain_gamma",
    # second variation
    "analyse_static_point": "variation.static_point", "jacobi_test": "variation.jacobi",
    "analyse_chain_static_point": "variation.chain_point",
    # classification
    "classify_phi12": "classify.pipeline", "classify_chain": "classify.chain_pipeline",
    "BatchEvaluator": "batch",
    # efficiency
    "solve_efficiency": "efficiency.problem", "EfficiencyProblem": "efficiency.problem",
    # the main job
    "run_job": "job",
    # status and errors
    "SolveStatus": "status", "InputError": "errors", "SolverError": "errors",
    "ConvergenceWarning": "errors",
}

_SUBMODULES = frozenset({
    "config", "classify", "efficiency", "variation", "plotting", "cli", "result", "reports",
    "params", "task", "model", "fourier", "averages", "quadrature", "evaluate", "batch",
    "gamma", "witness", "chain_gamma", "job", "trajectory_file", "errors", "status",
    "samples", "measured", "series", "sample_file",
})

__all__ = [
    "ArmParams", "build_arm_model",                      # model
    "Task", "Config", "load_config",                     # task and configuration
    "FourierTrajectory", "Evaluator",                    # evaluate
    "fit_samples", "evaluate_samples",                   # measured samples
    "solve_gamma", "gamma12_witness", "solve_chain_gamma",  # gamma
    "analyse_static_point", "jacobi_test", "analyse_chain_static_point",  # variation
    "classify_phi12", "classify_chain", "BatchEvaluator",  # classify
    "solve_efficiency", "EfficiencyProblem",             # efficiency
    "run_job",                                           # job
    "SolveStatus", "InputError", "SolverError", "ConvergenceWarning",  # status, errors
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .batch import BatchEvaluator
    from .chain_gamma import solve_chain_gamma
    from .classify.chain_pipeline import classify_chain
    from .classify.pipeline import classify_phi12
    from .config.core import Config, load_config
    from .efficiency.problem import EfficiencyProblem, solve_efficiency
    from .errors import ConvergenceWarning, InputError, SolverError
    from .evaluate import Evaluator
    from .fourier import FourierTrajectory
    from .gamma import solve_gamma
    from .job import run_job
    from .measured import evaluate_samples
    from .model import build_arm_model
    from .params import ArmParams
    from .samples import fit_samples
    from .status import SolveStatus
    from .task import Task
    from .variation.chain_point import analyse_chain_static_point
    from .variation.jacobi import jacobi_test
    from .variation.static_point import analyse_static_point
    from .witness import gamma12_witness


def __getattr__(name: str) -> Any:
    """Import a public name (or a submodule) on first use."""
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'ecd_opt' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public names only (the curated ones, the version and the public submodules)."""
    return sorted({*__all__, "__version__", *_SUBMODULES})
