"""``ecd-opt solve`` in-process: exit codes, output files, the error contract.

References: exit 0 on verified success, 1 on solver failure (a torque limit
below the static holding torque ``G(qA) - J(qA)^T F = (7.45, 7.45) N m`` of
the default task), 2 on bad input with one line on stderr and nothing
written.
"""

from __future__ import annotations

import json

import pytest
from references import GAMMA_21

from ecd_opt.cli.main import main
from ecd_opt.reports import FIGURE_NAMES


def write(tmp_path, text: str) -> str:
    p = tmp_path / "c.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.slow  # several solves (5-15 s): the long suite
def test_solve_default_json(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["solve", "--out", str(out), "--starts", "2", "--json", "--no-plots"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] is True
    assert d["gamma_21"] == pytest.approx(GAMMA_21, rel=1e-6)
    assert json.loads((out / "result.json").read_text()) == d
    assert (out / "trajectory.npz").is_file()
    assert not (out / "cycle.gif").exists()


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_solve_table_and_figures(tmp_path, capsys):
    out = tmp_path / "res"
    cfg = write(tmp_path, "[solve]\nstarts = 1\ngamma = 2.5\n")
    assert main(["solve", "--config", cfg, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "with ECD" in text and "eta" in text and "wrote 13 files" in text
    for name in FIGURE_NAMES:
        assert (out / name).is_file()


def test_infeasible_torque_limit_exits_1_and_says_so(tmp_path, capsys):
    out = tmp_path / "res"
    # the local start only, so the status is Ipopt's own verdict (not a screened start that
    # meets the limit at the nodes only, which is "unverified", also exit 1)
    cfg = write(tmp_path, "[solve]\nstarts = 1\ngamma = 2.5\ntau_max = [3.0, 3.0]\n"
                "screen = \"none\"\n")
    assert main(["solve", "--config", cfg, "--out", str(out), "--no-plots"]) == 1
    d = json.loads((out / "result.json").read_text())
    assert d["success"] is False
    assert d["with_ecd"]["status"] == "infeasible"
    assert d["with_ecd"]["message"] == "Infeasible_Problem_Detected"
    text = capsys.readouterr().out
    assert "infeasible" in text
    # no number of an unverified iterate is printed as a result, and no price
    eta_row = next(line for line in text.splitlines() if line.startswith("eta "))
    assert eta_row.split()[1:] == ["-", "-"]
    assert "price of the second law: not available" in text
    assert d["price_of_second_law"]["delta_eta"] is None
    assert not any("binds" in n for n in d["notes"])
    # the failure names the limit and the peak torque of the optimum without limits
    assert "solve.tau_max = [3, 3] N m is below the peak torque" in text
    assert any("of the optimum without limits" in n for n in d["notes"])


@pytest.mark.parametrize("toml, args, needle", [
    ("[task]\nforce = [0.0, 5.0]\n", [], "W_out"),
    ("[drive]\nmodel = \"electrical\"\nR = 0.0\nregen = 1.0\n", [], "degenerate"),
    ("[drive]\nR = -1.0\n", [], "drive.R"),
    ("[drive]\nk = 0.0\n", [], "drive.k"),
    ("[drive]\ngear = -3.0\n", [], "drive.gear"),
    ("[drive]\nregen = 2.0\n", [], "drive.regen"),
    ("[solve]\nT_min = 5.0\nT_max = 1.0\n", [], "solve.T_max"),
    ("[solve]\nphi_min = -0.5\n", [], "solve.phi_min"),
    ("[solve]\nbogus = 1\n", [], "bogus"),
    ("", ["--starts", "0"], "--starts"),
    ("", ["--starts", "many"], "--starts"),
])
def test_bad_input_exits_2_one_line_nothing_written(tmp_path, capsys, toml, args, needle):
    out = tmp_path / "res"
    cfg = write(tmp_path, toml)
    assert main(["solve", "--config", cfg, "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
    assert not out.exists()


def test_out_is_a_file_exits_2(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["solve", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err
