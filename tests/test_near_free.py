"""Near-free motions: verified on the energy scale, reported as what they are.

Reference case (issue 28): the electrical drive ``R = 1``, ``k = 1``,
``gear = 1``, ``regen = 0`` with co-designed springs (``stiffness_max =
[20, 20]``, ``rest_range = [[-2, 2], [0, 3]]``) on the default task. Its
optimum below (``ecd-opt solve`` on that config, 256 nodes) needs ``E_in =
0.0162 J`` for ``W_out = 6 J``; the NLP's node ``eta`` is 1.5e-3 above the
fine grid's at any node count (a relative gap of a tiny ``E_in``), 4e-6 of
``W_out``. A long search (every seed, the landscape) found ``eta = 0.3883``
(verified before), ``0.8565`` (at ``T = T_max``) and this ``eta = 369``.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from references import GAMMA_21

from ecd_opt.config.core import Config
from ecd_opt.efficiency.landscape import LocalOptimum
from ecd_opt.efficiency.near_free import NEAR_FREE, bounding_losses, near_free
from ecd_opt.efficiency.result import EfficiencyResult
from ecd_opt.efficiency.verification import energy_gap, verify_solution
from ecd_opt.fourier import FourierTrajectory

ISSUE_28 = {"drive": {"model": "electrical", "R": 1.0, "k": 1.0, "gear": 1.0, "regen": 0.0},
            "springs": {"stiffness_max": [20.0, 20.0], "rest_range": [[-2.0, 2.0], [0.0, 3.0]]}}
#: the near-free optimum of ISSUE_28 (full coefficients, period, spring (k, k q0))
C = [-1.1115448079188182, -0.3822889813795912, -0.02352133299285217, -0.049351447578410576,
     -0.004089756925224333, 2.3911185531599225e-06, 1.2637478502008312e-05,
     -7.970395177063616e-07, -6.318739251014365e-06, 1.7122469474163113,
     -0.24680135288585425, 0.003343275616566609, 0.09445502587815548, 0.007552430769717293,
     1.9012007296270298e-05, -2.1318056232634283e-05, -6.337335765433007e-06,
     1.0659028116324321e-05]
T = 3.2764326306977907
SPRING = [7.002326680016141, 20.0, 3.499990382627533, 39.87432715406318]
ETA_NODES = 369.93073334276346  # the NLP's own figure at 256 nodes
#: the best eta a long search verified apart from the near-free optimum
ETA_LONG_SEARCH = 0.8565
#: what the job answered before the energy-scale check
ETA_WORSE_BASIN = 0.3883
RTOL = 1e-3


@pytest.fixture(scope="module")
def sprung(model):
    from ecd_opt.evaluate import Evaluator

    return Evaluator.from_config(Config.from_dict(ISSUE_28), model=model)


def test_energy_gap_is_the_relative_gap_for_eta_at_most_one():
    """Bit for bit below eta = 1 (the default job's numbers cannot move); / eta above."""
    for rel in (6.4e-3, 1.3e-3, 3.4e-4):
        for eta in (0.2, 0.5193501, 1.0):
            assert energy_gap(rel, eta) == rel
        assert energy_gap(rel, 369.0) == rel / 369.0
    assert np.isnan(energy_gap(float("nan"), 0.5))


def test_near_free_motion_is_verified_on_the_energy_scale_and_carries_the_note(sprung):
    traj = FourierTrajectory.from_coefficients(np.asarray(C), T)
    rep = verify_solution(sprung, traj, eta_nodes=ETA_NODES, ecd=True, phi_min=0.0,
                          gamma=GAMMA_21, eta_rtol=RTOL, spring=np.asarray(SPRING))
    e = rep.evaluation
    assert e.E_in == pytest.approx(0.016244, rel=1e-4) and e.W_out == pytest.approx(6.0)
    assert rep.eta_rel_diff > RTOL  # the relative check of a tiny E_in fails
    gap = abs(e.W_out / ETA_NODES - e.E_in) / e.W_out
    assert rep.energy_gap == pytest.approx(gap, rel=1e-9) and rep.energy_gap < 1e-5
    assert rep.passed, rep.failures
    assert not rep.resolved and rep.needs_refinement  # more nodes are still tried
    free = near_free(e.E_in, e.W_out, sprung.config.drive)
    assert free is not None and not free.eta_bounded and free.share < NEAR_FREE
    note = free.note()
    assert note.startswith("near-free motion: the optimum needs")
    assert "nothing in this drive bounds eta (unbounded" in note
    assert "copper loss and unregenerated power vanish" in note
    assert "drive.viscous" in note and "add friction" not in note


def test_what_bounds_eta_is_friction_not_copper_loss():
    cfg = Config.from_dict({"drive": {"model": "electrical", "R": 5.0, "viscous": [0.05, 0.0]}})
    assert bounding_losses(cfg.drive) == ("drive.viscous",)
    assert bounding_losses(Config.from_dict(ISSUE_28).drive) == ()
    free = near_free(0.01, 6.0, cfg.drive)
    assert free is not None and free.eta_bounded and free.eta == pytest.approx(600.0)
    assert "here eta is bounded by the joint friction (drive.viscous)" in free.note()
    assert near_free(NEAR_FREE * 6.0, 6.0, cfg.drive) is None  # the edge is not near-free
    assert near_free(-1e-3, 6.0, cfg.drive) is None
    assert free.to_dict()["bounded_by"] == ["drive.viscous"]


def _optimum(eta: float, T: float, verified: bool, failures: tuple[str, ...] = ()):
    return LocalOptimum(eta=eta, eta_nodes=eta, T=T, phi12_avg=0.0, E1_avg=1.0, E2_avg=1.0,
                        energy_ratio=1.0, count=1, elbow_flip=False, tau_peak=(0.0, 0.0),
                        verified=verified, starts=(0,), z=np.zeros(10), failures=failures)


def test_a_better_unverified_optimum_is_reported_beside_the_answer():
    """Never a worse basin as 'the optimum' while a better one is only unverified."""
    from ecd_opt.job import _notes

    optima = (_optimum(ETA_WORSE_BASIN, 6.24, True),
              _optimum(369.37, 3.28, False, ("eta_nodes_vs_fine",)))
    res = SimpleNamespace(success=True, eta=ETA_WORSE_BASIN, E_in=6.0 / ETA_WORSE_BASIN,
                          W_out=6.0, config=None, local_optima=optima, active={},
                          energy_ratio=1.25, verification=None)
    better = EfficiencyResult.better_unverified.fget(res)  # type: ignore[attr-defined]
    assert better is optima[1]
    res.better_unverified = better
    notes = _notes(None, 2.0, res, SimpleNamespace(success=False, E_in=np.nan, W_out=6.0))
    assert any(n.startswith("with ECD: a better optimum did not verify: eta = 369.37")
               and "eta_nodes_vs_fine" in n and "best verified one, eta = 0.3883" in n
               for n in notes), notes
    tie = SimpleNamespace(eta=0.5, config=None,
                          local_optima=(_optimum(0.5 * (1 + 0.5 * RTOL), 3.0, False),))
    assert EfficiencyResult.better_unverified.fget(tie) is None  # type: ignore[attr-defined]


@pytest.mark.slow
def test_issue_28_answer_is_the_near_free_optimum_reported_as_such(model):
    """The job's answer is at least the best verifiable eta of a long search, never the
    worse basin 0.3883, and says that it is near-free and unbounded."""
    from ecd_opt.job import run_job

    job = run_job(Config.from_dict(ISSUE_28), model=model)
    a = job.with_ecd
    assert a.success and a.eta >= ETA_LONG_SEARCH
    assert abs(a.eta - ETA_WORSE_BASIN) > 1e-2
    assert a.better_unverified is None
    free = job.near_free
    assert free is not None and not free.eta_bounded
    assert any(n.startswith("near-free motion") for n in job.notes)
    assert job.to_dict()["near_free"]["eta_bounded"] is False
    assert a.E_in > 0.0


def test_lossless_drive_with_springs_never_gives_a_negative_energy(model):
    """E_in >= oint P dt >= 0 for regen <= 1: no drive the config accepts goes negative."""
    from ecd_opt.evaluate import Evaluator

    rng = np.random.default_rng(3)
    spring = {"stiffness": [7.0, 20.0], "rest": [0.5, 2.0]}
    for drive in ({}, {"model": "electrical", "R": 1e-6, "regen": 0.9}):
        ev = Evaluator.from_config(Config.from_dict({"drive": drive, "springs": spring}),
                                   model=model)
        for _ in range(5):
            e = ev.evaluate(ev.trajectory(rng.uniform(-0.2, 0.2, 10), rng.uniform(1.0, 5.0)))
            assert e.E_in >= 0.0 and e.eta > 0.0
