"""Time series, figures and ``ecd-opt evaluate`` of chains of n links.

References: the evaluator's own fine-grid node series (the same motion, built
independently of the series; to 1e-12) and its cycle averages ``E_avg``,
``phi_avg`` (to 1e-10 of the energy scale); the interface identity
``avg phi_{i,i+1} = -avg sum_{k<=i} tau_k dq_k``; forward kinematics written out
in numpy from the relative joint angles and the link lengths (to 1e-12); the
two-link figures drawn from the two-link keys (``E1``, ``E2``, ``phi12``,
``l1``, ``l2``), byte for byte equal to those drawn from the chain's layout
(``E``, ``phi``, ``lengths``).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.evaluate import Evaluator
from ecd_opt.series import CYCLE_FIGURES, SERIES_NAMES, series_names

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SMALL = {"fourier": {"harmonics": 2}, "quadrature": {"points": 24}, "solve": {"fine_factor": 8}}
LINKS4 = [{"m": 1.0, "I": 0.05, "l": 0.5, "lc": 0.25}, {"m": 0.9, "I": 0.04, "l": 0.45, "lc": 0.2},
          {"m": 0.6, "I": 0.02, "l": 0.35, "lc": 0.15}, {"m": 0.4, "I": 0.01, "l": 0.25,
                                                         "lc": 0.1}]


def forward_kinematics(q, lengths):
    """The ends of the links (n x 2 x M) [m] of relative joint angles q (n x M), in numpy."""
    q = np.atleast_2d(q)
    angle = np.cumsum(q, axis=0)
    steps = np.stack([np.asarray(lengths)[:, None] * np.cos(angle),
                      np.asarray(lengths)[:, None] * np.sin(angle)], axis=1)
    return np.cumsum(steps, axis=0)


def chain4_config():
    qA, qB = [-0.9, 0.6, 0.5, 0.3], [-0.2, 0.5, 0.4, 0.2]
    L = [link["l"] for link in LINKS4]
    A, B = forward_kinematics(np.c_[qA], L)[-1, :, 0], forward_kinematics(np.c_[qB], L)[-1, :, 0]
    return Config.from_dict({"arm": {"links": LINKS4},
                             "task": {"A": A.tolist(), "B": B.tolist(), "qA": qA, "qB": qB},
                             **SMALL})


def chain3_config(**extra):
    return Config.from_dict({"arm": {"links": [
        {"m": 2.0, "I": 0.06, "l": 0.6, "lc": 0.3}, {"m": 1.5, "I": 0.03125, "l": 0.5, "lc": 0.25},
        {"m": 0.8, "I": 0.01, "l": 0.35, "lc": 0.15}]},
        "task": {"A": [0.9, -0.5], "B": [0.9, 0.4], "phi_A": -0.5, "phi_B": 0.5},
        **SMALL, **extra})


@pytest.fixture(scope="module")
def chain3():
    ev = Evaluator.from_config(chain3_config(), fine_factor=8)
    z = np.random.default_rng(3).normal(0.0, 0.08, ev.averages.bmap.n_free)
    res = ev.evaluate_free(z, 1.7)
    return ev, res, res.series()


@pytest.fixture(scope="module")
def chain4():
    ev = Evaluator.from_config(chain4_config(), fine_factor=8)
    z = np.random.default_rng(4).normal(0.0, 0.05, ev.averages.bmap.n_free)
    res = ev.evaluate_free(z, 2.1)
    return ev, res, res.series()


def lengths_of(config):
    n = config.n_links
    return config.arm.to_vector()[2 * n:3 * n]


def test_chain_series_equals_the_evaluators_nodes_and_averages(chain3):
    ev, res, s = chain3
    cfg = ev.config
    assert s.n_links == 3 and s.t.size == ev.fine.points == 8 * 24
    nodes = ev.fine.nodes(res.c, res.T, np.asarray(cfg.task.force), cfg.arm.to_vector(),
                          ev.drive_vector())
    nd = {k: np.asarray(x) for k, x in zip(ev.fine.nodes.name_out(), nodes)}
    for k in ("q", "dq", "ddq", "tau", "joint_power", "electrical_power", "ee", "phi", "E",
              "motor_torque"):
        got = getattr(s, k)
        assert got.shape == nd[k].shape, k
        np.testing.assert_allclose(got, nd[k], rtol=1e-12, atol=1e-12 * np.abs(nd[k]).max(),
                                   err_msg=k)
    np.testing.assert_allclose(s.P_ext, nd["P_ext"].ravel(), rtol=1e-12, atol=1e-12)
    assert s.phi.shape == (2, s.t.size) and s.E.shape == (3, s.t.size)
    assert s.joints.shape == (6, s.t.size)
    # the named first rows
    assert np.array_equal(s.E1, s.E[0]) and np.array_equal(s.E2, s.E[1])
    assert np.array_equal(s.phi12, s.phi[0])
    # the averages of the series are the evaluator's
    scale = float(np.abs(res.E_avg).sum())
    np.testing.assert_allclose(s.E.mean(axis=1), res.E_avg, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(s.phi.mean(axis=1), res.phi_avg, rtol=0,
                               atol=1e-10 * scale / res.T)
    # and satisfy the interface identity avg phi_{i,i+1} = -avg sum_{k<=i} tau_k dq_k
    joint = s.joint_power.mean(axis=1)
    np.testing.assert_allclose(s.phi.mean(axis=1), -np.cumsum(joint)[:-1], rtol=0,
                               atol=1e-10 * scale / res.T)
    q, _, _ = res.trajectory.evaluate(s.t)
    assert np.max(np.abs(q - s.q)) < 1e-12


@pytest.mark.parametrize("which", ["chain3", "chain4"])
def test_joint_positions_are_the_forward_kinematics(which, request):
    from ecd_opt.plotting import arm_points

    ev, _, s = request.getfixturevalue(which)
    L = lengths_of(ev.config)
    n = len(L)
    ends = forward_kinematics(s.q, L)  # n x 2 x M
    np.testing.assert_allclose(s.joints, ends.reshape(2 * n, -1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.joints[-2:], s.ee, rtol=0, atol=1e-12)
    pts = arm_points(s.q, *L)  # what the figures draw: the base, then every joint's end
    assert pts.shape == (n + 1, 2, s.t.size)
    assert np.all(pts[0] == 0.0)
    np.testing.assert_allclose(pts[1:], ends, rtol=0, atol=1e-12)


def test_chain_columns_npz_names_csv_and_pandas(chain3, tmp_path):
    _, _, s = chain3
    cols = list(s.columns())
    expected = ["t", *(f"{p}{i}" for p in ("q", "dq", "ddq", "tau", "P", "P_el")
                       for i in (1, 2, 3)), "phi12", "phi23", "E1", "E2", "E3", "x_ee", "y_ee",
                "P_ext"]
    assert cols == expected
    assert list(s.as_dict()) == list(series_names(3))
    assert set(series_names(3)) == set(SERIES_NAMES) - {"phi12", "E1", "E2"}
    np.testing.assert_array_equal(s.columns()["phi23"], s.phi[1])
    np.testing.assert_array_equal(s.columns()["E3"], s.E[2])
    path = s.to_csv(tmp_path / "c.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header == expected
    back = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(back, np.column_stack(list(s.columns().values())))
    pd = pytest.importorskip("pandas")
    df = s.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == expected
    assert len(df) == s.t.size


def test_two_link_series_keeps_its_names_and_adds_the_chain_layout(evaluator):
    # the two-link arrays and columns as they always were, the chain's layout after them
    assert SERIES_NAMES[:12] == ("t", "q", "dq", "ddq", "tau", "joint_power",
                                 "electrical_power", "phi12", "E1", "E2", "ee", "P_ext")
    assert series_names(2) == SERIES_NAMES
    s = evaluator.evaluate_free(np.zeros(10), 2.0).series(points=64)
    assert list(s.columns()) == ["t", "q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "tau1", "tau2",
                                 "P1", "P2", "P_el1", "P_el2", "phi12", "E1", "E2", "x_ee",
                                 "y_ee", "P_ext"]
    assert s.n_links == 2 and s.phi.shape == (1, 64) and s.E.shape == (2, 64)
    np.testing.assert_allclose(s.phi[0], s.phi12, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.E, np.vstack([s.E1, s.E2]), rtol=1e-14)
    cfg = evaluator.config
    ends = forward_kinematics(s.q, [cfg.arm.l1, cfg.arm.l2])
    np.testing.assert_allclose(s.joints, ends.reshape(4, -1), rtol=0, atol=1e-12)


def _labels(ax):
    return [line.get_label() for line in ax.get_lines()]


@pytest.mark.parametrize("which", ["chain3", "chain4"])
def test_every_cycle_figure_of_a_chain(which, request):
    ev, res, s = request.getfixturevalue(which)
    n = ev.n_links
    figs = res.plot()
    try:
        assert list(figs) == list(CYCLE_FIGURES)
        a1, a2 = figs["joints"].axes
        assert _labels(a1) == [f"q{i}" for i in range(1, n + 1)]
        assert _labels(a2)[:n] == [f"dq{i}" for i in range(1, n + 1)]
        tau_lines = [x for x in _labels(figs["torques"].axes[0]) if re.fullmatch(r"tau\d", x)]
        assert tau_lines == [f"tau{i}" for i in range(1, n + 1)]
        assert [x for x in _labels(figs["powers"].axes[0]) if x.startswith("P")] == [
            f"P{i} = tau{i} dq{i}" for i in range(1, n + 1)]
        energies, powers = figs["energies"].axes
        assert _labels(energies) == [f"E{i}" for i in range(1, n + 1)]  # one curve per link
        phis = [f"phi{i}{i + 1}" for i in range(1, n)]  # one curve per interface
        assert [x for x in _labels(powers) if not x.startswith("avg")] == phis
        assert [x for x in _labels(powers) if x.startswith("avg")] == [f"avg({p})" for p in phis]
        for i, line in enumerate(energies.get_lines()):
            np.testing.assert_array_equal(line.get_ydata(), s.E[i])
        for i, name in enumerate(phis):
            line = next(x for x in powers.get_lines() if x.get_label() == name)
            np.testing.assert_array_equal(line.get_ydata(), s.phi[i])
        ts = [ax for ax in figs["torque_speed"].axes]
        assert [ax.get_title() for ax in ts] == [f"joint {j}: torque against speed"
                                                 for j in range(1, n + 1)]
        # the path: the whole chain (base, every joint, the tip) at A, at B and the ghosts
        path = figs["path"].axes[0]
        poses = {x.get_label(): x for x in path.get_lines()}
        L = lengths_of(ev.config)
        for name, k in (("arm at A", 0), ("arm at B", s.t.size // 2)):
            x, y = poses[name].get_data()
            assert len(x) == n + 1
            ends = forward_kinematics(s.q[:, k:k + 1], L)[:, :, 0]
            np.testing.assert_allclose(np.c_[x, y][1:], ends, rtol=0, atol=1e-12)
        ghosts = [x for x in path.get_lines() if x.get_color() == "0.55"]
        assert len(ghosts) >= 4 and all(len(g.get_xdata()) == n + 1 for g in ghosts)
        assert "F_ext = (0, -5) N" in [t.get_text() for t in path.get_legend().get_texts()]
        assert "input energy [J]" == figs["input_energy"].axes[0].get_ylabel()
    finally:
        for fig in figs.values():
            plt.close(fig)


def test_chain_cycle_files_and_animation(chain4, tmp_path):
    from PIL import Image

    from ecd_opt.cycle_files import write_cycle_files
    from ecd_opt.plotting import animate_cycle, realtime_frames

    ev, res, s = chain4
    paths = write_cycle_files(tmp_path, s, W_out=res.W_out, label="motion")
    assert {p.name for p in paths} == {*(f"{n}.png" for n in CYCLE_FIGURES), "cycle.gif",
                                       "cycle.html"}
    with Image.open(tmp_path / "cycle.gif") as im:
        assert im.n_frames == realtime_frames(s.T)[0] and min(im.size) >= 480
    assert (tmp_path / "cycle.html").read_text().count("data:image/png;base64") == \
        realtime_frames(s.T)[0]
    assert not plt.get_fignums()
    L = lengths_of(ev.config)
    anim = animate_cycle(s.t, s.q, A=ev.config.task.A, B=ev.config.task.B, lengths=L,
                         power=s.joint_power)
    arm_ax, power_ax = anim._fig.axes
    assert [t.get_text() for t in power_ax.get_xticklabels()] == [f"joint {i}"
                                                                  for i in range(1, 5)]
    assert len(power_ax.patches) == 4
    assert arm_ax.get_xlim()[1] == pytest.approx(1.05 * sum(L))
    plt.close(anim._fig)
    with pytest.raises(InputError, match="lengths: 2 link lengths for joint angles of 4"):
        animate_cycle(s.t, s.q, 0.5, 0.45, ev.config.task.A, ev.config.task.B)
    with pytest.raises(InputError, match="A, B: the task points"):
        animate_cycle(s.t, s.q, lengths=L)
    plt.close("all")


def test_chain_limits_fit_the_joints():
    s_cfg = chain3_config(solve={"tau_max": 20.0, "speed_max": [4.0, 4.0], "fine_factor": 8})
    ev = Evaluator.from_config(s_cfg, fine_factor=8)
    s = ev.evaluate(ev.default_trajectory()).series(points=32)
    opts = s.figure_options()
    assert opts["tau_max"] == (20.0, 20.0, 20.0) and opts["speed_max"] == (4.0, 4.0, 4.0)
    assert opts["arm"] == (0.6, 0.5, 0.35)
    with pytest.raises(InputError, match="solve.tau_max has 2 entries but the arm has 3"):
        s_cfg.updated(solve={"tau_max": [20.0, 10.0]})  # refused with the config


@pytest.mark.slow  # several solves or a whole CLI run: the long suite
def test_two_link_figures_from_the_chain_layout_are_the_same_files(evaluator, tmp_path):
    """Two links drawn through the chain's layout (``E``, ``phi``, ``lengths``) give the
    two-link figures byte for byte; a drive's motor torque is drawn beside the link torque."""
    from ecd_opt.plotting import write_cycle_animations, write_cycle_figures

    cfg = evaluator.config
    s = evaluator.evaluate_free([0.05, -0.03, 0.02, 0.01, 0.0, -0.04, 0.02, 0.0, 0.01, 0.0],
                                1.9).series(points=128)
    named = {k: x for k, x in s.as_dict().items() if k not in ("E", "phi", "joints")}
    layout = {k: x for k, x in s.as_dict().items() if k not in ("E1", "E2", "phi12")}
    opts = {k: x for k, x in s.figure_options().items() if k not in ("A", "B")}
    assert opts["arm"] == (cfg.arm.l1, cfg.arm.l2)
    a = write_cycle_figures(tmp_path / "a", named, cfg.task.A, cfg.task.B, free=named, **opts)
    b = write_cycle_figures(tmp_path / "b", layout, cfg.task.A, cfg.task.B, free=layout, **opts)
    assert [p.name for p in a] == [p.name for p in b] == [f"{n}.png" for n in CYCLE_FIGURES]
    for p, q in zip(a, b):
        assert p.read_bytes() == q.read_bytes(), p.name
    g1, _ = write_cycle_animations(tmp_path / "1.gif", tmp_path / "1.html", s.t, s.q,
                                   cfg.arm.l1, cfg.arm.l2, cfg.task.A, cfg.task.B,
                                   power=s.joint_power, dpi=40)
    g2, _ = write_cycle_animations(tmp_path / "2.gif", tmp_path / "2.html", s.t, s.q,
                                   A=cfg.task.A, B=cfg.task.B, lengths=opts["arm"],
                                   power=s.joint_power, dpi=40)
    assert g1.read_bytes() == g2.read_bytes()
    # the default drive: the motor torque is the link torque, not drawn twice
    figs = s.plot(names=("torques", "energies"))
    assert _labels(figs["torques"].axes[0]) == ["tau1", "tau2"]
    assert _labels(figs["energies"].axes[0]) == ["E1", "E2"]
    assert figs["energies"].axes[0].get_title() == "link energies and inter-link power"
    plt.close("all")
    drive = Evaluator.from_config(cfg.updated(drive={"viscous": [0.5, 0.2]}), fine_factor=2)
    sd = drive.evaluate_free(np.zeros(10), 2.0).series(points=64)
    figs = sd.plot(names=("torques", "torque_speed"))
    labels = _labels(figs["torques"].axes[0])
    assert "tau_m1 (motor)" in labels and "tau_m2 (motor)" in labels
    line = figs["torque_speed"].axes[0].get_lines()[0]
    np.testing.assert_array_equal(line.get_ydata()[:-1], sd.motor_torque[0])
    plt.close("all")


