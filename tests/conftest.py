"""Shared fixtures: the symbolic model and the default evaluator are built once."""

from __future__ import annotations

import os

import matplotlib
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _close_figures():
    """Each test starts with no open figure (a test that checks that a function closes its
    figures must not see another test's)."""
    import matplotlib.pyplot as plt

    yield
    plt.close("all")


@pytest.fixture(scope="session")
def model():
    """The arm's CasADi Functions (built once per test session)."""
    from ecd_opt.model import build_arm_model

    return build_arm_model()


@pytest.fixture(scope="session")
def evaluator(model):
    """Evaluator of the default config."""
    from ecd_opt.evaluate import Evaluator

    return Evaluator.from_config(model=model)


@pytest.fixture(scope="session")
def default_job(model):
    """The main job on the embedded default, 2 starts (shared by the job and contract tests)."""
    from ecd_opt.config.core import Config
    from ecd_opt.job import run_job

    return run_job(Config(), starts=2, model=model)


@pytest.fixture(autouse=True, scope="session")
def _kernel_cache(tmp_path_factory):
    """Compiled SIMD kernels go to a private folder, never the user's cache."""
    os.environ["ECD_OPT_CACHE_DIR"] = str(tmp_path_factory.mktemp("kernel-cache"))
    yield
