"""The global phase, the landscape of local optima, joint limits and cross-seeding.

References: the electrical-drive case of issue 9 (``R = k = gear = 1``,
``regen = 0``), whose best optimum ``eta = 0.23856`` at ``T = 6.23 s`` (an
elbow flip) was found by a wide 16-start search and confirmed by ``ecd-opt
evaluate``; the default solve's 4-harmonic optimum padded with zeros is a
6-harmonic motion (so 6 harmonics can never be worse); relaxation (the ECD
optimum is feasible without ECD); identities of the screen evaluator
against the NLP's own node Functions.
"""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest

from ecd_opt.batch import SCREEN_OUTPUTS, SCREEN_PARAMS
from ecd_opt.cli.main import main
from ecd_opt.config.core import Config, FourierSettings
from ecd_opt.config.drive import DRIVE_SIZE, DriveParams
from ecd_opt.config.solve import SolveSettings
from ecd_opt.efficiency.landscape import cluster
from ecd_opt.efficiency.problem import (
    EfficiencyProblem,
    check_efficiency_task,
    pad_harmonics,
    position_bounds,
)
from ecd_opt.efficiency.screen import ScreenBounds, merit, screen, spread_best
from ecd_opt.errors import ConvergenceWarning, InputError
from ecd_opt.fourier import BoundaryMap, FourierBasis, FourierTrajectory
from ecd_opt.job import run_job

GAMMA_21 = 1.64 / 0.75  # docs/conventions.md: E1/E2 at the hanging point
ELECTRICAL_ETA = 0.2385  # issue 9: verified wide-search optimum 0.23856
HARMONICS_RTOL = 1e-6  # more harmonics never lose, up to solver tolerance
PAD_ATOL = 1e-12  # padded motion equals the original [rad]
SCREEN_RTOL = 1e-10  # screen evaluator vs the NLP's node Functions
POSITION_ATOL = 1e-4  # fine-grid overshoot of a node-enforced position bound [rad]
ELECTRICAL = DriveParams(model="electrical", R=1.0, k=1.0, gear=1.0, regen=0.0)
GEARING_ETA = 0.4775  # default electrical gearing: best known optimum 0.477563 (the suite)


def electrical(**solve: object) -> Config:
    return Config(drive=ELECTRICAL, solve=SolveSettings(**solve))  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def el_problem(model):
    return EfficiencyProblem.build(electrical(), model=model)


# -- fast identities ---------------------------------------------------------------------------

def test_pad_harmonics_is_the_same_motion():
    rng = np.random.default_rng(1)
    qA, qB = np.array([-0.7, 1.2]), np.array([0.3, 0.9])
    low, high = BoundaryMap(FourierBasis(4)), BoundaryMap(FourierBasis(6))
    z4 = rng.uniform(-0.3, 0.3, low.n_free)
    c4 = low.coefficients(z4, qA, qB)
    z6 = pad_harmonics(c4, high, qA, qB)
    t = np.linspace(0.0, 2.0, 57)
    for a, b in zip(FourierTrajectory.from_coefficients(c4, 2.0).evaluate(t),
                    FourierTrajectory.from_coefficients(high.coefficients(z6, qA, qB),
                                                        2.0).evaluate(t)):
        np.testing.assert_allclose(a, b, atol=PAD_ATOL)


def test_screen_evaluator_matches_the_nlp_nodes(el_problem):
    prob = el_problem
    nlp = prob.nlp
    par = prob.parameters(prob.config, GAMMA_21)
    rng = np.random.default_rng(2)
    X = np.column_stack([rng.uniform(-0.3, 0.3, (5, nlp.n_free)), rng.uniform(1, 6, 5)])
    fig = prob.screener.evaluate(X, par)
    assert fig.shape == (5, len(SCREEN_OUTPUTS))
    for row, x in zip(fig, X):
        z, T = x[:-1], float(x[-1])
        P = np.asarray(nlp.node_powers(z, T, par))
        s = np.maximum(P, 0.0).T.ravel()
        xx = np.concatenate([z, [T], s])
        E_in, phi, E1, E2, _ = (float(a) for a in nlp.averages(xx, par))
        np.testing.assert_allclose(row[:4], [E_in, phi, E1, E2], rtol=SCREEN_RTOL)
        c = prob.evaluator.averages.bmap.coefficients(z, par[0:2], par[2:4])
        nd = dict(zip(prob.evaluator.averages.nodes.name_out(), prob.evaluator.averages.nodes(
            c, T, par[4:6], par[6:16], par[16:16 + DRIVE_SIZE])))
        tau, dq, q = (np.asarray(nd[k]) for k in ("tau", "dq", "q"))
        want = [*np.abs(tau).max(1), *np.abs(dq).max(1), q[0].min(), q[0].max(), q[1].min(),
                q[1].max()]
        np.testing.assert_allclose(row[4:], want, rtol=SCREEN_RTOL)


