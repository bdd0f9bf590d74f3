"""More than four harmonics on a chain: the harmonic continuation from the 4-harmonic optimum.

References: a motion padded with zero higher harmonics is the same motion (its angles at any
time, to rounding); the continuation never loses against the optimum it starts from (the
padded optimum is feasible and held when nothing verifies better), every level verified on
the fine grid; free postures reach A and B at rest (forward kinematics).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.starts import pad_harmonics
from ecd_opt.evaluate import Evaluator
from ecd_opt.job import run_job
from ecd_opt.task import chain_tip

#: the padded motion against the lower one [rad]
PAD_ATOL = 1e-12
#: tip miss [m] of an optimum's postures at A and B
TIP_ATOL = 1e-8

LINKS = [{"m": 1.0, "I": 0.1, "l": 0.6, "lc": 0.3}, {"m": 1.2, "I": 0.1, "l": 0.7, "lc": 0.3},
         {"m": 0.5, "I": 0.05, "l": 0.4, "lc": 0.2}]
TASK = {"A": [1.0, -0.8], "B": [1.0, 0.4], "phi_A": -1.0, "phi_B": 0.5, "force": [0.0, -5.0]}
DRIVE = {"model": "electrical", "regen": 0.3}


def chain(harmonics, task=TASK, **fourier):
    return Config.from_dict({"arm": {"links": LINKS}, "task": task, "drive": DRIVE,
                             "fourier": {"harmonics": harmonics, **fourier},
                             "solve": {"screen": "none", "starts": 1, "gamma": 3.0}})


def test_a_chain_motion_padded_with_harmonics_is_the_same_motion():
    low, high = Evaluator.from_config(chain(4)), Evaluator.from_config(chain(7))
    rng = np.random.default_rng(7)
    traj = low.trajectory(rng.uniform(-0.2, 0.2, low.averages.bmap.n_free), 1.6)
    z = pad_harmonics(traj.c, high.averages.bmap, low.qA, low.qB)
    padded = high.trajectory(z, 1.6)
    t = np.linspace(0.0, 1.6, 97)
    for a, b in zip(traj.evaluate(t), padded.evaluate(t)):
        np.testing.assert_allclose(b, a, rtol=0, atol=PAD_ATOL)


@pytest.mark.slow
def test_three_links_with_six_harmonics_never_lose_against_four():
    r4 = EfficiencyProblem.build(chain(4)).solve(3.0)
    r6 = EfficiencyProblem.build(chain(6)).solve(3.0)
    assert r4.success and r6.success and r6.verification.passed, r6.summary()
    assert r6.harmonics == 6 and r6.stats["continued_from"]["harmonics"] == 4
    assert r6.stats["continued_from"]["eta"] == pytest.approx(r4.eta, rel=1e-12)
    assert r6.eta >= r4.eta * (1 - r6.config.solve.eta_rtol)


@pytest.mark.slow
def test_free_postures_continue_on_the_lower_optimum_s_postures():
    free = {k: TASK[k] for k in ("A", "B", "force")}
    r4 = EfficiencyProblem.build(chain(4, free)).solve(3.0)
    r6 = EfficiencyProblem.build(chain(6, free)).solve(3.0)
    assert r4.success and r6.success and r6.verification.passed, r6.summary()
    assert r6.stats["continued_from"]["harmonics"] == 4
    assert r6.eta >= r4.eta * (1 - r6.config.solve.eta_rtol)
    q, dq, _ = r6.trajectory.evaluate([0.0, r6.config.task.tb_fraction * r6.T])
    lengths = [x["l"] for x in LINKS]
    np.testing.assert_allclose(chain_tip(q[:, 0], lengths), TASK["A"], atol=TIP_ATOL)
    np.testing.assert_allclose(chain_tip(q[:, 1], lengths), TASK["B"], atol=TIP_ATOL)
    assert np.max(np.abs(dq)) < 1e-10


@pytest.mark.slow
def test_auto_harmonics_of_a_chain_climb_the_ladder():
    res = run_job(chain("auto", max_harmonics=6), periods=0)
    h = res.harmonics
    assert res.success and h is not None
    assert [lv.harmonics for lv in h.levels] == [4, 6]
    assert all(len(lv.tau_peak) == 3 for lv in h.levels)
    etas = [lv.eta for lv in h.levels]
    assert etas[1] >= etas[0] * (1 - res.config.solve.eta_rtol)
    assert len(h.table()[1].split()) == 3 + 3 + 1  # m, N, eta, three peaks, the share
