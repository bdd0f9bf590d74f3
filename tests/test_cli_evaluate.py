"""The ``ecd-opt evaluate`` command and the CLI's error contract, in-process."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ecd_opt.cli.main import main
from ecd_opt.evaluate import Evaluator


def write(tmp_path, name, obj):
    p = tmp_path / name
    p.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return str(p)


def test_evaluate_json_matches_library(tmp_path, capsys, evaluator):
    z = list(np.linspace(-0.2, 0.2, 10))
    path = write(tmp_path, "t.json", {"T": 1.8, "z": z})
    assert main(["evaluate", "--trajectory", path, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = evaluator.evaluate_free(z, 1.8)
    for key in ("E1_avg", "E2_avg", "phi12_avg", "E_in", "W_out", "eta", "T"):
        assert out[key] == pytest.approx(getattr(ref, key), rel=1e-12, abs=1e-15)
    assert out["boundary_residual"] < 1e-12
    assert out["quadrature"]["N_vs_2N"] < 1e-9


def test_evaluate_full_coefficients_text(tmp_path, capsys):
    a = [[-1.0, 0.3, 0.0, 0.0, 0.0], [1.2, -0.2, 0.0, 0.0, 0.0]]
    b = [[0.0] * 4, [0.0] * 4]
    path = write(tmp_path, "t.json", {"T": 2.0, "a": a, "b": b})
    assert main(["evaluate", "--trajectory", path]) == 0
    assert "E1_avg" in capsys.readouterr().out


@pytest.mark.parametrize(
    "content",
    [
        {"T": 0, "z": [0] * 10},
        {"T": -2, "z": [0] * 10},
        {"T": 1, "z": [0] * 3},
        '{"T": 1, "z": [NaN, 0, 0, 0, 0, 0, 0, 0, 0, 0]}',
        "{not json",
    ],
)
def test_evaluate_bad_trajectory_exit_2(tmp_path, capsys, content):
    path = write(tmp_path, "t.json", content)
    assert main(["evaluate", "--trajectory", path]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err and "Traceback" not in err


def test_evaluate_missing_and_bad_config(tmp_path, capsys):
    assert main(["evaluate", "--trajectory", str(tmp_path / "none.json")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    traj = write(tmp_path, "t.json", {"T": 1, "z": [0] * 10})
    cfg = write(tmp_path, "c.toml", "[arm\n")
    assert main(["evaluate", "--config", cfg, "--trajectory", traj]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    cfg = write(tmp_path, "c2.toml", "[task]\nB = [3.0, 0.0]\n")
    assert main(["evaluate", "--config", cfg, "--trajectory", traj]) == 2
    assert "task.B" in capsys.readouterr().err


def test_usage_errors_exit_2(capsys):
    assert main(["evaluate"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert main(["no-such-command"]) == 2


def test_python_dash_m(tmp_path):
    path = write(tmp_path, "t.json", {"T": 1.5, "z": [0] * 10})
    r = subprocess.run([sys.executable, "-m", "ecd_opt", "evaluate", "--trajectory", path,
                        "--json"], capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["T"] == 1.5


def test_config_changes_the_answer(tmp_path, capsys):
    traj = write(tmp_path, "t.json", {"T": 1.5, "z": [0] * 10})
    cfg = write(tmp_path, "c.toml", "[arm]\nm2 = 2.0\n")
    assert main(["evaluate", "--config", cfg, "--trajectory", traj, "--json"]) == 0
    heavy = json.loads(capsys.readouterr().out)
    assert main(["evaluate", "--trajectory", traj, "--json"]) == 0
    light = json.loads(capsys.readouterr().out)
    assert heavy["E2_avg"] > light["E2_avg"]
    from ecd_opt import Config, load_config
    ev = Evaluator.from_config(load_config(cfg))
    assert heavy["E2_avg"] == pytest.approx(ev.evaluate_free(np.zeros(10), 1.5).E2_avg)
    assert Config().arm.m2 == 1.0
