"""The figures that show the motion: each drawn, with labelled axes and units.

References: a cycle of the default task from the evaluator's fine grid; the
last value of the cumulative input energy equals the evaluator's exact
``E_in`` (mechanical drive) up to the trapezoid error of the positive part
on 1024 nodes; the GIF is read back with Pillow (size, frame count, delay:
``frames * delay`` within 2% of the period); the fixed-period optimum at
the optimal ``T`` equals the free optimum.
"""

from __future__ import annotations

import re

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.plotting import (
    cumulative_input_energy,
    plot_arm_path,
    plot_cumulative_energy,
    plot_eta_vs_T,
    plot_torque_speed,
    realtime_frames,
    write_cycle_figures,
    write_cycle_gif,
    write_cycle_html,
)

UNIT = re.compile(r"\[[^\]]+\]")
E_IN_RTOL = 1e-3
T = 1.9
Z = [0.05, -0.03, 0.02, 0.01, 0.0, -0.04, 0.02, 0.0, 0.01, 0.0]


@pytest.fixture(scope="module")
def cycle(evaluator):
    cfg = evaluator.config
    traj = evaluator.trajectory(Z, T)
    fine = evaluator.fine
    out = fine.nodes(traj.c, T, np.asarray(cfg.task.force), cfg.arm.to_vector(),
                     cfg.efficiency.to_vector())
    s = {k: np.asarray(x) for k, x in zip(fine.nodes.name_out(), out)}
    for k in ("t", "phi12", "E1", "E2"):
        s[k] = s[k].ravel()
    return s, evaluator.evaluate(traj)


def labelled(ax):
    assert UNIT.search(ax.get_xlabel()), ax.get_xlabel()
    assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
    assert ax.get_title()


def legend_outside(ax):
    leg = ax.get_legend()
    assert leg is not None
    ax.figure.canvas.draw()
    lb, ab = leg.get_window_extent(), ax.get_window_extent()
    assert lb.x0 >= ab.x1 - 1  # right of the data area


def test_arm_path(cycle):
    s, _ = cycle
    cfg = Config()
    ax = plot_arm_path(s, cfg.task.A, cfg.task.B, l1=cfg.arm.l1, l2=cfg.arm.l2,
                       force=cfg.task.force, free=s, ghosts=3)
    labelled(ax)
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    for needle in ("arm at A", "arm at B", "ghost poses", "without ECD", "F_ext", "out A -> B",
                   "back B -> A"):
        assert any(needle in x for x in labels), needle
    assert sum(1 for c in ax.get_children() if type(c).__name__ == "Annotation") >= 3  # arrows
    legend_outside(ax)
    plt.close(ax.figure)


@pytest.mark.parametrize("joint", [0, 1])
def test_torque_speed_with_limits(cycle, joint):
    s, _ = cycle
    ax = plot_torque_speed(s, joint, tau_max=(30.0, 15.0), speed_max=(5.0, 5.0))
    labelled(ax)
    assert "[rad/s]" in ax.get_xlabel() and "[N m]" in ax.get_ylabel()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "torque limit" in labels and "speed limit" in labels
    x, y = ax.get_lines()[0].get_data()
    np.testing.assert_allclose(x[:-1], s["dq"][joint])
    np.testing.assert_allclose(y[:-1], s["tau"][joint])
    legend_outside(ax)
    plt.close(ax.figure)


def test_cumulative_energy_ends_at_E_in(cycle):
    s, res = cycle
    E = cumulative_input_energy(s["t"], s["joint_power"])
    assert np.all(np.diff(E) >= 0)
    assert E[-1] == pytest.approx(res.E_in_mechanical, rel=E_IN_RTOL)
    ax = plot_cumulative_energy(s, W_out=res.W_out)
    labelled(ax)
    assert ax.get_ylabel() == "input energy [J]"
    legend_outside(ax)
    plt.close(ax.figure)


def test_eta_vs_T_plot():
    ax = plot_eta_vs_T([1.0, 2.0, 3.0], [0.4, 0.5, np.nan], T_opt=2.0, eta_opt=0.5)
    labelled(ax)
    assert ax.get_xlabel() == "period T [s]"
    legend_outside(ax)
    plt.close(ax.figure)


def test_cycle_figures_all_labelled(cycle, tmp_path):
    s, res = cycle
    cfg = Config()
    paths = write_cycle_figures(tmp_path, s, cfg.task.A, cfg.task.B, arm=(0.8, 1.0),
                                force=cfg.task.force, free=s, W_out=res.W_out)
    assert {p.name for p in paths} == {"joints.png", "torques.png", "powers.png",
                                       "energies.png", "path.png", "torque_speed.png",
                                       "input_energy.png"}
    assert not plt.get_fignums()  # all closed


