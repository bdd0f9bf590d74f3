"""Tests of the gamma NLP (``docs/conventions.md`` section 6) and ``ecd-opt gamma``.

References: the paper's ``gamma_21 = E1/E2 = 1.64 / 0.75`` at the hanging
point (``docs/conventions.md`` 6); brute-force random sampling through the foundation's
independent :class:`~ecd_opt.evaluate.Evaluator` (never above the NLP's sup);
the static extremals of :mod:`ecd_opt.variation.second_variation` (a second route to the
free sup).
"""

from __future__ import annotations

import json
import time
import warnings

import numpy as np
import pytest
from references import GAMMA_21

from ecd_opt import ArmParams, Config, Evaluator
from ecd_opt._io import dumps
from ecd_opt.cli.main import main
from ecd_opt.errors import ConvergenceWarning, InputError, SolverError
from ecd_opt.gamma import GammaProblem, GammaSettings, solve_gamma
from ecd_opt.status import SolveStatus
from ecd_opt.variation.second_variation import static_extremals

GAMMA_TOL = 1e-6          # paper's gamma_21 (1e-6 asked for)
Q_TOL = 1e-5              # optimiser location [rad]
CROSS_TOL = 1e-9          # NLP ratio vs the independent Evaluator averages (same N)
BRUTE_SLACK = 1e-9        # sampled ratios may not exceed the sup
PAPER_GAMMA = GAMMA_21


@pytest.fixture(scope="module")
def free_result(model):
    return solve_gamma(model=model)


@pytest.fixture(scope="module")
def task_result(model):
    return solve_gamma(task_constrained=True, model=model)


def test_free_gamma_is_the_paper_value_at_the_hanging_point(free_result):
    r = free_result
    assert r.success and r.status in (SolveStatus.SOLVED, SolveStatus.ACCEPTABLE)
    assert abs(r.gamma_21 - PAPER_GAMMA) < GAMMA_TOL
    assert abs(r.gamma_21 - 2.18667) < 5e-6  # the paper's printed digits
    assert r.static and r.harmonic_amplitude < 1e-4
    np.testing.assert_allclose(r.q_static, [-np.pi / 2, 0.0], atol=Q_TOL)
    np.testing.assert_allclose([r.E1_avg, r.E2_avg], [16.0884, 7.3575], atol=1e-9)
    assert 0.5 <= r.T <= 10.0
    assert len(r.starts) == 8 and r.n_failed == 0
    assert "immaterial" in r.summary()


def test_free_solve_is_fast(model):
    t0 = time.perf_counter()
    solve_gamma(model=model)
    assert time.perf_counter() - t0 < 3.0


