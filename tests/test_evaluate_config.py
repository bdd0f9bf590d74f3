"""Evaluator results, TOML config and trajectory files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from references import W_OUT_DEFAULT

from ecd_opt import Config, InputError, load_config
from ecd_opt.evaluate import Evaluator
from ecd_opt.fourier import BoundaryMap, FourierBasis
from ecd_opt.trajectory_file import parse_trajectory, read_trajectory


def test_default_evaluation(evaluator):
    res = evaluator.evaluate(evaluator.default_trajectory())
    assert res.boundary_residual < 1e-12
    assert res.quadrature["N_vs_2N"] < 1e-9  # docs/conventions.md 4: default N converged
    assert res.W_out == pytest.approx(W_OUT_DEFAULT)
    assert res.eta == pytest.approx(res.W_out / res.E_in)
    assert abs(res.work_net.sum()) < 1e-10 and abs(res.W_ext) < 1e-10
    assert res.E_in == pytest.approx(res.work_pos.sum())
    d = res.to_dict()
    for key in ("E1_avg", "E2_avg", "phi12_avg", "E_in", "W_out", "eta", "T"):
        assert key in d
    assert "eta" in res.summary()


def test_fine_grid_e_in_is_exact(model):
    """E_in from located zero crossings: grid-independent, equal to a Richardson-extrapolated
    piecewise-linear integral on 2^16 and 2^17 samples (an O(h^2) rule)."""
    from ecd_opt.quadrature import cycle_positive_integral

    cfg = Config()
    ev16 = Evaluator.from_config(cfg, model=model, fine_factor=8)
    ev64 = Evaluator.from_config(cfg, model=model, fine_factor=64)
    rng = np.random.default_rng(4)
    z, T = rng.uniform(-0.3, 0.3, 10), 1.5
    a, b = ev16.evaluate_free(z, T), ev64.evaluate_free(z, T)
    assert abs(a.E_in - b.E_in) / b.E_in < 1e-12
    assert a.E1_avg == b.E1_avg
    traj = ev16.trajectory(z, T)
    coarse, fine = (cycle_positive_integral(ev16.powers(traj, np.arange(M) * T / M)[0], T).sum()
                    for M in (1 << 16, 1 << 17))
    assert a.E_in == pytest.approx((4 * fine - coarse) / 3, rel=1e-9)


def test_default_n_meets_the_spec_on_random_task_trajectories(evaluator):
    rng = np.random.default_rng(9)
    for _ in range(10):
        res = evaluator.evaluate_free(rng.uniform(-0.5, 0.5, 10), rng.uniform(0.5, 5))
        assert res.quadrature["N_vs_2N"] < 1e-9


def test_harmonics_mismatch_is_an_error(evaluator):
    from ecd_opt.fourier import FourierTrajectory

    with pytest.raises(InputError, match="harmonics"):
        evaluator.evaluate(FourierTrajectory(a=np.zeros((2, 3)), b=np.zeros((2, 2)), T=1.0))


def test_config_defaults_and_round_trip(tmp_path):
    cfg = load_config(None)
    assert cfg == Config()
    path = tmp_path / "c.toml"
    path.write_text(
        '[arm]\nm1 = 2.0\n[task]\nA = [1.0, -0.5]\nforce = [0.0, -3.0]\n'
        '[fourier]\nharmonics = 3\n[quadrature]\npoints = 48\n'
        '[drive]\nmodel = "electrical"\nR = [1.0, 2.0]\nregen = 0.5\n'
    )
    cfg = load_config(path)
    assert cfg.arm.m1 == 2.0 and cfg.task.A == (1.0, -0.5) and cfg.fourier.harmonics == 3
    assert cfg.quadrature.points == 48 and cfg.drive.R == (1.0, 2.0)
    assert Config.from_dict(cfg.to_dict()) == cfg


@pytest.mark.parametrize(
    "text, match",
    [
        ("[arm]\nmass = 1\n", "unknown key.*mass"),
        ("[robot]\n", "unknown config table.*robot"),
        ("[arm\n", "not valid TOML"),
        ("[arm]\nm1 = -1\n", "arm.m1"),
        ("[task]\nA = [5.0, 0.0]\n", None),
        ("[fourier]\nharmonics = 1\n", "fourier.harmonics"),
        ("[quadrature]\npoints = 10\n", "quadrature.points"),
        ("[drive]\nregen = 2\n", "drive.regen"),
        ("[task]\nelbow = 2\n", "task.elbow"),
        ("arm = 3\n", "must be a table"),
    ],
)
def test_bad_config(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    if match is None:  # unreachable point: detected when the task is solved for joints
        cfg = load_config(path)
        with pytest.raises(InputError, match="task.A"):
            cfg.task.joint_endpoints(cfg.arm)
    else:
        with pytest.raises(InputError, match=match):
            load_config(path)


def test_missing_config():
    with pytest.raises(InputError, match="cannot be read"):
        load_config("/nonexistent/config.toml")


def test_trajectory_files(tmp_path):
    bmap = BoundaryMap(FourierBasis(4))
    qA, qB = np.array([0.0, 1.0]), np.array([0.5, 1.5])
    tr = parse_trajectory({"T": 2, "z": [0.0] * 10}, bmap, qA, qB)
    np.testing.assert_allclose(tr.evaluate([0.0])[0][:, 0], qA, atol=1e-14)
    tr2 = parse_trajectory({"T": 2, "a": tr.a.tolist(), "b": tr.b.tolist()}, bmap, qA, qB)
    np.testing.assert_array_equal(tr2.c, tr.c)
    p = tmp_path / "t.json"
    p.write_text(json.dumps({"T": 1.0, "z": [0.1] * 10}))
    assert read_trajectory(p, bmap, qA, qB).T == 1.0


@pytest.mark.parametrize(
    "data, match",
    [
        ({"T": 0, "z": [0] * 10}, "trajectory.T must be > 0"),
        ({"T": -1, "z": [0] * 10}, "trajectory.T"),
        ({"T": math.inf, "z": [0] * 10}, "trajectory.T"),
        ({"z": [0] * 10}, "trajectory.T .* missing"),
        ({"T": 1, "z": [0] * 9}, r"trajectory.z must have shape \(10,\)"),
        ({"T": 1, "z": [math.nan] * 10}, "finite"),
        ({"T": 1, "a": [[0] * 5] * 2}, "both a and b"),
        ({"T": 1, "a": [[0] * 4] * 2, "b": [[0] * 4] * 2}, "trajectory.a must have shape"),
        ({"T": 1, "z": [0] * 10, "a": [[0] * 5] * 2, "b": [[0] * 4] * 2}, "either z"),
        ({"T": 1, "q": 1}, "unknown trajectory key"),
        ([1, 2], "JSON object"),
    ],
)
def test_bad_trajectory(data, match):
    with pytest.raises(InputError, match=match):
        parse_trajectory(data, BoundaryMap(), np.zeros(2), np.ones(2))