def test_screen_evaluator_is_the_same_for_any_call_size(el_problem):
    prob = el_problem
    scr = prob.screener
    par = prob.parameters(prob.config, GAMMA_21)
    rng = np.random.default_rng(7)
    n = 2 * scr.chunk + 3
    X = np.column_stack([rng.uniform(-0.5, 0.5, (n, scr.n_features - 1)), rng.uniform(1, 6, n)])
    whole = scr.evaluate(X, par)
    one = np.vstack([np.asarray(scr.function(x, par[:SCREEN_PARAMS])).T for x in X[:3]])
    np.testing.assert_array_equal(whole[:3], one)
    for size in (1, 105, scr.chunk - 1, scr.chunk, scr.chunk + 1):
        np.testing.assert_array_equal(scr.evaluate(X[:size], par), whole[:size])


def test_merit_ranks_feasible_by_efficiency_and_penalises_violations():
    b = ScreenBounds(W_out=6.0, ecd=True, phi_min=0.0, gamma=GAMMA_21,
                     tau_max=np.array([5.0, np.inf]), speed_max=np.full(2, np.inf),
                     q_lo=np.array([-np.inf, 0.05]), q_hi=np.full(2, np.inf))
    base = np.array([12.0, 0.1, 1.0, 1.0, 4.0, 1.0, 1.0, 1.0, -1.0, 1.0, 0.5, 1.0])
    fig = np.tile(base, (5, 1))
    fig[1, 0] = 24.0  # half as efficient
    fig[2, 1] = -0.2  # ECD class violated
    fig[3, 4] = 6.0  # torque limit violated
    fig[4, 10] = -0.2  # elbow branch left
    f = merit(fig, b)
    assert f[0] == pytest.approx(2.0)
    assert f[1] == pytest.approx(4.0)
    assert all(f[k] > f[0] for k in (2, 3, 4))


def test_spread_best_skips_copies_of_one_basin():
    U = np.array([[0.5, 0.5], [0.52, 0.5], [0.1, 0.9], [0.9, 0.1]])
    f = np.array([1.0, 1.1, 2.0, 3.0])
    assert spread_best(U, f, 3) == [0, 2, 3]


def test_cluster_groups_equal_optima_best_first():
    c = [np.zeros(3), np.full(3, 0.5), np.full(3, 1e-4), np.full(3, 0.5 + 2e-3)]
    T = [2.0, 3.0, 2.0 * (1 + 1e-4), 3.0]
    groups = cluster(c, T, [1.0, 2.0, 1.5, 0.5])
    assert groups == [[1], [2, 0], [3]]


def test_screen_is_seeded_and_reproducible(el_problem):
    prob = el_problem
    par = prob.parameters(prob.config, GAMMA_21)
    inst = prob.instance(GAMMA_21)
    lo, hi = inst.lo.copy(), inst.hi.copy()
    lo[:-1], hi[:-1] = -0.3, 0.3
    b = ScreenBounds(W_out=float(par[-1]), ecd=True, phi_min=0.0, gamma=GAMMA_21,
                     tau_max=np.full(2, np.inf), speed_max=np.full(2, np.inf),
                     q_lo=np.full(2, -np.inf), q_hi=np.full(2, np.inf))
    runs = [screen(prob.screener, par, lo, hi, b, method=m, budget=600, count=3, seed=s)
            for m, s in (("de", 3), ("de", 3), ("de", 4), ("random", 3), ("random", 3))]
    same = [np.concatenate([np.append(z, T) for z, T in r[0]]) for r in runs]
    np.testing.assert_array_equal(same[0], same[1])
    np.testing.assert_array_equal(same[3], same[4])
    assert not np.array_equal(same[0], same[2])
    assert runs[0][1].evaluations >= 600 * 0.8 and runs[3][1].evaluations == 600
    for starts, _ in runs:
        for z, T in starts:
            assert np.all(np.abs(z) <= 0.3) and lo[-1] <= T <= hi[-1]


