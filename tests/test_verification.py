"""The fine-grid verification against hand-built cases.

References: the default cosine trajectory (``z = 0``, ``T = 2 s``) is
time-symmetric, so ``phi12_avg = 0`` exactly (``tau`` even, ``dq`` odd);
its node and fine-grid ``eta`` differ by the known trapezoid kink error of
``max(P, 0)`` at ``N = 64``; torque peaks come from an independent dense
CasADi evaluation.
"""

from __future__ import annotations

import numpy as np
import pytest
from references import GAMMA_21

from ecd_opt.efficiency.verification import verify_solution

GAMMA = GAMMA_21
DENSE = 4096
PEAK_RTOL = 1e-3  # fine-grid peak vs dense peak


@pytest.fixture(scope="module")
def traj(evaluator):
    return evaluator.default_trajectory()


def node_eta(evaluator, traj) -> float:
    cfg = evaluator.config
    out = evaluator.averages.of_coefficients(traj.c, traj.T, np.asarray(cfg.task.force),
                                             cfg.arm.to_vector(), cfg.drive.to_vector())
    return float(dict(zip(evaluator.averages.of_coefficients.name_out(), out))[
        "eta_mechanical"])


def test_true_node_eta_of_default_passes_when_tolerance_allows(evaluator, traj):
    eta_n = node_eta(evaluator, traj)
    rep = verify_solution(evaluator, traj, eta_nodes=eta_n, ecd=True, phi_min=0.0,
                          gamma=GAMMA, eta_rtol=1e-2)
    assert rep.passed, rep.failures
    assert rep.eta_fine == pytest.approx(rep.evaluation.eta)
    assert rep.eta_rel_diff == pytest.approx(abs(eta_n - rep.eta_fine) / rep.eta_fine)
    assert abs(rep.evaluation.phi12_avg) < 1e-12  # time-symmetric motion
    assert rep.fine_points == 16 * 64
    assert rep.to_dict()["success"] is True and rep.status.value == "solved"


def test_wrong_node_eta_fails_and_asks_for_refinement(evaluator, traj):
    rep = verify_solution(evaluator, traj, eta_nodes=0.6, ecd=False, phi_min=0.0,
                          gamma=GAMMA)
    assert not rep.passed
    assert rep.failures == ("eta_nodes_vs_fine",)
    assert rep.needs_refinement


def test_torque_limit_overshoot_between_nodes_is_caught(evaluator, traj):
    cfg = evaluator.config
    t = np.arange(DENSE) * traj.T / DENSE
    q, dq, ddq = traj.evaluate(t)
    tau = np.asarray(evaluator.model.inverse_dynamics.map(DENSE)(
        q, dq, ddq, np.asarray(cfg.task.force), cfg.arm.to_vector()))
    peak = np.max(np.abs(tau), axis=1)
    eta_n = node_eta(evaluator, traj)
    rep = verify_solution(evaluator, traj, eta_nodes=eta_n, ecd=False, phi_min=0.0,
                          gamma=GAMMA, tau_max=tuple(1.01 * peak), eta_rtol=1e-2)
    assert rep.passed
    np.testing.assert_allclose(rep.max_abs_tau, peak, rtol=PEAK_RTOL)
    rep = verify_solution(evaluator, traj, eta_nodes=eta_n, ecd=False, phi_min=0.0,
                          gamma=GAMMA, tau_max=(0.95 * peak[0], 2 * peak[1]), eta_rtol=1e-2)
    assert rep.failures == ("torque_1",) and rep.needs_refinement


def test_ecd_checks(evaluator, traj):
    eta_n = node_eta(evaluator, traj)
    rep = verify_solution(evaluator, traj, eta_nodes=eta_n, ecd=True, phi_min=0.1,
                          gamma=GAMMA, eta_rtol=1e-2)
    assert rep.failures == ("ecd_class",)
    assert not rep.needs_refinement  # a real violation, not a resolution artefact
    check = next(c for c in rep.checks if c.name == "ecd_class")
    assert check.slack == pytest.approx(rep.evaluation.phi12_avg - 0.1)


def test_boundary_violation_is_caught(evaluator, traj):
    from ecd_opt.fourier import FourierTrajectory

    c = traj.c.copy()
    c[0] += 1e-6  # shift a10: q1(0) != qA1
    bad = FourierTrajectory.from_coefficients(c, traj.T)
    rep = verify_solution(evaluator, bad, eta_nodes=node_eta(evaluator, bad), ecd=False,
                          phi_min=0.0, gamma=GAMMA, eta_rtol=1e-2)
    assert "boundary_conditions" in rep.failures
    assert not rep.needs_refinement
