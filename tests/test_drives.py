"""Drive terms: rotor inertia, friction, shared DC bus (``docs/drives.md``).

References: the ECD quantities (``phi12``, ``E1``, ``E2``) use the rigid-body
torque, so no drive term may change them; ``E_in`` is checked against an
independent numpy integral on a dense grid with the drive terms written out by
hand; the rotor torque against finite differences of the rotor kinetic energy
``K_r = 1/2 J1 n1^2 dq1^2 + 1/2 J2 (dq1 + n2 dq2)^2``; ``[a + b]^+ <= [a]^+ +
[b]^+`` makes the shared bus never worse than per-axis regeneration, with
equality at ``rho = 1`` (both are ``oint sum P dt``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecd_opt.cli.main import main
from ecd_opt.config import Config, DriveParams
from ecd_opt.errors import InputError

REL = 1e-9  # identities that hold to rounding
DENSE_REL = 1e-6  # dense-grid reference integral (trapezoid of max(P, 0), 2e5 points)
FD_REL = 1e-6  # central finite differences with h = 1e-5 s

#: E_in of the default trajectory (z = 0, T = 2 s) before the drive terms existed [J]
E_MECH_BEFORE = 11.681205338606611
E_EL_BEFORE = 24.211734054754473

TERMS = dict(model="electrical", regen=0.4, rotor_inertia=(2e-5, 1e-5), viscous=(0.05, 0.03),
             coulomb=(0.2, 0.1), v_s=0.05)


def with_drive(ev, spring=None, **kw):
    cfg = dataclasses.replace(ev.config, drive=DriveParams(**kw))
    return dataclasses.replace(ev, config=cfg)


def random_traj(ev, seed):
    rng = np.random.default_rng(seed)
    return ev.trajectory(rng.uniform(-0.2, 0.2, ev.averages.bmap.n_free), rng.uniform(1.0, 4.0))


def hand_powers(ev, traj, t, drive: DriveParams, spring=None):
    """Electrical and motor powers with every drive term written out in numpy."""
    spring = np.zeros(4) if spring is None else spring
    q, dq, ddq = traj.evaluate(t)
    tau = np.asarray(ev.model.inverse_dynamics(q, dq, ddq, np.asarray(ev.config.task.force),
                                               ev.config.arm.to_vector()))
    (J1, J2), (n1, n2) = drive.rotor_inertia, drive.gear
    rotor = np.vstack([(J1 * n1**2 + J2) * ddq[0] + J2 * n2 * ddq[1],
                       J2 * n2 * ddq[0] + J2 * n2**2 * ddq[1]])
    b, c = np.asarray(drive.viscous)[:, None], np.asarray(drive.coulomb)[:, None]
    k, kq = spring[0:2, None], spring[2:4, None]
    tau_m = tau + rotor + b * dq + c * np.tanh(dq / drive.v_s) + k * q - kq
    R, kt, n = (np.asarray(x)[:, None] for x in (drive.R, drive.k, drive.gear))
    Pm = tau_m * dq
    return Pm, Pm + R * (tau_m / (n * kt)) ** 2


def dense_E_in(ev, traj, drive, spring=None, M=200_000):
    t = np.arange(M) * traj.T / M
    Pm, Pel = hand_powers(ev, traj, t, drive, spring)
    P = Pm if drive.model == "mechanical" else Pel
    rho = 0.0 if drive.model == "mechanical" else drive.regen
    if drive.bus == "shared":
        P = P.sum(axis=0, keepdims=True)
    return traj.T * np.mean((1 - rho) * np.maximum(P, 0) + rho * P, axis=1).sum()


def test_zero_terms_equal_today(evaluator):
    e = evaluator.evaluate(evaluator.default_trajectory())
    assert e.E_in_mechanical == pytest.approx(E_MECH_BEFORE, rel=REL)
    assert e.E_in_electrical == pytest.approx(E_EL_BEFORE, rel=REL)
    ev0 = with_drive(evaluator, rotor_inertia=0.0, viscous=0.0, coulomb=0.0)
    e0 = ev0.evaluate(evaluator.default_trajectory())
    assert e0.E_in_electrical == e.E_in_electrical and e0.E_in == e.E_in


@pytest.mark.parametrize("bus", ["per_axis", "shared"])
def test_ecd_invariant_and_E_in_matches_dense_grid(evaluator, bus):
    traj = random_traj(evaluator, 3)
    spring = np.array([8.0, 3.0, 8.0 * -1.2, 3.0 * 0.4])
    base = evaluator.evaluate(traj)
    ev = with_drive(evaluator, bus=bus, **TERMS)
    e = ev.evaluate(traj, spring=spring)
    for k in ("E1_avg", "E2_avg", "phi12_avg"):
        assert getattr(e, k) == getattr(base, k)
    assert np.array_equal(e.work_net, base.work_net)
    assert abs(e.E_in - base.E_in_electrical) > 1e-3 * base.E_in_electrical
    ref = dense_E_in(ev, traj, ev.config.drive, spring)
    assert e.E_in == pytest.approx(ref, rel=DENSE_REL)


def test_friction_alone_matches_dense_grid_mechanical(evaluator):
    traj = random_traj(evaluator, 5)
    ev = with_drive(evaluator, model="mechanical", viscous=0.1, coulomb=0.3, v_s=0.02)
    e = ev.evaluate(traj)
    assert e.E_in > evaluator.evaluate(traj).E_in  # friction only dissipates
    assert e.E_in == pytest.approx(dense_E_in(ev, traj, ev.config.drive), rel=DENSE_REL)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), rho=st.floats(0.0, 1.0),
       mech=st.booleans())
def test_shared_bus_never_above_per_axis(evaluator, seed, rho, mech):
    traj = random_traj(evaluator, seed)
    kw = dict(TERMS, regen=rho, model="mechanical" if mech else "electrical")
    per = with_drive(evaluator, bus="per_axis", **kw).evaluate(traj).E_in
    shared = with_drive(evaluator, bus="shared", **kw).evaluate(traj).E_in
    assert shared <= per * (1 + REL)


def test_shared_bus_equals_per_axis_at_full_regen(evaluator):
    for seed in range(3):
        traj = random_traj(evaluator, seed)
        kw = dict(TERMS, regen=1.0)
        per = with_drive(evaluator, bus="per_axis", **kw).evaluate(traj).E_in
        shared = with_drive(evaluator, bus="shared", **kw).evaluate(traj).E_in
        assert shared == pytest.approx(per, rel=1e-12, abs=1e-12)


def test_rotor_torque_is_derivative_of_rotor_energy(evaluator):
    """tau_r = d/dt dK_r/d(dq) (K_r has no q dependence) and tau_r . dq = dK_r/dt."""
    J, n = (3e-5, 2e-5), (50.0, 30.0)
    ev = with_drive(evaluator, rotor_inertia=J, gear=n)
    traj = random_traj(evaluator, 7)
    t = np.linspace(0.1, traj.T - 0.1, 9)
    h = 1e-5
    s = ev.motor_series(traj, t)
    tau_r = s["motor_torque"] - s["tau"]

    def momentum(tt):
        _, dq, _ = traj.evaluate(tt)
        w2 = dq[0] + n[1] * dq[1]
        return np.vstack([J[0] * n[0] ** 2 * dq[0] + J[1] * w2, J[1] * n[1] * w2])

    def K_r(tt):
        _, dq, _ = traj.evaluate(tt)
        return 0.5 * J[0] * n[0] ** 2 * dq[0] ** 2 + 0.5 * J[1] * (dq[0] + n[1] * dq[1]) ** 2

    fd = (momentum(t + h) - momentum(t - h)) / (2 * h)  # central differences: O(h^2)
    np.testing.assert_allclose(tau_r, fd, rtol=FD_REL, atol=FD_REL * np.abs(fd).max())
    dK = (K_r(t + h) - K_r(t - h)) / (2 * h)
    np.testing.assert_allclose((tau_r * s["dq"]).sum(axis=0), dK, rtol=FD_REL,
                               atol=FD_REL * np.abs(dK).max())
    # and J = 0 gives the rigid torque exactly
    s0 = with_drive(evaluator, rotor_inertia=0.0, gear=n).motor_series(traj, t)
    assert np.array_equal(s0["motor_torque"], s0["tau"])


@pytest.mark.parametrize("kw, field", [
    ({"viscous": -0.1}, "drive.viscous"), ({"coulomb": [0.1, -1]}, "drive.coulomb"),
    ({"rotor_inertia": -1e-5}, "drive.rotor_inertia"), ({"v_s": 0.0}, "drive.v_s"),
    ({"v_s": -1.0}, "drive.v_s"), ({"bus": "common"}, "drive.bus"),
])
def test_bad_drive_terms(kw, field):
    with pytest.raises(InputError, match=field.replace(".", r"\.")):
        DriveParams(**kw)


@pytest.mark.parametrize("text, field", [
    ("[drive]\nviscous = -1.0\n", "drive.viscous"),
    ("[drive]\ncoulomb = [0.1, -0.2]\n", "drive.coulomb"),
    ("[drive]\nv_s = 0.0\n", "drive.v_s"),
    ('[drive]\nbus = "dc"\n', "drive.bus"),
    ("[springs]\nstiffness = [-1.0, 0.0]\n", "springs.stiffness"),
    ("[springs]\nstiffness_max = [10.0, 10.0]\nrest_range = [[1.0, -1.0], [0.0, 1.0]]\n",
     "springs.rest_range"),
    ("[springs]\nstiffness_max = [10.0, 10.0]\nrest_range = [[], [0.0, 1.0]]\n",
     "springs.rest_range"),
    ("[springs]\nstiffness_max = [10.0, 10.0]\nrest_range = [[0.5, 0.5], [0.0, 1.0]]\n",
     "springs.rest_range"),
])
def test_cli_bad_input_exit_2_nothing_written(tmp_path, capsys, text, field):
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    out = tmp_path / "res"
    assert main(["solve", "--config", str(cfg), "--out", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert field in err and err.count("\n") == 1
    assert not out.exists()


def test_drive_config_round_trip():
    cfg = Config.from_dict({"drive": {"model": "electrical", "bus": "shared",
                                           "viscous": [0.1, 0.2], "v_s": 0.1},
                            "springs": {"stiffness_max": [5.0, 0.0]}})
    assert Config.from_dict(cfg.to_dict()) == cfg
    assert cfg.drive.to_vector()[14] == 1.0


def test_screen_ranks_with_the_same_drive_model(evaluator):
    """The global screen's node E_in and torque peaks are those of the drive model."""
    from ecd_opt.batch import ScreenEvaluator

    for bus in ("per_axis", "shared"):
        ev = with_drive(evaluator, bus=bus, **TERMS)
        scr = ScreenEvaluator.from_averages(ev.averages, chunk=8, threads=1)
        par = np.concatenate([ev.qAB, ev.config.task.force, ev.config.arm.to_vector(),
                              ev.drive_vector()])  # (qAB, F, p, drive)
        rng = np.random.default_rng(11)
        X = np.column_stack([rng.uniform(-0.2, 0.2, (5, ev.averages.bmap.n_free)),
                             rng.uniform(1.0, 4.0, 5)])
        fig = scr.evaluate(X, par)
        for row, x in zip(fig, X):
            out = ev.averages.of_free(x[:-1], x[-1], ev.qAB, np.asarray(ev.config.task.force),
                                      ev.config.arm.to_vector(), ev.drive_vector())
            E_nodes = float(dict(zip(ev.averages.of_free.name_out(), out))["E_in_electrical"])
            assert row[0] == pytest.approx(E_nodes, rel=1e-12)
            nd = dict(zip(ev.averages.nodes.name_out(), ev.averages.nodes(
                ev.averages.bmap.coefficients(x[:-1], ev.qA, ev.qB), x[-1],
                np.asarray(ev.config.task.force), ev.config.arm.to_vector(), ev.drive_vector())))
            peaks = np.abs(np.asarray(nd["motor_torque"])).max(axis=1)
            np.testing.assert_allclose(row[4:6], peaks, rtol=1e-12)
