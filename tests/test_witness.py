"""Tests of the ``gamma_12`` witness (``docs/conventions.md`` section 6).

Reference: the closed form along ``q1 = q1_hold``, ``q2 = omega t``:
``avg(E2)/avg(E1) = [1/2 (m2 lc2^2 + I2) omega^2 + m2 g (H + l1 sin q1)]
/ [m1 g (H + lc1 sin q1)]`` (the energies of docs/conventions.md 2: ``K1 = 0``, the mean of
``sin(q1 + q2)`` over a turn vanishes).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt import ArmParams
from ecd_opt.errors import InputError
from ecd_opt.witness import gamma12_witness

CLOSED_TOL = 1e-12  # relative: graph vs closed form (trapezoid exact for a turn)


def closed_form(arm, omega, q1):
    num = 0.5 * (arm.m2 * arm.lc2**2 + arm.I2) * omega**2 + arm.m2 * arm.g * (
        arm.H + arm.l1 * np.sin(q1))
    return num / (arm.m1 * arm.g * (arm.H + arm.lc1 * np.sin(q1)))


def test_ratio_grows_without_bound_and_matches_closed_form(model):
    w = gamma12_witness(model=model)
    np.testing.assert_allclose(w.ratio, closed_form(ArmParams(), w.omega, -np.pi / 2),
                               rtol=CLOSED_TOL)
    assert w.unbounded and np.all(np.diff(w.ratio) > 0)
    assert w.ratio[-1] > 100
    big = gamma12_witness(omegas=[1e3, 1e4], model=model)
    assert big.ratio[1] > 1e6 and big.ratio[1] / big.ratio[0] > 99
    np.testing.assert_allclose(w.T, 2 * np.pi / w.omega)


def test_closed_form_at_random_parameters(model):
    rng = np.random.default_rng(0)
    for _ in range(4):
        l1, l2 = rng.uniform(0.5, 1.5, 2)
        arm = ArmParams(m1=rng.uniform(0.5, 2), m2=rng.uniform(0.5, 2), I1=rng.uniform(0.2, 2),
                        I2=rng.uniform(0.2, 2), l1=l1, l2=l2, lc1=0.4 * l1, lc2=0.6 * l2)
        q1, q20 = rng.uniform(-np.pi, np.pi, 2)
        om = np.sort(rng.uniform(0.5, 80, 5))
        w = gamma12_witness(arm, om, q1_hold=q1, q2_0=q20, points=7, model=model)
        np.testing.assert_allclose(w.ratio, closed_form(arm, om, q1), rtol=CLOSED_TOL)
        assert w.unbounded


def test_summary_dict_and_plot(model):
    import matplotlib

    matplotlib.use("Agg")
    w = gamma12_witness(model=model)
    d = w.to_dict()
    assert d["unbounded"] and len(d["ratio"]) == len(d["omega"])
    assert "without bound" in w.summary()
    ax = w.plot()
    assert len(ax.lines) == 1
    np.testing.assert_allclose(ax.lines[0].get_ydata(), w.ratio)


@pytest.mark.parametrize("kwargs, words", [
    ({"omegas": [1.0, 0.0]}, r"omegas\[1\]"),
    ({"omegas": [-2.0]}, r"omegas\[0\]"),
    ({"omegas": []}, "non-empty"),
    ({"points": 2}, "points"),
    ({"q1_hold": float("nan")}, "q1_hold"),
])
def test_bad_input(model, kwargs, words):
    with pytest.raises(InputError, match=words):
        gamma12_witness(model=model, **kwargs)
