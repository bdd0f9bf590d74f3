"""Parallel springs: the exact inner spring solve, the spring report, co-design.

References: for a fixed motion the node input energy is convex in ``(k, k q0)``
(``docs/drives.md``), so the inner solve must match a brute-force grid over
``(k, q0)`` (coarse over the whole box, then zoomed around the optimum); a
spring is conservative, so its net work per cycle is zero; zero stiffness is
feasible, so co-design never loses against the rigid arm, and a fixed spring
of zero stiffness is the rigid arm.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from ecd_opt.config import Config, DriveParams, SpringSettings
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.springs import (
    best_spring,
    build_inner_spring_solver,
    rest_angles,
    spring_report,
)
from ecd_opt.errors import ConvergenceWarning, InputError

GAMMA_21 = 1.64 / 0.75
RIGID_REL = 1e-9  # fixed zero stiffness against the rigid arm
WORK_ATOL = 1e-9  # spring net work per cycle, relative to the peak stored energy
GRID_REL = 1e-9  # no grid point may beat the convex optimum by more than rounding
EVAL_REL = 1e-9  # ecd-opt evaluate of a stored optimum against the solve's own figures

DRIVE = DriveParams(model="electrical", regen=0.3, viscous=(0.05, 0.05), coulomb=(0.1, 0.1))


def config(springs: SpringSettings, bus: str = "per_axis") -> Config:
    return dataclasses.replace(Config(), drive=dataclasses.replace(DRIVE, bus=bus),
                               springs=springs)


def evaluator_for(evaluator, cfg):
    return dataclasses.replace(evaluator, config=cfg)


def motion(ev, seed=1):
    rng = np.random.default_rng(seed)
    return ev.trajectory(rng.uniform(-0.15, 0.15, ev.averages.bmap.n_free), 2.5)


def node_energy(ev, traj, sp):
    """Node input energy [J] for springs ``sp`` (..., 4), written out in numpy."""
    cfg = ev.config
    d = ev.drive_vector(np.zeros(4))
    nd = dict(zip(ev.averages.nodes.name_out(), ev.averages.nodes(
        traj.c, traj.T, np.asarray(cfg.task.force), cfg.arm.to_vector(), d)))
    a, q, dq = (np.asarray(nd[k]) for k in ("motor_torque", "q", "dq"))
    sp = np.asarray(sp, float)[..., None, :]
    k, kq = np.moveaxis(sp[..., 0:2], -1, -2), np.moveaxis(sp[..., 2:4], -1, -2)
    tau = a + k * q - kq
    dr = cfg.drive
    R, kt, n = (np.asarray(x)[:, None] for x in (dr.R, dr.k, dr.gear))
    P = tau * dq + R * (tau / (n * kt)) ** 2
    rho = dr.regen
    if dr.bus == "shared":
        rows = P.sum(axis=-2)
    else:
        rows = P
    pos = np.maximum(rows, 0).sum(axis=(-1,) if dr.bus == "shared" else (-2, -1))
    return traj.T / q.shape[1] * ((1 - rho) * pos + rho * P.sum(axis=(-2, -1)))


def grid(kmax, rr, n):
    k = np.linspace(0, kmax, n)
    q0 = np.linspace(rr[0], rr[1], n)
    K, Q = np.meshgrid(k, q0, indexing="ij")
    return K.ravel(), (K * Q).ravel()


def test_the_spring_screen_ranks_each_motion_with_its_least_squares_spring(model):
    # independent reference: per joint the least-squares fit of the motor torque by a spring
    # (numpy lstsq, then the documented clipping), the node energy written out in numpy,
    # and the better of that spring and none
    cfg = config(SpringSettings(stiffness_max=(40.0, 40.0), rest_range=((-1.0, 1.0),
                                                                        (-2.0, 2.0))))
    prob = EfficiencyProblem.build(cfg, model=model)
    ev = prob.evaluator
    from ecd_opt.efficiency.starts import screen_parameters

    par = screen_parameters(prob.screener, cfg, prob.parameters(cfg, GAMMA_21))
    rng = np.random.default_rng(3)
    nf = ev.averages.bmap.n_free
    used_spring = 0
    for T in (1.5, 2.5, 4.0, 6.0):
        z = rng.uniform(-0.3, 0.3, nf)
        traj = ev.trajectory(z, T)
        nd = dict(zip(ev.averages.nodes.name_out(), ev.averages.nodes(
            traj.c, T, np.asarray(cfg.task.force), cfg.arm.to_vector(),
            ev.drive_vector(np.zeros(4)))))
        a, q = np.asarray(nd["motor_torque"]), np.asarray(nd["q"])
        sp = np.zeros(4)
        for i in range(2):
            (k, kq), *_ = np.linalg.lstsq(np.column_stack([q[i], -np.ones(q.shape[1])]),
                                          -a[i], rcond=None)
            k = min(max(k, 0.0), 40.0)
            lo, hi = cfg.springs.rest_range[i]
            sp[i], sp[2 + i] = k, min(max(np.mean(a[i]) + k * np.mean(q[i]), k * lo), k * hi)
        E_ls, E_rigid = node_energy(ev, traj, sp), node_energy(ev, traj, np.zeros(4))
        got = prob.screener.evaluate(np.r_[z, T][None, :], par)[0, 0]
        assert got == pytest.approx(min(E_ls, E_rigid), rel=1e-9)
        used_spring += E_ls < E_rigid
        best = best_spring(ev, traj)
        assert best.E_in_nodes <= got * (1 + 1e-9) and got <= E_rigid * (1 + 1e-12)
    assert used_spring >= 2


def test_inner_solve_matches_grid_per_axis(evaluator):
    sp_cfg = SpringSettings(stiffness_max=(30.0, 20.0), rest_range=((-2.5, 0.5), (-0.5, 2.5)))
    ev = evaluator_for(evaluator, config(sp_cfg))
    traj = motion(ev)
    res = best_spring(ev, traj)
    assert res.success and res.E_in_nodes < res.E_in_rigid_nodes
    assert node_energy(ev, traj, res.spring) == pytest.approx(res.E_in_nodes, rel=1e-12)
    # per axis the joints decouple: a 2-D grid per joint, the other at the optimum
    for i, (kmax, rr) in enumerate(zip(sp_cfg.stiffness_max, sp_cfg.rest_range)):
        K, KQ = grid(kmax, rr, 81)
        sp = np.tile(res.spring, (K.size, 1))
        sp[:, i], sp[:, 2 + i] = K, KQ
        e = node_energy(ev, traj, sp)
        assert e.min() >= res.E_in_nodes * (1 - GRID_REL)
        assert e.min() <= res.E_in_nodes * 1.02  # the coarse grid comes close
        # zoomed grid around the optimum: nothing better either
        k0, q0 = res.spring[i], rest_angles(res.spring)[i]
        Kz, Qz = np.meshgrid(np.clip(k0 + np.linspace(-0.05, 0.05, 21), 0, kmax),
                             np.clip(q0 + np.linspace(-0.01, 0.01, 21), *rr), indexing="ij")
        sp = np.tile(res.spring, (Kz.size, 1))
        sp[:, i], sp[:, 2 + i] = Kz.ravel(), (Kz * Qz).ravel()
        assert node_energy(ev, traj, sp).min() >= res.E_in_nodes * (1 - GRID_REL)


def test_inner_solve_matches_grid_shared_bus(evaluator):
    sp_cfg = SpringSettings(stiffness_max=(30.0, 20.0), rest_range=((-2.5, 0.5), (-0.5, 2.5)))
    ev = evaluator_for(evaluator, config(sp_cfg, bus="shared"))
    traj = motion(ev, 2)
    res = best_spring(ev, traj, build_inner_spring_solver(ev.averages.points))
    K1, KQ1 = grid(30.0, (-2.5, 0.5), 15)
    K2, KQ2 = grid(20.0, (-0.5, 2.5), 15)
    i, j = np.meshgrid(np.arange(K1.size), np.arange(K2.size), indexing="ij")
    sp = np.stack([K1[i.ravel()], K2[j.ravel()], KQ1[i.ravel()], KQ2[j.ravel()]], axis=1)
    e = node_energy(ev, traj, sp)
    assert e.min() >= res.E_in_nodes * (1 - GRID_REL)
    assert e.min() <= res.E_in_nodes * 1.1  # 15 x 15 per joint is coarse


def test_spring_net_work_zero_and_report(evaluator):
    ev = evaluator_for(evaluator, config(SpringSettings(stiffness=(12.0, 4.0), rest=(-1.0, 0.8))))
    traj = motion(ev, 3)
    rep = spring_report(ev, traj, ev.spring_vector())
    np.testing.assert_allclose(rep.net_work, 0.0, atol=WORK_ATOL * rep.energy_max.max())
    np.testing.assert_allclose(rep.rest, (-1.0, 0.8), rtol=1e-15)
    s = rep.series
    np.testing.assert_allclose(s["motor_torque"] - s["motor_torque_rigid"],
                               -s["spring_torque"], atol=1e-12)
    np.testing.assert_allclose(rep.E_in, ev.evaluate(traj).E_in, rtol=1e-15)
    assert rep.E_in_rigid_motion == ev.evaluate(traj, spring=np.zeros(4)).E_in


def test_write_spring_figures(evaluator, tmp_path):
    from ecd_opt.plotting import SPRING_FIGURE_NAMES, write_spring_figures

    ev = evaluator_for(evaluator, config(SpringSettings(stiffness=(5.0, 5.0))))
    rep = spring_report(ev, motion(ev), ev.spring_vector())
    paths = write_spring_figures(tmp_path, rep.series, dpi=40)
    assert [p.name for p in paths] == list(SPRING_FIGURE_NAMES)
    assert all(p.stat().st_size > 0 for p in paths)


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_springs_never_lose_and_zero_stiffness_is_rigid(model):
    rigid_cfg = config(SpringSettings())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        rigid = EfficiencyProblem.build(rigid_cfg, model=model).solve(GAMMA_21, starts=2)
        zero = EfficiencyProblem.build(config(SpringSettings(stiffness=(0.0, 0.0))),
                                       model=model).solve(GAMMA_21, starts=2)
        prob = EfficiencyProblem.build(config(SpringSettings(stiffness_max=(40.0, 40.0))),
                                       model=model)
        co = prob.solve(GAMMA_21, starts=1, initial=[(rigid.z, rigid.T)])
    assert rigid.success and zero.success and co.success
    assert zero.eta == pytest.approx(rigid.eta, rel=RIGID_REL)
    assert zero.E_in == pytest.approx(rigid.E_in, rel=RIGID_REL)
    assert co.eta >= rigid.eta
    # the co-designed spring is the exact best spring of the optimal motion
    inner = best_spring(prob.evaluator, co.trajectory)
    E_nodes = co.W_out / co.eta_nodes
    assert inner.E_in_nodes == pytest.approx(E_nodes, rel=1e-4)
    # ECD quantities of the optimum are those of the rigid-body torque of that motion
    e_rigid = prob.evaluator.evaluate(co.trajectory, spring=np.zeros(4))
    assert co.phi12_avg == e_rigid.phi12_avg and co.E1_avg == e_rigid.E1_avg


@pytest.mark.parametrize("kw, match", [
    ({"stiffness": (-1.0, 0.0)}, r"springs\.stiffness"),
    ({"stiffness_max": (1.0, -2.0)}, r"springs\.stiffness_max"),
    ({"stiffness_max": (1.0, 1.0), "rest_range": ((0.0, 1.0), (2.0, 1.0))},
     r"springs\.rest_range\[1\].*inverted"),
    ({"stiffness_max": (1.0, 1.0), "rest_range": ((0.0, 1.0), ())}, r"springs\.rest_range\[1\]"),
    ({"stiffness_max": (1.0, 1.0), "rest_range": ((0.0, 1.0),)}, r"springs\.rest_range"),
    ({"stiffness": (1.0, 1.0), "stiffness_max": (1.0, 1.0)}, r"springs: give either"),
    ({"rest": (0.0, 0.0)}, r"springs\.rest needs"),
])
def test_bad_springs(kw, match):
    with pytest.raises(InputError, match=match):
        SpringSettings(**kw)


def test_springs_modes_and_round_trip():
    assert SpringSettings().mode == "off"
    assert SpringSettings(stiffness=(1.0, 2.0)).mode == "fixed"
    s = SpringSettings(stiffness_max=(1.0, 2.0))
    assert s.mode == "codesign" and s.rest_range == ((-np.pi, np.pi), (-np.pi, np.pi))
    cfg = Config.from_dict({"springs": {"stiffness": [3.0, 0.0], "rest": [0.1, 0.2]}})
    assert Config.from_dict(cfg.to_dict()) == cfg
    np.testing.assert_allclose(cfg.springs.fixed_vector(), [3.0, 0.0, 0.3, 0.0])


@pytest.mark.slow  # a full solve in a subprocess or two: the long suite
def test_cli_solve_prints_spring_and_saving(tmp_path, capsys):
    import json

    from ecd_opt.cli.main import main

    cfg = tmp_path / "c.toml"
    cfg.write_text('[drive]\nmodel = "electrical"\nviscous = [0.05, 0.05]\ncoulomb = [0.1, 0.1]\n'
                   "[springs]\nstiffness_max = [40.0, 40.0]\n[solve]\ngamma = 2.2\n")
    out = tmp_path / "res"
    assert main(["solve", "--config", str(cfg), "--out", str(out), "--starts", "1",
                 "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "parallel springs (codesign): k = " in text and "saving" in text
    d = json.loads((out / "result.json").read_text())
    s = d["springs"]
    assert s["mode"] == "codesign" and 0.0 < s["saving"] < 1.0
    assert d["rigid"]["success"] and s["eta"] >= s["eta_rigid"]
    assert s["E_in"] == pytest.approx(d["with_ecd"]["E_in"], rel=1e-12)
    assert max(abs(w) for w in s["net_work"]) < 1e-6
    # ecd-opt evaluate of the result reproduces the solve: it evaluates the stored spring
    assert main(["evaluate", "--trajectory", str(out / "result.json"), "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert ev["spring"] == d["with_ecd"]["spring"]
    assert ev["eta"] == pytest.approx(d["with_ecd"]["eta"], rel=EVAL_REL)
    # the bare motion with the co-design config: its own best spring, the same one
    traj = tmp_path / "traj.json"
    traj.write_text(json.dumps({"T": d["with_ecd"]["T"], "z": d["with_ecd"]["z"]}))
    assert main(["evaluate", "--trajectory", str(traj), "--config", str(cfg), "--json"]) == 0
    bare = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(bare["spring"], d["with_ecd"]["spring"], rtol=1e-6, atol=1e-8)
    assert bare["eta"] == pytest.approx(d["with_ecd"]["eta"], rel=1e-7)
    # a fixed spring given by --config is the one evaluated
    fixed = tmp_path / "f.toml"
    fixed.write_text('[drive]\nmodel = "electrical"\nviscous = [0.05, 0.05]\n'
                     'coulomb = [0.1, 0.1]\n[springs]\nstiffness = [0.0, 0.0]\n'
                     'rest = [0.0, 0.0]\n[solve]\ngamma = 2.2\n')
    assert main(["evaluate", "--trajectory", str(out / "result.json"), "--config", str(fixed),
                 "--json"]) == 0
    rigid = json.loads(capsys.readouterr().out)
    assert rigid["spring"] == [0.0, 0.0, 0.0, 0.0]
    assert rigid["E_in"] == pytest.approx(s["E_in_rigid_motion"], rel=EVAL_REL)


def test_a_stored_spring_that_is_not_four_numbers_is_an_input_error():
    from ecd_opt.stored_result import stored_spring

    assert stored_spring({"with_ecd": {"T": 1.0}}) is None
    np.testing.assert_array_equal(stored_spring({"with_ecd": {"spring": [1, 2, 3, 4]}}),
                                  [1.0, 2.0, 3.0, 4.0])
    for bad in ([1.0, 2.0], ["a", 1, 2, 3], [1.0, float("nan"), 0.0, 0.0]):
        with pytest.raises(InputError, match="with_ecd.spring must be 4 finite numbers"):
            stored_spring({"with_ecd": {"spring": bad}})


def test_screen_short_list_ranked_with_best_springs(model):
    from ecd_opt.efficiency.screen import ScreenBounds

    prob = EfficiencyProblem.build(config(SpringSettings(stiffness_max=(40.0, 40.0))),
                                   model=model)
    par = prob.parameters(prob.config, GAMMA_21)
    rng = np.random.default_rng(4)
    nf = prob.evaluator.averages.bmap.n_free
    cands = [(rng.uniform(-0.2, 0.2, nf), float(T)) for T in rng.uniform(1.0, 4.0, 5)]
    inf2 = np.full(2, np.inf)
    bounds = ScreenBounds(W_out=float(par[-1]), ecd=False, phi_min=0.0, gamma=GAMMA_21,
                          tau_max=inf2, speed_max=inf2, q_lo=-inf2, q_hi=inf2)
    from ecd_opt.efficiency.starts import _rank_with_springs

    ranked = _rank_with_springs(prob.instance(GAMMA_21, ecd=False), cands, prob.screener,
                                bounds)
    assert sorted(T for _, T in ranked) == sorted(T for _, T in cands)
    E = [best_spring(prob.evaluator, prob.evaluator.trajectory(z, T)).E_in_nodes
         for z, T in ranked]
    assert E == sorted(E)
