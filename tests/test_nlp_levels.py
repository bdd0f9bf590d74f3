"""The NLP built per level and row set, warm starts, and the shortcuts of the main job.

Each shortcut must give the answer of the long way: the NLP without unused
limit rows, the refined levels built on first use, the ``eta_T``
continuation on the optimum's nodes, cross-seeding that skips ties.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt import _nlp
from ecd_opt.config.core import Config
from ecd_opt.efficiency._epigraph import LIMIT_ROWS, build_epigraph_nlp
from ecd_opt.efficiency.pair import CROSS_RTOL
from ecd_opt.efficiency.problem import EfficiencyProblem, limit_rows
from ecd_opt.errors import InputError


@pytest.fixture(scope="module")
def problem(model):
    return EfficiencyProblem.build(Config(), model=model)


def test_rows_follow_the_limits(problem):
    """Limit rows only when the config sets a limit; one NLP per (level, rows), kept."""
    assert not set(LIMIT_ROWS) & set(problem.nlp.rows)
    lim = Config().updated(solve={"tau_max": [50.0, 50.0], "q_max": [4.0, 4.0]})
    assert limit_rows(lim) == frozenset({"torque", "position"})
    assert limit_rows(Config().updated(solve={"speed_max": [9.0, 9.0]})) == {"speed"}
    assert limit_rows(Config().updated(solve={"keep_elbow": True})) == {"position"}
    nlp = problem.nlp_at(0, lim)
    assert {"torque", "position"} <= set(nlp.rows) and "speed" not in nlp.rows
    assert problem.nlp_at(0, lim) is nlp
    assert problem.nlp is problem.nlp_at(0) is problem.nlp_at(0, Config())
    N = problem.nlp.points
    assert nlp.ng == problem.nlp.ng + 4 * N
    assert problem.level_of(nlp) == 0
    with pytest.raises(InputError, match="families: unknown row families"):
        build_epigraph_nlp(problem.evaluator.averages, families=("torques",))


def test_level_out_of_range_is_an_input_error(problem):
    """``solve(level=)`` names the field and its range before any solve."""
    for bad in (-1, 3, 1.5, True):
        with pytest.raises(InputError, match="level"):
            problem.solve(2.5, level=bad)


def test_limit_rows_do_not_change_the_node_problem(problem):
    """The same start gives the same optimum with and without unused (infinite) limit rows."""
    cfg = Config()
    gamma = 2.5
    full = build_epigraph_nlp(problem.evaluator.averages, ipopt_options=problem.ipopt_options,
                              families=LIMIT_ROWS)
    inst = problem.instance(gamma, config=cfg)
    z0 = np.zeros(problem.nlp.n_free)
    outs = []
    for nlp in (problem.nlp, full):
        lbx, ubx, lbg, ubg = inst.bounds(nlp)
        outs.append(nlp.solver.solve(inst.x0(nlp, z0, 2.0), p=inst.par, lbx=lbx,
                                     ubx=ubx, lbg=lbg, ubg=ubg))
    assert outs[0].success and outs[1].success
    assert outs[0].f == pytest.approx(outs[1].f, rel=1e-7)
    np.testing.assert_allclose(outs[0].x, outs[1].x, rtol=1e-5, atol=1e-6)


def test_warm_start_is_the_reported_solve(default_job):
    """``warm_start`` is Ipopt's point of the reported optimum, on its level; not in JSON."""
    for r in (default_job.with_ecd, default_job.without_ecd):
        w = r.warm_start
        assert w is not None and "warm_start" not in r.to_dict()
        assert w.level == r.stats["refinements"]
        nf = r.z.size
        np.testing.assert_allclose(w.x[:nf], r.z, rtol=0, atol=0)
        assert w.x[nf] == r.T
        assert w.lam_x.size == w.x.size


