"""Execution backends: validation, order of results, seeds, the worker cache."""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt import _cache
from ecd_opt.config.core import Config
from ecd_opt.efficiency.problem import efficiency_key
from ecd_opt.errors import InputError
from ecd_opt.parallel import Backend, SerialExecutor, open_executor, run_tasks, task_seeds


def _square(x: int) -> int:
    return x * x


def _where(_: int) -> bool:
    from ecd_opt.parallel import in_worker

    return in_worker()


def _fail_on_three(x: int) -> int:
    if x == 3:
        raise ValueError("three")
    return x


def test_serial_executor_runs_at_submit_and_stores_exceptions():
    ex = SerialExecutor()
    assert ex.submit(_square, 4).result() == 16
    fut = ex.submit(_fail_on_three, 3)
    with pytest.raises(ValueError, match="three"):
        fut.result()
    ex.shutdown()
    with pytest.raises(RuntimeError):
        ex.submit(_square, 1)


@pytest.mark.parametrize("scheduler, workers, match", [
    ("threads", None, "--scheduler must be one of"),
    ("tcp://nohost", None, "tcp://HOST:PORT"),
    ("tcp://host:notaport", None, "tcp://HOST:PORT"),
    ("processes", 0, "--workers must be an integer in"),
    ("processes", -2, "--workers must be an integer in"),
    ("serial", 2, "--workers must be 1"),
])
def test_bad_backends_are_input_errors(scheduler, workers, match):
    with pytest.raises(InputError, match=match):
        Backend(scheduler, workers)


def test_unreachable_scheduler_is_an_input_error():
    pytest.importorskip("distributed")
    be = Backend("tcp://127.0.0.1:1")
    with pytest.raises(InputError, match="unreachable"):
        be.check_reachable()


def test_dask_without_the_extra_is_an_input_error(monkeypatch):
    import ecd_opt.parallel as par

    monkeypatch.setattr(par, "dask_available", lambda: False)
    with pytest.raises(InputError, match=r"ecd-opt\[dask\]"):
        Backend("local")


def test_processes_return_results_in_task_order():
    seen = []
    with open_executor("processes", 2) as ex:
        out = run_tasks(ex, _square, list(range(7)), on_result=lambda i, r: seen.append(i))
    assert out == [i * i for i in range(7)]
    assert sorted(seen) == list(range(7))
    with open_executor("processes", 1) as ex:
        assert run_tasks(ex, _where, [0]) == [True]
    with open_executor("serial") as ex:
        assert run_tasks(ex, _where, [0]) == [False]


def test_a_failing_task_raises_from_run_tasks():
    with open_executor("serial") as ex, pytest.raises(ValueError, match="three"):
        run_tasks(ex, _fail_on_three, [1, 2, 3, 4])


def test_task_seeds_are_spawned_children():
    s = task_seeds(5, 3)
    ref = [int(c.generate_state(1, np.uint64)[0]) for c in np.random.SeedSequence(5).spawn(3)]
    assert s == ref and len(set(s)) == 3
    assert task_seeds(5, 4)[:3] == s  # a child's seed does not depend on the task count


def test_worker_cache_builds_once_per_structural_key():
    _cache.clear_cache()
    built = []
    a = _cache.cached(("thing", 1), lambda: built.append(1) or object())
    b = _cache.cached(("thing", 1), lambda: built.append(1) or object())
    assert a is b and built == [1] and _cache.build_count("thing") == 1
    base = Config()
    other = Config.from_dict({"arm": {"m2": 3.0}, "task": {"force": [0.0, -9.0]}})
    assert efficiency_key(base) == efficiency_key(other)
    more = Config.from_dict({"fourier": {"harmonics": 5}})
    assert efficiency_key(base) != efficiency_key(more)
    _cache.clear_cache()
    assert _cache.build_count("thing") == 0
