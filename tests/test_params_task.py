"""Arm parameters, tasks, inverse kinematics and drive validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from references import W_OUT_DEFAULT

from ecd_opt import ArmParams, InputError, Task
from ecd_opt.config.drive import DriveParams
from ecd_opt.task import forward_kinematics, inverse_kinematics

ATOL_IK = 1e-12


def test_default_params_are_the_papers():
    a = ArmParams()
    assert (a.m1, a.m2, a.I1, a.I2, a.l1, a.l2) == (1, 1, 1, 1, 0.8, 1.0)
    assert a.lc1 == pytest.approx(0.16) and a.lc2 == pytest.approx(0.25)
    assert a.H == pytest.approx(1.8) and a.g == 9.81
    assert ArmParams.from_vector(a.to_vector()) == a


@pytest.mark.parametrize("field", ["m1", "m2", "I1", "I2", "l1", "l2", "g"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x"])
def test_bad_params_named(field, bad):
    with pytest.raises(InputError, match=f"arm.{field}"):
        ArmParams(**{field: bad})


def test_centre_of_mass_and_reference_level():
    with pytest.raises(InputError, match=r"arm.lc1 must be in \(0, l1\]"):
        ArmParams(lc1=0.9)
    with pytest.raises(InputError, match="arm.lc2"):
        ArmParams(lc2=0.0)
    with pytest.raises(InputError, match="arm.H"):
        ArmParams(H=1.05)  # l1 + lc2 = 1.05: E2 would vanish when hanging
    assert ArmParams(H=1.0500001).H > 1.05
    with pytest.raises(InputError):
        ArmParams(H=math.nan)


def test_inverse_kinematics_round_trip():
    a = ArmParams()
    rng = np.random.default_rng(0)
    for _ in range(200):
        r = rng.uniform(abs(a.l1 - a.l2) + 0.01, a.l1 + a.l2 - 0.01)
        th = rng.uniform(-np.pi, np.pi)
        p = r * np.array([np.cos(th), np.sin(th)])
        for elbow in (1, -1):
            q = inverse_kinematics(p, a, elbow)
            assert np.sign(q[1]) == elbow
            np.testing.assert_allclose(forward_kinematics(q, a), p, atol=ATOL_IK)


def test_default_task_endpoints():
    a, t = ArmParams(), Task()
    qA, qB = t.joint_endpoints(a)
    np.testing.assert_allclose(qA, [-np.pi / 2, np.pi / 2], atol=1e-14)
    np.testing.assert_allclose(forward_kinematics(qB, a), t.B, atol=ATOL_IK)
    assert t.W_out == pytest.approx(W_OUT_DEFAULT)  # 5 N lifted by 1.2 m


def test_endpoints_take_the_short_way_round():
    a = ArmParams()
    t = Task(A=(-1.2, -0.05), B=(-1.2, 0.05))  # straddles the q1 = +-pi cut
    qA, qB = t.joint_endpoints(a)
    assert abs(qB[0] - qA[0]) < 0.2


@pytest.mark.parametrize(
    "point, msg",
    [((2.0, 0.0), "unreachable"), ((1.8, 0.0), "unreachable"), ((0.0, 0.1), "inner"),
     ((0.2, 0.0), "inner")],
)
def test_unreachable_and_singular_points(point, msg):
    with pytest.raises(InputError, match=msg):
        Task(A=point).joint_endpoints(ArmParams())


def test_bad_task_fields():
    with pytest.raises(InputError, match="must differ"):
        Task(A=(1.0, 0.0), B=(1.0, 0.0))
    with pytest.raises(InputError, match="task.elbow"):
        Task(elbow=0)
    with pytest.raises(InputError, match="task.tb_fraction"):
        Task(tb_fraction=1.0)
    with pytest.raises(InputError, match="task.force"):
        Task(force=(0.0, math.nan))
    with pytest.raises(InputError, match=r"task.A must have 2 entries"):
        Task(A=(1.0, 2.0, 3.0))


def test_drive_validation():
    assert DriveParams().model == "mechanical"
    d = DriveParams(model="electrical", R=2.0, regen=0.5)
    vec = d.to_vector()
    assert d.R == (2.0, 2.0) and vec.shape == (19,)  # the layout of DRIVE_VECTOR
    # R, k, gear, regen first; the drive terms and the spring after them, zero by default
    assert vec[:7].tolist() == [2.0, 2.0, 0.1, 0.1, 50.0, 50.0, 0.5]
    assert vec[7:13].tolist() == [0.0] * 6 and vec[15:].tolist() == [0.0] * 4
    with pytest.raises(InputError, match="drive.model"):
        DriveParams(model="hydraulic")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="degenerate"):
        DriveParams(model="electrical", R=0.0, regen=1.0)
    with pytest.raises(InputError, match=r"drive.R\[0\]"):
        DriveParams(R=(-1.0, 1.0))
    with pytest.raises(InputError, match=r"drive.k\[1\]"):
        DriveParams(k=(1.0, 0.0))
    with pytest.raises(InputError, match=r"drive.gear"):
        DriveParams(gear=-3.0)
    with pytest.raises(InputError, match=r"drive.regen must be in \[0.0, 1.0\]"):
        DriveParams(regen=1.5)


def test_full_regeneration_needs_a_copper_loss_that_can_be_told_from_zero(model):
    """regen = 1 with R = 1e-300 is an input error naming drive.R; just above the limit the
    input energy is the copper loss oint sum_i R_i (tau_i / (n_i k_i))^2 dt (a conservative
    cycle's joint work is zero), positive and resolved to 1e-6."""
    from ecd_opt.config.core import Config
    from ecd_opt.config.drive import COPPER_MIN
    from ecd_opt.evaluate import Evaluator

    with pytest.raises(InputError, match=r"drive.R\[0\].*cannot be told from zero"):
        DriveParams(model="electrical", R=1e-300, regen=1.0)
    gear, k = 50.0, 0.1
    R = 10 * COPPER_MIN * (gear * k) ** 2
    cfg = Config.from_dict({"drive": {"model": "electrical", "R": R, "k": k, "gear": gear,
                                      "regen": 1.0}})
    ev = Evaluator.from_config(cfg, model=model)
    traj = ev.trajectory(np.array([0.05, 0.0, 0.02, 0.0, 0.0, -0.03, 0.0, 0.0, 0.01, 0.0]),
                         2.0)
    res = ev.evaluate(traj)
    fine = ev.fine
    nd = dict(zip(fine.nodes.name_out(), fine.nodes(
        traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(), ev.drive_vector())))
    tau = np.asarray(nd["motor_torque"])
    copper = float(np.sum(R * (tau / (gear * k)) ** 2) * traj.T / tau.shape[1])
    assert res.E_in > 0 and res.eta > 0
    assert res.E_in == pytest.approx(copper, rel=1e-6)