def test_cross_seeding_skips_ties(default_job):
    """Two optima within CROSS_RTOL are a tie: no re-solve beyond the relaxed solve from the
    ECD optimum, made only when an ECD row binds there; eta_free >= eta_ecd still."""
    from ecd_opt.efficiency.pair import ecd_binds

    a, b = default_job.with_ecd, default_job.without_ecd
    assert b.eta >= a.eta
    if abs(b.eta - a.eta) <= CROSS_RTOL * a.eta:
        assert default_job.stats["cross_seed_rounds"] == (1 if ecd_binds(a) else 0)


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_eta_along_period_follow_matches_and_is_cheaper(model, monkeypatch):
    """Following the optimum on its nodes: every period verified, the optimum's own period
    is the optimum, no period above it (beyond the check tolerance), fewer Ipopt solves
    than the default continuation, and each answer within the fine-grid tolerance of it
    (or better)."""
    from ecd_opt.efficiency.fixed_period import default_periods, eta_along_period

    gamma = 2.5
    prob = EfficiencyProblem.build(model=model)
    opt = prob.solve(gamma, starts=1)
    assert opt.success and opt.warm_start is not None
    periods = default_periods(opt, 0.5, 10.0, 5)
    assert np.any(np.abs(periods - opt.T) <= 1e-12 * opt.T)
    counts = {"n": 0}
    solve = _nlp.NlpSolver.solve

    def counted(self, *a, **k):
        counts["n"] += 1
        return solve(self, *a, **k)

    monkeypatch.setattr(_nlp.NlpSolver, "solve", counted)
    slow = eta_along_period(prob, gamma, periods, initial=[(opt.z, opt.T)])
    n_slow, counts["n"] = counts["n"], 0
    fast = eta_along_period(prob, gamma, periods, initial=[(opt.z, opt.T)],
                            level=opt.warm_start.level, follow=opt)
    n_fast = counts["n"]
    assert fast.success.all() and slow.success.all()
    k = int(np.argmin(np.abs(fast.T - opt.T)))
    assert fast.eta[k] == opt.eta
    assert np.all(fast.eta <= opt.eta * (1 + opt.config.solve.eta_rtol))
    assert np.all(fast.eta >= slow.eta * (1 - opt.config.solve.eta_rtol))
    assert n_fast < n_slow


def test_next_level_skips_levels_that_would_fail_again():
    """The N^-2 prediction: 6.4e-3 at level 0 -> level 2; 1.3e-3 -> next; limits -> next."""
    from types import SimpleNamespace

    from ecd_opt.efficiency.problem import next_level

    def rep(gap, failures=("eta_nodes_vs_fine",)):
        return SimpleNamespace(eta_rel_diff=gap, failures=failures)

    assert next_level(rep(6.4e-3), 0, 2, 1e-3) == 2  # 6.4e-3 / 4 = 1.6e-3 would fail again
    assert next_level(rep(1.3e-3), 1, 2, 1e-3) == 2
    assert next_level(rep(1.5e-3), 0, 2, 1e-3) == 1  # 1.5e-3 / 4 < 5e-4
    assert next_level(rep(1.0), 0, 2, 1e-3) == 2  # capped at the top level
    assert next_level(rep(6.4e-3, ("eta_nodes_vs_fine", "torque_1")), 0, 2, 1e-3) == 1
    assert next_level(rep(float("nan")), 0, 3, 1e-3) == 1


def test_period_seed_is_the_nearest_known_optimum_in_log_T():
    """Each fixed period starts from the optimum (warm) or the verified local optimum
    nearest to it in log T (cold); unverified optima and ties do not take it."""
    from types import SimpleNamespace

    from ecd_opt.efficiency.fixed_period import period_seed

    warm = object()
    local = (SimpleNamespace(T=3.0, verified=True, z=np.array([0.0])),   # the optimum itself
             SimpleNamespace(T=1.8, verified=True, z=np.array([1.0])),
             SimpleNamespace(T=6.0, verified=False, z=np.array([2.0])))
    follow = SimpleNamespace(T=3.0, z=np.array([0.0]), warm_start=warm, local_optima=local)
    for T, z, w in ((2.2, 1.0, None), (1.5, 1.0, None), (4.2, 0.0, warm), (6.0, 0.0, warm),
                    (3.0, 0.0, warm), (np.sqrt(3.0 * 1.8), 0.0, warm)):
        z0, w0 = period_seed(follow, T)
        assert z0[0] == z and w0 is w, T