def test_free_sup_beats_random_trajectories(free_result):
    """Brute force: no sampled trajectory exceeds the NLP's sup."""
    ev = Evaluator.from_config(Config())
    rng = np.random.default_rng(7)
    nc = ev.averages.basis.n_coeffs
    for _ in range(200):
        c = rng.uniform(-0.5, 0.5, nc) * rng.uniform(0, 1)
        c[0], c[nc // 2] = rng.uniform(-np.pi, np.pi, 2)
        T = rng.uniform(0.5, 10.0)
        out = ev.averages.of_coefficients(c, T, [0, -5], ArmParams().to_vector(),
                                          ev.config.drive.to_vector())
        ratio = float(out[0]) / float(out[1])
        assert ratio <= free_result.gamma_21 + BRUTE_SLACK


def test_task_constrained_gamma_matches_evaluator_and_brute_force(task_result):
    r = task_result
    assert r.success and r.task_constrained and not r.static
    ev = Evaluator.from_config(Config())
    z = ev.averages.bmap.free(r.coefficients)
    e = ev.evaluate_free(z, r.T)
    assert e.boundary_residual < 1e-12
    assert abs(e.E1_avg / e.E2_avg - r.gamma_21) < CROSS_TOL
    assert r.gamma_21 < PAPER_GAMMA  # the task forces motion away from the static sup
    rng = np.random.default_rng(3)
    n = 400
    Z = rng.uniform(-0.5, 0.5, (ev.averages.bmap.n_free, n))
    T = rng.uniform(0.5, 10.0, (1, n))
    out = ev.averages.of_free.map(n)(Z, T, ev.qAB, [0, -5], ArmParams().to_vector(),
                                     ev.config.drive.to_vector())
    ratios = np.asarray(out[0]).ravel() / np.asarray(out[1]).ravel()
    assert np.max(ratios) <= r.gamma_21 + BRUTE_SLACK


def test_free_sup_equals_best_static_extremal_at_other_parameters(model):
    """Second route: the sup over free motions is the best static extremal's E1/E2."""
    arm = ArmParams(m1=1.3, m2=0.8, I1=0.6, I2=0.9, l1=0.7, l2=0.9)
    cfg = Config(arm=arm)
    r = solve_gamma(cfg, model=model, starts=6, seed=2)
    best = static_extremals(arm, model=model)[0]
    assert r.static
    assert abs(r.gamma_21 - best.ratio) < GAMMA_TOL
    np.testing.assert_allclose(r.q_static, best.q, atol=Q_TOL)


def test_multistart_is_reproducible_for_a_seed(model):
    a = solve_gamma(model=model, starts=3, seed=11)
    b = solve_gamma(model=model, starts=3, seed=11)
    c = solve_gamma(model=model, starts=3, seed=12)
    assert [s.ratio for s in a.starts] == [s.ratio for s in b.starts]
    assert all(np.array_equal(s.x, t.x) for s, t in zip(a.starts, b.starts))
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):  # timings differ; everything else is reproducible
        d.pop("seconds")
        d["stats"].pop("seconds")
        for st in d["starts"]:
            st.pop("seconds")
            st["stats"].pop("seconds")
    assert da == db
    prob = GammaProblem.build(model=model)
    x11 = prob.start_points(GammaSettings(starts=3, seed=11))
    x12 = prob.start_points(GammaSettings(starts=3, seed=12))
    assert not np.allclose(x11, x12)
    assert [s.T for s in c.starts] != [s.T for s in a.starts]


def test_failed_starts_are_reported_not_hidden(model):
    prob = GammaProblem.build(model=model, ipopt_options={"max_iter": 8})
    res = prob.solve(settings=GammaSettings(starts=8, seed=0))
    failed = [s for s in res.starts if not s.success]
    assert failed, "max_iter = 8 should stop some starts"
    assert all(s.status is SolveStatus.MAX_ITERATIONS for s in failed)
    assert res.n_failed == len(failed) and len(res.starts) == 8
    d = json.loads(dumps(res.to_dict()))
    assert d["n_failed"] == len(failed)
    assert sum(s["status"] == "max_iterations" for s in d["starts"]) == len(failed)


def test_all_failed_warns_or_raises(model):
    prob = GammaProblem.build(model=model, ipopt_options={"max_iter": 1})
    with pytest.warns(ConvergenceWarning):
        res = prob.solve(settings=GammaSettings(starts=2))
    assert not res.success and res.status is SolveStatus.MAX_ITERATIONS
    assert res.message == "Maximum_Iterations_Exceeded"
    with pytest.raises(SolverError):
        prob.solve(settings=GammaSettings(starts=2), strict=True)


@pytest.mark.parametrize("kwargs, words", [
    ({"starts": 0}, "gamma.starts"),
    ({"T_bounds": (5.0, 1.0)}, "T_bounds.T_min must be < T_bounds.T_max"),
    ({"T_bounds": (-1.0, 1.0)}, "T_bounds.T_min must be > 0"),
    ({"T_bounds": (1.0,)}, "pair"),
    ({"seed": -1}, "gamma.seed"),
])
def test_bad_input_is_a_clear_error(model, kwargs, words):
    with pytest.raises(InputError, match=words.replace(".", r"\.").replace("(", r"\(")):
        solve_gamma(model=model, **kwargs)


