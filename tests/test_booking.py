"""The ``[ecd]`` energy booking: the drive's stored energy in the links.

References (``ecd_opt.booking``): booked to link ``i``, spring ``i`` adds
``V_s,i = 1/2 k_i (q_i - q0_i)^2`` to ``E_i`` and leaves ``phi12`` unchanged at
every instant (``dV_s,i/dt = -tau_s,i dq_i``), so ``E1 + E2`` booked to the
links equals the rigid ``E1 + E2`` plus the springs' energies, and every
motion keeps its ECD class. Rotor ``i`` adds ``K_r,i`` (``K_r,1 = 1/2 J1 n1^2
dq1^2``, ``K_r,2 = 1/2 J2 (dq1 + n2 dq2)^2``) and ``phi12`` gains ``-J2 (ddq1 +
n2 ddq2) dq1``, whose average ``-J2 n2 avg(ddq2 dq1)`` vanishes for a
time-symmetric motion (the default cosine ``z = 0``) and for ``J2 = 0``.
The spring energies are recomputed here in numpy from the node angles.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.evaluate import Evaluator

SPRING = {"stiffness": [3.0, 2.0], "rest": [0.5, -0.3]}
ROTOR = {"rotor_inertia": [2e-4, 3e-4], "gear": [50.0, 40.0]}
ATOL = 1e-10  # [J], [W]: sums of the same node values in another order
Z = np.array([0.1, -0.05, 0.02, 0.08, -0.03, -0.07, 0.04, 0.01, 0.05, -0.02])  # not symmetric
T = 2.3


def _ev(model, drive=None, springs=None, **ecd):
    tables = {"springs": springs or {}, "drive": drive or {}, "ecd": ecd}
    return Evaluator.from_config(Config.from_dict(tables), model=model)


def _nodes(ev, traj):
    cfg = ev.config
    out = ev.fine.nodes(traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(),
                        ev.drive_vector())
    return {k: np.asarray(x) for k, x in zip(ev.fine.nodes.name_out(), out)}


@pytest.fixture(scope="module")
def pair(model):
    return _ev(model, springs=SPRING), _ev(model, springs=SPRING, spring_energy="link")


def test_bad_booking_names_the_key_and_the_values():
    for key in ("spring_energy", "rotor_energy"):
        with pytest.raises(InputError, match=rf"ecd\.{key} must be one of 'drive', 'link', "
                                             r"got 'links'"):
            Config.from_dict({"ecd": {key: "links"}})
    with pytest.raises(InputError, match="ecd.spring_energy"):
        Config.from_dict({"ecd": {"spring_energy": 1}})
    assert Config().ecd.default and Config().to_dict()["ecd"] == {
        "spring_energy": "drive", "rotor_energy": "drive"}


def test_link_booking_is_for_two_links():
    three = {"links": [{"m": 1.0, "I": 0.1, "l": 0.5, "lc": 0.25}] * 3}
    with pytest.raises(InputError, match="two links"):
        Config.from_dict({"arm": three, "ecd": {"spring_energy": "link"}})


def test_spring_energy_in_the_links_adds_up_to_the_total(pair):
    """E1 + E2 booked to the links = rigid E1 + E2 + the springs' energies, node by node."""
    drive, link = pair
    traj = drive.trajectory(Z, T)
    nd, nl = _nodes(drive, traj), _nodes(link, traj)
    k, q0 = np.asarray(SPRING["stiffness"]), np.asarray(SPRING["rest"])
    Vs = 0.5 * k[:, None] * (nd["q"] - q0[:, None]) ** 2
    np.testing.assert_allclose(nl["E1"] - nd["E1"], Vs[0:1], atol=ATOL)
    np.testing.assert_allclose(nl["E2"] - nd["E2"], Vs[1:2], atol=ATOL)
    np.testing.assert_allclose(nl["phi12"], nd["phi12"], atol=ATOL)  # instantaneously
    ed, el = drive.evaluate(traj), link.evaluate(traj)
    total = ed.E1_avg + ed.E2_avg + float(Vs.mean(axis=1).sum())
    assert el.E1_avg + el.E2_avg == pytest.approx(total, abs=ATOL)
    assert el.phi12_avg == pytest.approx(ed.phi12_avg, abs=ATOL)  # the class is the same
    assert np.sign(el.phi12_avg) == np.sign(ed.phi12_avg) != 0
    assert el.E_in == ed.E_in and el.eta == ed.eta  # the input energy is not booked


