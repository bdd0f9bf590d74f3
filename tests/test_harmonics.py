"""Harmonic continuation: the ladder, the node rule, ``harmonics = "auto"``, the probe.

References: the ladder and the node rule are their definitions
(``ecd_opt.efficiency.ladder``); the share of power above the base harmonics
is Parseval's identity on a two-tone signal; a level holds the one below
(its padded optimum is the same motion, so ``eta`` never decreases along the
continuation: an identity, up to the round-off of padding, ``PAD_RTOL``);
the optimum without ECD is never below the ECD one at any level (the ECD
optimum is feasible without ECD); the probe of the next level leaves the
reported optimum bit for bit (the stored golden electrical case,
``tests/golden.py``); on the electrical default the continuation reaches
0.5115 (issue 26: 0.511929 at 16 harmonics, 0.511952 by collocation).
"""

from __future__ import annotations

import dataclasses
import json
import warnings

import golden
import numpy as np
import pytest
from references import GAMMA_21

from ecd_opt.cli.main import main
from ecd_opt.config.core import Config, FourierSettings, load_config
from ecd_opt.efficiency.continuation import probe_next_level, regularity_verdict
from ecd_opt.efficiency.ladder import harmonic_ladder, next_rung, rung_config, rung_points
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.verification import high_harmonic_share
from ecd_opt.errors import ConvergenceWarning, InputError
from ecd_opt.job import run_job

#: padding a lower optimum (a least-squares solve for ``z``) moves ``eta`` by round-off only
PAD_RTOL = 1e-12
#: issue 26: at least this on the electrical default with ``harmonics = "auto"``
ELECTRICAL_AUTO_ETA = 0.5115
#: the 4-harmonic optimum of the electrical default (docs/efficiency.md, el-gearing)
ELECTRICAL_4_ETA = 0.477563

#: a small problem on which every stage runs in seconds
SMALL = {"solve": {"starts": 1, "screen_budget": 600, "polish": 1, "gamma": GAMMA_21},
         "quadrature": {"points": 48}}


def small(drive=None, **fourier):
    tables = {**SMALL, "fourier": fourier}
    if drive is not None:
        tables["drive"] = drive
    return Config.from_dict(tables)


# -- the rules -----------------------------------------------------------------------------------

def test_the_ladder_multiplies_by_three_halves_or_four_thirds():
    assert harmonic_ladder(4, 16) == (4, 6, 8, 12, 16)
    assert harmonic_ladder(4, 64) == (4, 6, 8, 12, 16, 24, 32, 48, 64)
    assert harmonic_ladder(4, 10) == (4, 6, 8, 10)
    assert harmonic_ladder(4, 4) == (4,)
    assert harmonic_ladder(2, 5) == (2, 3, 4, 5)
    assert next_rung(4, 16) == 6 and next_rung(12, 16) == 16 and next_rung(16, 16) is None
    with pytest.raises(InputError, match="base <= top"):
        harmonic_ladder(8, 4)


@pytest.mark.parametrize("points", [32, 48, 64, 72])
def test_the_node_rule_doubles_the_nodes_until_they_exceed_4m(points):
    for m in range(2, 65):
        n = rung_points(m, points)
        assert n > 4 * m and n >= points
        j = np.log2(n / points)
        assert j == int(j)  # the configured nodes, doubled
        assert n == points or n // 2 <= 4 * m  # the least such
    assert [rung_points(m, 64) for m in (4, 15, 16, 31, 32)] == [64, 64, 128, 128, 256]


def test_a_level_config_has_its_harmonics_and_nodes():
    cfg = Config(fourier=FourierSettings("auto", max_harmonics=12))
    lv = rung_config(cfg, 16)
    assert lv.fourier.harmonics == 16 and not lv.fourier.auto
    assert lv.quadrature.points == 128 and lv.fourier.max_harmonics == 16
    base = rung_config(cfg, 4)
    assert base.fourier.harmonics == 4 and not base.fourier.auto
    assert base.quadrature == cfg.quadrature and base.solve == cfg.solve


