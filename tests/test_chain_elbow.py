"""The elbow branch of a chain: ``task.elbow`` per joint and ``solve.keep_elbow``.

References: the side of each joint (the sign of ``q_i``, ``i >= 2``) of the start postures
and of the optimum, recomputed on a grid 8 times finer than the NLP's nodes from the
returned Fourier series; forward kinematics of the postures at A and B; the two-link
arm's bounds ``elbow * q2 >= elbow_margin``, unchanged.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.cli.main import main
from ecd_opt.config.core import Config
from ecd_opt.efficiency.instance import position_bounds
from ecd_opt.efficiency.postures import TIP_TOL, start_postures
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.errors import InputError
from ecd_opt.task import Task, chain_tip

#: tip miss [m] of the optimum's postures at A and B
TIP_ATOL = 1e-8
#: the recomputation grid against the NLP's nodes
DENSE = 8

LINKS = [{"m": 1.0, "I": 0.1, "l": 0.6, "lc": 0.3}, {"m": 1.2, "I": 0.1, "l": 0.7, "lc": 0.3},
         {"m": 0.5, "I": 0.05, "l": 0.4, "lc": 0.2}]
LENGTHS = [x["l"] for x in LINKS]
POINTS = {"A": [1.0, -0.8], "B": [1.0, 0.4], "force": [0.0, -5.0]}


def chain(task=None, **solve):
    return Config.from_dict({"arm": {"links": LINKS}, "task": {**POINTS, **(task or {})},
                             "solve": {"screen": "none", "starts": 1, "gamma": 3.0, **solve}})


# --- task.elbow: one sign, or one per joint 2..n ------------------------------------------

@pytest.mark.parametrize("elbow", [[1], [1, -1, 1], [1, 0], [1, "up"], [True, 1], 0, 2, "up",
                                   [], [1] * 6])
def test_bad_elbow_of_a_chain_names_the_field_and_the_allowed_values(elbow):
    with pytest.raises(InputError, match="task.elbow") as exc:
        chain({"elbow": elbow})
    assert "+1 or -1" in str(exc.value) and "joint 2..n" in str(exc.value)


def test_elbow_list_of_the_wrong_length_says_the_length():
    with pytest.raises(InputError, match=r"task.elbow.*2 entries for 3 links, got 3"):
        chain({"elbow": [1, -1, 1]})
    with pytest.raises(InputError, match=r"task.elbow.*1 entry for 2 links, got 2"):
        Config(task={"elbow": [1, -1]})


def test_one_sign_is_every_joint_s_and_a_list_round_trips():
    assert chain({"elbow": -1}).task.elbow_signs(3) == (-1, -1)
    cfg = chain({"elbow": [1, -1]})
    assert cfg.task.elbow == (1, -1) and cfg.task.to_dict()["elbow"] == [1, -1]
    assert Config.from_dict(cfg.to_dict()).task == cfg.task
    two = Config(task={"elbow": [-1]})  # two links: the one-entry list is the sign
    assert two.task.elbow == -1 and isinstance(two.task.elbow, int)
    assert Config().task.to_dict()["elbow"] == 1 and Task().elbow == 1


def test_cli_bad_elbow_of_a_chain_exits_2_one_line(tmp_path, capsys):
    links = ",\n".join(f"{{ m = {x['m']}, I = {x['I']}, l = {x['l']}, lc = {x['lc']} }}"
                       for x in LINKS)
    cfg = tmp_path / "chain.toml"
    cfg.write_text(f"[arm]\nlinks = [\n{links}\n]\n[task]\nelbow = [1, -1, 1]\n"
                   "[solve]\nkeep_elbow = true\n")
    out = tmp_path / "res"
    assert main(["solve", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "task.elbow" in err and "+1 or -1" in err
    assert not out.exists()


# --- the bounds of keep_elbow ----------------------------------------------------------------

def test_two_link_bounds_are_unchanged():
    m = 0.05
    for elbow, lo, hi in ((1, [-np.inf, m], [np.inf, np.inf]),
                          (-1, [-np.inf, -np.inf], [np.inf, -m])):
        cfg = Config(task={"elbow": elbow}, solve={"keep_elbow": True, "elbow_margin": m})
        got = position_bounds(cfg)
        np.testing.assert_array_equal(got[0], lo)
        np.testing.assert_array_equal(got[1], hi)
    lo, hi = position_bounds(Config(solve={"q_min": [-3.0, 0.2], "keep_elbow": True}))
    np.testing.assert_array_equal(lo, [-3.0, 0.2])
    np.testing.assert_array_equal(hi, [np.inf, np.inf])


def test_chain_bounds_keep_each_joint_on_its_side_within_the_limits():
    cfg = chain({"elbow": [1, -1]}, keep_elbow=True, elbow_margin=0.1, q_max=[3.0, 0.5, 3.0])
    lo, hi = position_bounds(cfg)
    np.testing.assert_array_equal(lo, [-np.inf, 0.1, -np.inf])
    np.testing.assert_array_equal(hi, [3.0, 0.5, -0.1])
    lo, hi = position_bounds(chain({"elbow": [1, -1]}))  # without keep_elbow: nothing
    assert not np.any(np.isfinite(lo)) and not np.any(np.isfinite(hi))


def test_a_joint_with_no_room_is_an_input_error():
    cfg = chain({"elbow": [1, 1]}, keep_elbow=True, elbow_margin=0.1, q_max=[3.0, 3.0, 0.05])
    with pytest.raises(InputError, match="keep_elbow: joint 3 has no room"):
        EfficiencyProblem.build(cfg)


@pytest.mark.parametrize("elbow", [1, -1, [1, -1], [-1, 1]])
@pytest.mark.parametrize("keep", [False, True])
def test_start_postures_are_on_the_joints_sides(elbow, keep):
    cfg = chain({"elbow": elbow}, keep_elbow=keep, elbow_margin=0.3)
    signs = np.array(cfg.task.elbow_signs(3))
    for q, point in zip(start_postures(cfg), (POINTS["A"], POINTS["B"])):
        np.testing.assert_allclose(chain_tip(q, LENGTHS), point, atol=TIP_TOL)
        assert np.all(signs * q[1:] >= (0.3 if keep else 0.0)), q


def test_start_postures_off_the_family_reach_on_the_sides():
    # (a, b, b) keeps the tip 0.14 m from the shoulder at least (sampled over b in [0, pi]);
    # with q2, q3 > 0 apart the chain folds nearer: a point 0.08 m away needs that posture
    cfg = chain({"elbow": [1, 1], "A": [0.08, 0.0], "B": [1.0, 0.4]}, keep_elbow=True)
    qA, _ = start_postures(cfg)
    np.testing.assert_allclose(chain_tip(qA, LENGTHS), [0.08, 0.0], atol=TIP_TOL)
    assert np.all(qA[1:] >= cfg.solve.elbow_margin) and qA[1] != qA[2]


def test_start_postures_out_of_reach_on_the_sides_is_an_input_error():
    # both bent up by at least 3 rad: the tip stays within 0.6 m of link 1's end
    cfg = chain({"elbow": [1, 1]}, keep_elbow=True, elbow_margin=1.0)
    cfg = cfg.updated(task={"A": [1.5, 0.0]})
    with pytest.raises(InputError, match=r"task.A.*out of reach.*sides task.elbow = \[1, 1\]"):
        start_postures(cfg)


def test_tip_orientation_takes_the_wrist_branch_of_joint_2():
    orient = {"phi_A": -1.0, "phi_B": 0.5}
    for elbow in ([1, -1], [-1, 1], [-1, -1]):
        qA, qB = chain({**orient, "elbow": elbow}).task.joint_endpoints(chain().arm)
        assert np.sign(qA[1]) == np.sign(qB[1]) == elbow[0]


def test_fixed_postures_off_their_side_are_reported_not_solved():
    # phi_A, phi_B fix q3 < 0 at A and B (elbow = +1 for joint 2)
    cfg = chain({"phi_A": -1.0, "phi_B": 0.5, "elbow": 1}, keep_elbow=True)
    with pytest.raises(InputError, match=r"task.A needs q3 = -1.18.*keep_elbow keeps joint 3 "
                                         r"on its side of task.elbow"):
        EfficiencyProblem.build(cfg)
    EfficiencyProblem.build(cfg.updated(task={"elbow": [1, -1]}))  # q3 < 0 on its side: solvable


# --- a three-link solve that keeps its sides -------------------------------------------------

@pytest.mark.slow
def test_three_link_keep_elbow_optimum_keeps_every_joint_on_its_side():
    """Free postures, joints 2 and 3 on opposite sides. Without keep_elbow the optimum swings
    joint 3 through zero (the bound binds); with it, q2 >= margin and q3 <= -margin hold on the
    fine grid and on a grid 8 times finer than the NLP's, and the postures reach A and B."""
    free = chain({"elbow": [1, -1]})
    loose = EfficiencyProblem.build(free).solve(3.0)
    assert loose.success and loose.verification.passed
    q3 = loose.verification.q_range[2]
    assert q3[0] < 0.0 < q3[1]  # leaves its side: the kept solve has something to keep
    cfg = free.updated(solve={"keep_elbow": True})
    r = EfficiencyProblem.build(cfg).solve(3.0)
    assert r.success and r.verification.passed, r.summary()
    checks = {c.name: c for c in r.verification.checks}
    assert checks["q_min_2"].ok and checks["q_max_3"].ok
    m = cfg.solve.elbow_margin
    tol = cfg.solve.eta_rtol  # the verification's tolerance of a position bound (|q| < 1)
    t = np.linspace(0.0, r.T, DENSE * int(r.stats["points"]), endpoint=False)
    q, _, _ = r.trajectory.evaluate(t)
    assert np.min(q[1]) >= m - tol and np.max(q[2]) <= -m + tol
    assert np.all(q[1] > 0.0) and np.all(q[2] < 0.0)
    qAB, dq, _ = r.trajectory.evaluate([0.0, cfg.task.tb_fraction * r.T])
    np.testing.assert_allclose(chain_tip(qAB[:, 0], LENGTHS), POINTS["A"], atol=TIP_ATOL)
    np.testing.assert_allclose(chain_tip(qAB[:, 1], LENGTHS), POINTS["B"], atol=TIP_ATOL)
