"""Evaluating a chain's motion: the averages per link and interface, the efficiency, and the
two-link numbers through the chain path.

References: the identity avg phi_{i,i+1} = -avg sum_{k<=i} tau_k q_k' (the joints' net work
per cycle); W_out = -F . (B - A) of the task; the boundary conditions; the two-link
evaluator on the same motion (to 1e-12).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.config.core import Config
from ecd_opt.evaluate import Evaluator
from ecd_opt.model import build_chain_model

LINKS = [{"m": 1.0, "I": 0.1, "l": 0.6, "lc": 0.3}, {"m": 1.2, "I": 0.1, "l": 0.7, "lc": 0.3},
         {"m": 0.5, "I": 0.05, "l": 0.4, "lc": 0.2}]
TASK = {"A": [1.0, -0.8], "B": [1.0, 0.4], "phi_A": -1.0, "phi_B": 0.5}


@pytest.fixture(scope="module")
def chain_config():
    return Config.from_dict({"arm": {"links": LINKS}, "task": TASK,
                             "drive": {"model": "electrical", "viscous": [0.05, 0.0, 0.02]}})


@pytest.fixture(scope="module")
def chain_evaluator(chain_config):
    return Evaluator.from_config(chain_config)


def test_chain_averages_identities(chain_evaluator, chain_config):
    ev = chain_evaluator
    rng = np.random.default_rng(1)
    z = rng.normal(0, 0.1, ev.averages.bmap.n_free)
    res = ev.evaluate_free(z, 2.5)
    assert res.n_links == 3 and res.E_avg.shape == (3,) and res.phi_avg.shape == (2,)
    assert res.E1_avg == res.E_avg[0] and res.phi12_avg == res.phi_avg[0]
    joint = np.asarray(res.work_net) / res.T
    np.testing.assert_allclose(res.phi_avg, -np.cumsum(joint)[:-1],
                               atol=1e-10 * np.abs(joint).max())
    assert res.boundary_residual < 1e-12
    task = chain_config.task
    assert res.W_out == pytest.approx(-np.dot(task.force, np.subtract(task.B, task.A)),
                                      rel=1e-12)
    assert res.eta == pytest.approx(res.W_out / res.E_in, rel=1e-12)
    assert res.quadrature["N_vs_2N"] < 1e-6
    assert res.trajectory.joints == 3


def test_two_links_through_the_chain_model_equal_the_two_link_evaluator(evaluator):
    chain = Evaluator.from_config(evaluator.config, model=build_chain_model(2))
    z = np.array([0.05, 0.0, 0.02, 0.0, 0.01, -0.03, 0.0, 0.0, 0.01, 0.0])
    a, b = evaluator.evaluate_free(z, 2.0), chain.evaluate_free(z, 2.0)
    for k in ("E1_avg", "E2_avg", "phi12_avg", "E_in", "eta", "W_out"):
        assert getattr(b, k) == pytest.approx(getattr(a, k), rel=1e-12, abs=1e-13)
    np.testing.assert_allclose(b.E_avg, a.E_avg, rtol=1e-12)
