"""Cycle averages of a chain: the two-link numbers through the chain path, the interface
identity, the drive terms per joint and the shared bus.

References: the two-link averages (the same motion through the two-link model, to 1e-12);
the identity avg phi_{i,i+1} = -avg sum_{k<=i} tau_k q_k' (each joint's net work per cycle
divided by T); the drive's input energy written out in numpy from the node series.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_chain_model import random_chain

from ecd_opt.averages import average_names, build_cycle_averages, node_names_of
from ecd_opt.config.drive import DriveParams
from ecd_opt.model import build_arm_model, build_chain_model
from ecd_opt.params import ArmParams, ChainParams

M, N = 3, 64
RTOL = 1e-12


def _call(avg, c, T, F, p, d):
    out = avg.of_coefficients.call({"c": c, "T": T, "F": F, "p": p, "drive": d})
    return {k: np.asarray(x, float).ravel() for k, x in out.items()}


def test_two_links_through_the_chain_path_equal_the_two_link_averages():
    rng = np.random.default_rng(0)
    arm = ArmParams(m1=1.3, m2=0.7, I1=0.2, I2=0.1, l1=0.9, l2=0.6, lc1=0.4, lc2=0.3)
    p = arm.to_vector()
    drive = DriveParams(model="electrical", viscous=0.05, rotor_inertia=1e-4,
                        bus="shared").to_vector(np.array([2.0, 1.0, 0.5, -0.2]))
    two = build_cycle_averages(build_arm_model(), harmonics=M, points=N)
    chain = build_cycle_averages(build_chain_model(2), harmonics=M, points=N)
    assert average_names(2) == tuple(two.of_coefficients.name_out())
    c, T, F = rng.normal(0, 0.3, 2 * (2 * M + 1)), 1.9, np.array([1.0, -4.0])
    a, b = _call(two, c, T, F, p, drive), _call(chain, c, T, F, p, drive)
    for k in ("E_avg", "phi_avg", "work_net", "work_pos", "E_in_electrical", "W_out"):
        np.testing.assert_allclose(b[k], a[k], rtol=RTOL, atol=1e-13 * np.abs(a[k]).max())
    np.testing.assert_array_equal(a["E_avg"], np.r_[a["E1_avg"], a["E2_avg"]])
    np.testing.assert_array_equal(a["phi_avg"], a["phi12_avg"])


@pytest.mark.parametrize("n", [3, 4, 6])
def test_interface_averages_are_minus_the_proximal_joint_powers(n):
    rng = np.random.default_rng(n)
    arm: ChainParams = random_chain(rng, n)
    avg = build_cycle_averages(build_chain_model(n), harmonics=M, points=N)
    assert tuple(avg.of_coefficients.name_out()) == average_names(n)
    d = DriveParams().for_joints(n).to_vector()
    c, T, F = rng.normal(0, 0.3, n * (2 * M + 1)), 2.3, np.array([0.5, -3.0])
    out = _call(avg, c, T, F, arm.to_vector(), d)
    assert out["E_avg"].shape == (n,) and out["phi_avg"].shape == (n - 1,)
    joint_avg = out["work_net"] / T  # avg tau_k q_k'
    scale = np.abs(joint_avg).max()
    np.testing.assert_allclose(out["phi_avg"], -np.cumsum(joint_avg)[:-1], atol=RTOL * scale)
    assert abs(out["W_ext"]) < 1e-10 * scale * T  # a periodic motion: oint F . v = 0


def test_chain_drive_terms_and_shared_bus_from_the_node_series():
    n = 3
    rng = np.random.default_rng(7)
    arm = random_chain(rng, n)
    avg = build_cycle_averages(build_chain_model(n), harmonics=M, points=N)
    drive = DriveParams(model="electrical", R=[1.0, 2.0, 0.5], k=0.2, gear=[30, 40, 50],
                        regen=0.4, viscous=[0.1, 0.0, 0.2], rotor_inertia=[1e-4, 2e-4, 0.0],
                        bus="shared").for_joints(n)
    d = drive.to_vector(np.r_[1.0, 0.0, 2.0, 0.3, 0.0, -0.4])
    c, T, F = rng.normal(0, 0.3, n * (2 * M + 1)), 1.7, np.array([0.0, -2.0])
    out = _call(avg, c, T, F, arm.to_vector(), d)
    nd = dict(zip(avg.nodes.name_out(), (np.asarray(x) for x in avg.nodes(
        c, T, F, arm.to_vector(), d))))
    assert tuple(avg.nodes.name_out()) == node_names_of(n)
    tau_m = nd["motor_torque"]
    R, k, g = np.array(drive.R), np.array(drive.k), np.array(drive.gear)
    P = tau_m * nd["dq"] + R[:, None] * (tau_m / (g * k)[:, None]) ** 2
    np.testing.assert_allclose(nd["electrical_power"], P, rtol=1e-12, atol=1e-12)
    bus = P.sum(axis=0)  # one DC bus: the motors' powers add before the regeneration
    E_in = T * np.mean((1 - drive.regen) * np.maximum(bus, 0.0) + drive.regen * bus)
    assert out["E_in_electrical"][0] == pytest.approx(E_in, rel=1e-12)
    # the rotors: motor i rides on link i-1, its rotor turns at theta_{i-1}' + n_i q_i'
    J = np.array(drive.rotor_inertia)
    Mr = np.zeros((n, n))
    for i in range(n):
        u = np.r_[np.ones(i), g[i], np.zeros(n - i - 1)]
        Mr += J[i] * np.outer(u, u)
    spring = (np.array([1.0, 0.0, 2.0])[:, None] * nd["q"] - np.array([0.3, 0.0, -0.4])[:, None])
    b = np.array(drive.viscous)[:, None]
    ref = nd["tau"] + Mr @ nd["ddq"] + b * nd["dq"] + spring
    np.testing.assert_allclose(tau_m, ref, rtol=1e-12, atol=1e-12)