def _small_nlp(model, springs, families):
    """The epigraph NLP on 16 nodes, 3 harmonics (with one node's derivatives)."""
    from ecd_opt.averages import build_cycle_averages
    from ecd_opt.efficiency._epigraph import build_epigraph_nlp

    return build_epigraph_nlp(build_cycle_averages(model, harmonics=3, points=16),
                              springs=springs, families=families)


def _random_points(nlp, rng, count=3):
    """``count`` random ``(x, par)``: ``x`` of scale 0.3 with ``T`` in [1.5, ...), ``par``
    uniform in [0.1, 2]."""
    n_par = nlp.solver.solver.size1_in("p")
    for _ in range(count):
        xv = 0.3 * rng.standard_normal(nlp.nx)
        xv[nlp.n_free] = 1.5 + abs(xv[nlp.n_free])
        yield xv, rng.uniform(0.1, 2.0, n_par)


@pytest.mark.parametrize("springs", [False, True])
@pytest.mark.parametrize("families", [(), ("torque", "speed", "position")])
def test_lagrangian_hessian_from_one_node_is_casadis_own(model, springs, families):
    """The Hessian built from one node's derivatives equals CasADi's Hessian of the unrolled
    Lagrangian (``hessian(sigma f + lambda . g)``) at random points, parameters and
    multipliers, with and without springs and limit rows."""
    import casadi as ca

    nlp = _small_nlp(model, springs, families)
    S = nlp.solver.solver
    x = ca.SX.sym("x", nlp.nx)
    p = ca.SX.sym("p", S.size1_in("p"))
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", nlp.ng)
    L = lam_f * S.get_function("nlp_f")(x, p) + ca.dot(lam_g, S.get_function("nlp_g")(x, p))
    ref = ca.Function("ref", [x, p, lam_f, lam_g], [ca.triu(ca.hessian(L, x)[0])])
    mine = S.get_function("nlp_hess_l")
    rng = np.random.default_rng(7)
    for xv, pv in _random_points(nlp, rng):
        args = (xv, pv, rng.uniform(0.1, 2.0), rng.standard_normal(nlp.ng))
        A = np.array(ca.densify(ref(*args)))
        B = np.array(ca.densify(mine(*args)))
        assert np.abs(B - A).max() <= 1e-12 * np.abs(A).max()


@pytest.mark.parametrize("springs", [False, True])
@pytest.mark.parametrize("families", [(), ("torque", "speed", "position")])
def test_constraint_jacobian_from_one_node_is_casadis_own(model, springs, families):
    """The constraint rows and their Jacobian built from one node equal ``g`` and CasADi's
    ``jacobian(g, x)`` at random points and parameters, with and without springs and limit
    rows."""
    import casadi as ca

    nlp = _small_nlp(model, springs, families)
    S = nlp.solver.solver
    x = ca.SX.sym("x", nlp.nx)
    p = ca.SX.sym("p", S.size1_in("p"))
    g = S.get_function("nlp_g")
    ref = ca.Function("ref", [x, p], [g(x, p), ca.jacobian(g(x, p), x)])
    mine = S.get_function("nlp_jac_g")
    for xv, pv in _random_points(nlp, np.random.default_rng(8)):
        (g_ref, J_ref), (g_mine, J_mine) = ref(xv, pv), mine(xv, pv)
        np.testing.assert_allclose(np.array(g_mine), np.array(g_ref), rtol=0,
                                   atol=1e-13 * np.abs(np.array(g_ref)).max())
        A, B = np.array(ca.densify(J_ref)), np.array(ca.densify(J_mine))
        assert np.abs(B - A).max() <= 1e-12 * np.abs(A).max()