def three_link_toml(tmp_path):
    """examples/three_link.toml with postures for its task and a small grid."""
    text = (EXAMPLES / "three_link.toml").read_text()
    text += ('\n[task]\nA = [0.9, -0.5]\nB = [0.9, 0.4]\nphi_A = -0.5\nphi_B = 0.5\n'
             '[fourier]\nharmonics = 2\n[quadrature]\npoints = 24\n[solve]\nfine_factor = 8\n')
    path = tmp_path / "three_link.toml"
    path.write_text(text)
    return path


@pytest.mark.slow  # several solves or a whole CLI run: the long suite
def test_cli_evaluate_a_chain(tmp_path, capsys):
    from ecd_opt.cli.main import main

    toml = three_link_toml(tmp_path)
    ev = Evaluator.from_config(chain3_config(), fine_factor=8)
    z = np.random.default_rng(5).normal(0.0, 0.05, ev.averages.bmap.n_free)
    (tmp_path / "z.json").write_text(json.dumps({"T": 1.8, "z": z.tolist()}))
    out = tmp_path / "D"
    assert main(["evaluate", "--config", str(toml), "--trajectory", str(tmp_path / "z.json"),
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for name in ("E1_avg", "E2_avg", "E3_avg", "phi12_avg", "phi23_avg"):
        assert re.search(rf"^{name} +\S+ [JW]$", text, re.M), name
    assert "wrote 11 files" in text
    assert {p.name for p in out.iterdir()} == {
        "evaluation.json", "trajectory.npz", *(f"{n}.png" for n in CYCLE_FIGURES), "cycle.gif",
        "cycle.html", ".ecd-opt-run.json"}
    doc = json.loads((out / "evaluation.json").read_text())
    ref = ev.evaluate_free(z, 1.8)
    np.testing.assert_allclose(doc["E_avg"], ref.E_avg, rtol=1e-12)
    np.testing.assert_allclose(doc["phi_avg"], ref.phi_avg, rtol=0, atol=1e-12)
    assert len(doc["trajectory"]["a"]) == 3 and doc["config"]["arm"]["links"]
    with np.load(out / "trajectory.npz") as npz:
        assert set(npz.files) == set(series_names(3)) | {"T"}
        assert npz["E"].shape == (3, 8 * 24) and npz["joints"].shape == (6, 8 * 24)
    # full coefficients of three rows: the same motion, the same numbers
    traj = ref.trajectory
    (tmp_path / "ab.json").write_text(json.dumps({"T": 1.8, "a": traj.a.tolist(),
                                                  "b": traj.b.tolist()}))
    assert main(["evaluate", "--config", str(toml), "--trajectory", str(tmp_path / "ab.json"),
                 "--json"]) == 0
    doc2 = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(doc2["E_avg"], doc["E_avg"], rtol=1e-12)
    assert doc2["eta"] == pytest.approx(doc["eta"], rel=1e-12)
    # two rows for a chain of three: exit 2, saying what the rows are
    (tmp_path / "two.json").write_text(json.dumps({"T": 1.8, "a": traj.a[:2].tolist(),
                                                   "b": traj.b[:2].tolist()}))
    assert main(["evaluate", "--config", str(toml), "--trajectory",
                 str(tmp_path / "two.json")]) == 2
    assert "trajectory.a must have shape (3, 3)" in capsys.readouterr().err


def test_measured_samples_of_a_chain_are_its_motion(chain3, tmp_path, capsys):
    """Samples of a chain's motion (and its motor torques), fitted and evaluated, give the
    motion's averages and efficiency (to 1e-9) and no torque mismatch; the CLI the same."""
    from ecd_opt import evaluate_samples, fit_samples
    from ecd_opt.cli.main import main

    ev, res, _ = chain3
    traj = res.trajectory
    t = np.linspace(0.0, 3 * traj.T, 240, endpoint=False)
    q, _, _ = traj.evaluate(t)
    tau = ev.motor_series(traj, t)["motor_torque"]
    fit = fit_samples(t, q, T=traj.T, t0=0.0, harmonics=2)
    assert fit.joints == 3 and np.max(fit.residual_max) < 1e-12
    got = evaluate_samples(fit, ev.config, tau=tau)
    e = got.evaluation
    assert e.n_links == 3 and e.config.task.qA == pytest.approx(tuple(ev.qA), abs=1e-12)
    np.testing.assert_allclose(e.E_avg, res.E_avg, rtol=1e-9)
    np.testing.assert_allclose(e.phi_avg, res.phi_avg, rtol=0, atol=1e-9 * np.abs(res.E_avg).sum())
    assert e.eta == pytest.approx(res.eta, rel=1e-9)
    assert np.all(got.torque.rms <= 1e-9 * got.torque.rms_model)
    figs = got.plot(names=("fit", "torque_mismatch", "energies"))
    assert len(figs["fit"].axes) == 2 * 3 and len(figs["torque_mismatch"].axes) == 3
    plt.close("all")
    rows = ["t,q1,q2,q3"] + [",".join(f"{x:.17g}" for x in (t[k], *q[:, k])) for k in
                             range(t.size)]
    (tmp_path / "s.csv").write_text("\n".join(rows) + "\n")
    toml = three_link_toml(tmp_path)
    assert main(["evaluate", "--config", str(toml), "--samples", str(tmp_path / "s.csv"),
                 "--period", str(traj.T), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(doc["E_avg"], res.E_avg, rtol=1e-9)
    # two columns of angles for three joints: exit 2 naming the missing column
    (tmp_path / "two.csv").write_text("t,q1,q2\n0,0,0\n1,0,0\n")
    assert main(["evaluate", "--config", str(toml), "--samples", str(tmp_path / "two.csv")]) == 2
    assert "q3" in capsys.readouterr().err


def test_chain_springs(tmp_path, capsys):
    """A fixed spring of a chain is evaluated and listed; within co-design bounds the
    motion's best spring, which never costs more than the rigid chain."""
    from ecd_opt.cli.main import main

    toml = three_link_toml(tmp_path)
    (tmp_path / "z.json").write_text(json.dumps({"T": 1.8, "z": [0.0] * 3}))
    fixed = tmp_path / "fixed.toml"
    fixed.write_text(toml.read_text() + "[springs]\nstiffness = [5.0, 2.0, 1.0]\n"
                     "rest = [0.1, 0.2, 0.3]\n")
    assert main(["evaluate", "--config", str(fixed), "--trajectory",
                 str(tmp_path / "z.json")]) == 0
    assert "spring k          5, 2, 1 N m/rad; q0 0.1, 0.2, 0.3 rad" in capsys.readouterr().out
    codesign = tmp_path / "codesign.toml"
    codesign.write_text(toml.read_text() + "[springs]\nstiffness_max = [50.0, 50.0, 50.0]\n")
    # co-design bounds: the motion's best spring within them, never above the rigid E_in
    assert main(["evaluate", "--config", str(codesign), "--trajectory",
                 str(tmp_path / "z.json"), "--json"]) == 0
    sprung = json.loads(capsys.readouterr().out)
    assert main(["evaluate", "--config", str(toml), "--trajectory",
                 str(tmp_path / "z.json"), "--json"]) == 0
    rigid = json.loads(capsys.readouterr().out)
    k = np.asarray(sprung["spring"][:3])  # (k_1..k_n, k_1 q0_1..k_n q0_n)
    assert k.shape == (3,) and np.all((k >= 0) & (k <= 50.0 + 1e-9))
    assert sprung["E_in"] <= rigid["E_in"] and sprung["W_out"] == rigid["W_out"]