def test_a_subset_of_the_cycle_figures_is_the_same_files(cycle, tmp_path):
    """``names`` draws only those figures, byte for byte the ones of the whole set (the job
    draws some in each of its two processes)."""
    s, res = cycle
    cfg = Config()
    opts = {"arm": (0.8, 1.0), "force": cfg.task.force, "free": s, "W_out": res.W_out}
    whole = tmp_path / "all"
    part = tmp_path / "part"
    write_cycle_figures(whole, s, cfg.task.A, cfg.task.B, **opts)
    paths = write_cycle_figures(part, s, cfg.task.A, cfg.task.B,
                                names=("torque_speed", "joints"), **opts)
    assert [p.name for p in paths] == ["joints.png", "torque_speed.png"]
    for p in paths:
        assert p.read_bytes() == (whole / p.name).read_bytes()
    assert not plt.get_fignums()
    with pytest.raises(InputError, match="names: unknown cycle figures"):
        write_cycle_figures(part, s, cfg.task.A, cfg.task.B, names=("eta_T",), **opts)


@pytest.mark.parametrize("period", [0.5, 1.87, 3.3, 10.0])
def test_realtime_frames(period):
    n, delay = realtime_frames(period)
    assert delay % 10 == 0 and n >= 8
    assert n * delay / 1000 == pytest.approx(period, rel=0.02)


def test_gif_size_and_realtime(cycle, tmp_path):
    s, _ = cycle
    p = write_cycle_gif(tmp_path / "c.gif", s["t"], s["q"], 0.8, 1.0, (1.0, -0.8), (1.0, 0.4),
                        power=s["joint_power"])
    with Image.open(p) as im:
        assert min(im.size) >= 480
        n = im.n_frames
        total = 0
        for k in range(n):
            im.seek(k)
            total += im.info["duration"]
    assert total / 1000 == pytest.approx(T, rel=0.02)
    assert not plt.get_fignums()


def test_html_animation(cycle, tmp_path):
    s, _ = cycle
    p = write_cycle_html(tmp_path / "c.html", s["t"], s["q"], 0.8, 1.0, (1.0, -0.8),
                         (1.0, 0.4), power=s["joint_power"])
    text = p.read_text()
    n, _ = realtime_frames(T)
    assert text.count("data:image/png;base64") == n
    assert "<html>" in text and "anim" in text


def test_animations_from_one_rendering_equal_the_separate_ones(cycle, tmp_path):
    """write_cycle_animations: the GIF byte for byte, the page with the same frames."""
    import re

    from ecd_opt.plotting import write_cycle_animations

    s, _ = cycle
    args = (s["t"], s["q"], 0.8, 1.0, (1.0, -0.8), (1.0, 0.4))
    g, h = write_cycle_animations(tmp_path / "a.gif", tmp_path / "a.html", *args,
                                  power=s["joint_power"])
    g1 = write_cycle_gif(tmp_path / "b.gif", *args, power=s["joint_power"])
    h1 = write_cycle_html(tmp_path / "b.html", *args, power=s["joint_power"], dpi=100)
    assert g.read_bytes() == g1.read_bytes()
    uid = re.compile(r"[0-9a-f]{32}")  # the jshtml player's random element id
    assert uid.sub("", h.read_text()) == uid.sub("", h1.read_text())
    assert not plt.get_fignums()


def test_animation_axes_in_metres_with_power_panel(cycle):
    from ecd_opt.plotting import animate_cycle

    s, _ = cycle
    anim = animate_cycle(s["t"], s["q"], 0.8, 1.0, (1.0, -0.8), (1.0, 0.4),
                         power=s["joint_power"])
    fig = anim._fig
    arm_ax, power_ax = fig.axes
    assert arm_ax.get_xlabel() == "x [m]" and arm_ax.get_ylabel() == "y [m]"
    assert "[W]" in power_ax.get_ylabel()
    w, h = fig.get_size_inches() * 100
    assert min(w, h) >= 480
    plt.close(fig)


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_eta_along_period_peaks_at_the_optimum(model):
    """At the optimal T the fixed-T optimum is the free one; elsewhere it is not better."""
    from ecd_opt.efficiency.fixed_period import default_periods, eta_along_period
    from ecd_opt.efficiency.problem import EfficiencyProblem

    gamma = 2.5
    prob = EfficiencyProblem.build(model=model)
    opt = prob.solve(gamma, starts=1)
    assert opt.success
    periods = np.sort(np.r_[opt.T, default_periods(opt, 0.5, 10.0, 3)])
    valley = eta_along_period(prob, gamma, periods, initial=[(opt.z, opt.T)])
    assert valley.success.all()
    k = int(np.argmin(np.abs(valley.T - opt.T)))
    assert valley.eta[k] == pytest.approx(opt.eta, rel=1e-6)
    assert np.all(valley.eta <= opt.eta * (1 + 1e-3))
    ax = valley.plot(optimum=opt)
    labelled(ax)
    plt.close(ax.figure)
