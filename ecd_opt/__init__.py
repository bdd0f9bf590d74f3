"""ecd_opt: energy cyclo-directionality analysis and efficiency optimisation
of cyclic two-link arm motions (Fathizadeh & Richter, arXiv 2410.21185).

Notation
--------
``q = (q1, q2)`` joint angles [rad]; ``T`` period [s]; ``w = 2 pi / T``;
``c`` full Fourier coefficients, ``z`` the free ones after eliminating the
8 boundary constraints, ``X = (z, T)`` the paper's features; ``E1, E2`` link
energies [J]; ``phi12`` power from link 2 into link 1 [W]; ``avg`` the cycle
average; ``eta = W_out / E_in`` the efficiency.
"""

from .averages import AVERAGE_NAMES, CycleAverages, build_cycle_averages
from .batch import BatchAverages, BatchEvaluator
from .classify.band import BandMetrics, band_metrics, predict_band
from .classify.dataset import PhiDataset, load_dataset, make_dataset, sample_features
from .classify.logistic import LogisticModel, fit_logistic
from .classify.pipeline import ClassificationResult, classify_phi12, fit_classifier
from .classify.polynomial import QuadraticPolynomial
from .classify.qda import QDAModel, fit_qda
from .config.classify import ClassifySettings
from .config.core import Config, load_config
from .config.drive import DriveParams
from .config.solve import SolveSettings
from .efficiency.problem import EfficiencyProblem, EfficiencyResult, StartOutcome, solve_efficiency
from .efficiency.verification import VerificationReport, verify_solution
from .errors import ConvergenceWarning, EcdOptError, InputError, SolverError
from .evaluate import CycleEvaluation, Evaluator
from .fourier import BoundaryMap, FourierBasis, FourierTrajectory
from .gamma import GammaProblem, GammaResult, GammaSettings, solve_gamma
from .job import JobResult, run_job, write_job_outputs
from .model import ArmModel, build_arm_model
from .params import PARAM_NAMES, ArmParams
from .status import SolveStatus
from .task import Task, forward_kinematics, inverse_kinematics
from .variation.jacobi import JacobiResult, closed_form_jacobi, jacobi_test
from .variation.second_variation import SecondVariation, build_second_variation, static_extremals
from .variation.static_point import StaticPointAnalysis, analyse_static_point
from .witness import Gamma12Witness, gamma12_witness

__version__ = "0.1.0"

__all__ = [
    "AVERAGE_NAMES", "ArmModel", "ArmParams", "BoundaryMap", "Config", "ConvergenceWarning",
    "CycleAverages", "CycleEvaluation", "DriveParams", "EcdOptError", "Evaluator",
    "FourierBasis", "FourierTrajectory", "InputError", "PARAM_NAMES", "SolveStatus",
    "SolverError", "Task", "build_arm_model", "build_cycle_averages", "forward_kinematics",
    "inverse_kinematics", "load_config", "__version__",
    "GammaProblem", "GammaResult", "GammaSettings", "solve_gamma",
    "JacobiResult", "closed_form_jacobi", "jacobi_test", "StaticPointAnalysis",
    "analyse_static_point", "SecondVariation", "build_second_variation", "static_extremals",
    "Gamma12Witness", "gamma12_witness",
    "BandMetrics", "band_metrics", "predict_band", "BatchAverages", "BatchEvaluator",
    "ClassificationResult", "classify_phi12", "fit_classifier", "ClassifySettings",
    "PhiDataset", "load_dataset", "make_dataset", "sample_features", "LogisticModel",
    "fit_logistic", "QuadraticPolynomial", "QDAModel", "fit_qda",
    "EfficiencyProblem", "EfficiencyResult", "StartOutcome", "solve_efficiency",
    "SolveSettings", "VerificationReport", "verify_solution", "JobResult", "run_job",
    "write_job_outputs",
]