def test_free_harmonics_follow_the_coefficient_names():
    for m, tb in ((4, 0.5), (6, 0.3), (2, 0.7)):
        bmap = BoundaryMap(FourierBasis(m), tb_fraction=tb)
        want = [int(name[2:]) for name in bmap.free_names()]  # "a1j" / "b2j": harmonic j
        assert bmap.free_harmonics().tolist() == want
    assert BoundaryMap(FourierBasis(4)).free_harmonics().tolist() == [2, 3, 4, 3, 4] * 2


class _Bowl:
    """Fake screen evaluator: ``E_in`` a narrow bowl at ``z*`` (no highest harmonic)."""

    def __init__(self, zstar: np.ndarray, T: float) -> None:
        self.zstar, self.T, self.calls = zstar, T, []

    def evaluate(self, X: np.ndarray, par: np.ndarray) -> np.ndarray:
        self.calls.append(X.copy())
        d = np.sum((X[:, :-1] - self.zstar) ** 2, axis=1) + np.log(X[:, -1] / self.T) ** 2
        fig = np.zeros((X.shape[0], len(SCREEN_OUTPUTS)))
        fig[:, 0] = 1.0 + 50.0 * d  # E_in [J]; W_out = 1
        fig[:, 2] = fig[:, 3] = 1.0
        return fig


