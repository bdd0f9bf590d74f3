"""The main job gives the stored golden results bit for bit (``tests/golden.py``).

The values were written by the code before the efficiency solve became
named stages; any restructuring must leave them unchanged. On a machine or
library version other than the stored one the comparison is relative, at
``golden.OTHER_ENV_RTOL`` (the last bits depend on the CPU's kernels).
"""

from __future__ import annotations

import json
import math

import golden
import pytest


@pytest.fixture(scope="module")
def stored():
    return json.loads(golden.GOLDEN.read_text())


def _compare(new, old, where, exact):
    if isinstance(old, dict):
        assert set(new) == set(old), where
        for k in old:
            _compare(new[k], old[k], f"{where}.{k}", exact)
    elif isinstance(old, list):
        assert len(new) == len(old), where
        for i, (a, b) in enumerate(zip(new, old)):
            _compare(a, b, f"{where}[{i}]", exact)
    elif isinstance(old, str):
        a, b = float.fromhex(new), float.fromhex(old)
        if exact:
            assert new == old, f"{where}: {a!r} != stored {b!r}"
        else:
            assert math.isclose(a, b, rel_tol=golden.OTHER_ENV_RTOL, abs_tol=1e-12), where
    else:
        assert new == old, where


def _exact(stored):
    return stored["environment"] == golden.environment()


def test_default_job_is_bit_for_bit(stored, default_job):
    new = {"gamma": golden._hex(default_job.gamma),
           "with_ecd": golden._optimum(default_job.with_ecd),
           "without_ecd": golden._optimum(default_job.without_ecd)}
    _compare(new, stored["cases"]["default"], "default", _exact(stored))


@pytest.mark.parametrize("name", ["electrical", "springs"])
def test_drive_and_spring_jobs_are_bit_for_bit(stored, name):
    _compare(golden.job_case(golden.CASES[name]), stored["cases"][name], name, _exact(stored))


def test_sweep_is_bit_for_bit(stored):
    _compare(golden.sweep_case(), stored["cases"]["sweep"], "sweep", _exact(stored))