def test_zero_stiffness_books_nothing(model):
    zero = {"stiffness": [0.0, 0.0], "rest": [0.5, -0.3]}
    drive, link = _ev(model, springs=zero), _ev(model, springs=zero, spring_energy="link")
    traj = drive.trajectory(Z, T)
    ed, el = drive.evaluate(traj), link.evaluate(traj)
    assert (el.E1_avg, el.E2_avg, el.phi12_avg) == pytest.approx(
        (ed.E1_avg, ed.E2_avg, ed.phi12_avg), abs=1e-12)


def test_rotor_energy_in_the_links_and_the_class_shift(model):
    drive = _ev(model, drive=ROTOR)
    link = _ev(model, drive=ROTOR, rotor_energy="link")
    J, n = np.asarray(ROTOR["rotor_inertia"]), np.asarray(ROTOR["gear"])
    for traj, symmetric in ((drive.trajectory(Z, T), False), (drive.default_trajectory(), True)):
        nd, nl = _nodes(drive, traj), _nodes(link, traj)
        dq, ddq = nd["dq"], nd["ddq"]
        Kr = np.vstack([0.5 * J[0] * n[0] ** 2 * dq[0] ** 2,
                        0.5 * J[1] * (dq[0] + n[1] * dq[1]) ** 2])
        np.testing.assert_allclose(nl["E1"] - nd["E1"], Kr[0:1], atol=1e-9)
        np.testing.assert_allclose(nl["E2"] - nd["E2"], Kr[1:2], atol=1e-9)
        shift = -J[1] * (ddq[0] + n[1] * ddq[1]) * dq[0]
        np.testing.assert_allclose(nl["phi12"] - nd["phi12"], shift[None, :], atol=1e-9)
        ed, el = drive.evaluate(traj), link.evaluate(traj)
        avg_shift = -J[1] * n[1] * float(np.mean(ddq[1] * dq[0]))
        assert el.phi12_avg - ed.phi12_avg == pytest.approx(avg_shift, abs=1e-9)
        if symmetric:  # time-symmetric: every interface average vanishes under both bookings
            assert abs(el.phi12_avg) < 1e-12 and abs(ed.phi12_avg) < 1e-12
    only1 = _ev(model, drive={**ROTOR, "rotor_inertia": [2e-4, 0.0]}, rotor_energy="link")
    traj = drive.trajectory(Z, T)
    base = _ev(model, drive={**ROTOR, "rotor_inertia": [2e-4, 0.0]}).evaluate(traj)
    assert only1.evaluate(traj).phi12_avg == pytest.approx(base.phi12_avg, abs=1e-12)


def test_nlp_rows_follow_the_booking(model):
    """The efficiency NLP's own averages (node derivatives) carry the booked energies."""
    from ecd_opt.efficiency.problem import EfficiencyProblem

    cfg = Config.from_dict({"springs": SPRING, "ecd": {"spring_energy": "link"},
                            "solve": {"gamma": 2.0}})
    prob = EfficiencyProblem.build(cfg, model=model)
    inst = prob.instance(2.0)
    nlp = inst.nlp(0)
    x = inst.x0(nlp, Z, T)
    E_in, phi12, E1, E2, second = (float(v) for v in nlp.averages(x, inst.par))
    e = _ev(model, springs=SPRING, spring_energy="link")
    ev = e.averages.of_free(Z, T, np.concatenate([e.qA, e.qB]), np.asarray(cfg.task.force),
                            cfg.arm.to_vector(), e.drive_vector())
    named = dict(zip(e.averages.of_free.name_out(), (float(np.asarray(v).ravel()[0])
                                                     for v in ev)))
    assert (E1, E2, phi12) == pytest.approx((named["E1_avg"], named["E2_avg"],
                                             named["phi12_avg"]), abs=1e-12)
    assert second == pytest.approx(phi12 * (E1 - 2.0 * E2), abs=1e-12)
