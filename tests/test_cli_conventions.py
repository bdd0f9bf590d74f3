"""CLI conventions: --version, -v/-q on either side, progress lines, result.json as input.

References: ``evaluate --trajectory result.json`` re-evaluates the stored
coefficients with the stored config, so its ``eta`` equals the solve's to
1e-12 (the same fine-grid arithmetic); the paper's P, Q table belongs to
its arm at ``q = (-pi/2, 0)`` only.
"""

from __future__ import annotations

import json

import pytest

from ecd_opt import __version__
from ecd_opt.cli.main import build_parser, main

ETA_RTOL = 1e-12


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    base = tmp_path_factory.mktemp("solve")
    cfg = base / "c.toml"
    cfg.write_text("[solve]\nstarts = 1\ngamma = 2.5\n")
    out = base / "res"
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["solve", "--config", str(cfg), "--out", str(out), "--no-plots"])
    assert rc == 0
    return out, err.getvalue()


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"ecd-opt {__version__}"


@pytest.mark.parametrize("argv, verbose, quiet", [
    (["-v", "gamma"], 1, False),
    (["gamma", "-v"], 1, False),
    (["gamma", "-vv"], 2, False),
    (["-q", "gamma"], 0, True),
    (["gamma", "-q"], 0, True),
    (["gamma"], 0, False),
])
def test_verbosity_either_side(argv, verbose, quiet):
    args = build_parser().parse_args(argv)
    assert int(getattr(args, "verbose", 0) or 0) == verbose
    assert bool(getattr(args, "quiet", False)) == quiet


def test_solve_progress_lines(solved):
    _, err = solved
    lines = [x for x in err.splitlines() if x.startswith("ecd-opt solve: ")]
    assert any("efficiency with ECD" in x and "starts converged" in x for x in lines)
    assert any("efficiency without ECD" in x for x in lines)
    assert any("verified on the fine grid" in x for x in lines)


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_quiet_solve_prints_no_progress(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[solve]\nstarts = 1\ngamma = 2.5\n")
    assert main(["solve", "-q", "--config", str(cfg), "--out", str(tmp_path / "r"),
                 "--no-plots"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("which", ["with_ecd", "without_ecd"])
def test_evaluate_result_json_reproduces_eta(solved, capsys, which):
    out, _ = solved
    stored = json.loads((out / "result.json").read_text())
    assert main(["evaluate", "--trajectory", str(out / "result.json"), "--which", which,
                 "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["eta"] == pytest.approx(stored[which]["eta"], rel=ETA_RTOL)
    assert got["T"] == stored[which]["T"]


def test_evaluate_default_which_and_config_from_result(solved, capsys):
    out, _ = solved
    res = str(out / "result.json")
    stored = json.loads((out / "result.json").read_text())
    assert main(["evaluate", "--trajectory", res, "--config", res, "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["eta"] == pytest.approx(stored["with_ecd"]["eta"], rel=ETA_RTOL)


def test_config_from_result_json_round_trips(solved):
    from ecd_opt.stored_result import read_json_file, stored_config

    out, _ = solved
    cfg = stored_config(read_json_file(out / "result.json", "result"))
    assert cfg.solve.gamma == 2.5 and cfg.solve.starts == 1


def test_which_needs_a_result_file(tmp_path, capsys):
    p = tmp_path / "t.json"
    p.write_text(json.dumps({"T": 2.0, "z": [0.0] * 10}))
    assert main(["evaluate", "--trajectory", str(p), "--which", "with_ecd"]) == 2
    assert "--which" in capsys.readouterr().err


def test_paper_table_only_at_paper_point(capsys):
    assert main(["variation"]) == 0
    assert "paper's table" in capsys.readouterr().out
    assert main(["variation", "--at", "1.5707963,0"]) in (0, 1)
    assert "paper's table" not in capsys.readouterr().out
