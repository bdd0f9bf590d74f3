"""The screen's staging and stagnation stop, the further search where starts disagree, and
the certainty statement of a solve (issue 28).

References: the rule of the screen's stages read off the coefficient layout
(:meth:`BoundaryMap.free_harmonics`: 3 harmonics have 4 of 7 searched
coordinates in the highest harmonic, 4 harmonics 4 of 11); the hit rates of
``benchmarks/bench_global_round2.py`` (reference ``eta`` of its long search,
cached in ``benchmarks/global_reference_round2.json``): ``lowm-R0.1`` 0.10527,
``far-gearing`` 0.149818, both missed by the default before (0 of 5 and 3 of
5 seeds of the pair; the solve with ECD alone of ``lowm-R0.1``: 1 of 8).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from ecd_opt.batch import SCREEN_OUTPUTS
from ecd_opt.config.core import Config
from ecd_opt.efficiency.certainty import Certainty, assess, carried
from ecd_opt.efficiency.landscape import Entry, LocalOptimum
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.screen import (
    EXTEND_FACTOR,
    STALL_GENERATIONS,
    Effort,
    ScreenBounds,
    screen,
    stages,
)
from ecd_opt.efficiency.second_search import disagree
from ecd_opt.efficiency.tolerance import EtaTolerance
from ecd_opt.errors import ConvergenceWarning
from ecd_opt.fourier import BoundaryMap, FourierBasis
from ecd_opt.result import StartRecord
from ecd_opt.status import SolveStatus

GAMMA_21 = 1.64 / 0.75  # docs/conventions.md: E1/E2 at the hanging point
TOL = EtaTolerance(rtol=1e-3, eta_rtol=1e-3, tol=1e-8)  # solve.eta_rtol + a tight Ipopt tol
HIT_RTOL = 1e-3  # a hit: within 1e-3 relative of the reference (the suites' rule)
LOWM_R01_ETA = 0.10527  # bench_global_round2.py: long-search reference of lowm-R0.1
FAR_GEARING_ETA = 0.149818  # bench_global_round2.py: reference of far-gearing (with ECD)
FAR = {"A": [1.6, -0.5], "B": [-1.2, 0.9]}


def _order(m: int) -> np.ndarray:
    return np.r_[BoundaryMap(FourierBasis(m)).free_harmonics(), 0]


# -- staging and stagnation ----------------------------------------------------------------------

def test_four_harmonics_keep_the_lower_harmonic_stage_three_do_not():
    four = stages(_order(4), 6000)
    assert four.low.size == 7 and four.effort == Effort.fixed(6000)  # 6 coefficients and T
    assert np.all(_order(4)[four.low] < 4)
    three = stages(_order(3), 6000)
    assert three.low.size == 0  # the top harmonic holds 4 of 7: one stage
    assert three.effort == Effort(6000, EXTEND_FACTOR * 6000)
    only_top = stages(np.array([5, 5, 5, 5]), 600)  # a continuation's single new harmonic
    assert only_top.low.size == 0 and only_top.effort == Effort.fixed(600)
    half = stages(np.array([5, 5, 6, 6]), 600)  # the top holds half: two stages
    assert half.low.tolist() == [0, 1]


def test_stagnation_stop_waits_for_the_floor_and_a_stall():
    e = Effort(least=1000, most=5000)
    flat = [1.0] * (STALL_GENERATIONS + 1)
    assert not e.stalled(flat, pop=10)  # 120 evaluations: below the floor
    assert e.stalled(flat, pop=100)  # 1200: past it, no progress in 10 generations
    improving = list(np.linspace(2.0, 1.0, STALL_GENERATIONS + 1))
    assert not e.stalled(improving, pop=100)
    assert not Effort.fixed(1000).stalled(flat, pop=100)  # a fixed count never stops early


class _Bowl:
    """Fake screen evaluator: ``E_in`` a bowl at ``z*`` (large highest-harmonic entries)."""

    def __init__(self, zstar: np.ndarray, T: float) -> None:
        self.zstar, self.T, self.rows = zstar, T, 0

    def evaluate(self, X: np.ndarray, par: np.ndarray) -> np.ndarray:
        self.rows += X.shape[0]
        d = np.sum((X[:, :-1] - self.zstar) ** 2, axis=1) + np.log(X[:, -1] / self.T) ** 2
        fig = np.zeros((X.shape[0], len(SCREEN_OUTPUTS)))
        fig[:, 0] = 1.0 + 50.0 * d  # E_in [J]; W_out = 1
        fig[:, 2] = fig[:, 3] = 1.0
        return fig


def test_three_harmonic_screen_is_one_stage_that_stops_on_stagnation():
    order = _order(3)
    zstar = np.where(order[:-1] == 3, 1.3, 0.2)  # the best basin: large top harmonic
    ev = _Bowl(zstar, 3.0)
    lo, hi = np.r_[np.full(6, -1.5), 0.5], np.r_[np.full(6, 1.5), 10.0]
    b = ScreenBounds(W_out=1.0, ecd=False, phi_min=0.0, gamma=1.0,
                     tau_max=np.full(2, np.inf), speed_max=np.full(2, np.inf),
                     q_lo=np.full(2, -np.inf), q_hi=np.full(2, np.inf))
    starts, rep = screen(ev, np.zeros(1), lo, hi, b, method="de", budget=6000, count=2, seed=0,
                         order=order)
    assert rep.evaluations == ev.rows
    assert 6000 <= rep.evaluations < EXTEND_FACTOR * 6000  # stopped on stagnation
    z, T = starts[0]
    assert np.max(np.abs(z - zstar)) < 0.02 and abs(T / 3.0 - 1.0) < 0.01


# -- disagreement and certainty ------------------------------------------------------------------

def _opt(eta: float, starts: tuple[int, ...], T: float = 2.0, verified: bool = True
         ) -> LocalOptimum:
    return LocalOptimum(eta=eta, eta_nodes=eta, T=T, phi12_avg=0.1, E1_avg=1.0, E2_avg=1.0,
                        energy_ratio=1.0, count=len(starts), elbow_flip=False,
                        tau_peak=(1.0, 1.0), verified=verified, starts=starts,
                        z=np.full(2, T))


def _records(origins: list[str]) -> list[StartRecord]:
    return [StartRecord(index=k, success=True, status=SolveStatus.SOLVED, message="ok", T=2.0,
                        iterations=10, seconds=0.1, origin=o) for k, o in enumerate(origins)]


def test_starts_disagree_only_on_basins_that_are_not_tied():
    rec = _records(["screen", "screen", "local", "local"])
    tied = [Entry(0, None, _opt(0.5, (0, 2))), Entry(1, None, _opt(0.5 * (1 - 1e-5), (1, 3)))]
    assert not disagree(tied, rec, TOL)  # type: ignore[arg-type]
    apart = [Entry(0, None, _opt(0.5, (0, 1))), Entry(2, None, _opt(0.45, (2, 3), T=3.0))]
    assert disagree(apart, rec, TOL)  # type: ignore[arg-type]
    alone = [Entry(0, None, _opt(0.5, (0, 1, 2, 3)))]
    assert not disagree(alone, rec, TOL)  # type: ignore[arg-type]


def test_certainty_levels_and_statement():
    rec = _records(["screen"] * 4 + ["local"] * 2)
    sure = assess([_opt(0.5, (0, 1, 2)), _opt(0.3, (3, 4, 5), T=3.0)], rec, TOL)
    assert sure == Certainty("high", 3, 6, pytest.approx(0.4), 0, 1, None)
    assert sure.statement() == ("certainty high: best basin reached by 3 of 6 converged starts; "
                                "runner-up 40.00% below")
    # one start in the best basin, a runner-up within 5%: low
    lone = assess([_opt(0.5, (0,)), _opt(0.49, (1, 2, 3, 4, 5), T=3.0)], rec, TOL)
    assert lone.level == "low" and lone.close == 1
    assert "runner-up 2.00% below (1 within 5%)" in lone.statement()
    # a tie counts as the same answer: its starts count, it does not compete
    tie = assess([_opt(0.5, (0,)), _opt(0.5 * (1 - 1e-5), (1, 2), T=3.0)], rec, TOL)
    assert tie.level == "high" and tie.best_count == 3 and tie.runner_up_gap is None
    more = _records(["screen"] * 4 + ["local"] * 2 + ["screen_reserve", "second_screen"])
    found = assess([_opt(0.5, (7,)), _opt(0.45, (0, 1, 2, 3, 4, 5), T=3.0)], more, TOL, 1)
    assert found.level == "low" and found.second_screen == "better" and found.screens == 2
    assert "1 more screen found it (the first missed it)" in found.statement()
    again = assess([_opt(0.5, (0, 7)), _opt(0.45, (1, 2, 3, 4, 5, 6), T=3.0)], more, TOL, 2)
    assert again.level == "medium" and again.second_screen == "confirmed"  # rugged: not high
    assert "2 more screens reached it again" in again.statement()
    assert assess([_opt(0.5, (0,), verified=False)], rec, TOL).level == "low"
    d = again.to_dict()
    assert d["level"] == "medium" and d["statement"] == again.statement()


def test_certainty_carried_over_cross_seeding():
    old = Certainty("high", 3, 6, 0.4, 0, 1, None)
    moved = carried(old, None, tied=False)
    assert moved is not None and moved.level == "medium" and moved.cross_seeded
    assert moved.statement().endswith("(cross-seeding)")
    kept = carried(old, None, tied=True)
    assert kept is not None and kept.level == "high"
    assert carried(None, old, tied=False) is old


def test_result_reports_its_certainty_in_the_summary_and_json(model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        r = EfficiencyProblem.build(Config(), model=model).solve(GAMMA_21, starts=2,
                                                                  screen="none")
    assert r.certainty is not None and r.certainty.screens == 1
    assert r.certainty.converged == r.stats["converged"]
    assert r.certainty.statement() in r.landscape_line()
    assert r.certainty.statement() in r.summary()
    d = r.to_dict()
    assert d["certainty"]["statement"] == r.certainty.statement()
    assert d["certainty"]["level"] in ("low", "medium", "high")


# -- hit rates (the long suite) ------------------------------------------------------------------

def _suite_config(tables: dict, seed: int) -> Config:
    return Config.from_dict({**tables, "solve": {"gamma": GAMMA_21, "seed": seed}})


@pytest.mark.slow  # 5 solves of a 3-harmonic problem (about a minute)
def test_three_harmonics_across_the_workspace_hit_on_most_seeds(model):
    # the solve with ECD alone (no cross-seeding): 4 of 5 (1 of 5 before this round)
    tables = {"efficiency": {"model": "electrical", "R": 0.1, "k": 1.0, "gear": 1.0,
                             "regen": 0.5}, "fourier": {"harmonics": 3}, "task": FAR}
    prob = EfficiencyProblem.build(_suite_config(tables, 0), model=model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        etas = [prob.solve(GAMMA_21, config=_suite_config(tables, s)).eta for s in range(5)]
    assert sum(e >= LOWM_R01_ETA * (1 - HIT_RTOL) for e in etas) >= 4, etas


@pytest.mark.slow  # two solves with further searches (about 30 s)
def test_seeds_that_disagreed_reach_the_best_and_say_how(model):
    tables = {"efficiency": {"model": "electrical"}, "task": FAR}
    prob = EfficiencyProblem.build(_suite_config(tables, 0), model=model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        r = prob.solve(GAMMA_21, config=_suite_config(tables, 2))  # missed before (0.14583)
    assert r.eta >= FAR_GEARING_ETA * (1 - HIT_RTOL)
    assert r.certainty is not None and r.certainty.screens >= 2
    assert r.certainty.second_screen == "better" and r.certainty.level == "low"
    assert {"screen_reserve", "second_screen"} <= {s.origin for s in r.starts}
