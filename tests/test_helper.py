"""The job's second process: tasks answered in order, errors and log records carried back,
a lost helper reported (and the job done here instead), Ctrl-C left to the parent, and the
main job's answers the same with and without it, bit for bit.

References: the serial job (:func:`ecd_opt.job.run_job` without a helper) and the
standard library functions run as tasks.
"""

from __future__ import annotations

import logging
import math
import operator
import os
import signal
import time

import numpy as np
import pytest

from ecd_opt import _worker
from ecd_opt._helper import HelperLost, JobHelper
from ecd_opt.config.core import Config
from ecd_opt.job import run_job
from ecd_opt.reports import write_job_outputs


def test_tasks_answer_in_order_and_raise_their_own_errors():
    with JobHelper(os.getpid) as h:
        a = h.submit(operator.add, 1, 2)
        b = h.submit(math.sqrt, -1.0)
        c = h.submit(os.getpid)
        assert c.result() != os.getpid()  # read out of order: the earlier answers are kept
        assert a.result() == 3
        with pytest.raises(ValueError, match="math domain error"):
            b.result()
        h.ready()


def test_work_after_the_next_answer(tmp_path):
    """``AfterNext``: its value comes back at once; its work runs after the next answer."""
    import functools

    from ecd_opt._helper import AfterNext

    flag = tmp_path / "done"
    with JobHelper(os.getpid) as h:
        assert h.submit(functools.partial(AfterNext, 5), flag.touch).result() == 5
        time.sleep(0.5)
        assert not flag.exists()
        assert h.submit(operator.add, 1, 1).result() == 2
        t0 = time.monotonic()
        while not flag.exists():
            assert time.monotonic() - t0 < 10
            time.sleep(0.02)


def test_log_records_come_back_to_this_process(caplog):
    with caplog.at_level(logging.INFO), JobHelper(os.getpid) as h:
        h.submit(logging.getLogger("ecd_opt.helper_test").warning, "built %d NLPs", 3).result()
    assert [(r.name, r.levelno, r.getMessage()) for r in caplog.records] == [
        ("ecd_opt.helper_test", logging.WARNING, "built 3 NLPs")]


def test_a_lost_helper_is_reported_and_close_does_not_hang():
    h = JobHelper(os.getpid)
    h.ready()
    os.kill(h._proc.pid, signal.SIGKILL)
    h._proc.join(10)
    p = h.submit(operator.add, 1, 1)
    with pytest.raises(HelperLost):
        p.result()
    t0 = time.monotonic()
    h.close()
    assert time.monotonic() - t0 < 5


def test_leaving_on_an_exception_stops_a_busy_helper_at_once():
    t0 = time.monotonic()
    with pytest.raises(KeyError), JobHelper(os.getpid) as h:
        h.submit(time.sleep, 60)
        raise KeyError("interrupted")
    assert time.monotonic() - t0 < 10
    assert not h._proc.is_alive()


def test_ctrl_c_is_left_to_the_parent():
    with JobHelper(os.getpid) as h:
        h.ready()
        os.kill(h._proc.pid, signal.SIGINT)
        assert h.submit(operator.mul, 6, 7).result() == 42


@pytest.mark.slow
def test_job_with_a_helper_gives_the_serial_answers_bit_for_bit(default_job, model, tmp_path):
    """The relaxed solve in the second process: the same optima, landscape and re-solves;
    the cycle figures drawn there are the serial ones."""
    cfg = Config()
    with JobHelper(_worker.helper_warm, cfg, True) as h:
        job = run_job(cfg, starts=2, model=model, helper=h)
        write_job_outputs(job, tmp_path / "h", model=model, helper=h)
    assert "without_ecd_wait_seconds" in job.stats
    for a, b in ((job.with_ecd, default_job.with_ecd),
                 (job.without_ecd, default_job.without_ecd)):
        assert a.success and b.success
        assert np.array_equal(a.z, b.z) and a.T == b.T and a.eta == b.eta
        assert [o.eta for o in a.local_optima] == [o.eta for o in b.local_optima]
    assert job.stats["cross_seed_rounds"] == default_job.stats["cross_seed_rounds"]
    write_job_outputs(default_job, tmp_path / "s", model=model)
    for name in ("joints.png", "path.png", "cycle.gif"):
        assert (tmp_path / "h" / name).read_bytes() == (tmp_path / "s" / name).read_bytes()


@pytest.mark.slow
def test_job_solves_here_when_the_helper_is_lost(default_job, model, caplog):
    h = JobHelper(os.getpid)
    h.ready()
    os.kill(h._proc.pid, signal.SIGKILL)
    h._proc.join(10)
    with caplog.at_level(logging.WARNING), h:
        job = run_job(Config(), starts=2, model=model, helper=h)
    assert any("solving without ECD in this process" in r.getMessage() for r in caplog.records)
    assert np.array_equal(job.without_ecd.z, default_job.without_ecd.z)
    assert job.without_ecd.eta == default_job.without_ecd.eta


def test_the_script_finds_its_command():
    from ecd_opt._console import command_of

    assert command_of(["-v", "solve", "--out", "x"]) == "solve"
    assert command_of(["-q"]) is None and command_of([]) is None


def test_the_script_closes_its_early_helper_on_bad_input(tmp_path):
    """``ecd-opt solve`` starts its helper before parsing: bad input still exits 2 at once,
    with the one-line error and nothing written."""
    import subprocess
    import sys

    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "ecd_opt", "solve", "--starts", "0"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        line for line in proc.stderr.strip().splitlines() if line.startswith("ecd-opt solve:")]
    assert len(proc.stderr.strip().splitlines()) == 1 and "--starts" in proc.stderr
    assert list(tmp_path.iterdir()) == []
    assert time.monotonic() - t0 < 60


def test_no_second_process_is_a_warning_and_none(monkeypatch, caplog):
    import ecd_opt.job as job

    def refuse() -> None:
        raise OSError("no processes here")

    monkeypatch.setattr(job, "JobHelper", refuse)
    monkeypatch.setattr(job, "helper_wanted", lambda n: True)
    with caplog.at_level(logging.WARNING), job.job_helper(Config()) as h:
        assert h is None
    assert any("no second process" in r.getMessage() for r in caplog.records)
