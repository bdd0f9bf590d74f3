"""Every statement of the main job holds within its stated tolerance; figures show what is bounded.

References: the statement tolerance ``rtol = solve.eta_rtol + solve.tol``
(``ecd_opt.efficiency.tolerance``); the relaxation order ``eta_without >=
eta_with`` (the ECD optimum is feasible without ECD); the time-symmetry
theorem (``docs/conventions.md``): a cycle with ``q(t_b - s) = q(t_b + s)``
has ``phi12_avg = 0`` exactly; ``E_in = oint P_in dt`` with ``P_in`` the
drive's input power (``ecd_opt.input_power``), computed here independently by
``Evaluator.evaluate``.
"""

from __future__ import annotations

import dataclasses
import json
from types import SimpleNamespace

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.config.solve import SolveSettings
from ecd_opt.efficiency.statements import binding_rows, price_of_second_law
from ecd_opt.efficiency.tolerance import eta_tolerance
from ecd_opt.series import trajectory_series

#: the figure's input energy against the reported E_in (both exact integrals of one power)
ENERGY_RTOL = 1e-9


def _tol_of(job):
    return eta_tolerance(job.config.solve)


# ---------------------------------------------------------------- the tolerance and the price


def test_tolerance_is_eta_rtol_plus_tol():
    tol = eta_tolerance(SolveSettings(eta_rtol=2e-3, tol=1e-7))
    assert tol.rtol == 2e-3 + 1e-7
    assert tol.bound(0.5, -0.6) == pytest.approx(tol.rtol * 0.6, rel=1e-15)
    assert tol.tied(0.5, 0.5 * (1 + 0.9 * tol.rtol))
    assert tol.above(0.5 * (1 + 1.1 * tol.rtol), 0.5)


def _opt(eta, success=True, **kw):
    base = {"success": success, "eta": eta, "T": 2.0, "phi12_avg": 0.0, "energy_ratio": 1.2,
            "E_in": 6.0 / eta, "config": Config(), "ecd": True, "phi_min": 0.0,
            "active": {"ecd_class": True, "second_law": False},
            "multipliers": {"ecd_class": -1e-3, "second_law": 0.0}, "second_law": 0.0,
            "E1_avg": 10.0, "E2_avg": 8.0}
    base.update(kw)
    return SimpleNamespace(**base)


@pytest.mark.parametrize("d_rel", [-3.6e-6 / 0.52, -1.6e-11, 0.0, 4e-4])
def test_a_price_inside_the_tolerance_is_no_measurable_price(d_rel):
    a = _opt(0.52)
    b = _opt(0.52 * (1 + d_rel), ecd=False)
    p = price_of_second_law(a, b)
    rtol = Config().solve.eta_rtol + Config().solve.tol
    assert p["measurable"] is False
    assert p["bound"] == pytest.approx(rtol * max(a.eta, b.eta), rel=1e-12)
    assert p["statement"].startswith("no measurable price (|delta eta| < ")
    assert "-" not in p["statement"]
    assert not binding_rows(a, b)["ecd_class"]["binds"]


def test_a_measurable_price_binds_and_a_negative_one_is_not_stated():
    a = _opt(0.50)
    b = _opt(0.52, ecd=False, phi12_avg=-0.4)
    p = price_of_second_law(a, b)
    assert p["measurable"] is True and p["delta_eta"] == pytest.approx(0.02)
    rows = binding_rows(a, b)
    assert rows["ecd_class"]["binds"] and not rows["second_law"]["binds"]
    assert rows["ecd_class"]["relaxed_violation"] == pytest.approx(0.4)
    worse = price_of_second_law(b, a)  # the "relaxed" one below beyond the tolerance
    assert worse["measurable"] is None and worse["statement"].startswith("not available")


def test_met_by_symmetry_needs_phi_min_zero():
    a, b = _opt(0.52), _opt(0.52, ecd=False)
    assert binding_rows(a, b, symmetric=True)["ecd_class"]["met_by_symmetry"]
    strict = _opt(0.52, phi_min=2.0)
    assert not binding_rows(strict, b, symmetric=True)["ecd_class"]["met_by_symmetry"]


