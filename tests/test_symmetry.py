"""Time symmetry about t_b: detection, the even part, and the theorem that every joint's
average power vanishes on a time-symmetric cycle (so phi12_avg = 0 exactly).

References: the closed form of the even/odd split of a Fourier series about t_b (the
motion itself evaluated at t_b + s and t_b - s), and the theorem of
``ecd_opt.symmetry`` checked by the evaluator's fine-grid averages on random arms, forces,
springs and fractions t_b / T.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.evaluate import Evaluator
from ecd_opt.fourier import FourierTrajectory
from ecd_opt.symmetry import SYMMETRY_RTOL, symmetrized, time_symmetry

M = 4
#: |avg joint power| of a symmetric cycle, relative to the cycle's mean |tau dq|
POWER_RTOL = 1e-10


def _random_c(rng: np.random.Generator, joints: int = 2) -> np.ndarray:
    return rng.normal(0.0, 0.3, joints * (2 * M + 1))


@pytest.mark.parametrize("f", [0.5, 0.4, 0.73])
def test_the_even_part_is_symmetric_and_keeps_q_at_tb(f):
    rng = np.random.default_rng(1)
    c = _random_c(rng)
    s = symmetrized(c, M, f)
    T = 2.7
    traj = FourierTrajectory.from_coefficients(c, T)
    even = FourierTrajectory.from_coefficients(s, T)
    shifts = rng.uniform(0, T, 7)
    q_plus = even.evaluate(f * T + shifts)[0]
    q_minus = even.evaluate(f * T - shifts)[0]
    np.testing.assert_allclose(q_plus, q_minus, atol=1e-14)
    np.testing.assert_allclose(even.evaluate([f * T])[0], traj.evaluate([f * T])[0], atol=1e-14)
    assert time_symmetry(s, M, f).asymmetry < 1e-14
    assert time_symmetry(c, M, f).asymmetry > 0.1 and not time_symmetry(c, M, f).symmetric


def test_for_half_period_symmetry_means_no_sine_terms():
    c = np.zeros(2 * (2 * M + 1))
    c[[1, 2, 10, 12]] = [0.3, -0.1, 0.2, 0.05]  # cosines only
    assert time_symmetry(c, M, 0.5).asymmetry < 1e-15  # sin(j pi) rounds to 1e-16
    c[M + 2] = 1e-7  # a tiny sine term of joint 1
    ts = time_symmetry(c, M, 0.5)
    assert 0 < ts.asymmetry < SYMMETRY_RTOL and ts.symmetric
    c[M + 2] = 1e-3
    assert not time_symmetry(c, M, 0.5).symmetric


def test_bad_coefficients_name_the_field():
    with pytest.raises(InputError, match="c: 7 coefficients"):
        time_symmetry(np.zeros(7), M)


@pytest.mark.parametrize("seed,f", [(0, 0.5), (1, 0.4), (2, 0.5), (3, 0.65)])
def test_every_joint_power_averages_to_zero_on_a_symmetric_cycle(model, seed, f):
    """The theorem, on a random arm, force and fixed parallel spring."""
    rng = np.random.default_rng(seed)
    l1, l2 = rng.uniform(0.8, 1.5), rng.uniform(1.0, 1.6)  # A and B stay reachable
    cfg = Config.from_dict({
        "arm": {"m1": rng.uniform(0.5, 3), "m2": rng.uniform(0.5, 3), "I1": rng.uniform(0.05, 1),
                "I2": rng.uniform(0.05, 1), "l1": l1, "l2": l2, "lc1": 0.4 * l1,
                "lc2": 0.6 * l2, "H": l1 + l2},
        "task": {"tb_fraction": f, "force": [float(x) for x in rng.normal(0, 5, 2)]},
        "springs": {"stiffness": [3.0, 1.5], "rest": [0.2, -0.4]},
    })
    ev = Evaluator.from_config(cfg, model=model)
    c = _random_c(rng)
    T = float(rng.uniform(1.0, 4.0))
    sym = ev.evaluate(FourierTrajectory.from_coefficients(symmetrized(c, M, f), T))
    gen = ev.evaluate(FourierTrajectory.from_coefficients(c, T))
    scale = float(np.sum(sym.work_pos)) / T  # mean |tau dq| / 2, per joint summed
    assert scale > 0
    assert abs(sym.phi12_avg) <= POWER_RTOL * scale
    assert np.all(np.abs(np.asarray(sym.work_net)) / T <= POWER_RTOL * scale)
    assert abs(gen.phi12_avg) > 1e3 * POWER_RTOL * scale  # a general cycle is not so
