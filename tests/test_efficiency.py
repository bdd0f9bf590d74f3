"""The efficiency NLP against independent references.

References: a brute-force grid search on a reduced problem (one free
coefficient, ``T`` fixed); an independent dense recomputation of ``eta``
from the returned coefficients (numpy Fourier series, CasADi inverse
dynamics, dense trapezoid of ``max(P, 0)``, no ``ecd_opt.quadrature``);
the identity ``oint sum_i tau_i dq_i dt = oint -F . v_ee dt = 0``; the
static holding torque ``G(qA) - J(qA)^T F``; and relaxation (dropping
constraints never lowers the optimum).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from references import GAMMA_21, W_OUT_DEFAULT

from ecd_opt.config.core import Config
from ecd_opt.config.drive import DriveParams
from ecd_opt.config.solve import SolveSettings
from ecd_opt.efficiency._epigraph import build_epigraph_nlp
from ecd_opt.efficiency.problem import EfficiencyProblem, solve_efficiency
from ecd_opt.errors import ConvergenceWarning, InputError, SolverError
from ecd_opt.status import SolveStatus
from ecd_opt.task import Task

BC_TOL = 1e-10  # boundary conditions [rad, rad/s]
ETA_RTOL = 1e-3  # node vs fine eta and brute force vs NLP (the verification tolerance)
DENSE_RTOL = 2e-5  # fine-grid eta vs the independent dense recomputation
WORK_RTOL = 1e-9  # net joint work per cycle relative to E_in
CONSTR_ATOL = 1e-6  # averaged constraints [W]
EPI_RTOL = 1e-12  # epigraph objective vs the exact node positive part
DENSE_POINTS = 8192
STARTS = 3


@pytest.fixture(scope="module")
def problem(model):
    return EfficiencyProblem.build(Config(), model=model)


@pytest.fixture(scope="module")
def optimum(problem):
    return problem.solve(GAMMA_21, starts=STARTS)


@pytest.fixture(scope="module")
def optimum_free(problem, optimum):
    return problem.solve(GAMMA_21, ecd=False, starts=STARTS, initial=[(optimum.z, optimum.T)])


def dense_eta(model, res, cfg: Config, points: int = DENSE_POINTS) -> tuple[float, float]:
    """Independent ``(eta, net work)`` on a dense grid (numpy + CasADi inverse dynamics)."""
    traj = res.trajectory
    t = np.arange(points) * traj.T / points
    q, dq, ddq = traj.evaluate(t)
    F = np.asarray(cfg.task.force)
    tau = np.asarray(model.inverse_dynamics.map(points)(q, dq, ddq, F, cfg.arm.to_vector()))
    P = tau * dq
    d = cfg.drive
    if d.model == "electrical":
        P = P + np.asarray(d.R)[:, None] * (tau / (np.asarray(d.gear) * np.asarray(d.k))
                                            [:, None]) ** 2
        integrand = np.maximum(P, 0) - d.regen * np.maximum(-P, 0)
    else:
        integrand = np.maximum(P, 0)
    h = traj.T / points
    E_in = float(integrand.sum() * h)
    return cfg.task.W_out / E_in, float(P.sum() * h) if d.model == "mechanical" else 0.0


# -- the reported optimum ------------------------------------------------------------------

def test_optimum_verified_and_boundary_conditions(optimum, problem):
    assert optimum.success and optimum.status in (SolveStatus.SOLVED, SolveStatus.ACCEPTABLE)
    assert optimum.verification is not None and optimum.verification.passed
    traj = optimum.trajectory
    q, dq, _ = traj.evaluate([0.0, 0.5 * traj.T])
    ev = problem.evaluator
    assert np.max(np.abs(q[:, 0] - ev.qA)) < BC_TOL
    assert np.max(np.abs(q[:, 1] - ev.qB)) < BC_TOL
    assert np.max(np.abs(dq)) < BC_TOL
    # c is the boundary map of z
    c = ev.averages.bmap.coefficients(optimum.z, ev.qA, ev.qB)
    np.testing.assert_allclose(optimum.c, c, rtol=0, atol=1e-14)


def test_optimum_eta_matches_independent_recomputation(optimum, model):
    eta, work = dense_eta(model, optimum, Config())
    assert abs(optimum.eta - eta) / eta < DENSE_RTOL
    assert abs(optimum.eta_nodes - optimum.eta) / optimum.eta <= ETA_RTOL
    assert optimum.W_out == pytest.approx(W_OUT_DEFAULT, rel=1e-12)  # -F.(B - A) = 5 N * 1.2 m
    assert optimum.E_in == pytest.approx(optimum.W_out / optimum.eta, rel=1e-12)
    # net joint work per cycle = oint -F . v_ee dt = 0
    assert abs(work) < WORK_RTOL * optimum.E_in
    assert abs(float(np.sum(optimum.work_net))) < WORK_RTOL * optimum.E_in


def test_optimum_constraints_hold_on_fine_grid(optimum):
    assert optimum.phi12_avg >= -CONSTR_ATOL
    assert optimum.second_law <= CONSTR_ATOL
    assert 0.5 <= optimum.T <= 10.0
    assert np.all(np.abs(optimum.z) <= 1.5)
    # gamma_21 is the sup of E1/E2, so the second-law row cannot bind
    assert optimum.energy_ratio < GAMMA_21
    assert optimum.active["second_law"] is False
    assert optimum.constraint_slacks["ecd_class"] == pytest.approx(optimum.phi12_avg)


def test_ecd_optimum_never_better_than_unconstrained(optimum, optimum_free):
    assert optimum_free.success
    assert optimum_free.eta >= optimum.eta * (1 - ETA_RTOL)
    assert optimum_free.constraint_slacks["ecd_class"] is None
    assert optimum_free.active["ecd_class"] is False


def test_starts_are_kept_and_spread(optimum):
    local = [s for s in optimum.starts if s.origin == "local"]
    assert len(local) == STARTS  # next to the screen's candidates
    assert {s.origin for s in optimum.starts} <= {"local", "screen"}
    T0 = [s.T0 for s in local]
    assert all(0.5 < t < 10.0 for t in T0) and T0 == sorted(T0)
    np.testing.assert_allclose(np.diff(np.log(T0)), np.log(20.0) / STARTS, rtol=1e-12)
    assert optimum.stats["converged"] == sum(s.success for s in optimum.starts)
    d = optimum.to_dict()
    assert d["status"] == optimum.status.value and len(d["starts"]) == len(optimum.starts)
    assert "eta" in optimum.summary()


# -- independent references ----------------------------------------------------------------

@pytest.mark.slow  # several solves or a whole CLI run: the long suite
def test_reduced_problem_matches_brute_force(problem):
    """One free coefficient (a12), T fixed: Ipopt vs a grid search of the fine-grid eta."""
    names = problem.evaluator.averages.bmap.free_names()
    T = 2.0
    fixed = {n: 0.0 for n in names[1:]}
    fixed["T"] = T
    res = problem.solve(GAMMA_21, ecd=False, fixed=fixed, starts=2)
    assert res.success
    ev = problem.evaluator
    grid = np.linspace(-0.5, 0.5, 41)
    for _ in range(2):  # coarse, then a finer grid around the best
        etas = [ev.evaluate_free(np.r_[a, np.zeros(len(names) - 1)], T).eta for a in grid]
        best = grid[int(np.argmax(etas))]
        step = grid[1] - grid[0]
        grid = np.linspace(best - step, best + step, 21)
    assert res.T == T and np.all(res.z[1:] == 0.0)
    assert abs(res.z[0] - best) < 0.01
    assert abs(res.eta - max(etas)) / max(etas) < ETA_RTOL


def test_epigraph_objective_is_exact_positive_part(problem, model):
    """At s = max(P, 0) the epigraph objective equals the node E_in of the averages."""
    rng = np.random.default_rng(3)
    for drive in (DriveParams(), DriveParams(model="electrical", regen=0.4)):
        cfg = dataclasses.replace(Config(), drive=drive)
        par = problem.parameters(cfg, GAMMA_21)
        nlp = problem.nlp
        z, T = rng.uniform(-0.2, 0.2, nlp.n_free), 1.7
        x = np.concatenate([z, [T], nlp.slack_start(z, T, par, margin=0.0)])
        E_in = float(nlp.averages(x, par)[0])
        out = problem.evaluator.averages.of_free(z, T, problem.evaluator.qAB, cfg.task.force,
                                                 cfg.arm.to_vector(), drive.to_vector())
        names = problem.evaluator.averages.of_free.name_out()
        ref = float(dict(zip(names, out))[f"E_in_{drive.model}"])
        assert E_in == pytest.approx(ref, rel=EPI_RTOL)


def test_electrical_drive_optimum(problem, model):
    cfg = dataclasses.replace(Config(), drive=DriveParams(model="electrical", regen=0.5))
    res = problem.solve(GAMMA_21, config=cfg, starts=2)
    assert res.success and res.model == "electrical"
    eta, _ = dense_eta(model, res, cfg)
    assert abs(res.eta - eta) / eta < DENSE_RTOL
    assert res.phi12_avg >= -CONSTR_ATOL


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_gamma_below_gamma21_binds_or_is_infeasible(problem, optimum):
    """gamma = 1 < E1_avg / E2_avg at the optimum: the second law must act."""
    assert optimum.energy_ratio > 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = problem.solve(1.0, starts=2)
    if res.success:
        assert res.active["second_law"] is True
        assert res.second_law <= CONSTR_ATOL
        # phi12_avg (E1 - E2) <= 0 with E1 > E2 forces phi12_avg onto 0
        assert res.energy_ratio > 1.0 and abs(res.phi12_avg) < 1e-5
        assert res.eta <= optimum.eta * (1 + ETA_RTOL)
    else:
        assert res.status is SolveStatus.INFEASIBLE


def test_gamma_below_ratio_with_phi_min_binds(problem):
    """phi_min > 0 and gamma = 0.8: E1_avg <= 0.8 E2_avg is forced (or infeasible).

    A failure is reported as one: Ipopt's own failure, or (``unverified``) a
    point Ipopt solved whose fine-grid check fails even on the most refined
    nodes (here a start can end at ``T = T_max``, where the nodes still
    misjudge ``eta`` by 0.18%); that point still satisfies the rows it was
    solved for, and the report names the failed check.
    """
    cfg = dataclasses.replace(Config(), solve=SolveSettings(phi_min=0.05, max_iter=300))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        res = problem.solve(0.8, config=cfg, starts=1)
    if res.success:
        assert res.active["second_law"] is True
        assert res.energy_ratio <= 0.8 * (1 + 1e-6)
    elif res.status is SolveStatus.UNVERIFIED:
        assert res.message == "Solve_Succeeded"
        assert res.verification.failures
        assert res.stats["refinements"] == cfg.solve.max_refinements
        assert res.energy_ratio <= 0.8 * (1 + 1e-6)
        assert res.phi12_avg >= 0.05 * (1 - 1e-6)
    else:
        assert res.status in (SolveStatus.INFEASIBLE, SolveStatus.MAX_ITERATIONS,
                              SolveStatus.FAILED)


def test_torque_limit_below_holding_torque_is_infeasible(problem, model):
    cfg = Config()
    qA = problem.evaluator.qA
    p = cfg.arm.to_vector()
    G = np.asarray(model.gravity(qA, p)).ravel()
    J = np.asarray(model.kinematics(qA, p)[2])
    hold = G - J.T @ np.asarray(cfg.task.force)
    limits = tuple(0.5 * np.abs(hold))
    bad = dataclasses.replace(cfg, solve=SolveSettings(tau_max=limits))
    # the local start only: Ipopt's own verdict (screened starts: tests/test_global.py)
    with pytest.warns(ConvergenceWarning):
        res = problem.solve(GAMMA_21, config=bad, starts=1, screen="none")
    assert res.success is False
    assert res.status is SolveStatus.INFEASIBLE
    assert res.message == "Infeasible_Problem_Detected"
    with pytest.raises(SolverError):
        problem.solve(GAMMA_21, config=bad, starts=1, strict=True, screen="none")


@pytest.mark.slow  # several solves or a whole CLI run: the long suite
def test_feasible_torque_limit_holds_on_fine_grid(problem, optimum):
    peak = optimum.verification.max_abs_tau
    limits = (0.9 * peak[0], 1.5 * peak[1])
    cfg = dataclasses.replace(Config(), solve=SolveSettings(tau_max=limits))
    res = problem.solve(GAMMA_21, config=cfg, starts=1, initial=[(optimum.z, optimum.T)])
    assert res.success
    assert all(res.verification.max_abs_tau[i] <= limits[i] * (1 + ETA_RTOL) for i in range(2))
    assert res.eta <= optimum.eta * (1 + ETA_RTOL)


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_sweep_reuses_the_solver(problem):
    solver = problem.nlp.solver
    cfg = dataclasses.replace(Config(), task=Task(force=(0.0, -8.0)))
    res = problem.solve(GAMMA_21, config=cfg, starts=1)
    assert problem.nlp.solver is solver
    assert res.W_out == pytest.approx(9.6, rel=1e-12)


# -- bad input ------------------------------------------------------------------------------

@pytest.mark.parametrize("table, key", [
    ({"T_min": 0.0}, "solve.T_min"), ({"T_min": 3.0, "T_max": 2.0}, "solve.T_max"),
    ({"starts": 0}, "solve.starts"), ({"phi_min": -1.0}, "solve.phi_min"),
    ({"gamma": 0.0}, "solve.gamma"), ({"tau_max": [1.0, -1.0]}, "solve.tau_max[1]"),
    ({"speed_max": [1.0]}, "solve.speed_max"), ({"fine_factor": 1}, "solve.fine_factor"),
    ({"eta_rtol": 0.0}, "solve.eta_rtol"), ({"max_refinements": 9}, "solve.max_refinements"),
    ({"seed": -1}, "solve.seed"), ({"z_max": 0}, "solve.z_max"), ({"tol": 1.0}, "solve.tol"),
])
def test_solve_settings_errors_name_the_key(table, key):
    with pytest.raises(InputError, match=key.replace("[", r"\[").replace("]", r"\]")):
        Config.from_dict({"solve": table})


@pytest.mark.parametrize("table, key", [
    ({"model": "electrical", "R": 0.0, "regen": 1.0}, "degenerate"),
    ({"R": -1.0}, "drive.R"), ({"k": 0.0}, "drive.k"),
    ({"gear": -2.0}, "drive.gear"), ({"regen": 1.5}, "drive.regen"),
    ({"regen": -0.1}, "drive.regen"),
])
@pytest.mark.parametrize("name", ["drive", "efficiency"])  # [efficiency]: the old name
def test_drive_errors(table, key, name):
    with pytest.raises(InputError, match=key):
        Config.from_dict({name: table})


def test_drive_table_alias():
    new = Config.from_dict({"drive": {"model": "electrical", "regen": 0.5}})
    old = Config.from_dict({"efficiency": {"model": "electrical", "regen": 0.5}})
    assert new == old and new.drive.regen == 0.5 and new.efficiency is new.drive
    assert "drive" in new.to_dict() and "efficiency" not in new.to_dict()
    with pytest.raises(InputError, match=r"both \[drive\] and \[efficiency\]"):
        Config.from_dict({"drive": {}, "efficiency": {}})


def test_nonpositive_useful_work_is_an_error(model):
    cfg = Config(task=Task(force=(0.0, 5.0)))  # pushes up: the arm gains, W_out = -6 J
    with pytest.raises(InputError, match=r"W_out = -F.\(B-A\) = -6 J must be > 0"):
        EfficiencyProblem.build(cfg, model=model)
    with pytest.raises(InputError, match="W_out"):
        solve_efficiency(Config(task=Task(force=(5.0, 0.0))), GAMMA_21, model=model)


def test_solve_argument_errors(problem):
    with pytest.raises(InputError, match="gamma"):
        problem.solve(0.0)
    with pytest.raises(InputError, match="fixed: unknown coefficient"):
        problem.solve(GAMMA_21, fixed={"a99": 0.0})
    with pytest.raises(InputError, match="fixed.T"):
        problem.solve(GAMMA_21, fixed={"T": 20.0})
    with pytest.raises(InputError, match="must match"):
        problem.solve(GAMMA_21, config=Config.from_dict({"quadrature": {"points": 32}}))
    with pytest.raises(InputError, match="gamma"):  # checked before anything is built
        solve_efficiency(Config(), -1.0)
    # without gamma, solve_efficiency computes gamma_21 (test_result_contract.py)


def test_epigraph_rows_layout(model):
    from ecd_opt.averages import build_cycle_averages

    avg = build_cycle_averages(model, points=24)
    nlp = build_epigraph_nlp(avg)
    N = 24
    sizes = {k: s.stop - s.start for k, s in nlp.rows.items()}
    assert sizes == {"epigraph": 2 * N, "ecd_class": 1, "second_law": 1, "torque": 2 * N,
                     "speed": 2 * N, "position": 2 * N}
    assert nlp.nx == avg.bmap.n_free + 1 + 2 * N