# ---------------------------------------------------------------- the default job


def test_default_states_no_price_and_no_binding(default_job):
    job = default_job
    assert job.success
    p = job.price
    assert p["delta_eta"] >= -p["bound"] and p["measurable"] is False
    text = job.summary()
    assert "price of the second law: no measurable price (|delta eta| < " in text
    assert "the ECD class bound binds" not in text
    assert not any(r["binds"] for r in job.ecd_rows.values())
    assert "the ECD class bound is met by symmetry" in text
    assert "tolerance of every comparison: rtol = eta_rtol + tol" in text


def test_default_reports_time_symmetry(default_job):
    job = default_job
    sym = job.time_symmetry["with_ecd"]
    assert sym.symmetric and sym.asymmetry <= sym.rtol
    assert job.ecd_rows["ecd_class"]["met_by_symmetry"]
    assert "time symmetry about t_b: with ECD symmetric" in job.summary()
    d = json.loads(json.dumps(job.to_dict(), allow_nan=True))
    assert d["time_symmetry"]["with_ecd"]["symmetric"] is True
    assert d["ecd_rows"]["ecd_class"]["met_by_symmetry"] is True
    assert d["tolerance"]["rtol"] == pytest.approx(job.config.solve.eta_rtol
                                                   + job.config.solve.tol)


def _no_stage_above(job):
    """Every stage's verified eta is at most the reported optimum's plus the tolerance."""
    a = job.with_ecd
    tol = _tol_of(job)
    curve = job.eta_T
    assert curve is not None and curve.success.any()
    seen = [float(x) for x in curve.eta[np.isfinite(curve.eta)]]
    seen += [o.eta for o in a.local_optima if o.verified]
    for eta in seen:
        assert eta <= a.eta + tol.bound(a.eta), (eta, a.eta)
    assert job.without_ecd.eta >= a.eta - tol.bound(a.eta)
    return seen


def test_default_no_stage_is_above_the_optimum(default_job):
    seen = _no_stage_above(default_job)
    a = default_job.with_ecd
    # the valley's better period was adopted: nothing is above the optimum at all
    assert max(seen) <= a.eta and a.eta >= 0.51935177 - 1e-8
    d = default_job.to_dict()
    assert d["eta_T"]["T"] == default_job.eta_T.T.tolist()
    assert max(x for x in d["eta_T"]["eta"] if x is not None) <= a.eta


@pytest.mark.slow
@pytest.mark.parametrize("name", ["springs", "electrical"])
def test_no_stage_is_above_the_optimum_on_springs_and_electrical(name, tmp_path):
    import golden

    from ecd_opt.config.core import load_config
    from ecd_opt.job import run_job

    path = tmp_path / "case.toml"
    path.write_text(golden.CASES[name])
    _no_stage_above(run_job(load_config(path)))


