"""The job's second process: tasks answered in order, errors and log records carried back,
work queued behind the next task, a lost process reported (and the job done here instead),
Ctrl-C left to the parent, no process left behind a killed parent, and the main job's
answers the same with and without it, bit for bit.

References: the serial job (:func:`ecd_opt.job.run_job` without a second process) and the
standard library functions run as tasks.
"""

from __future__ import annotations

import logging
import math
import operator
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from ecd_opt._side import SideLost, SideProcess
from ecd_opt.config.core import Config
from ecd_opt.efficiency.pair import warm_problem
from ecd_opt.job import run_job
from ecd_opt.reports import write_cycle_files, write_job_outputs
from ecd_opt.series import trajectory_series

#: a small but complete main job (screen, starts, landscape, refinement, cross-seeding)
QUICK = {"solve": {"starts": 1, "screen_budget": 600, "polish": 1, "gamma": 2.2}}


@pytest.fixture(scope="module")
def quick_config():
    return Config.from_dict(QUICK)


@pytest.fixture(scope="module")
def serial_job(quick_config, model):
    """The reference: the quick job in this process alone."""
    return run_job(quick_config, model=model)


def _gone(pid: int, seconds: float = 10.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        try:  # a zombie child of this process counts as gone
            if os.waitpid(pid, os.WNOHANG)[0] == pid:
                return True
        except ChildProcessError:
            pass
        time.sleep(0.05)
    return False


def test_tasks_answer_in_order_and_raise_their_own_errors():
    with SideProcess() as s:
        a = s.submit(operator.add, 1, 2)
        b = s.submit(math.sqrt, -1.0)
        c = s.submit(os.getpid)
        assert c.result() == s.pid != os.getpid()  # read out of order: earlier answers kept
        assert a.result() == 3
        with pytest.raises(ValueError, match="math domain error"):
            b.result()


def test_work_queued_behind_the_next_task(tmp_path):
    """``after_next``: the work runs in the worker right after the next submitted task."""
    flag = tmp_path / "done"
    with SideProcess() as s:
        s.after_next(flag.touch)
        time.sleep(0.5)
        assert not flag.exists()  # nothing submitted yet: nothing ran
        assert s.submit(operator.add, 1, 1).result() == 2
        assert s.submit(flag.exists).result() is True  # it ran before this one


def test_log_records_come_back_to_this_process(caplog):
    with caplog.at_level(logging.INFO), SideProcess() as s:
        s.submit(logging.getLogger("ecd_opt.side_test").warning, "built %d NLPs", 3).result()
    assert [(r.name, r.levelno, r.getMessage()) for r in caplog.records
            if r.name == "ecd_opt.side_test"] == [
        ("ecd_opt.side_test", logging.WARNING, "built 3 NLPs")]


def test_a_lost_process_is_reported_and_close_does_not_hang():
    s = SideProcess()
    os.kill(s.pid, signal.SIGKILL)
    assert _gone(s.pid)
    time.sleep(0.2)
    with pytest.raises(SideLost):
        s.submit(operator.add, 1, 1).result()
    t0 = time.monotonic()
    s.close()
    assert time.monotonic() - t0 < 5


def test_leaving_on_an_exception_stops_a_busy_process_at_once():
    t0 = time.monotonic()
    with pytest.raises(KeyError), SideProcess() as s:
        pid = s.pid
        s.submit(time.sleep, 60)
        raise KeyError("interrupted")
    assert time.monotonic() - t0 < 10
    assert _gone(pid)


def test_ctrl_c_is_left_to_the_parent():
    with SideProcess() as s:
        os.kill(s.pid, signal.SIGINT)
        assert s.submit(operator.mul, 6, 7).result() == 42


def test_the_worker_dies_with_a_killed_parent(tmp_path):
    """``kill -9`` of the parent leaves no second process running (its watchdog ends it)."""
    script = textwrap.dedent("""
        import sys, time
        from ecd_opt._side import SideProcess
        s = SideProcess()
        print(s.pid, flush=True)
        s.submit(time.sleep, 60)
        time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            cwd=tmp_path)
    try:
        pid = int(proc.stdout.readline())
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        assert _gone(pid, 10.0)
    finally:
        proc.kill()
        proc.stdout.close()


@pytest.mark.slow  # a full solve in a subprocess or two: the long suite
def test_job_with_a_second_process_gives_the_serial_answers_bit_for_bit(
        serial_job, quick_config, model, tmp_path):
    """The relaxed solve in the second process: the same optima, landscape and re-solves;
    the cycle figures drawn there are the serial ones."""
    with SideProcess() as s:
        s.submit(warm_problem, quick_config)
        job = run_job(quick_config, model=model, side=s)
        write_job_outputs(job, tmp_path / "h", model=model, side=s)
    assert "without_ecd_wait_seconds" in job.stats
    for a, b in ((job.with_ecd, serial_job.with_ecd),
                 (job.without_ecd, serial_job.without_ecd)):
        assert a.success and b.success
        assert np.array_equal(a.z, b.z) and a.T == b.T and a.eta == b.eta
        assert [o.eta for o in a.local_optima] == [o.eta for o in b.local_optima]
    assert job.stats["cross_seed_rounds"] == serial_job.stats["cross_seed_rounds"]
    series = trajectory_series(serial_job.with_ecd, model=model)  # drawn here, for reference
    free = trajectory_series(serial_job.without_ecd, model=model)
    write_cycle_files(tmp_path / "s", series, free=free, W_out=serial_job.with_ecd.W_out,
                      names=("joints", "path"), animations=False)
    for name in ("joints.png", "path.png"):
        assert (tmp_path / "h" / name).read_bytes() == (tmp_path / "s" / name).read_bytes()


@pytest.mark.slow  # a full solve in a subprocess or two: the long suite
def test_job_solves_here_when_the_process_is_lost(serial_job, quick_config, model, caplog):
    s = SideProcess()
    os.kill(s.pid, signal.SIGKILL)
    assert _gone(s.pid)
    time.sleep(0.2)
    with caplog.at_level(logging.WARNING), s:
        job = run_job(quick_config, model=model, side=s)
    assert any("solving without ECD in this process" in r.getMessage() for r in caplog.records)
    assert np.array_equal(job.without_ecd.z, serial_job.without_ecd.z)
    assert job.without_ecd.eta == serial_job.without_ecd.eta


def test_the_script_finds_its_command():
    from ecd_opt._console import command_of

    assert command_of(["-v", "solve", "--out", "x"]) == "solve"
    assert command_of(["-q"]) is None and command_of([]) is None


def test_the_script_closes_its_early_process_on_bad_input(tmp_path):
    """``ecd-opt solve`` starts its second process before parsing: bad input still exits 2
    at once, with the one-line error and nothing written."""
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "ecd_opt", "solve", "--starts", "0"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "--starts" in proc.stderr
    assert proc.stderr.startswith("ecd-opt solve:")
    assert list(tmp_path.iterdir()) == []
    assert time.monotonic() - t0 < 60


def test_no_second_process_is_a_warning_and_none(monkeypatch, caplog):
    from ecd_opt import job
    from ecd_opt.cli import _solve

    def refuse() -> None:
        raise OSError("no processes here")

    monkeypatch.setattr(job, "SideProcess", refuse)
    monkeypatch.setattr(job, "side_process_pays", lambda n: True)
    for block in (_solve.job_side_process(Config()), job.second_process(Config())):
        caplog.clear()
        with caplog.at_level(logging.WARNING), block as s:
            assert s is None
        assert any("no second process" in r.getMessage() for r in caplog.records)
