"""The second hardening campaign (issues 25 and 27): no user file is ever lost, no planted
code runs, sweeps survive interrupts, every stored input is validated.

Each reproducer of the issues is a test here; the ones that run a solver or time a child
process are marked slow. Exit codes as in the contract: 0 success, 1 solver failure, 2 bad
input (one line on stderr, nothing written), 130 interrupted, 143 terminated. References:
the rules of ``docs/inputs_and_outputs.md`` and the module docstrings they cite.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import signal
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ecd_opt import _interrupt, _rundir
from ecd_opt._rundir import LOCK_NAME, MANIFEST, SWEEP_MANIFEST, lock_folder, run_folder
from ecd_opt.cli.main import main
from ecd_opt.config.core import FINE_MAX, Config, load_config
from ecd_opt.errors import InputError
from ecd_opt.parallel import MAX_WORKERS, Backend
from ecd_opt.sweep import grid as grid_mod
from ecd_opt.sweep import point as _point
from ecd_opt.sweep import runner as runner_mod
from ecd_opt.sweep.runner import run_sweep
from ecd_opt.sweep.table import JOURNAL_NAME, error_row

#: a concurrent or refused run must give up long before any work would end [s]
AT_ONCE = 3.0
#: how long a child process may take to die after its parent is gone [s]
DIES_WITHIN = 5.0

#: a classification of a few hundred samples without the compiled kernel (about 1 s)
CLASSIFY = "[classify]\ncompile = false\nchunk = 1024\n"
#: a verified solve in a few seconds (as in test_hardening)
SMALL_SOLVE = ("[fourier]\nharmonics = 2\n[quadrature]\npoints = 32\n"
               "[solve]\nstarts = 1\ngamma = 2.5\n")
#: a sweep point solved in about a second (as in test_sweep)
SMALL_SWEEP = """
[fourier]
harmonics = 2
[quadrature]
points = 48
[solve]
starts = 1
screen = "random"
screen_budget = 200
polish = 1
fine_factor = 8
max_refinements = 0
eta_rtol = 0.01
gamma = 2.2
"""


def _files(root: Path) -> dict[str, bytes]:
    """Every file below ``root`` with its bytes (folders as ``name/``)."""
    out: dict[str, bytes] = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        out[rel + "/" if p.is_dir() else rel] = b"" if p.is_dir() else p.read_bytes()
    return out


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _one_line(err: str, key: str) -> None:
    assert err.count("\n") == 1 and key in err, err
    assert "Traceback" not in err


def _fake_point(task: _point.PointTask) -> dict:
    """A solved row without a solve (the runner's bookkeeping is what is tested)."""
    row = error_row(task.index, task.values, RuntimeError("unused"), seconds=0.0,
                    worker="test")
    row.update(success=True, status="solved", message="fake", eta=0.5, local_optima=1)
    return row


@pytest.fixture()
def fake_solves(monkeypatch):
    calls: list[int] = []

    def point(task):
        calls.append(task.index)
        return _fake_point(task)

    monkeypatch.setattr(_point, "solve_point", point)
    return calls


@pytest.fixture()
def no_solves(monkeypatch):
    def boom(task):
        raise AssertionError("a point was solved")

    monkeypatch.setattr(_point, "solve_point", boom)


def _sweep_cfg(tmp_path: Path, grid: str, name: str = "sweep.toml") -> Path:
    return _write(tmp_path / name, SMALL_SWEEP + "[sweep]\n" + grid + "\n")


# ---- data loss: a run replaces only what its own manifest lists -------------------------

def test_user_files_added_to_a_run_folder_make_the_next_run_refuse(tmp_path, capsys):
    """Issue 25: ``classify --out D; echo mine > D/notes.txt; mkdir D/mydata; classify``."""
    cfg = _write(tmp_path / "c.toml", CLASSIFY)
    d = tmp_path / "D"
    args = ["classify", "--config", str(cfg), "--samples", "300", "--out", str(d)]
    assert main(args) == 0
    capsys.readouterr()
    _write(d / "notes.txt", "mine")
    (d / "mydata").mkdir()
    before = _files(d)
    assert main(args) == 2
    _one_line(capsys.readouterr().err, "--out")
    assert _files(d) == before  # the user's files and the earlier run, byte for byte


def test_a_run_replaces_exactly_the_files_of_its_manifest(tmp_path, capsys):
    cfg = _write(tmp_path / "c.toml", CLASSIFY)
    d = tmp_path / "D"
    args = ["classify", "--config", str(cfg), "--samples", "300", "--out", str(d)]
    assert main(args) == 0
    first = json.loads((d / MANIFEST).read_text())
    assert main(args + ["--seed", "7"]) == 0
    second = json.loads((d / MANIFEST).read_text())
    assert set(second["files"]) == set(first["files"]) and second["run_id"] != first["run_id"]
    assert {p.name for p in d.iterdir()} == set(second["files"]) | {MANIFEST}


def test_another_commands_run_is_not_replaced(tmp_path, capsys):
    cfg = _write(tmp_path / "c.toml", CLASSIFY)
    d = tmp_path / "D"
    assert main(["classify", "--config", str(cfg), "--samples", "300", "--out", str(d)]) == 0
    before = _files(d)
    capsys.readouterr()
    assert main(["solve", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "ecd-opt classify")
    assert _files(d) == before


def test_a_damaged_manifest_is_refused(tmp_path, capsys):
    d = tmp_path / "D"
    _write(d / MANIFEST, "{not json")
    _write(d / "result.json", "{}")
    before = _files(d)
    assert main(["solve", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "damaged")
    assert _files(d) == before


def test_sweep_never_writes_into_a_single_runs_folder(tmp_path, capsys, no_solves):
    d = tmp_path / "D"
    with run_folder(d, command="solve") as stage:
        _write(stage / "result.json", "{}")
    before = _files(d)
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
    assert main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "single run")
    assert _files(d) == before


def test_sweep_never_overwrites_a_users_sweep_csv(tmp_path, capsys, no_solves):
    d = tmp_path / "D"
    _write(d / "sweep.csv", "my,own\n1,2\n")
    before = _files(d)
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
    assert main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "sweep.csv")
    assert _files(d) == before


def test_solve_never_writes_into_a_sweeps_folder(tmp_path, capsys, fake_solves):
    d = tmp_path / "D"
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
    assert main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d),
                 "--no-plots"]) == 0
    assert {JOURNAL_NAME, SWEEP_MANIFEST, "sweep.csv", "sweep.json"} == \
        {p.name for p in d.iterdir()}
    before = _files(d)
    capsys.readouterr()
    assert main(["solve", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "sweep")
    assert _files(d) == before


def test_a_user_file_beside_a_sweep_is_refused_by_the_rerun(tmp_path, capsys, fake_solves):
    d = tmp_path / "D"
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
    args = ["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d)]
    assert main(args) == 0
    _write(d / "notes.txt", "mine")
    before = _files(d)
    capsys.readouterr()
    assert main(args) == 2
    _one_line(capsys.readouterr().err, "notes.txt")
    assert _files(d) == before


def test_a_grid_that_lost_a_value_keeps_its_row(tmp_path, fake_solves):
    """Issue 25: the journal only grows; the lost value's row comes back with the value."""
    d = tmp_path / "D"
    two = load_config(_sweep_cfg(tmp_path, '"arm.m2" = [0.5, 1.0]'))
    one = load_config(_sweep_cfg(tmp_path, '"arm.m2" = [0.5]', "one.toml"))
    run_sweep(two, out=d, plots=False)
    journal = (d / JOURNAL_NAME).read_bytes()
    assert len(journal.splitlines()) == 3
    res = run_sweep(one, out=d, plots=False)
    assert res.stats["computed"] == 0 and len(res.rows) == 1
    assert (d / JOURNAL_NAME).read_bytes().startswith(journal)  # only grows
    fake_solves.clear()
    res = run_sweep(two, out=d, plots=False)
    assert fake_solves == [] and res.stats["reused"] == 2


def test_a_point_is_one_value_whatever_its_spelling(tmp_path, fake_solves):
    d = tmp_path / "D"
    run_sweep(load_config(_sweep_cfg(tmp_path, '"arm.m2" = [1]')), out=d, plots=False)
    res = run_sweep(load_config(_sweep_cfg(tmp_path, '"arm.m2" = [1.0]', "b.toml")), out=d,
                    plots=False)
    assert res.stats["reused"] == 1 and fake_solves == [0]


#: the operations of the property test: a user file, a single run, a sweep, a broken run
_NAMES = st.sampled_from(["notes.txt", "result.json", "sweep.csv", "band.png", "sub/a.txt",
                          ".hidden", "mine.dat"])
_OPS = st.lists(st.one_of(
    st.tuples(st.just("user"), _NAMES, st.binary(min_size=0, max_size=20)),
    st.tuples(st.just("run"), st.sampled_from(["solve", "classify"]),
              st.sampled_from([("result.json",), ("result.json", "trajectory.npz"),
                               ("band.png", "sub/model.json")])),
    st.tuples(st.just("sweep"), st.sampled_from(['[0.5]', '[0.5, 1.0]']), st.booleans()),
    st.tuples(st.just("broken"), st.sampled_from(["solve", "classify"]), st.just(())),
), min_size=1, max_size=6)


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(ops=_OPS)
def test_no_sequence_of_runs_loses_a_user_file(tmp_path_factory, monkeypatch, ops):
    """Property (issue 25): random mixtures of user files, runs and sweeps in one folder;
    every user file is still there, byte for byte, after every step."""
    monkeypatch.setattr(_point, "solve_point", _fake_point)
    root = tmp_path_factory.mktemp("prop")
    d = root / "D"
    cfgs = {g: load_config(_sweep_cfg(root, f'"arm.m2" = {g}', f"s{i}.toml"))
            for i, g in enumerate(['[0.5]', '[0.5, 1.0]'])}
    mine: dict[str, bytes] = {}
    for op in ops:
        if op[0] == "user":
            _, name, data = op
            target = d / name
            if target.exists() or any(p.is_file() for p in target.parents if p != d and
                                      p.exists()):
                continue
            if any(name == k or name.startswith(k + "/") or k.startswith(name + "/")
                   for k in mine):
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            with contextlib.suppress(IsADirectoryError):
                target.write_bytes(data)
                mine[name] = data
        elif op[0] in ("run", "broken"):
            _, command, names = op
            with contextlib.suppress(InputError, RuntimeError):
                with run_folder(d, command=command) as stage:
                    for n in names:
                        _write(stage / n, f"{command} {n}")
                    if op[0] == "broken":
                        raise RuntimeError("the run failed")
        else:
            _, g, plots = op
            with contextlib.suppress(InputError):
                run_sweep(cfgs[g], out=d, plots=plots)
        for name, data in mine.items():
            assert (d / name).read_bytes() == data, (op, name)
        if d.exists():  # no stage or lock stays behind
            assert not [p.name for p in d.iterdir() if p.name.startswith(".ecd-opt-stage")
                        or p.name == LOCK_NAME]


# ---- stale stages and locks; the swap ----------------------------------------------------

def test_a_stale_stage_and_lock_are_removed_by_the_next_run(tmp_path):
    d = tmp_path / "D"
    _write(d / LOCK_NAME, "")  # its owner was killed: the flock is free
    _write(d / ".ecd-opt-stage-dead" / "result.json", "half")
    with run_folder(d, command="solve") as stage:
        _write(stage / "result.json", "new")
    assert {p.name for p in d.iterdir()} == {"result.json", MANIFEST}
    assert (d / "result.json").read_text() == "new"


def test_a_complete_stage_cut_short_while_moving_in_is_finished(tmp_path):
    d = tmp_path / "D"
    with run_folder(d, command="solve") as stage:
        _write(stage / "result.json", "old")
        _write(stage / "old-only.png", "old")
    # a run killed in the middle of its move: result.json moved, figure.png not yet
    stale = d / ".ecd-opt-stage-killed"
    _write(stale / "figure.png", "new fig")
    files = {"result.json": "x", "figure.png": "y"}
    _write(stale / MANIFEST, json.dumps({"command": "solve", "files": files}))
    _write(d / "result.json", "new")
    with run_folder(d, command="solve") as stage:  # finishes the move first, then runs
        assert (d / "figure.png").read_text() == "new fig"
        assert not (d / "old-only.png").exists()
        assert set(json.loads((d / MANIFEST).read_text())["files"]) == set(files)
        _write(stage / "result.json", "newest")
    assert {p.name for p in d.iterdir()} == {"result.json", MANIFEST}


def test_the_output_folder_itself_is_never_renamed(tmp_path, monkeypatch):
    """A mount point cannot be renamed (EBUSY): the files move in, the folder stays."""
    d = tmp_path / "D"
    d.mkdir()
    ino = d.stat().st_ino
    real = os.replace

    def replace(src, dst, *a, **k):
        if Path(src) == d or Path(dst) == d:
            raise OSError(16, "Device or resource busy")
        return real(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", replace)
    for text in ("one", "two"):
        with run_folder(d, command="solve") as stage:
            _write(stage / "result.json", text)
    assert d.stat().st_ino == ino and (d / "result.json").read_text() == "two"


def test_readers_never_see_the_folder_without_its_result(tmp_path):
    """Issue 27: reads of D/result.json in a loop while runs replace D: none ever fails."""
    d = tmp_path / "D"
    with run_folder(d, command="solve") as stage:
        _write(stage / "result.json", json.dumps({"run": -1}))
    stop = threading.Event()
    failures: list[str] = []
    reads = [0]

    def reader() -> None:
        while not stop.is_set():
            try:
                json.loads((d / "result.json").read_text())
                reads[0] += 1
            except (OSError, ValueError) as exc:
                failures.append(repr(exc))

    t = threading.Thread(target=reader)
    t.start()
    try:
        for i in range(60):
            with run_folder(d, command="solve") as stage:
                _write(stage / "result.json", json.dumps({"run": i, "pad": "x" * 5000}))
                _write(stage / "trajectory.npz", "t" * (i % 7))
    finally:
        stop.set()
        t.join()
    assert failures == [] and reads[0] > 60


def test_locks_are_taken_on_the_folder_whatever_its_spelling(tmp_path):
    d = tmp_path / "D"
    d.mkdir()
    link = tmp_path / "link"
    link.symlink_to(d)
    spelled = "/" + str(d)  # //tmp/...: the same folder
    with lock_folder(d):
        for other in (spelled, link):
            with pytest.raises(InputError, match="in use by another"), run_folder(other):
                pass


def test_a_read_only_existing_out_is_one_line(tmp_path, monkeypatch, capsys, no_solves):
    d = tmp_path / "D"
    d.mkdir()
    real = _rundir.tempfile.mkstemp

    def mkstemp(*a, **k):  # what a read-only folder does (root may write anywhere)
        if Path(k.get("dir", "")) == d:
            raise PermissionError(13, "Permission denied")
        return real(*a, **k)

    monkeypatch.setattr(_rundir.tempfile, "mkstemp", mkstemp)
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
    assert main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "cannot write in")
    assert main(["solve", "--out", str(d)]) == 2
    _one_line(capsys.readouterr().err, "cannot write in")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_existing_out_really(tmp_path, capsys, no_solves):
    d = tmp_path / "D"
    d.mkdir()
    d.chmod(0o555)
    try:
        cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
        assert main(["sweep", "--config", str(cfg), "--scheduler", "serial",
                     "--out", str(d)]) == 2
        _one_line(capsys.readouterr().err, "--out")
    finally:
        d.chmod(0o755)


# ---- reproduce writes like solve (issue 27) -----------------------------------------------

class _FakeReproduction:
    success = True

    def to_dict(self):
        return {"rows": []}

    def markdown(self):
        return "# table\n## Beyond the paper\n"


@pytest.mark.parametrize("where", ["file", "under-file"])
def test_reproduce_out_on_a_file_is_refused_before_any_work(tmp_path, monkeypatch, capsys,
                                                            where):
    import ecd_opt.cli._reproduce as rep_cmd

    def no_work(*a, **k):
        raise AssertionError("the work started")

    monkeypatch.setattr(rep_cmd, "reproduce", no_work)
    f = _write(tmp_path / "f", "x")
    out = f if where == "file" else f / "sub"
    t0 = time.monotonic()
    assert main(["reproduce", "--out", str(out)]) == 2
    assert time.monotonic() - t0 < AT_ONCE
    _one_line(capsys.readouterr().err, "--out")
    assert f.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_reproduce_interrupted_while_writing_leaves_nothing(tmp_path, monkeypatch, capsys):
    import ecd_opt.cli._reproduce as rep_cmd

    def half(rep, folder):
        _write(Path(folder) / "reproduction.md", "half")
        raise KeyboardInterrupt

    monkeypatch.setattr(rep_cmd, "reproduce", lambda *a, **k: _FakeReproduction())
    monkeypatch.setattr(rep_cmd, "write_reproduction_files", half)
    assert main(["reproduce", "--out", str(tmp_path / "D")]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["ecd-opt reproduce: interrupted"]
    assert list(tmp_path.iterdir()) == []


def test_two_reproductions_into_one_folder_do_not_mix(tmp_path, monkeypatch, capsys):
    import ecd_opt.cli._reproduce as rep_cmd

    def files(rep, folder):
        return [_write(Path(folder) / "reproduction.md", "whole")]

    monkeypatch.setattr(rep_cmd, "reproduce", lambda *a, **k: _FakeReproduction())
    monkeypatch.setattr(rep_cmd, "write_reproduction_files", files)
    d = tmp_path / "D"
    with lock_folder(d):  # another run holds the folder
        assert main(["reproduce", "--out", str(d)]) == 2
        _one_line(capsys.readouterr().err, "in use by another")
    assert main(["reproduce", "--out", str(d)]) == 0
    assert {p.name for p in d.iterdir()} == {"reproduction.md", MANIFEST}
    assert json.loads((d / MANIFEST).read_text())["command"] == "reproduce"
    _write(d / "notes.txt", "mine")
    assert main(["reproduce", "--out", str(d)]) == 2  # a user's file: refused
    assert (d / "notes.txt").read_text() == "mine"


# ---- interrupts and signals ---------------------------------------------------------------

def _swallowed_sigint() -> None:
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        pass


def test_a_point_whose_ctrl_c_casadi_swallowed_is_not_journalled(tmp_path, monkeypatch,
                                                                 capsys):
    """Issue 25: Ctrl-C inside a CasADi call of a serial point made a permanent error row."""
    calls: list[int] = []

    def point(task):
        calls.append(task.index)
        if task.index == 1:  # CasADi turns the KeyboardInterrupt into a RuntimeError
            _swallowed_sigint()
            return error_row(task.index, task.values, RuntimeError("KeyboardInterrupt"),
                             seconds=0.0, worker="test")
        return _fake_point(task)

    monkeypatch.setattr(_point, "solve_point", point)
    d = tmp_path / "D"
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [0.5, 1.0, 2.0]')
    args = ["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d),
            "--no-plots"]
    assert main(args) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "ecd-opt sweep: interrupted"
    rows = [json.loads(x) for x in (d / JOURNAL_NAME).read_text().splitlines()[1:]]
    assert [r["point"] for r in rows] == [0]
    monkeypatch.setattr(_point, "solve_point", _fake_point)
    calls.clear()
    assert main(args) == 0  # the interrupted point is solved again, the others are not


def test_an_interrupted_row_from_a_worker_is_not_journalled(tmp_path, monkeypatch):
    def point(task):
        return error_row(task.index, task.values, KeyboardInterrupt(), seconds=0.0,
                         worker="w")

    monkeypatch.setattr(_point, "solve_point", point)
    d = tmp_path / "D"
    res = run_sweep(load_config(_sweep_cfg(tmp_path, '"arm.m2" = [1.0]')), out=d, plots=False)
    assert not res.success and "KeyboardInterrupt" in res.rows[0]["message"]
    assert (d / JOURNAL_NAME).read_text().count("\n") == 1  # the header only: not a result


def test_sigterm_is_an_interrupt_with_exit_143(tmp_path, monkeypatch, capsys):
    import ecd_opt.cli._solve as solve_cmd

    def job(*a, **k):
        signal.raise_signal(signal.SIGTERM)
        raise AssertionError("SIGTERM did not stop the job")

    monkeypatch.setattr(solve_cmd, "run_job", job)
    monkeypatch.setattr(solve_cmd.EfficiencyProblem, "build",
                        staticmethod(lambda config, model=None: None))
    assert main(["solve", "--out", str(tmp_path / "D"), "--no-plots"]) == 143
    assert capsys.readouterr().err.strip().splitlines() == ["ecd-opt solve: terminated"]
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_signal_during_the_move_waits_for_its_end(tmp_path, monkeypatch):
    d = tmp_path / "D"
    with run_folder(d, command="solve") as stage:
        _write(stage / "a.txt", "old")
        _write(stage / "b.txt", "old")
    real = _rundir._install

    def install(stage, out):  # Ctrl-C after the first file has moved
        real_replace = os.replace
        moved = [0]

        def replace(src, dst):
            real_replace(src, dst)
            moved[0] += 1
            if moved[0] == 1:
                signal.raise_signal(signal.SIGINT)

        monkeypatch.setattr(os, "replace", replace)
        try:
            real(stage, out)
        finally:
            monkeypatch.setattr(os, "replace", real_replace)

    monkeypatch.setattr(_rundir, "_install", install)
    with _interrupt.watching(), pytest.raises(KeyboardInterrupt), \
            run_folder(d, command="solve") as stage:
        _write(stage / "a.txt", "new")
        _write(stage / "b.txt", "new")
    assert (d / "a.txt").read_text() == (d / "b.txt").read_text() == "new"  # whole


def _spawn(args: list[str], cwd: Path, **kw) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "ecd_opt", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _wait_for(cond, proc: subprocess.Popen[str], limit: float = 120.0) -> None:
    t0 = time.monotonic()
    while not cond():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < limit
        time.sleep(0.05)


def _staged(d: Path) -> bool:
    with contextlib.suppress(OSError):
        return any(p.name.startswith(".ecd-opt-stage-") for p in d.iterdir())
    return False


@pytest.mark.slow
def test_sigterm_of_solve_cleans_up_and_exits_143(tmp_path):
    proc = _spawn(["solve", "-q", "--starts", "2", "--out", "D", "--no-plots"], tmp_path)
    _wait_for(lambda: _staged(tmp_path / "D"), proc)
    time.sleep(1.5)
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.strip().splitlines() == ["ecd-opt solve: terminated"]
    assert list(tmp_path.iterdir()) == []  # no folder, stage or lock


@pytest.mark.slow
def test_kill_9_of_solve_is_cleaned_up_by_the_next_run(tmp_path):
    cfg = _write(tmp_path / "c.toml", SMALL_SOLVE)
    proc = _spawn(["solve", "-q", "--starts", "2", "--out", "D", "--no-plots"], tmp_path)
    _wait_for(lambda: _staged(tmp_path / "D"), proc)
    time.sleep(1.0)
    proc.kill()
    proc.communicate(timeout=60)
    assert _staged(tmp_path / "D")  # what a killed run leaves
    again = _spawn(["solve", "-q", "--config", str(cfg), "--out", "D", "--no-plots"],
                   tmp_path)
    _out, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    assert {p.name for p in (tmp_path / "D").iterdir()} == {"result.json", "trajectory.npz",
                                                           MANIFEST}


def _children(pid: int) -> list:
    import psutil

    return psutil.Process(pid).children(recursive=True)


def _alive(procs: list) -> list[int]:
    import psutil

    out = []
    for p in procs:
        with contextlib.suppress(psutil.NoSuchProcess):
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p.pid)
    return out


_SWEEP_16 = '"arm.m2" = [' + ", ".join(f"{0.5 + 0.1 * i:.1f}" for i in range(16)) + "]"


@pytest.mark.slow
@pytest.mark.parametrize("how", ["SIGTERM", "SIGKILL", "ctrl-c"])
def test_process_workers_die_with_the_parent(tmp_path, how):
    """Issue 25: kill -9 or SIGTERM of a processes sweep left workers and the resource
    tracker running; a Ctrl-C (to the whole process group) prints one line."""
    cfg = _sweep_cfg(tmp_path, _SWEEP_16)
    proc = _spawn(["sweep", "--config", str(cfg), "--out", "D", "--workers", "2",
                   "--no-plots"], tmp_path, start_new_session=True)
    _wait_for(lambda: len(_children(proc.pid)) >= 3, proc)  # 2 workers, resource tracker
    time.sleep(1.0)
    kids = _children(proc.pid)
    if how == "ctrl-c":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(getattr(signal, how))
    _out, err = proc.communicate(timeout=60)
    t0 = time.monotonic()
    while _alive(kids) and time.monotonic() - t0 < DIES_WITHIN:
        time.sleep(0.1)
    assert _alive(kids) == []
    if how != "SIGKILL":
        assert proc.returncode == (143 if how == "SIGTERM" else 130)
        last = "terminated" if how == "SIGTERM" else "interrupted"
        assert err.strip().splitlines()[-1] == f"ecd-opt sweep: {last}", err
        assert "Traceback" not in err and "resource_tracker" not in err
        rows = (tmp_path / "D" / JOURNAL_NAME).read_text().splitlines()[1:]
        assert all(json.loads(r)["status"] == "solved" for r in rows)


@pytest.mark.slow
def test_ctrl_c_of_a_dask_local_sweep_prints_one_line(tmp_path):
    cfg = _sweep_cfg(tmp_path, _SWEEP_16)
    proc = _spawn(["sweep", "--config", str(cfg), "--out", "D", "--scheduler", "local",
                   "--workers", "2", "--no-plots"], tmp_path, start_new_session=True)
    journal = tmp_path / "D" / JOURNAL_NAME

    def two_rows() -> bool:
        with contextlib.suppress(OSError):
            return journal.read_text().count("\n") >= 3
        return False

    _wait_for(two_rows, proc)
    os.killpg(proc.pid, signal.SIGINT)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    lines = [x for x in err.splitlines() if not x.startswith("sweep: point ")]
    assert lines == ["ecd-opt sweep: interrupted"], err


def test_workers_watch_their_parent(monkeypatch):
    """The worker initializer's watchdog ends the worker when the parent pid changes."""
    from ecd_opt import parallel

    exits: list[int] = []
    monkeypatch.setattr(parallel, "PARENT_POLL", 0.01)
    monkeypatch.setattr(parallel.os, "_exit", lambda code: exits.append(code))
    monkeypatch.setattr(parallel.signal, "signal", lambda *a: None)
    monkeypatch.setenv(parallel._WORKER_ENV, "0")
    parallel._mark_worker(parent=-12345)  # not our parent: the watchdog fires at once
    t0 = time.monotonic()
    while not exits and time.monotonic() - t0 < 2:
        time.sleep(0.01)
    assert exits == [1]


# ---- the kernel cache: no planted code runs ----------------------------------------------

_PLANT = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen("%s", "w"); if (f) { fputs("ran", f); fclose(f); }
}
void block(const double *X, double *Y, long n) { (void)X; (void)Y; (void)n; }
"""

_NO_BLOCK = "double not_block(double x) { return x; }\n"


def _compile_so(tmp: Path, source: str, name: str) -> bytes:
    c = _write(tmp / f"{name}.c", source)
    so = tmp / f"{name}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(so), str(c)], check=True)
    return so.read_bytes()


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    """A private cache folder with one real kernel of the toy Function in it."""
    from ecd_opt import _simd
    from ecd_opt.batch import find_compiler

    if find_compiler() is None or not Path("/usr/bin/gcc").exists():
        pytest.skip("no C compiler")
    folder = tmp_path / "cache"
    monkeypatch.setenv(_simd.CACHE_ENV, str(folder))
    assert _simd.SimdKernel.compile(_toy(), find_compiler()) is not None
    (so,) = folder.glob("simd-*.so")
    assert so.with_name(so.name + ".sha256").is_file()
    return folder, so


def _toy():
    import casadi as ca

    from ecd_opt._simd import poly_sincos

    x = ca.SX.sym("x", 3)
    s, _c = poly_sincos(x[0] * x[1])
    return ca.Function("toy", [x], [ca.vertcat(s * x[2], -x[0] + 2 * x[2], x[1])])


def _works(kernel) -> bool:
    X = np.ascontiguousarray(np.arange(48.0).reshape(16, 3) / 10)
    Y = np.zeros((16, 3))
    kernel.run(X, Y)
    return bool(np.allclose(Y[:, 1], -X[:, 0] + 2 * X[:, 2], rtol=1e-15))


def _plant(tmp_path: Path, so: Path, *, digest: bool) -> Path:
    marker = tmp_path / "planted-code-ran"
    data = _compile_so(tmp_path, _PLANT % marker, "plant")
    so.write_bytes(data)
    if digest:
        so.with_name(so.name + ".sha256").write_text(hashlib.sha256(data).hexdigest())
    return marker


@pytest.mark.parametrize("case", ["folder-writable-by-others", "file-writable-by-others",
                                  "no-digest", "wrong-digest"])
def test_a_planted_kernel_is_never_loaded(tmp_path, cache, case):
    from ecd_opt import _simd
    from ecd_opt.batch import find_compiler

    folder, so = cache
    marker = _plant(tmp_path, so, digest=case != "wrong-digest")
    if case == "folder-writable-by-others":
        folder.chmod(0o777)
    elif case == "file-writable-by-others":
        so.chmod(0o666)
    elif case == "no-digest":
        so.with_name(so.name + ".sha256").unlink()
    kernel = _simd.SimdKernel.compile(_toy(), find_compiler())
    assert not marker.exists()  # the planted constructor never ran
    assert kernel is not None and _works(kernel)


def test_a_cached_library_without_the_routine_is_rebuilt(tmp_path, cache, caplog):
    from ecd_opt import _simd
    from ecd_opt.batch import find_compiler

    _folder, so = cache
    data = _compile_so(tmp_path, _NO_BLOCK, "noblock")
    so.write_bytes(data)
    so.with_name(so.name + ".sha256").write_text(hashlib.sha256(data).hexdigest())
    kernel = _simd.SimdKernel.compile(_toy(), find_compiler())
    assert kernel is not None and _works(kernel)
    assert hashlib.sha256(so.read_bytes()).hexdigest() != hashlib.sha256(data).hexdigest()
    assert stat.S_IMODE(so.stat().st_mode) & 0o022 == 0


# ---- validated up front --------------------------------------------------------------------

def _result_document(**with_ecd) -> dict:
    m = 4
    c = [0.0] * (2 * (2 * m + 1))
    c[1] = c[2 * m + 2] = 0.1  # a1 of both joints: the arm moves
    opt = {"T": 2.0, "c": c, "spring": [0.0, 0.0, 0.0, 0.0]}
    return {"config": Config().to_dict(), "with_ecd": {**opt, **with_ecd},
            "without_ecd": dict(opt)}


STORED = [
    ("T-str", {"T": "2"}, "with_ecd.T"),
    ("T-1e300", {"T": 1e300}, "with_ecd.T"),
    ("T-1e-300", {"T": 1e-300}, "with_ecd.T"),
    ("c-str", {"c": ["0.1"] + [0.0] * 17}, "with_ecd.c[0]"),
    ("c-1e300", {"c": [1e300] + [0.0] * 17}, "with_ecd.c"),
    ("c-short", {"c": [0.0] * 7}, "with_ecd.c"),
    ("spring-negative", {"spring": [-1.0, 0.0, 0.0, 0.0]}, "with_ecd.spring[0]"),
    ("spring-1e300", {"spring": [1e300, 0.0, 0.0, 0.0]}, "with_ecd.spring[0]"),
    ("spring-str", {"spring": ["1", 0.0, 0.0, 0.0]}, "with_ecd.spring"),
    ("spring-torque-without-stiffness", {"spring": [0.0, 0.0, 5.0, 0.0]},
     "with_ecd.spring[2]"),
]


@pytest.mark.parametrize("change, key", [c[1:] for c in STORED], ids=[c[0] for c in STORED])
def test_a_bad_stored_result_is_bad_input(tmp_path, capsys, change, key):
    f = _write(tmp_path / "result.json", json.dumps(_result_document(**change)))
    assert main(["evaluate", "--trajectory", str(f)]) == 2
    _one_line(capsys.readouterr().err, key)


def test_a_good_stored_result_evaluates(tmp_path, capsys):
    f = _write(tmp_path / "result.json", json.dumps(_result_document()))
    assert main(["evaluate", "--trajectory", str(f)]) == 0


def test_a_non_finite_average_is_a_failure(tmp_path, monkeypatch, capsys):
    import dataclasses

    from ecd_opt.evaluate import Evaluator

    real = Evaluator.evaluate

    def overflowed(self, *a, **k):
        return dataclasses.replace(real(self, *a, **k), E1_avg=float("inf"))

    monkeypatch.setattr(Evaluator, "evaluate", overflowed)
    f = _write(tmp_path / "result.json", json.dumps(_result_document()))
    assert main(["evaluate", "--trajectory", str(f)]) == 1
    out, err = capsys.readouterr()
    assert out == "" and "E1_avg" in err and err.count("\n") == 1


BAD_SWEEPS = [
    ("quoted-and-bare", '"arm.m2" = [1.0]\narm.m2 = [2.0]', "given twice"),
    ("1-and-1.0", '"arm.m2" = [1, 1.0]', "repeats the value"),
    ("nested-repeat", '"task.force" = [[0, -2], [0.0, -2.0]]', "repeats the value"),
    ("solve-size", '"fourier.harmonics" = [2, 64]\n"quadrature.points" = [512]',
     "fourier.harmonics x quadrature.points"),
    ("fine-grid", '"quadrature.points" = [16384]', "fine verification grid"),
    ("fine-factor", '"solve.fine_factor" = [2]\n"solve.max_refinements" = [2]',
     "fine_factor must be >="),
    ("combination-W_out", '"task.B" = [[1.0, 0.4], [1.0, -1.2]]\n'
     '"task.force" = [[0.0, -5.0], [0.0, 5.0]]', "W_out"),
]


@pytest.mark.parametrize("grid, match", [c[1:] for c in BAD_SWEEPS],
                         ids=[c[0] for c in BAD_SWEEPS])
def test_bad_sweep_specs_are_found_before_any_work(tmp_path, capsys, no_solves, grid, match):
    cfg = _sweep_cfg(tmp_path, grid)
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out",
                 str(out)]) == 2
    _one_line(capsys.readouterr().err, match)
    assert not out.exists()


def test_swept_keys_that_are_valid_together_are_accepted(tmp_path, no_solves):
    # each value alone would break points >= 4 m + 1 with the base 48 nodes; together fine
    cfg = load_config(_sweep_cfg(tmp_path, '"fourier.harmonics" = [16]\n'
                                           '"quadrature.points" = [128]'))
    (p,) = grid_mod.expand_grid(cfg)
    assert p.config.fourier.harmonics == 16 and p.config.quadrature.points == 128


def test_a_large_grid_is_validated_in_time_linear_in_its_keys(tmp_path, monkeypatch):
    """Issue 27: 10^5 points took 3 minutes to validate; the cross-table checks run once per
    distinct combination of the values they read, not once per point."""
    ten = ", ".join(f"{1 + 0.1 * i:.1f}" for i in range(10))
    forces = ", ".join(f"[0.0, {-1.0 - i}]" for i in range(10))
    cfg = load_config(_sweep_cfg(tmp_path, f'"arm.m1" = [{ten}]\n"arm.m2" = [{ten}]\n'
                                           f'"drive.R" = [{ten}]\n"solve.gamma" = [{ten}]\n'
                                           f'"task.force" = [{forces}]'))
    counts = {"efficiency": 0, "size": 0}
    real_eff, real_size = grid_mod._check_efficiency, grid_mod._check_solve_size

    def eff(c):
        counts["efficiency"] += 1
        real_eff(c)

    def size(c):
        counts["size"] += 1
        real_size(c)

    monkeypatch.setattr(grid_mod, "_check_efficiency", eff)
    monkeypatch.setattr(grid_mod, "_check_solve_size", size)
    t0 = time.perf_counter()
    points = grid_mod.expand_grid(cfg)
    seconds = time.perf_counter() - t0
    assert len(points) == 100_000
    assert counts == {"efficiency": 10, "size": 1}  # 10 forces; nothing changes the size
    p = points[12345]  # the last key varies fastest: the digits are the value indices
    assert (p.config.arm.m2, p.config.solve.gamma, p.config.task.force) == (1.2, 1.4, (0.0, -6.0))
    assert seconds < 30.0  # 3 minutes before; about 2 s on the 2-core machine


class _Peer:
    """A TCP peer on localhost: silent, or answering like an HTTP server."""

    def __init__(self, greeting: bytes | None) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]
        self.greeting = greeting
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        with contextlib.suppress(OSError):
            while True:
                conn, _ = self.sock.accept()
                self.conns.append(conn)
                if self.greeting is not None:
                    conn.sendall(self.greeting)

    def close(self) -> None:
        for c in self.conns:
            c.close()
        self.sock.close()


@pytest.mark.parametrize("greeting, match", [
    (None, "no Dask scheduler answered"),
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n", "does not speak Dask"),
])
def test_a_tcp_peer_that_is_no_dask_scheduler_is_one_line(greeting, match):
    peer = _Peer(greeting)
    try:
        be = Backend(f"tcp://127.0.0.1:{peer.port}", connect_timeout=0.5)
        t0 = time.monotonic()
        with pytest.raises(InputError, match=match):
            be.check_reachable()
        assert time.monotonic() - t0 < AT_ONCE
    finally:
        peer.close()


def test_sweep_to_an_http_peer_exits_2_at_once(tmp_path, capsys, no_solves):
    peer = _Peer(b"HTTP/1.1 400 Bad Request\r\n\r\n")
    try:
        cfg = _sweep_cfg(tmp_path, '"arm.m2" = [1.0]')
        t0 = time.monotonic()
        assert main(["sweep", "--config", str(cfg), "--scheduler",
                     f"tcp://127.0.0.1:{peer.port}", "--out", str(tmp_path / "o")]) == 2
        assert time.monotonic() - t0 < AT_ONCE
        _one_line(capsys.readouterr().err, "does not speak Dask")
        assert not (tmp_path / "o").exists()
    finally:
        peer.close()


def test_a_null_or_bad_journal_line_is_skipped(tmp_path, fake_solves, capsys):
    d = tmp_path / "D"
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [0.5, 1.0]')
    args = ["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(d),
            "--no-plots"]
    assert main(args) == 0
    lines = (d / JOURNAL_NAME).read_text().splitlines()
    bad = json.loads(lines[2])
    bad["eta"] = "high"
    (d / JOURNAL_NAME).write_text("\n".join([lines[0], lines[1], "null", json.dumps(bad),
                                             "[1, 2]"]) + "\n")
    fake_solves.clear()
    capsys.readouterr()
    assert main(args) == 0
    assert fake_solves == [1]  # the point of the bad row is solved again
    assert "Traceback" not in capsys.readouterr().err


def test_quiet_sweep_prints_no_line_per_point(tmp_path, fake_solves, capsys):
    cfg = _sweep_cfg(tmp_path, '"arm.m2" = [0.5, 1.0]')
    assert main(["-q", "sweep", "--config", str(cfg), "--scheduler", "serial",
                 "--out", str(tmp_path / "D"), "--no-plots"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["sweep", "-q", "--config", str(cfg), "--scheduler", "serial",
                 "--out", str(tmp_path / "E"), "--no-plots"]) == 0
    assert capsys.readouterr().err == ""


def test_at_most_one_worker_per_point_and_a_stated_bound(tmp_path, monkeypatch, capsys,
                                                         fake_solves, no_solves):
    from ecd_opt.parallel import SerialExecutor

    started: list[Backend] = []

    @contextlib.contextmanager
    def fake_executor(be):
        started.append(be)
        yield SerialExecutor()

    monkeypatch.setattr(_point, "solve_point", _fake_point)
    monkeypatch.setattr(runner_mod, "open_executor", fake_executor)
    cfg = load_config(_sweep_cfg(tmp_path, '"arm.m2" = [1.0]'))
    res = run_sweep(cfg, backend=Backend("processes", 8))
    assert [b.workers for b in started] == [1] and res.stats["workers"] == 1
    assert main(["sweep", "--config", str(_sweep_cfg(tmp_path, '"arm.m2" = [1.0]')),
                 "--workers", str(MAX_WORKERS + 1), "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys.readouterr().err, f"--workers must be an integer in [1, {MAX_WORKERS}]")


# ---- the Python API ------------------------------------------------------------------------

def test_updated_accepts_the_old_name_of_the_drive_table():
    cfg = Config().updated(efficiency={"R": 2.0})
    assert cfg.drive.R == (2.0, 2.0)
    with pytest.raises(InputError, match="give only drive"):
        Config().updated(efficiency={"R": 2.0}, drive={"R": 1.0})
    with pytest.raises(InputError, match="must be a mapping"):
        Config().updated(solve=4)


@pytest.mark.parametrize("kwargs, match", [
    ({"arm": "oops"}, "Config.arm must be an instance of ArmParams"),
    ({"solve": 3}, "Config.solve"),
    ({"solve": {"starts": 0}}, "solve.starts"),
    ({"solve": {"nokey": 1}}, "unknown key"),
    ({"drive": {"R": -1.0}}, "drive.R"),
    ({"quadrature": {"points": 8192}, "solve": {"fine_factor": 16}}, "fine verification"),
])
def test_the_constructor_validates_like_load_config(kwargs, match):
    with pytest.raises(InputError, match=match):
        Config(**kwargs)


def test_a_table_given_as_a_mapping_is_built_and_validated():
    cfg = Config(solve={"starts": 3}, drive={"R": 1.5})
    assert cfg.solve.starts == 3 and cfg.drive.R == (1.5, 1.5)
    assert cfg == Config.from_dict({"solve": {"starts": 3}, "drive": {"R": 1.5}})
    assert FINE_MAX == 1 << 16


def test_a_bogus_mplbackend_falls_back_to_agg_from_python(tmp_path):
    """Issue 27: MPLBACKEND=bogus broke ``.plot()`` from Python (the CLI was fine)."""
    code = ("import warnings\n"
            "from ecd_opt.params import ArmParams\n"
            "from ecd_opt.witness import gamma12_witness\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    warnings.simplefilter('always')\n"
            "    ax = gamma12_witness(ArmParams()).plot()\n"
            "ax.figure.savefig('w.png')\n"
            "import matplotlib, os\n"
            "print(matplotlib.get_backend().lower(), os.environ['MPLBACKEND'],\n"
            "      any('MPLBACKEND' in str(x.message) for x in w))\n")
    env = {**os.environ, "MPLBACKEND": "bogus"}
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["agg", "bogus", "True"]
    assert (tmp_path / "w.png").stat().st_size > 0


# ---- the Coulomb friction diagnosis -----------------------------------------------------------

def test_a_coulomb_friction_above_the_torque_limit_is_named():
    from ecd_opt.efficiency.limits import LimitDiagnosis, friction_floor

    cfg = Config().updated(drive={"coulomb": 1e6}, solve={"tau_max": 50.0})
    floor = friction_floor(cfg)
    assert all(f > 1e5 for f in floor)
    diag = LimitDiagnosis(success=True, peak_tau=np.array([1.0, 1.0]),
                          peak_speed=np.array([1.0, 1.0]), tau_max=(50.0, 50.0),
                          speed_max=None, eta=0.1, friction_floor=floor)
    msg = diag.message()
    assert "Coulomb friction" in msg and "above the peaks" not in msg
    small = Config().updated(drive={"coulomb": 0.01}, solve={"tau_max": 50.0})
    assert all(f < 0.01 for f in friction_floor(small))  # c tanh(...) <= c


@pytest.mark.slow
def test_the_solve_names_the_friction(tmp_path, capsys):
    cfg = _write(tmp_path / "c.toml", SMALL_SOLVE + "tau_max = [50.0, 50.0]\n"
                                                    "[drive]\ncoulomb = [1e6, 1e6]\n")
    assert main(["solve", "--config", str(cfg), "--out", str(tmp_path / "D"),
                 "--no-plots"]) == 1
    out = capsys.readouterr().out
    assert "Coulomb friction" in out and "above the peaks" not in out


@pytest.mark.parametrize("entry", ["../outside.txt", "/etc/passwd", "a/../../x", "", "."])
def test_a_manifest_naming_files_outside_its_folder_is_damaged(tmp_path, capsys, entry):
    victim = _write(tmp_path / "outside.txt", "mine")
    d = tmp_path / "D"
    _write(d / MANIFEST, json.dumps({"command": "solve", "files": {entry: "0"}}))
    with pytest.raises(InputError, match="damaged"), run_folder(d, command="solve"):
        pass
    assert victim.read_text() == "mine"


def test_an_unfinished_move_never_removes_a_users_folder(tmp_path):
    d = tmp_path / "D"
    with run_folder(d, command="solve") as stage:
        _write(stage / "result.json", "old")
    stale = d / ".ecd-opt-stage-killed"
    _write(stale / "figs", "a file where the user now has a folder")
    _write(stale / MANIFEST, json.dumps({"command": "solve", "files": {"figs": "x"}}))
    _write(d / "figs" / "mine.txt", "mine")
    with pytest.raises(InputError, match="no ecd-opt run there wrote"), \
            run_folder(d, command="solve"):
        pass
    assert (d / "figs" / "mine.txt").read_text() == "mine" and stale.is_dir()