def test_auto_is_a_config_value_and_round_trips(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('[fourier]\nharmonics = "auto"\nmax_harmonics = 8\nharmonics_rtol = 0.01\n')
    cfg = load_config(p)
    assert cfg.fourier.auto and cfg.fourier.harmonics == 4
    assert (cfg.fourier.max_harmonics, cfg.fourier.harmonics_rtol) == (8, 0.01)
    assert cfg.to_dict()["fourier"] == {"harmonics": "auto", "max_harmonics": 8,
                                        "harmonics_rtol": 0.01}
    assert Config.from_dict(cfg.to_dict()) == cfg
    assert Config().fourier == FourierSettings(4) and not Config().fourier.auto


@pytest.mark.parametrize("table, field", [
    ({"harmonics": "many"}, "fourier.harmonics"),
    ({"harmonics": 65}, "fourier.harmonics"),
    ({"max_harmonics": 3}, "fourier.max_harmonics"),
    ({"max_harmonics": 65}, "fourier.max_harmonics"),
    ({"harmonics_rtol": 0.0}, "fourier.harmonics_rtol"),
    ({"harmonics_rtol": 0.5}, "fourier.harmonics_rtol"),
    ({"auto": True}, "auto"),
])
def test_bad_fourier_values_name_the_field(table, field):
    with pytest.raises(InputError, match=field):
        Config.from_dict({"fourier": table})


def test_high_harmonic_share_is_parseval():
    th = 2 * np.pi * np.arange(256) / 256
    x = np.vstack([3.0 + np.sin(2 * th) + 0.5 * np.sin(6 * th), np.cos(th)])
    # above harmonic 4: 0.5^2 / 2 of the AC power 1/2 + 0.5^2/2 + 1/2
    assert high_harmonic_share(x, 4) == pytest.approx(0.125 / 1.125, rel=1e-12)
    assert high_harmonic_share(x, 6) == pytest.approx(0.0, abs=1e-25)
    assert np.isnan(high_harmonic_share(np.ones((2, 64)), 4))


# -- continuation --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def auto_run(tmp_path_factory):
    """``ecd-opt solve`` with ``harmonics = "auto"`` to 8 harmonics on the electrical default
    (small search): its ``result.json`` and what it printed."""
    import contextlib
    import io

    base = tmp_path_factory.mktemp("auto")
    cfg = base / "c.toml"
    cfg.write_text('[fourier]\nharmonics = "auto"\nmax_harmonics = 8\nharmonics_rtol = 1e-4\n'
                   '[quadrature]\npoints = 48\n[solve]\nstarts = 1\nscreen_budget = 600\n'
                   'polish = 1\ngamma = 2.5\n[drive]\nmodel = "electrical"\n')
    out = base / "res"
    text = io.StringIO()
    with contextlib.redirect_stdout(text), contextlib.redirect_stderr(io.StringIO()):
        assert main(["solve", "--config", str(cfg), "--out", str(out), "--no-plots"]) == 0
    return out, json.loads((out / "result.json").read_text()), text.getvalue()


def test_eta_never_decreases_along_the_continuation(auto_run):
    _, d, _ = auto_run
    h = d["harmonics"]
    assert h["success"] and not h["probe"]
    levels = h["levels"]
    assert [lv["harmonics"] for lv in levels] == [4, 6, 8]
    for below, lv in zip(levels, levels[1:]):
        assert lv["eta"] >= below["eta"] * (1 - PAD_RTOL)
        assert lv["gain"] == pytest.approx((lv["eta"] - below["eta"]) / below["eta"], rel=1e-12)
        assert lv["eta_free"] >= lv["eta"] * (1 - PAD_RTOL)  # the ECD optimum is feasible without
    assert d["with_ecd"]["eta"] == levels[-1]["eta"] and d["with_ecd"]["harmonics"] == 8
    assert d["with_ecd"]["stats"]["continued_from"]["harmonics"] == 6
    assert h["harmonics"] == 8 and h["converged"] == (levels[-1]["gain"] < 1e-4)


def test_auto_reports_the_solved_config_the_table_and_evaluates(auto_run, capsys):
    out, d, text = auto_run
    assert d["config"]["fourier"] == {"harmonics": 8, "max_harmonics": 8,
                                      "harmonics_rtol": 1e-4}
    assert d["config"]["quadrature"]["points"] == 48
    assert "eta against the harmonics (with ECD):" in text
    assert all(f"{lv['eta']:11.6f}" in text for lv in d["harmonics"]["levels"])
    for key in ("tau_peak", "torque_high_share", "harmonics"):
        assert key in d["with_ecd"] and key in d["without_ecd"]
    assert "problem" not in d
    # the stored config evaluates the stored 8-harmonic optimum to its own eta
    assert main(["evaluate", "--trajectory", str(out / "result.json"), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["eta"] == pytest.approx(d["with_ecd"]["eta"], rel=1e-12)


def test_the_harmonics_figure_draws_the_levels(auto_run, tmp_path):
    from ecd_opt.plotting import write_harmonics_figure

    _, d, _ = auto_run
    path = write_harmonics_figure(tmp_path / "harmonics.png", d["harmonics"]["levels"])
    assert path.is_file() and path.stat().st_size > 1000


def test_a_level_held_by_the_padded_motion_says_there_is_no_smooth_optimum():
    """The mechanical default: at 6 harmonics the best motion at the nodes cheats between
    them, the 4-harmonic motion is held (the same eta), and the verdict says so."""
    cfg = small(harmonics=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        prob = EfficiencyProblem.build(cfg)
        base = prob.solve(GAMMA_21)
        h = probe_next_level(base, GAMMA_21, cfg, model=prob.model)
    assert h is not None and h.probe and h.harmonics == 4
    low, up = h.levels
    assert up.harmonics == 6
    assert up.eta >= low.eta * (1 - PAD_RTOL)
    if up.held:  # the padded motion: the same eta, the same torques
        assert up.eta == pytest.approx(low.eta, rel=PAD_RTOL)
        assert up.tau_peak == pytest.approx(low.tau_peak, rel=1e-9)
    assert not h.smooth and h.verdict.startswith("no smooth optimum")
    assert "the 4-harmonic optimum is the answer" in h.message


def test_regularity_verdict_reads_torque_growth():
    from ecd_opt.efficiency.continuation import Level

    def level(m, eta, peak, nodes_peak=float("nan"), held=False, nodes_eta=float("nan")):
        return Level(harmonics=m, points=64, success=True, eta=eta, eta_free=eta,
                     gain=float("nan"), T=1.0, tau_peak=(peak, peak / 2),
                     torque_high_share=0.1, held=held, nodes_eta=nodes_eta,
                     nodes_tau_peak=nodes_peak, seconds=0.0)

    smooth, text = regularity_verdict((level(4, 0.5, 10.0), level(6, 0.51, 12.0, 12.0)))
    assert smooth and text.startswith("smooth")
    smooth, text = regularity_verdict((level(4, 0.5, 10.0), level(6, 0.5001, 12.0, 31.0)))
    assert not smooth and "3.1x" in text
    smooth, text = regularity_verdict((level(4, 0.5, 10.0),
                                       level(6, 0.5, 10.0, 11.0, held=True, nodes_eta=0.6)))
    assert not smooth and "gains only between the nodes" in text


def test_explicit_harmonics_continue_from_the_global_4_harmonic_optimum():
    cfg = small({"model": "electrical"}, harmonics=6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        prob = EfficiencyProblem.build(cfg)
        res = prob.solve(GAMMA_21)
        low = prob.lower.solve(GAMMA_21, config=dataclasses.replace(
            cfg, fourier=FourierSettings(4)))
    assert prob.lower is not None and prob.lower.config.fourier.harmonics == 4
    assert res.success and res.eta >= low.eta * (1 - PAD_RTOL)
    origins = [s.origin for s in res.starts]
    assert origins[0] == "lower_harmonics" and "local" not in origins
    assert res.stats["continued_from"] == {"harmonics": 4, "eta": low.eta,
                                           "points": low.stats["points"]}


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_the_probe_leaves_the_reported_optimum_bit_for_bit():
    """The stored golden electrical case, solved with the probe of the next level."""
    stored = json.loads(golden.GOLDEN.read_text())
    from tempfile import TemporaryDirectory

    with TemporaryDirectory() as tmp:
        p = f"{tmp}/c.toml"
        open(p, "w").write(golden.CASES["electrical"])
        cfg = load_config(p)
    job = run_job(cfg, next_level=True)
    assert job.harmonics is not None and job.harmonics.probe
    assert job.harmonics.levels[1].harmonics == 6
    new = {"gamma": golden._hex(job.gamma), "with_ecd": golden._optimum(job.with_ecd),
           "without_ecd": golden._optimum(job.without_ecd)}
    exact = stored["environment"] == golden.environment()
    old = stored["cases"]["electrical"]
    for key in ("with_ecd", "without_ecd"):
        for field in ("eta", "T", "E_in"):
            a, b = float.fromhex(new[key][field]), float.fromhex(old[key][field])
            assert (new[key][field] == old[key][field]) if exact else (
                a == pytest.approx(b, rel=golden.OTHER_ENV_RTOL))
    up = job.harmonics.levels[1]
    assert job.harmonics.message.startswith(f"with 6 harmonics eta = {up.eta:.4f}, ")
    assert up.eta >= job.with_ecd.eta * (1 - PAD_RTOL)
    assert "more harmonics: with 6 harmonics eta = " in job.summary()


@pytest.mark.slow
def test_auto_on_the_electrical_default_reaches_0_5115(model):
    """Issue 26: the default search, ``harmonics = "auto"`` (to 16), the electrical default."""
    cfg = Config.from_dict({"drive": {"model": "electrical"}, "fourier": {"harmonics": "auto"},
                            "solve": {"gamma": GAMMA_21}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        job = run_job(cfg, model=model)
    h = job.harmonics
    assert job.success and h.success and h.smooth
    assert job.with_ecd.eta >= ELECTRICAL_AUTO_ETA
    assert job.with_ecd.eta >= h.levels[0].eta >= ELECTRICAL_4_ETA * (1 - 1e-6)
    assert all(b.eta >= a.eta * (1 - PAD_RTOL) for a, b in zip(h.levels, h.levels[1:]))