def test_settings_validation_and_config_table():
    with pytest.raises(InputError, match="gamma.T_min must be < gamma.T_max"):
        GammaSettings(T_min=3.0, T_max=3.0)
    with pytest.raises(InputError, match="gamma.amplitude"):
        GammaSettings(amplitude=0.0)
    cfg = Config.from_dict({"gamma": {"starts": 2, "seed": 5, "T_max": 4.0}})
    assert cfg.gamma.starts == 2 and cfg.to_dict()["gamma"]["T_max"] == 4.0
    with pytest.raises(InputError, match="unknown key"):
        Config.from_dict({"gamma": {"start": 2}})


def test_task_problem_needs_endpoints(model):
    prob = GammaProblem.build(model=model, task_constrained=True)
    with pytest.raises(InputError, match="qAB"):
        prob.solve()


def test_config_starts_and_T_bounds_are_used(model):
    cfg = Config.from_dict({"gamma": {"starts": 2, "seed": 1, "T_min": 1.0, "T_max": 2.0}})
    r = solve_gamma(cfg, model=model, task_constrained=True)
    assert len(r.starts) == 2 and r.seed == 1
    assert all(1.0 <= s.T <= 2.0 for s in r.starts)
    assert r.active_bounds  # fast motions: the sup sits on the T or coefficient bounds


def test_cli_gamma_json(capsys):
    assert main(["gamma", "--starts", "3", "--seed", "4", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert abs(d["gamma_21"] - PAPER_GAMMA) < GAMMA_TOL and d["static"] is True
    assert len(d["starts"]) == 3 and d["seed"] == 4
    w = d["gamma_12_witness"]
    assert w["unbounded"] and w["ratio"][-1] > 100


def test_cli_gamma_text_task_and_plot(capsys, tmp_path):
    out = tmp_path / "witness.png"
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        code = main(["gamma", "--task-constrained", "--starts", "2", "--plot", str(out)])
    assert code == 0 and out.stat().st_size > 0
    text = capsys.readouterr().out
    assert "task-constrained" in text and "gamma_12 witness" in text


@pytest.mark.parametrize("argv", [
    ["gamma", "--starts", "0"],
    ["gamma", "--seed", "-3"],
    ["gamma", "--starts", "x"],
    ["gamma", "--config", "/nonexistent/cfg.toml"],
])
def test_cli_gamma_bad_input_exits_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_cli_gamma_bad_T_bounds_in_config(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[gamma]\nT_min = 4.0\nT_max = 2.0\n")
    assert main(["gamma", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "T_min" in err


def test_the_kinetic_bound_is_gamma_21_when_it_exceeds_every_motion_in_the_box(model):
    """With I2 = 0.002 kappa = 52.85 > the box optimum: gamma_21 is kappa (approached by fast
    small oscillations: the chain witness of tests/test_chain_gamma.py); the paper's arm keeps
    its static 2.18666667."""
    from ecd_opt.gamma import kinetic_bound_21

    arm = ArmParams(I2=0.002)
    kappa = kinetic_bound_21(arm)
    assert kappa == pytest.approx((0.16**2 + 1.0) * (0.25**2 + 0.002) / (0.8**2 * 0.002))
    cfg = Config(arm=arm)
    res = solve_gamma(cfg, model=model, starts=2)
    assert res.box_sup < kappa and res.gamma_21 == kappa and res.attained == "fast motions"
    assert "kinetic bound" in res.summary()
    paper = solve_gamma(Config(), model=model, starts=2)
    assert paper.attained == "static" and paper.gamma_21 == paper.box_sup
    assert paper.kinetic_bound == pytest.approx(kinetic_bound_21(ArmParams()))
    assert paper.kinetic_bound < paper.gamma_21