@pytest.fixture(scope="module")
def force_sweep():
    """``examples/force_sweep.py`` as a module (gamma and the problem built once)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parent.parent / "examples" / "force_sweep.py"
    spec = importlib.util.spec_from_file_location("force_sweep", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
@pytest.mark.parametrize("F", [2.0, 5.0, 8.0, 12.0])
def test_force_sweep_has_no_negative_price_and_no_idle_binding(F, force_sweep):
    pt = force_sweep.sweep_point(F, starts=1)
    for price, rows, a in ((pt["price"], pt["rows"], pt["with_ecd"]),
                           (pt["price_strict"], pt["rows_strict"], pt["strict"])):
        b = pt["without_ecd"]
        assert a.success and b.success
        assert price["delta_eta"] >= -price["bound"], price["statement"]
        assert not price["statement"].startswith("not available")
        tied = _tol_of(SimpleNamespace(config=a.config)).tied(a.eta, b.eta)
        for r in rows.values():
            assert not (r["binds"] and tied)


# ---------------------------------------------------------------- figures of the bounded quantity


@pytest.fixture(scope="module")
def motion(default_job):
    return default_job.with_ecd


def _drawn_energy(evaluator, cfg, motion, spring=None):
    """(reported E_in, the input-energy figure's last value, the figure's axes)."""
    from ecd_opt.plotting import plot_cumulative_energy

    ev = dataclasses.replace(evaluator, config=cfg)
    m = dataclasses.replace(motion, config=cfg,
                            spring=motion.spring if spring is None else np.asarray(spring))
    rep = ev.evaluate(m.trajectory, spring=m.spring)
    series = trajectory_series(m, averages=ev.fine)
    opts = series.figure_options()
    ax = plot_cumulative_energy(series.as_dict(), power_key=opts["power_key"],
                                regen=opts["regen"])
    xy = ax.lines[0].get_xydata()
    return rep.E_in, xy, series


@pytest.mark.parametrize("case", ["springs", "friction", "shared_bus"])
def test_input_energy_figure_integrates_to_the_reported_E_in(case, evaluator, motion):
    base = Config()
    spring = None
    if case == "springs":
        cfg = base.updated(springs={"stiffness": [20.0, 5.0], "rest": [-0.3, 0.4]})
        spring = np.array([20.0, 5.0, 20.0 * -0.3, 5.0 * 0.4])
    elif case == "friction":
        cfg = base.updated(drive={"viscous": [0.05, 0.03], "coulomb": [0.2, 0.1],
                                  "rotor_inertia": [1e-5, 2e-5]})
    else:
        cfg = base.updated(drive={"model": "electrical", "R": [1.0, 1.0], "k": [0.1, 0.1],
                                  "gear": [50.0, 50.0], "regen": 0.6, "bus": "shared"})
    E_in, xy, series = _drawn_energy(evaluator, cfg, motion, spring)
    assert xy[-1, 1] == pytest.approx(E_in, rel=ENERGY_RTOL)
    assert xy[-1, 0] == pytest.approx(motion.T, rel=1e-12) and xy[0, 1] == 0.0
    # the curve is the integral of the drive's input power (the trapezoid to the grid's order)
    P = series.input_power
    trap = np.concatenate([[0.0], np.cumsum(0.5 * (P + np.roll(P, -1)))]) * (motion.T / P.size)
    assert np.max(np.abs(trap - xy[:, 1])) <= 1e-3 * abs(E_in) + 1e-9
    rigid = float(np.sum(np.maximum(series.joint_power, 0.0)) * motion.T / P.size)
    if case == "springs":  # the rigid joint power is not what the drive pays
        assert abs(rigid - E_in) > 1e-3 * E_in


def test_torques_figure_draws_the_motor_torque_against_tau_max(evaluator, motion):
    from ecd_opt.plotting import plot_torques

    cfg = Config().updated(drive={"viscous": [0.5, 0.3]})
    _, _, series = _drawn_energy(evaluator, cfg, motion)
    ax = plot_torques(series.as_dict(), tau_max=(40.0, 20.0))
    labels = [ln.get_label() for ln in ax.lines]
    assert labels[:2] == ["tau_m1 (motor)", "tau1 (link, rigid)"]
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), series.motor_torque[0])
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), series.tau[0])
    assert "+-tau_max1 (motor)" in labels
    assert "bounded by tau_max" in ax.get_title()


def test_eta_T_figure_has_no_offset_text_over_its_title(default_job):
    import matplotlib.pyplot as plt

    ax = default_job.eta_T.plot(optimum=default_job.with_ecd)
    ax.figure.canvas.draw()
    assert ax.yaxis.get_offset_text().get_text() == ""  # a flat valley: full tick values
    T, eta = ax.lines[0].get_data()
    np.testing.assert_array_equal(T, default_job.eta_T.T)
    assert np.nanmax(eta) <= default_job.with_ecd.eta
    plt.close(ax.figure)
    from ecd_opt.plotting import plot_eta_vs_T

    flat = plot_eta_vs_T([1.7, 2.4, 3.4, 4.8], [0.5193466, 0.5193517, 0.5193501, 0.519348],
                         T_opt=2.4, eta_opt=0.5193517)  # the default's valley without 1.19 s
    flat.figure.canvas.draw()
    assert flat.yaxis.get_offset_text().get_text() == ""
    plt.close(flat.figure)
