"""A second transcription of the efficiency problem: Hermite-Simpson direct collocation.

References: the collocation (``ecd_opt.efficiency.collocation``) shares only
the arm model and the drive with the Fourier NLP; its optimum, refitted by a
Fourier series of many harmonics and evaluated by the package's exact
fine-grid integral (``ecd_opt.evaluate``), gives the collocation's own
``eta`` to ``REFIT_RTOL`` (two integrations of one motion); a Fourier motion
is a motion of the collocation's class, so the collocation optimum started
from it is not below it beyond the mesh error (``MESH_RTOL``); on a drive
with losses the auto-harmonic optimum agrees with the fine-mesh collocation
to ``AGREE_RTOL`` (issue 26: 0.511929 at 16 harmonics, 0.511952 by a
100-interval collocation, electrical default).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from references import GAMMA_21

from ecd_opt.config.core import Config
from ecd_opt.efficiency.collocation import CollocationOptions, solve_collocation
from ecd_opt.efficiency.ladder import rung_config
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.errors import ConvergenceWarning, InputError
from ecd_opt.evaluate import Evaluator
from ecd_opt.fourier import FourierTrajectory
from ecd_opt.job import run_job

#: the collocation's Simpson rule against the exact integral of its motion's refit
REFIT_RTOL = 1e-3
#: a collocation optimum is not below the Fourier motion it starts from by more than this
MESH_RTOL = 1e-3
#: issue 26: auto-harmonic against fine-mesh collocation on drives with losses
AGREE_RTOL = 1e-3
#: heavy copper loss: R / (n k)^2 = 5 W / (N m)^2
COPPER = {"model": "electrical", "R": 5.0, "k": 1.0, "gear": 1.0}
SMALL = {"starts": 1, "screen_budget": 600, "polish": 1, "gamma": GAMMA_21}


def refit_eta(cfg, coll, harmonics, model):
    """``eta`` of the collocation motion fitted by ``harmonics`` harmonics (least squares at
    its knots and midpoints, the boundary conditions exact), by the package's evaluator."""
    cm = rung_config(cfg, harmonics)
    ev = Evaluator.from_config(cm, model=model, fine_factor=cm.solve.fine_factor)
    bm = ev.averages.bmap
    qA, qB = cm.task.joint_endpoints(cm.arm)
    B0, _, _ = bm.basis.rows(2 * np.pi * coll.t / coll.T)
    nj = bm.basis.n_joint
    part = bm.S @ np.r_[qA, qB]
    A = np.vstack([B0 @ bm.Ns[i * nj:(i + 1) * nj] for i in range(2)])
    b = np.concatenate([coll.q[i] - B0 @ part[i * nj:(i + 1) * nj] for i in range(2)])
    z, *_ = np.linalg.lstsq(A, b, rcond=None)
    return ev.evaluate(FourierTrajectory.from_free(bm, z, coll.T, qA, qB)).eta


@pytest.fixture(scope="module")
def copper(model):
    cfg = Config.from_dict({"drive": COPPER, "solve": SMALL, "quadrature": {"points": 48}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = EfficiencyProblem.build(cfg, model=model).solve(GAMMA_21)
    coll = solve_collocation(cfg, GAMMA_21, res.trajectory, CollocationOptions(intervals=40),
                             model=model)
    return cfg, res, coll


def test_collocation_is_the_same_physics_as_the_evaluator(copper, model):
    cfg, res, coll = copper
    assert res.success and coll.success, coll.message
    # 24 harmonics: 49 coefficients a joint from 80 samples (they resolve 40 harmonics)
    assert refit_eta(cfg, coll, 24, model) == pytest.approx(coll.eta, rel=REFIT_RTOL)
    assert coll.phi12_avg >= cfg.solve.phi_min - 1e-8  # the ECD class holds
    assert coll.stats["intervals"] == 40 and coll.t.size == 80 and coll.q.shape == (2, 80)


def test_collocation_is_not_below_the_fourier_motion_it_starts_from(copper):
    cfg, res, coll = copper
    assert coll.eta >= res.eta * (1 - MESH_RTOL)
    assert cfg.solve.T_min <= coll.T <= cfg.solve.T_max


def test_collocation_input_errors(copper):
    cfg, res, _ = copper
    with pytest.raises(InputError, match="intervals"):
        CollocationOptions(intervals=2)
    with pytest.raises(InputError, match="scheme"):
        CollocationOptions(scheme="euler")
    spring = cfg.updated(springs={"stiffness_max": [10.0, 10.0]})
    with pytest.raises(InputError, match="springs"):
        solve_collocation(spring, GAMMA_21, res.trajectory)
    with pytest.raises(InputError, match="FourierTrajectory"):
        solve_collocation(cfg, GAMMA_21, res.c)


@pytest.mark.slow
@pytest.mark.parametrize("drive", [{"model": "electrical"},
                                   {"model": "electrical", "R": 0.1, "k": 1.0, "gear": 1.0}],
                         ids=["electrical-default", "electrical-direct-drive"])
def test_auto_harmonics_agree_with_a_fine_mesh_collocation(model, drive):
    """Issue 26: on drives with losses the auto-harmonic eta agrees with the fine-mesh
    collocation (200 intervals, started from the auto optimum) within 1e-3 relative."""
    cfg = Config.from_dict({"drive": drive, "fourier": {"harmonics": "auto"},
                            "solve": {"gamma": GAMMA_21}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        job = run_job(cfg, model=model)
    assert job.success and job.harmonics.success
    coll = solve_collocation(job.config, GAMMA_21, job.with_ecd.trajectory,
                             CollocationOptions(intervals=200), model=model)
    assert coll.success, coll.message
    assert job.with_ecd.eta == pytest.approx(coll.eta, rel=AGREE_RTOL)
