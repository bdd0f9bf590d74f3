"""The Python API takes what the command line takes: a config, a TOML path or None, and
keyword overrides of the common settings, with the command line's one-line errors.

Reference: the same settings read from a TOML file by ``load_config`` (the CLI's path).
"""

from __future__ import annotations

import pytest

from ecd_opt.config.core import Config, load_config, resolve_config
from ecd_opt.config.solve import SolveSettings
from ecd_opt.efficiency.problem import solve_efficiency
from ecd_opt.errors import InputError
from ecd_opt.gamma import solve_gamma
from ecd_opt.job import run_job


def _toml(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


def test_a_path_none_or_config_give_the_same_config(tmp_path):
    p = _toml(tmp_path, "[solve]\nstarts = 2\nT_max = 6.0\n")
    assert resolve_config(p) == resolve_config(str(p)) == load_config(p)
    assert resolve_config(None) == Config()
    cfg = Config()
    assert resolve_config(cfg) is cfg


def test_overrides_equal_the_same_keys_in_a_file(tmp_path):
    p = _toml(tmp_path, "[solve]\nstarts = 2\nT_max = 6.0\nphi_min = 0.5\n")
    assert resolve_config(None, starts=2, T_max=6.0, phi_min=0.5) == load_config(p)
    assert resolve_config(None, starts=None) == Config()  # None: not given
    p = _toml(tmp_path, "[gamma]\nstarts = 3\n")
    assert resolve_config(None, table="gamma", starts=3) == load_config(p)


@pytest.mark.parametrize("call,needle", [
    (lambda: resolve_config(None, phi_mn=2.0), "unknown key(s) in [solve]: phi_mn"),
    (lambda: resolve_config(None, phi_mn=2.0), "did you mean 'phi_min'?"),
    (lambda: resolve_config(None, phi_min=-1.0), "solve.phi_min must be in"),
    (lambda: resolve_config(3), "config must be a Config, the path of a TOML file or None"),
    (lambda: resolve_config("nope.toml"), "config file 'nope.toml' cannot be read"),
    (lambda: Config().updated(solv={"starts": 2}), "did you mean 'solve'?"),
    (lambda: solve_gamma("nope.toml"), "config file 'nope.toml' cannot be read"),
    (lambda: solve_efficiency("nope.toml"), "config file 'nope.toml' cannot be read"),
    (lambda: solve_efficiency(None, 2.0, phi_mn=2.0), "did you mean 'phi_min'?"),
    (lambda: solve_efficiency(None, 2.0, T_max=-1.0), "solve.T_max"),
    (lambda: run_job("nope.toml"), "config file 'nope.toml' cannot be read"),
    (lambda: run_job(None, sed=3), "did you mean 'seed'?"),
])
def test_bad_input_is_an_input_error_naming_the_field(call, needle):
    with pytest.raises(InputError) as err:
        call()
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_the_cli_prints_the_same_message(tmp_path, capsys):
    from ecd_opt.cli.main import main

    p = _toml(tmp_path, "[solve]\nphi_mn = 2.0\n")
    assert main(["gamma", "--config", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    with pytest.raises(InputError) as api:
        resolve_config(None, phi_mn=2.0)
    assert err.endswith(str(api.value))


def test_solve_gamma_reads_a_path(tmp_path, model):
    p = _toml(tmp_path, "[gamma]\nstarts = 2\nseed = 3\n")
    a = solve_gamma(p, model=model)
    b = solve_gamma(load_config(p), model=model)
    assert a.gamma_21 == b.gamma_21 and len(a.starts) == 2


def test_solve_efficiency_reads_a_path_with_overrides(tmp_path, model):
    """The result carries the config it solved: the file's keys plus the overrides."""
    p = _toml(tmp_path, "[solve]\nT_max = 6.0\n")
    res = solve_efficiency(p, 2.18666667, model=model, starts=1, seed=3, phi_min=0.0)
    want = load_config(p).updated(solve={"starts": 1, "seed": 3})
    assert res.config == want
    assert res.success and res.T <= 6.0 + 1e-9


def test_reprs_round_floats_as_the_summary_does():
    text = repr(SolveSettings(T_max=3.123456789, eta_rtol=1.23456789e-4))
    assert "T_max=3.12346" in text and "eta_rtol=0.000123457" in text
    assert repr(Config()).startswith("Config(") and "3.123456789" not in text


def test_job_plot_overlays_the_optimum_without_ecd(default_job):
    import matplotlib.pyplot as plt

    try:
        figs = default_job.plot(names=("path", "landscape"))
        assert set(figs) == {"path", "landscape"}
        labels = [ln.get_label() for ln in figs["path"].axes[0].get_lines()]
        assert any("without ECD" in lb for lb in labels), labels
        with pytest.raises(TypeError):
            default_job.plot(ax=object())
    finally:
        plt.close("all")
