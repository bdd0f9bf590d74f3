"""Spring co-design on a chain: parallel springs of every joint as unknowns of the NLP.

References: CasADi's own derivatives of the NLP unrolled over the nodes (the one-node
Jacobian and Hessian with the spring states, to rounding); the node input energy is
convex in ``(k, k q0)`` for a fixed motion, so no sampled spring of the box may beat the
inner solve; more freedom never loses (co-design against the rigid chain and against the
same problem with the springs fixed at the co-design's own), every optimum verified on
the fine grid; the evaluator of the co-designed motion with that spring fixed (its eta).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.averages import build_cycle_averages
from ecd_opt.config.core import Config
from ecd_opt.config.drive import drive_layout
from ecd_opt.config.springs import rest_angles
from ecd_opt.efficiency._chain_epigraph import build_chain_epigraph_nlp, chain_layout
from ecd_opt.efficiency.instance import parameters
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.springs import best_spring, build_inner_spring_solver, feasible_spring
from ecd_opt.evaluate import Evaluator
from ecd_opt.model import build_chain_model
from ecd_opt.task import chain_tip

#: the one-node derivatives against CasADi's (relative to the largest entry)
DERIV_REL = 1e-12
#: no sampled spring may beat the convex optimum by more than rounding (relative)
GRID_REL = 1e-9
#: the rest-range rows of the inner solve [N m] (Ipopt's constraint tolerance)
ROW_ATOL = 1e-6
#: the co-designed motion evaluated with its spring fixed, against the solve's eta
EVAL_REL = 1e-9

LINKS = [{"m": 1.0, "I": 0.1, "l": 0.6, "lc": 0.3}, {"m": 1.2, "I": 0.1, "l": 0.7, "lc": 0.3},
         {"m": 0.5, "I": 0.05, "l": 0.4, "lc": 0.2}]
TASK = {"A": [1.0, -0.8], "B": [1.0, 0.4], "phi_A": -1.0, "phi_B": 0.5, "force": [0.0, -5.0]}
CODESIGN = {"stiffness_max": [3.0, 3.0, 3.0], "rest_range": [[-1.0, 1.0]] * 3}


def chain(springs=None, **solve):
    return Config.from_dict({"arm": {"links": LINKS}, "task": TASK,
                             "springs": springs or {},
                             "solve": {"screen": "none", "starts": 1, "gamma": 3.0, **solve}})


# --- the NLP ----------------------------------------------------------------------------------

def test_chain_codesign_parameters_rows_and_unknowns():
    cfg = chain(CODESIGN)
    par = parameters(cfg, 3.0)
    assert par.size == sum(k for _, k in chain_layout(3, springs=True))
    i = sum(k for name, k in chain_layout(3, springs=True)[:5])  # after qAB, F, p, drive, AB
    np.testing.assert_array_equal(par[i:i + 6], [-1.0] * 3 + [1.0] * 3)
    N = 20
    nlp = build_chain_epigraph_nlp(build_cycle_averages(build_chain_model(3), points=N),
                                   families=(), springs=True)
    assert nlp.rows["spring_rest"].stop - nlp.rows["spring_rest"].start == 6
    assert nlp.n_spring == 6 and nlp.nx == nlp.n_free + 1 + 3 * N + 6
    x = np.arange(nlp.nx, dtype=float)
    np.testing.assert_array_equal(nlp.spring_of(x), x[nlp.n_free + 1 + 3 * N:][:6])
    assert parameters(chain(), 3.0).size == sum(k for _, k in chain_layout(3))


@pytest.mark.parametrize("n, free", [(3, False), (3, True), (4, False)])
def test_chain_codesign_node_derivatives_equal_casadi_s(n, free):
    av = build_cycle_averages(build_chain_model(n), harmonics=2, points=9)
    a = build_chain_epigraph_nlp(av, node_derivatives=True, free_postures=free, springs=True)
    b = build_chain_epigraph_nlp(av, node_derivatives=False, free_postures=free, springs=True)
    assert a.rows == b.rows and a.nx == b.nx and "spring_rest" in a.rows
    rng = np.random.default_rng(n + free)
    par = rng.uniform(0.2, 1.0, sum(k for _, k in chain_layout(n, springs=True)))
    x = rng.normal(0.0, 0.3, a.nx)
    x[a.n_free] = 1.7
    lam = rng.normal(size=a.ng)
    (ga, Ja), (gb, Jb) = (tuple(m.full() for m in nlp.solver.solver.get_function(
        "nlp_jac_g")(x, par)) for nlp in (a, b))
    Ha, Hb = (np.triu(nlp.solver.solver.get_function("nlp_hess_l")(x, par, 0.7, lam).full())
              for nlp in (a, b))
    np.testing.assert_allclose(ga, gb, rtol=0, atol=DERIV_REL * np.abs(gb).max())
    np.testing.assert_allclose(Ja, Jb, rtol=0, atol=DERIV_REL * np.abs(Jb).max())
    np.testing.assert_allclose(Ha, Hb, rtol=0, atol=DERIV_REL * np.abs(Hb).max())


# --- the exact best spring of a chain's motion ------------------------------------------------

@pytest.mark.parametrize("drive", [{}, {"model": "electrical", "R": 0.5, "regen": 0.4,
                                        "bus": "shared"}])
def test_inner_spring_of_three_joints_beats_every_sampled_spring(drive):
    cfg = Config.from_dict({"arm": {"links": LINKS}, "task": TASK, "drive": drive,
                            "springs": CODESIGN})
    ev = Evaluator.from_config(cfg)
    rng = np.random.default_rng(3)
    traj = ev.trajectory(rng.uniform(-0.15, 0.15, ev.averages.bmap.n_free), 1.8)
    best = best_spring(ev, traj)
    assert best.success and best.E_in_nodes <= best.E_in_rigid_nodes
    sp = best.spring
    assert np.all(sp[:3] >= 0) and np.all(sp[:3] <= 3.0)  # bounds: held exactly
    # the rest-range rows: held to Ipopt's constraint tolerance
    np.testing.assert_allclose(feasible_spring(sp, CODESIGN["rest_range"]), sp, rtol=0,
                               atol=ROW_ATOL)
    # node input energy of sampled springs of the box (k, q0) through the same Function
    solver = build_inner_spring_solver(ev.averages.points, joints=3)
    d = ev.drive_vector(np.zeros(6))
    if cfg.drive.model == "mechanical":
        idx = drive_layout(3)[0]
        d[idx["R"]] = 0.0
        d[idx["regen"]] = 0.0
    nd = dict(zip(ev.averages.nodes.name_out(), ev.averages.nodes(
        traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(), d)))
    flat = [np.asarray(nd[k]).T.ravel() for k in ("motor_torque", "q", "dq")]
    k = rng.uniform(0.0, 3.0, (400, 3))
    q0 = rng.uniform(-1.0, 1.0, (400, 3))
    samples = np.vstack([np.hstack([k, k * q0]), sp + rng.normal(0, 1e-3, (50, 6))])
    for s in samples:
        s = feasible_spring(np.r_[np.clip(s[:3], 0, 3), s[3:]], CODESIGN["rest_range"])
        e = float(solver.energy(s, *flat, d)) * traj.T
        assert e >= best.E_in_nodes * (1 - GRID_REL)


def test_feasible_spring_clips_a_torque_without_stiffness():
    sp = feasible_spring([3.0, 0.0, 2.0, 3.0 + 1e-12, 2.4e-10, -0.5], [[-1, 1]] * 3)
    np.testing.assert_array_equal(sp, [3.0, 0.0, 2.0, 3.0, 0.0, -0.5])
    assert np.isnan(rest_angles(sp)[1])


# --- more freedom never loses -----------------------------------------------------------------

@pytest.mark.slow
def test_three_link_codesign_never_loses():
    """Co-design from the rigid chain's optimum reaches at least its eta; the same problem
    with the springs fixed at the co-design's own, solved from its motion, does not beat it;
    every optimum verified on the fine grid; the co-designed motion, evaluated with its
    spring fixed, has the solve's eta."""
    rigid = EfficiencyProblem.build(chain()).solve(3.0)
    assert rigid.success and rigid.verification.passed
    cfg = chain(CODESIGN)
    co = EfficiencyProblem.build(cfg).solve(3.0, initial=[(rigid.z, rigid.T)])
    assert co.success and co.verification.passed, co.summary()
    rtol = cfg.solve.eta_rtol
    assert co.eta >= rigid.eta * (1 - rtol)
    sp = co.spring
    k, q0 = sp[:3], np.nan_to_num(rest_angles(sp))
    assert np.all(k <= 3.0) and np.all(np.abs(q0) <= 1.0)
    fixed = chain({"stiffness": k.tolist(), "rest": q0.tolist()})
    np.testing.assert_allclose(fixed.springs.fixed_vector(3), sp, rtol=1e-12, atol=1e-15)
    ev = Evaluator.from_config(fixed, fine_factor=fixed.solve.fine_factor)
    assert ev.evaluate(co.trajectory).eta == pytest.approx(co.eta, rel=EVAL_REL)
    rf = EfficiencyProblem.build(fixed).solve(3.0, starts=0, initial=[(co.z, co.T)])
    assert rf.success and rf.verification.passed
    assert co.eta >= rf.eta * (1 - rtol)
    q, _, _ = co.trajectory.evaluate([0.0, cfg.task.tb_fraction * co.T])
    lengths = [x["l"] for x in LINKS]
    np.testing.assert_allclose(chain_tip(q[:, 0], lengths), TASK["A"], atol=1e-9)
