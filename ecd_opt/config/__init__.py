"""Settings of a run: the TOML tables and their frozen dataclasses.

Nothing here imports CasADi: loading a configuration is cheap.

Notation
--------
``q`` joint angles [rad], ``T`` period [s], ``z`` free Fourier coefficients
[rad], ``N`` quadrature nodes, ``m`` harmonics (see :mod:`ecd_opt.fourier`).
"""

from .classify import CLASSIFIER_MODELS, DEFAULT_EPS, ClassifySettings
from .core import DEFAULT_POINTS, Config, FourierSettings, QuadratureSettings, load_config
from .drive import DRIVE_MODELS, DriveParams
from .ecd import EcdSettings
from .gamma import GammaSettings
from .solve import SolveSettings
from .springs import SpringSettings
from .sweep import SweepSettings

__all__ = ["CLASSIFIER_MODELS", "DEFAULT_EPS", "DEFAULT_POINTS", "DRIVE_MODELS",
           "ClassifySettings", "Config", "DriveParams", "EcdSettings", "FourierSettings",
           "GammaSettings",
           "QuadratureSettings", "SolveSettings", "SpringSettings", "SweepSettings",
           "load_config"]