def test_de_screen_searches_the_lower_harmonics_first_then_the_whole_box():
    order = np.array([2, 3, 4, 3, 4, 2, 3, 4, 3, 4, 0])
    zstar = np.where(order[:-1] < 4, 0.9, 0.0) * np.array([1, -1] * 5)
    ev = _Bowl(zstar, 3.0)
    lo, hi = np.r_[np.full(10, -1.5), 0.5], np.r_[np.full(10, 1.5), 10.0]
    b = ScreenBounds(W_out=1.0, ecd=False, phi_min=0.0, gamma=1.0,
                     tau_max=np.full(2, np.inf), speed_max=np.full(2, np.inf),
                     q_lo=np.full(2, -np.inf), q_hi=np.full(2, np.inf))
    starts, rep = screen(ev, np.zeros(1), lo, hi, b, method="de", budget=6000, count=3, seed=0,
                         order=order)
    X = np.vstack(ev.calls)
    assert rep.evaluations == X.shape[0] == 6000
    first = X[: 3000 // (15 * 7) * 15 * 7]  # whole generations of the 7-coordinate stage
    top = order[:-1] == 4
    assert np.all(first[:, :-1][:, top] == 0.0) and np.ptp(first[:, :-1][:, ~top]) > 2.0
    assert np.ptp(X[-1000:, :-1][:, top]) > 0.0  # then the whole box
    z, T = starts[0]
    assert np.max(np.abs(z - zstar)) < 0.1 and abs(T / 3.0 - 1.0) < 0.05
    assert rep.best_eta > 1.0 / (1.0 + 50.0 * 0.05)


def test_screen_box_defaults_to_the_nlp_box():
    assert SolveSettings().screen_z is None
    assert SolveSettings().screen_half_width == SolveSettings().z_max
    assert SolveSettings(z_max=0.8).screen_half_width == 0.8
    assert SolveSettings(screen_z=0.3).screen_half_width == 0.3
    assert "screen_z" not in SolveSettings().to_dict()


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_serial_and_parallel_starts_give_the_same_result(el_problem):
    kw = {"starts": 2, "seed": 5, "screen": "random"}
    cfg = electrical(screen_budget=300, polish=2, max_refinements=0, fine_factor=16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        a = el_problem.solve(GAMMA_21, config=cfg, workers=1, **kw)
        b = el_problem.solve(GAMMA_21, config=cfg, workers=2, **kw)
    assert a.stats["workers"] == 1 and b.stats["workers"] == 2
    np.testing.assert_array_equal(a.z, b.z)
    assert a.T == b.T and a.eta == b.eta
    assert [s.eta_nodes for s in a.starts] == [s.eta_nodes for s in b.starts]
    origins = [s.origin for s in a.starts]
    assert origins == [s.origin for s in b.starts]
    # the first search's starts in order; then, where they disagreed, the further
    # searches' (efficiency.second_search: the screen's reserve, other screens)
    assert origins[:4] == ["screen", "screen", "local", "local"]
    assert set(origins[4:]) <= {"screen_reserve", "second_screen"}
    assert (len(origins) > 4) == (a.certainty.screens > 1)


# -- limits --------------------------------------------------------------------------------------

def test_position_bounds_and_infeasible_limits():
    cfg = Config(solve=SolveSettings(keep_elbow=True, elbow_margin=0.1))
    lo, hi = position_bounds(cfg)
    assert lo[1] == 0.1 and np.isinf(lo[0]) and np.all(np.isinf(hi))
    qA, qB = cfg.task.joint_endpoints(cfg.arm)
    check_efficiency_task(Config(solve=SolveSettings(q_min=(-3.0, 0.0), q_max=(3.0, 3.0))))
    with pytest.raises(InputError, match="task.B needs q1"):
        check_efficiency_task(Config(solve=SolveSettings(q_max=(qB[0] - 0.01, 4.0))))
    with pytest.raises(InputError, match="task.A needs q2"):
        check_efficiency_task(Config(solve=SolveSettings(q_min=(-4.0, qA[1] + 0.01))))
    with pytest.raises(InputError, match="solve.q_max"):
        SolveSettings(q_min=(0.0, 0.0), q_max=(1.0, -1.0))


def test_position_limit_holds_on_the_fine_grid(problem_default):
    """A bound halfway between the end points and the free optimum's excursion binds."""
    prob, base = problem_default
    qA, qB = prob.evaluator.qA, prob.evaluator.qB
    rng = base.verification.q_range
    # the joint and side where the optimum swings furthest beyond its end points
    swing = [(rng[i][1] - max(qA[i], qB[i]), i, "max") for i in range(2)]
    swing += [(min(qA[i], qB[i]) - rng[i][0], i, "min") for i in range(2)]
    size, i, side = max(swing)
    assert size > 1e-3  # the unconstrained optimum leaves [lo, hi] by 0.5 size
    lo, hi = [-4.0, -4.0], [4.0, 4.0]
    if side == "max":
        hi[i] = max(qA[i], qB[i]) + 0.5 * size
    else:
        lo[i] = min(qA[i], qB[i]) - 0.5 * size
    cfg = dataclasses.replace(prob.config, solve=dataclasses.replace(
        prob.config.solve, q_min=tuple(lo), q_max=tuple(hi)))
    res = prob.solve(GAMMA_21, config=cfg, starts=2, screen="none")
    assert res.success
    got = res.verification.q_range[i]
    assert got[1] <= hi[i] + POSITION_ATOL and got[0] >= lo[i] - POSITION_ATOL
    names = {c.name for c in res.verification.checks}
    assert {"q_min_1", "q_max_2"} <= names


@pytest.fixture(scope="module")
def problem_default(model):
    prob = EfficiencyProblem.build(Config(), model=model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        base = prob.solve(GAMMA_21, starts=2, screen="none")
    return prob, base


def test_torque_limit_below_holding_torque_not_verified_with_the_screen(problem_default, model):
    """Screened starts may satisfy the limit at the nodes only; never a verified answer."""
    prob, _ = problem_default
    cfg = prob.config
    qA = prob.evaluator.qA
    p = cfg.arm.to_vector()
    G = np.asarray(model.gravity(qA, p)).ravel()
    J = np.asarray(model.kinematics(qA, p)[2])
    hold = G - J.T @ np.asarray(cfg.task.force)
    bad = dataclasses.replace(cfg, solve=SolveSettings(tau_max=tuple(0.5 * np.abs(hold)),
                                                       screen_budget=500, polish=2))
    with pytest.warns(ConvergenceWarning):
        res = prob.solve(GAMMA_21, config=bad, starts=1)
    assert res.success is False
    assert res.status.value in ("infeasible", "unverified")


# -- the targets of issue 9 ----------------------------------------------------------------------

@pytest.mark.slow
def test_electrical_case_found_and_no_negative_price(model):
    job = run_job(electrical(), model=model)
    a, b = job.with_ecd, job.without_ecd
    assert a.success and b.success
    assert a.eta >= ELECTRICAL_ETA
    assert b.eta >= a.eta
    assert job.price["delta_eta"] >= 0.0
    best = a.local_optima[0]
    assert best.verified and best.eta == pytest.approx(a.eta, rel=1e-3)
    assert best.elbow_flip  # the optimum passes the straight arm
    d = job.to_dict()
    assert d["with_ecd"]["local_optima"] and d["without_ecd"]["local_optima"]
    assert "distinct" in job.summary()


@pytest.mark.slow
def test_default_gearing_elbow_flip_found_on_a_seed_that_used_to_miss(model):
    # a single DE plus uniform candidates in |z| <= 0.5 ended at eta = 0.4126 for this
    # seed; the best motion needs z = 1.39 rad on the elbow, outside that box
    cfg = Config(drive=DriveParams(model="electrical"), solve=SolveSettings(seed=1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        r = EfficiencyProblem.build(cfg, model=model).solve(GAMMA_21)
    assert r.success and r.eta >= GEARING_ETA
    assert r.local_optima[0].elbow_flip


@pytest.mark.slow
def test_keep_elbow_stays_on_the_branch_and_costs_efficiency(el_problem):
    cfg = electrical(keep_elbow=True)
    res = el_problem.solve(GAMMA_21, config=cfg)
    assert res.success
    assert res.verification.q_range[1][0] > 0.0  # elbow up over the whole fine grid
    # the margin holds at the nodes and, between them, within the verification tolerance
    assert res.verification.q_range[1][0] >= cfg.solve.elbow_margin - cfg.solve.eta_rtol
    assert res.eta < ELECTRICAL_ETA
    assert not any(o.elbow_flip for o in res.local_optima if o.verified)


@pytest.mark.slow
def test_more_harmonics_never_lose(model):
    res = {}
    for m in (4, 6):
        cfg = Config(fourier=FourierSettings(m))
        prob = EfficiencyProblem.build(cfg, model=model)
        assert (prob.lower is not None) == (m > 4)
        res[m] = prob.solve(GAMMA_21)
        assert res[m].success
    assert res[6].eta >= res[4].eta * (1 - HARMONICS_RTOL)
    assert res[6].stats["points"] >= res[4].stats["points"]
    assert "lower_harmonics" in [s.origin for s in res[6].starts]


# -- bad input -----------------------------------------------------------------------------------

@pytest.mark.parametrize("toml, needle", [
    ("[solve]\nq_min = [-3.0, 1.6]\n", "task.A needs q2"),
    ("[solve]\nq_max = [-1.0, 3.0]\n", "needs q1"),
    ("[solve]\nscreen_budget = -5\n", "solve.screen_budget"),
    ("[solve]\nscreen = \"everything\"\n", "solve.screen"),
    ("[solve]\nworkers = 0\n", "solve.workers"),
    ("[solve]\npolish = -1\n", "solve.polish"),
    ("[solve]\nscreen_z = 2.0\n", "solve.screen_z"),
    ("[solve]\nkeep_elbow = 1\n", "solve.keep_elbow"),
    ("[task]\nelbow = -1\n[solve]\nkeep_elbow = true\nq_max = [4.0, -1.7]\n",
     "task.A needs q2"),
])
def test_bad_limits_screen_workers_exit_2_nothing_written(tmp_path, capsys, toml, needle):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    out = tmp_path / "res"
    assert main(["solve", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_result_json_lists_local_optima(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[solve]\nstarts = 1\ngamma = 2.5\nscreen_budget = 300\npolish = 1\n")
    out = tmp_path / "res"
    assert main(["solve", "--config", str(cfg), "--out", str(out), "--no-plots"]) == 0
    d = json.loads((out / "result.json").read_text())
    for key in ("with_ecd", "without_ecd"):
        opts = d[key]["local_optima"]
        assert opts and {"eta", "T", "phi12_avg", "E1_avg", "E2_avg", "count", "elbow_flip",
                         "tau_peak", "verified"} <= set(opts[0])
        assert d[key]["screen"]["method"] == "de"
    assert d["without_ecd"]["eta"] >= d["with_ecd"]["eta"]
    assert "local optima with ECD" in capsys.readouterr().out
