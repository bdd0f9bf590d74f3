"""The efficiency NLP and the main job for chains of n links.

References: the two-link NLP (the chain NLP of two links has its optimum, eta to 1e-9);
the evaluator of the returned motion (E_in to 1e-9, the fine grid); the zero net work
of a periodic motion against a constant force (sum of the joints' net works and the
force's work); the class rows per interface; the input errors of ``solve.phi_min``.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.averages import build_cycle_averages
from ecd_opt.cli.main import main
from ecd_opt.config.core import Config
from ecd_opt.config.solve import SolveSettings
from ecd_opt.efficiency._chain_epigraph import build_chain_epigraph_nlp, chain_layout
from ecd_opt.efficiency.instance import parameters
from ecd_opt.efficiency.postures import TIP_TOL, free_postures, start_postures
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.verification import AVG_ATOL
from ecd_opt.errors import InputError
from ecd_opt.evaluate import Evaluator
from ecd_opt.model import build_chain_model
from ecd_opt.task import chain_tip

#: eta of the default optimum through the chain NLP of two links (relative)
ETA_RTOL = 1e-9
#: E_in of the returned motion against the evaluator's (relative)
E_IN_RTOL = 1e-9
#: net work identity, relative to E_in
WORK_RTOL = 1e-9

LINKS = [{"m": 1.0, "I": 0.1, "l": 0.6, "lc": 0.3}, {"m": 1.2, "I": 0.1, "l": 0.7, "lc": 0.3},
         {"m": 0.5, "I": 0.05, "l": 0.4, "lc": 0.2}]
TASK = {"A": [1.0, -0.8], "B": [1.0, 0.4], "phi_A": -1.0, "phi_B": 0.5, "force": [0.0, -5.0]}


def chain_config(**solve):
    return Config.from_dict({"arm": {"links": LINKS}, "task": TASK,
                             "solve": {"screen": "none", "starts": 1, "gamma": 3.0, **solve}})


# --- solve.phi_min: one number, "free", or one entry per interface --------------------------

def test_phi_min_per_interface_and_free_are_accepted():
    cfg = chain_config(phi_min=[0.5, "free"])
    assert cfg.solve.phi_min == (0.5, "free")
    np.testing.assert_array_equal(cfg.solve.interface_bounds(3), [0.5, -np.inf])
    np.testing.assert_array_equal(chain_config(phi_min=0.2).solve.interface_bounds(3),
                                  [0.2, 0.2])
    np.testing.assert_array_equal(chain_config(phi_min="free").solve.interface_bounds(3),
                                  [-np.inf, -np.inf])
    two = Config(solve={"phi_min": [0.25]})  # two links: the one-interface list is a number
    assert two.solve.phi_min == 0.25 and isinstance(two.solve.phi_min, float)
    assert Config().solve.phi_min == 0.0


@pytest.mark.parametrize("value, needle", [
    ([0.0], "one entry per interface"),
    ([0.0, 0.0, 0.0], "one entry per interface"),
    ([0.0, "loose"], "solve.phi_min[1]"),
    ([-1.0, 0.0], "solve.phi_min[0]"),
    ("loose", '"free"'),
])
def test_bad_phi_min_of_a_chain_names_the_field(value, needle):
    with pytest.raises(InputError, match="solve.phi_min") as exc:
        chain_config(phi_min=value)
    assert needle in str(exc.value)


def test_free_phi_min_of_two_links_is_an_input_error():
    with pytest.raises(InputError, match="solve.phi_min.*3 to 6 links"):
        Config(solve={"phi_min": "free"})
    with pytest.raises(InputError, match="solve.phi_min"):
        SolveSettings(phi_min=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])


def test_cli_bad_phi_min_of_a_chain_exits_2_one_line(tmp_path, capsys):
    cfg = tmp_path / "chain.toml"
    links = ",\n".join(f"{{ m = {x['m']}, I = {x['I']}, l = {x['l']}, lc = {x['lc']} }}"
                       for x in LINKS)
    cfg.write_text(f"[arm]\nlinks = [\n{links}\n]\n[task]\nphi_A = -1.0\nphi_B = 0.5\n"
                   "[solve]\nphi_min = [0.0, \"loose\"]\n")
    out = tmp_path / "res"
    assert main(["solve", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "solve.phi_min[1]" in err and '"free"' in err
    assert not out.exists()


def test_chain_nlp_rows_are_sized_by_n():
    cfg = chain_config(tau_max=50.0)
    N = 20  # few nodes: the rows' sizes, not the solve
    av = build_cycle_averages(build_chain_model(3), points=N)
    nlp = build_chain_epigraph_nlp(av, families={"torque"})
    sizes = {k: s.stop - s.start for k, s in nlp.rows.items()}
    assert sizes == {"epigraph": 3 * N, "ecd_class": 2, "second_law": 1, "torque": 3 * N}
    assert nlp.nx == av.bmap.n_free + 1 + 3 * N
    assert parameters(cfg, 3.0).size == sum(k for _, k in chain_layout(3))


# --- n = 2 through the chain path ----------------------------------------------------------

def test_two_links_through_the_chain_nlp_give_the_default_optimum(default_job):
    r = default_job.with_ecd
    assert r.success
    cfg = default_job.config
    N = int(r.stats["points"])
    opts = {**default_job.problem.ipopt_options, "mu_init": 1e-5,  # a refined level's
            "warm_start_init_point": "yes"} if r.stats["refinements"] else \
        default_job.problem.ipopt_options
    nlp = build_chain_epigraph_nlp(build_cycle_averages(build_chain_model(2), points=N),
                                   ipopt_options=opts, families=())
    par2 = parameters(cfg, default_job.gamma)  # (qAB, F, p, drive, rest_lo, rest_hi, gamma, W)
    base = 4 + 2 + 10 + 19
    par = np.concatenate([par2[:base], cfg.task.A, cfg.task.B, par2[-2:]])
    assert par.size == sum(k for _, k in chain_layout(2))
    # the period held at the optimum's: the job's answer may be the eta_T stage's motion at a
    # fixed period (a flat valley), a KKT point of the problem at that T
    lbx = np.concatenate([np.full(r.z.size, -cfg.solve.z_max), [r.T], np.zeros(2 * N)])
    ubx = np.concatenate([np.full(r.z.size, cfg.solve.z_max), [r.T], np.full(2 * N, np.inf)])
    lbg = np.full(nlp.ng, -np.inf)
    ubg = np.full(nlp.ng, np.inf)
    lbg[nlp.rows["epigraph"]] = 0.0
    lbg[nlp.rows["ecd_class"]] = cfg.solve.phi_min
    ubg[nlp.rows["second_law"]] = 0.0
    x0 = np.concatenate([r.z, [r.T], nlp.slack_start(r.z, r.T, par)])
    o = nlp.solver.solve(x0, p=par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    assert o.success
    assert 1.0 / o.f == pytest.approx(r.eta_nodes, rel=ETA_RTOL)


# --- a three-link solve with fixed postures --------------------------------------------------

@pytest.fixture(scope="module")
def three_link():
    cfg = chain_config(phi_min=[0.0, 0.0])
    return cfg, EfficiencyProblem.build(cfg).solve(3.0)


def test_three_link_fixed_postures_solve_verifies(three_link):
    cfg, r = three_link
    assert r.success and r.verification.passed, r.summary()
    assert r.n_links == 3 and r.E_avg.shape == (3,) and r.phi_avg.shape == (2,)
    names = {c.name for c in r.verification.checks}
    assert {"ecd_class_12", "ecd_class_23", "second_law"} <= names
    bounds = cfg.solve.interface_bounds(3)
    assert np.all(r.phi_avg >= bounds - AVG_ATOL)
    assert set(r.multipliers) >= {"ecd_class_12", "ecd_class_23", "second_law", "T"}


def test_three_link_energy_balance_and_net_work(three_link):
    cfg, r = three_link
    ev = Evaluator.from_config(cfg, fine_factor=cfg.solve.fine_factor)
    e = ev.evaluate(r.trajectory)
    assert r.E_in == pytest.approx(e.E_in, rel=E_IN_RTOL)
    assert r.eta == pytest.approx(e.W_out / e.E_in, rel=E_IN_RTOL)
    assert e.boundary_residual < 1e-10
    assert abs(float(np.sum(r.work_net)) + e.W_ext) < WORK_RTOL * r.E_in
    np.testing.assert_allclose(r.phi_avg, e.phi_avg, rtol=0, atol=1e-12 * r.E_in)


@pytest.mark.slow
def test_a_free_interface_is_not_checked_and_never_loses(three_link):
    cfg, r = three_link
    loose = chain_config(phi_min=[0.0, "free"])
    rf = EfficiencyProblem.build(loose).solve(3.0, initial=[(r.z, r.T)])
    assert rf.success
    names = {c.name for c in rf.verification.checks}
    assert "ecd_class_12" in names and "ecd_class_23" not in names
    assert rf.eta >= r.eta * (1 - cfg.solve.eta_rtol)


# --- free postures ---------------------------------------------------------------------------

def test_free_postures_never_lose_against_a_fixed_feasible_pair_and_verify():
    free = Config.from_dict({"arm": {"links": LINKS},
                             "task": {"A": TASK["A"], "B": TASK["B"], "force": TASK["force"]},
                             "solve": {"screen": "none", "starts": 1, "gamma": 3.0}})
    assert free_postures(free)
    qA, qB = start_postures(free)  # a feasible pair: the tip at A and at B
    lengths = [x["l"] for x in LINKS]
    np.testing.assert_allclose(chain_tip(qA, lengths), TASK["A"], atol=TIP_TOL)
    np.testing.assert_allclose(chain_tip(qB, lengths), TASK["B"], atol=TIP_TOL)
    fixed = free.updated(task={"qA": qA.tolist(), "qB": qB.tolist()})
    assert not free_postures(fixed)
    rf = EfficiencyProblem.build(fixed).solve(3.0)
    assert rf.success
    prob = EfficiencyProblem.build(free)
    assert "tip" in prob.nlp.rows and prob.nlp.free_postures
    r = prob.solve(3.0, initial=[(rf.z, rf.T)])
    assert r.success and r.verification.passed, r.summary()
    assert r.eta >= rf.eta * (1 - free.solve.eta_rtol)
    q, dq, _ = r.trajectory.evaluate([0.0, free.task.tb_fraction * r.T])
    np.testing.assert_allclose(chain_tip(q[:, 0], lengths), TASK["A"], atol=1e-8)
    np.testing.assert_allclose(chain_tip(q[:, 1], lengths), TASK["B"], atol=1e-8)
    assert np.max(np.abs(dq)) < 1e-10


def test_free_postures_start_out_of_reach_is_an_input_error():
    cfg = Config.from_dict({"arm": {"links": LINKS}, "task": {"A": [1.0, -0.8], "B": [3.0, 0.0]}})
    with pytest.raises(InputError, match="task.B.*out of reach"):
        start_postures(cfg)


# --- the one-node derivatives of a chain's NLP -------------------------------------------------

@pytest.mark.parametrize("n, bus, free", [(3, "per_axis", False), (4, "shared", False),
                                          (3, "shared", True)])
def test_chain_node_derivatives_equal_casadi_s(n, bus, free):
    length = 1.2 / n
    links = [{"m": 1.0 + 0.1 * i, "I": 0.05, "l": length, "lc": 0.4 * length}
             for i in range(n)]
    q = np.r_[-0.6, np.full(n - 1, 0.3)]
    qB = np.r_[0.2, np.full(n - 1, 0.25)]
    lengths = [length] * n
    cfg = Config.from_dict({
        "arm": {"links": links},
        "task": {"A": chain_tip(q, lengths).tolist(), "B": chain_tip(qB, lengths).tolist(),
                 "qA": q.tolist(), "qB": qB.tolist()},
        "drive": {"model": "electrical", "regen": 0.5, "R": 0.4, "bus": bus,
                  "viscous": 0.05}})
    par = parameters(cfg, 2.0)
    av = build_cycle_averages(build_chain_model(n), harmonics=2, points=9)
    a = build_chain_epigraph_nlp(av, node_derivatives=True, free_postures=free)
    b = build_chain_epigraph_nlp(av, node_derivatives=False, free_postures=free)
    assert ("tip" in a.rows) == free and a.nx == b.nx
    rng = np.random.default_rng(n)
    x = np.concatenate([rng.normal(0, 0.1, a.n_free), [1.7], rng.uniform(0, 3, n * 9),
                        par[:2 * n] + rng.normal(0, 0.2, 2 * n) if free else []])
    lam = rng.normal(size=a.ng)
    (ga, Ja), (gb, Jb) = (tuple(m.full() for m in nlp.solver.solver.get_function(
        "nlp_jac_g")(x, par)) for nlp in (a, b))
    Ha, Hb = (np.triu(nlp.solver.solver.get_function("nlp_hess_l")(x, par, 0.7, lam).full())
              for nlp in (a, b))
    np.testing.assert_allclose(ga, gb, rtol=0, atol=1e-12 * np.abs(gb).max())
    np.testing.assert_allclose(Ja, Jb, rtol=0, atol=1e-12 * np.abs(Jb).max())
    np.testing.assert_allclose(Ha, Hb, rtol=0, atol=1e-12 * np.abs(Hb).max())


# --- ecd-opt solve on a chain ------------------------------------------------------------------

@pytest.mark.slow
def test_cli_solve_of_a_chain_writes_its_result(tmp_path, capsys):
    import json

    links = ",\n".join(f"{{ m = {x['m']}, I = {x['I']}, l = {x['l']}, lc = {x['lc']} }}"
                       for x in LINKS)
    cfg = tmp_path / "chain.toml"
    cfg.write_text(f"[arm]\nlinks = [\n{links}\n]\n[task]\nphi_A = -1.0\nphi_B = 0.5\n"
                   "[solve]\ngamma = 3.0\nstarts = 1\nscreen = \"none\"\n"
                   "phi_min = [0.0, \"free\"]\n")
    out = tmp_path / "res"
    assert main(["-q", "solve", "--config", str(cfg), "--out", str(out), "--no-plots"]) == 0
    doc = json.loads((out / "result.json").read_text())
    w = doc["with_ecd"]
    assert len(w["E_avg"]) == 3 and len(w["phi_avg"]) == 2 and w["success"]
    assert {"ecd_class_12", "ecd_class_23"} <= set(w["multipliers"])
    rows = doc["price_of_second_law"]["interfaces"]
    assert [r["interface"] for r in rows] == ["12", "23"] and rows[1]["phi_min"] is None
    # the next-level probe runs on a chain too and leaves the answer where it was
    h = doc["harmonics"]
    assert h["probe"] and [lv["harmonics"] for lv in h["levels"]] == [4, 6]
    assert h["levels"][0]["eta"] == w["eta"]
    assert h["levels"][1]["eta"] >= w["eta"] * (1 - 1e-9) or not h["levels"][1]["success"]
    assert main(["evaluate", "--trajectory", str(out / "result.json")]) == 0
    text = capsys.readouterr().out
    assert "phi23_avg" in text


# --- a torque limit no motion meets: the diagnosis names every joint -------------------------

def test_limit_diagnosis_of_a_chain_names_every_joint_with_the_evaluator_s_peaks():
    import dataclasses

    from ecd_opt.efficiency.limits import diagnose_limits, friction_floor

    cfg = chain_config(tau_max=[3.0, 3.0, 3.0])
    prob = EfficiencyProblem.build(cfg)
    d = diagnose_limits(prob, cfg, 3.0)
    assert d.success and d.peak_tau.shape == (3,) and d.peak_speed.shape == (3,)
    # the peaks are those of the optimum without limits on the evaluator's fine grid
    free = dataclasses.replace(cfg, solve=dataclasses.replace(cfg.solve, tau_max=None))
    r = prob.solve(3.0, config=free, starts=1)
    s = Evaluator.from_config(cfg, fine_factor=cfg.solve.fine_factor).evaluate(
        r.trajectory).series()
    np.testing.assert_allclose(d.peak_tau, np.max(np.abs(s.motor_torque), axis=1), rtol=1e-9)
    np.testing.assert_allclose(d.peak_speed, np.max(np.abs(s.dq), axis=1), rtol=1e-9)
    low = ", ".join(f"joint {i + 1}" for i in range(3) if d.peak_tau[i] > 3.0)
    assert d.message().startswith("solve.tau_max = [3, 3, 3] N m is below the peak torque (")
    assert d.message().endswith(f"of the optimum without limits ({low})")
    # free postures: the joints' travel is unknown before the solve, no friction floor
    loose = Config.from_dict({**cfg.to_dict(), "task": {k: TASK[k] for k in ("A", "B", "force")},
                              "drive": {"coulomb": [5.0, 5.0, 5.0]}})
    assert free_postures(loose) and friction_floor(loose) == (0.0, 0.0, 0.0)
    assert all(f > 0 for f in friction_floor(cfg.updated(drive={"coulomb": [5.0, 5.0, 5.0]})))
