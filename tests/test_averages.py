"""Cycle averages: closed forms, identities and convergence in N.

References: Parseval's identity for the mean of a squared trigonometric
polynomial; ``avg sin(a + A cos theta) = sin(a) J0(A)`` (Abramowitz & Stegun
9.1.18); zero net work of a constant force over a closed path; spectral
convergence of the periodic trapezoid rule.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import j0

from ecd_opt import ArmParams, FourierTrajectory, Task
from ecd_opt.averages import build_cycle_averages
from ecd_opt.config.drive import DriveParams
from ecd_opt.quadrature import cycle_positive_integral

EXACT = 1e-12
CONVERGED = 1e-10


def outputs(av, c, T, F=(0.0, -5.0), arm=None, drive=None):
    arm = arm or ArmParams()
    drive = drive or DriveParams()
    res = av.of_coefficients.call({"c": c, "T": T, "F": np.asarray(F), "p": arm.to_vector(),
                                   "drive": drive.to_vector()})
    return {k: np.asarray(v).ravel() for k, v in res.items()}


def test_kinetic_average_of_a_trig_polynomial_is_exact(model):
    """q2 constant: K1 + K2 is a trigonometric polynomial; N = 4m + 1 nodes are exact."""
    m, arm = 4, ArmParams()
    av = build_cycle_averages(model, harmonics=m, points=4 * m + 1)
    rng = np.random.default_rng(0)
    a = np.zeros((2, m + 1))
    b = np.zeros((2, m))
    a[0], b[0] = rng.normal(0, 0.3, m + 1), rng.normal(0, 0.3, m)
    a[1, 0] = 0.7
    T = 1.3
    traj = FourierTrajectory(a=a, b=b, T=T)
    nodes = av.nodes(traj.c, T, [0, 0], arm.to_vector(), DriveParams().to_vector())
    names = av.nodes.name_out()
    nd = dict(zip(names, (np.asarray(x) for x in nodes)))
    K = model.energies.map(av.points)(nd["q"], nd["dq"], arm.to_vector())
    Kavg = float(np.mean(np.asarray(K[0]) + np.asarray(K[1])))
    w = 2 * np.pi / T
    j = np.arange(1, m + 1)
    mean_dq1_sq = 0.5 * w**2 * np.sum(j**2 * (a[0, 1:] ** 2 + b[0] ** 2))
    D = arm.m1 * arm.lc1**2 + arm.I1 + arm.m2 * (arm.l1**2 + arm.lc2**2
                                                 + 2 * arm.l1 * arm.lc2 * np.cos(0.7)) + arm.I2
    assert Kavg == pytest.approx(0.5 * D * mean_dq1_sq, rel=EXACT)


def test_energy_averages_match_bessel_closed_form(model):
    """q1 = a0 + A cos(w t), q2 = c: averages of V by J0, of K by Parseval."""
    arm = ArmParams()
    av = build_cycle_averages(model, harmonics=2, points=64)
    a0, A, c2, T = -1.2, 0.6, 0.4, 2.5
    traj = FourierTrajectory(a=[[a0, A, 0], [c2, 0, 0]], b=np.zeros((2, 2)), T=T)
    out = outputs(av, traj.c, T, F=(0, 0), arm=arm)
    w = 2 * np.pi / T
    mean_dq1_sq = 0.5 * (w * A) ** 2
    D1 = arm.m1 * arm.lc1**2 + arm.I1
    D2 = arm.m2 * (arm.l1**2 + arm.lc2**2 + 2 * arm.l1 * arm.lc2 * np.cos(c2)) + arm.I2
    E1 = 0.5 * D1 * mean_dq1_sq + arm.m1 * arm.g * (arm.H + arm.lc1 * np.sin(a0) * j0(A))
    E2 = 0.5 * D2 * mean_dq1_sq + arm.m2 * arm.g * (
        arm.H + arm.l1 * np.sin(a0) * j0(A) + arm.lc2 * np.sin(a0 + c2) * j0(A))
    assert out["E1_avg"][0] == pytest.approx(E1, rel=EXACT)
    assert out["E2_avg"][0] == pytest.approx(E2, rel=EXACT)
    # time-reversible motion: no net work of either motor, no net inter-link power
    assert abs(out["phi12_avg"][0]) < 1e-12
    np.testing.assert_allclose(out["work_net"], 0, atol=1e-11)


def test_identities_on_random_task_trajectories(model):
    """Zero net work per cycle; phi12_avg = -avg(tau1 dq1); W_out = -F.(B - A)."""
    task, arm = Task(), ArmParams()
    av = build_cycle_averages(model, points=64)
    qA, qB = task.joint_endpoints(arm)
    rng = np.random.default_rng(1)
    for _ in range(10):
        z, T = rng.uniform(-0.5, 0.5, 10), rng.uniform(0.5, 5)
        c = av.bmap.coefficients(z, qA, qB)
        out = outputs(av, c, T)
        scale = out["work_pos"].sum() + 1
        assert abs(out["work_net"].sum() + out["W_ext"][0]) < 1e-11 * scale
        assert abs(out["W_ext"][0]) < 1e-11 * scale
        assert out["phi12_avg"][0] == pytest.approx(-out["work_net"][0] / T, rel=1e-12, abs=1e-12)
        assert out["W_out"][0] == pytest.approx(task.W_out, rel=1e-12)
        assert out["eta_mechanical"][0] == pytest.approx(task.W_out / out["E_in_mechanical"][0])
        assert np.all(out["work_pos"] >= out["work_net"] - 1e-12)


def test_free_and_full_coefficient_functions_agree(model):
    task, arm = Task(), ArmParams()
    av = build_cycle_averages(model)
    qA, qB = task.joint_endpoints(arm)
    z, T = np.linspace(-0.3, 0.3, 10), 1.7
    d = DriveParams(model="electrical", regen=0.3)
    a = av.of_free(z, T, np.r_[qA, qB], task.force, arm.to_vector(), d.to_vector())
    b = av.of_coefficients(av.bmap.coefficients(z, qA, qB), T, task.force, arm.to_vector(),
                           d.to_vector())
    for x, y in zip(a, b):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-13, atol=1e-13)


def test_averages_converge_in_n(model):
    """Spectral convergence: N = 64 already agrees with N = 512 to 1e-10 (smooth averages)."""
    task, arm = Task(), ArmParams()
    qA, qB = task.joint_endpoints(arm)
    ref_av = build_cycle_averages(model, points=512)
    av = build_cycle_averages(model, points=64)
    rng = np.random.default_rng(2)
    for _ in range(5):
        z, T = rng.uniform(-0.5, 0.5, 10), rng.uniform(0.5, 5)
        c = av.bmap.coefficients(z, qA, qB)
        o, r = outputs(av, c, T), outputs(ref_av, c, T)
        e = r["E1_avg"][0] + r["E2_avg"][0]
        for k, scale in (("E1_avg", e), ("E2_avg", e), ("phi12_avg", e / T), ("work_net", e)):
            assert np.max(np.abs(o[k] - r[k])) < CONVERGED * scale, k


def test_electrical_model_against_numpy(model):
    """E_in (electrical) at the nodes equals a numpy recomputation from the node torques."""
    task, arm = Task(), ArmParams()
    qA, qB = task.joint_endpoints(arm)
    d = DriveParams(model="electrical", R=(1.5, 0.7), k=(0.2, 0.1), gear=(30, 60), regen=0.4)
    av = build_cycle_averages(model, points=96)
    z, T = np.full(10, 0.05), 2.0
    c = av.bmap.coefficients(z, qA, qB)
    out = outputs(av, c, T, drive=d)
    nd = dict(zip(av.nodes.name_out(), (np.asarray(x) for x in av.nodes(
        c, T, task.force, arm.to_vector(), d.to_vector()))))
    P = nd["tau"] * nd["dq"] + np.array([[1.5], [0.7]]) * (nd["tau"] / np.array([[6.0], [6.0]]))**2
    E = T * np.mean(np.maximum(P, 0) - 0.4 * np.maximum(-P, 0), axis=1).sum()
    assert out["E_in_electrical"][0] == pytest.approx(E, rel=1e-12)


def test_smooth_positive_part_is_close(model):
    task, arm = Task(), ArmParams()
    qA, qB = task.joint_endpoints(arm)
    ex = build_cycle_averages(model)
    sm = build_cycle_averages(model, positive_part="smooth", smoothing=1e-4)
    c = ex.bmap.coefficients(np.zeros(10), qA, qB)
    a, b = outputs(ex, c, 2.0), outputs(sm, c, 2.0)
    # each node's error is at most delta / 2 W, times T over N nodes per joint
    assert abs(a["E_in_mechanical"][0] - b["E_in_mechanical"][0]) <= 2 * 2.0 * 0.5e-4 + 1e-14


def test_positive_integral_reference():
    """Piecewise-linear exact [y]^+ integral: sin has oint [sin]^+ = T / pi."""
    T = 3.0
    for M in (64, 1024, 8192):
        t = np.arange(M) * T / M
        y = np.sin(2 * np.pi * t / T + 0.3)
        err = abs(cycle_positive_integral(y, T) - T / np.pi)
        assert err < 2.0 * T * (2 * np.pi / M) ** 2


def test_symbolic_gradient_and_numeric_batch(model):
    """of_free is differentiable by AD (checked by central differences) and maps over batches."""
    import casadi as ca

    task, arm = Task(), ArmParams()
    qA, qB = task.joint_endpoints(arm)
    av = build_cycle_averages(model, positive_part="smooth", smoothing=1e-2)
    fixed = (np.r_[qA, qB], np.asarray(task.force), arm.to_vector(), DriveParams().to_vector())
    z, T = ca.SX.sym("z", 10), ca.SX.sym("T")
    out = av.of_free(z, T, *fixed)
    names = av.of_free.name_out()
    phi, e_in = out[names.index("phi12_avg")], out[names.index("E_in_mechanical")]
    grad = ca.Function("g", [z, T], [ca.jacobian(ca.vertcat(phi, e_in), ca.vertcat(z, T))])
    val = ca.Function("v", [z, T], [ca.vertcat(phi, e_in)])
    rng = np.random.default_rng(3)
    x0 = np.r_[rng.uniform(-0.2, 0.2, 10), 1.7]
    J = np.asarray(grad(x0[:10], x0[10]))
    h = 1e-6
    for k in range(11):
        e = np.zeros(11)
        e[k] = h
        fd = (np.asarray(val((x0 + e)[:10], (x0 + e)[10]))
              - np.asarray(val((x0 - e)[:10], (x0 - e)[10]))).ravel() / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, rtol=1e-5, atol=1e-5)
    n = 50
    Z, Ts = rng.uniform(-0.5, 0.5, (10, n)), rng.uniform(0.5, 5, (1, n))
    batch = av.of_free.map(n, "thread", 2)(Z, Ts, *fixed)
    for i in (0, 17, 49):
        single = av.of_free(Z[:, i], Ts[0, i], *fixed)
        for b, s in zip(batch, single):
            np.testing.assert_allclose(np.asarray(b)[:, i], np.asarray(s).ravel(), rtol=1e-14,
                                       atol=1e-14)


def test_exact_positive_integral_closed_forms():
    """oint [sin(w t + 0.3)]^+ = T/pi; oint [cos(2 w t) + 1/2]^+ = T/(2 pi) (sqrt 3 + 2 pi/3)."""
    from ecd_opt.quadrature import cycle_positive_integral_exact

    T = 3.0
    w = 2 * np.pi / T

    def f(t):
        t = np.asarray(t)
        return np.vstack([np.sin(w * t + 0.3), np.cos(2 * w * t) + 0.5, np.ones_like(t),
                          -np.ones_like(t), np.sin(w * t)])

    ref = [T / np.pi, T / (2 * np.pi) * (np.sqrt(3) + 2 * np.pi / 3), T, 0.0, T / np.pi]
    for samples in (16, 64, 1000):
        np.testing.assert_allclose(cycle_positive_integral_exact(f, T, samples), ref,
                                   rtol=1e-14, atol=1e-14)


def test_mapped_graph_gives_the_unrolled_values(model):
    """``symbolic = "MX"`` (the node Functions mapped) against the unrolled SX graph: the
    same averages, node series and free-coefficient averages, on a drive with every term;
    an unknown graph kind names the field."""
    from ecd_opt.errors import InputError

    sx = build_cycle_averages(model, harmonics=4, points=96, tb_fraction=0.3)
    mx = build_cycle_averages(model, harmonics=4, points=96, tb_fraction=0.3, symbolic="MX")
    rng = np.random.default_rng(7)
    c = rng.normal(0.0, 0.3, sx.basis.n_coeffs)
    drive = DriveParams(model="electrical", R=(0.8, 1.2), k=(0.9, 1.1), gear=(3.0, 2.0),
                        regen=0.4, bus="shared", rotor_inertia=(1e-3, 2e-3),
                        viscous=(0.01, 0.02), coulomb=(0.05, 0.03))
    args = [c, 1.7, np.array([2.0, -3.0]), ArmParams().to_vector(), drive.to_vector()]
    for a, b in zip(sx.of_coefficients(*args), mx.of_coefficients(*args)):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-13, atol=1e-13)
    for a, b in zip(sx.nodes(*args), mx.nodes(*args)):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-13, atol=1e-13)
    z = rng.normal(0.0, 0.2, sx.bmap.n_free)
    qab = np.array([0.3, 1.1, -0.4, 0.9])
    zargs = [z, 1.7, qab, *args[2:]]
    for a, b in zip(sx.of_free(*zargs), mx.of_free(*zargs)):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-13, atol=1e-13)
    with pytest.raises(InputError, match="symbolic"):
        build_cycle_averages(model, points=32, symbolic="sx")
