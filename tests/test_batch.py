"""Batch evaluator: against the foundation's Function, single-sample evaluation,
a hand-typed closed-form reference, and compiled vs virtual machine."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from ecd_opt import batch as batch_mod
from ecd_opt.averages import AVERAGE_NAMES
from ecd_opt.batch import BATCH_OUTPUTS, BatchEvaluator, find_compiler
from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.fourier import FourierTrajectory

#: relative agreement of two evaluations of the same graph (JIT vs VM, FMA contraction)
TOL_SAME_GRAPH = 1e-12
#: relative agreement with the foundation's of_free Function (same sums, other order)
TOL_FOUNDATION = 1e-12
#: relative agreement with the hand-typed closed-form dynamics (hand forms)
TOL_CLOSED_FORM = 1e-10
#: relative agreement with the single-sample Evaluator
TOL_SINGLE = 1e-10
#: N = 64 vs N = 128, relative to the largest |phi12_avg| (measured 6e-12 on 200k samples)
TOL_CONVERGED = 1e-10


def _samples(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.5, 0.5, (n, 10)), rng.uniform(0.5, 5.0, n)])


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


@pytest.fixture(scope="module")
def compiled(model):
    return BatchEvaluator.from_config(model=model, chunk=1024)


@pytest.fixture(scope="module")
def vm(model):
    return BatchEvaluator.from_config(model=model, chunk=1024, compile=False)


def closed_form_averages(X: np.ndarray, cfg: Config, evaluator) -> np.ndarray:
    """phi12_avg, E1_avg, E2_avg from the textbook M, C, G of a two-link arm (numpy)."""
    a, av = cfg.arm, evaluator.averages
    qA, qB = evaluator.qA, evaluator.qB
    c = av.bmap.coefficients(X[:, :-1], qA, qB)  # (n, 18)
    T = X[:, -1:]
    w = 2 * np.pi / T
    _, B0, B1, B2 = av.basis.nodes(av.points)
    nj = av.basis.n_joint
    q1, q2 = c[:, :nj] @ B0.T, c[:, nj:] @ B0.T
    d1, d2 = w * (c[:, :nj] @ B1.T), w * (c[:, nj:] @ B1.T)
    a1, a2 = w**2 * (c[:, :nj] @ B2.T), w**2 * (c[:, nj:] @ B2.T)
    Fx, Fy = cfg.task.force
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    c12, s12 = np.cos(q1 + q2), np.sin(q1 + q2)
    k1 = a.m1 * a.lc1**2 + a.I1
    M22 = a.m2 * a.lc2**2 + a.I2
    M12 = M22 + a.m2 * a.l1 * a.lc2 * c2
    M11 = k1 + a.m2 * (a.l1**2 + a.lc2**2) + a.I2 + 2 * a.m2 * a.l1 * a.lc2 * c2
    h = a.m2 * a.l1 * a.lc2 * s2
    G1 = (a.m1 * a.lc1 + a.m2 * a.l1) * a.g * c1 + a.m2 * a.g * a.lc2 * c12
    JtF1 = Fx * (-a.l1 * s1 - a.l2 * s12) + Fy * (a.l1 * c1 + a.l2 * c12)
    tau1 = M11 * a1 + M12 * a2 - h * (2 * d1 * d2 + d2 * d2) + G1 - JtF1
    E1 = 0.5 * k1 * d1**2 + a.m1 * a.g * (a.H + a.lc1 * s1)
    E2 = (0.5 * ((M11 - k1) * d1**2 + 2 * M12 * d1 * d2 + M22 * d2**2)
          + a.m2 * a.g * (a.H + a.l1 * s1 + a.lc2 * s12))
    # phi12 = dE1/dt - tau1 dq1; dE1/dt averages to ~0 (spectral), kept as in the model
    dE1 = k1 * d1 * a1 + a.m1 * a.g * a.lc1 * c1 * d1
    return np.column_stack([(dE1 - tau1 * d1).mean(1), E1.mean(1), E2.mean(1)])


@pytest.mark.slow
def test_compiler_is_used_when_present(compiled, vm):
    assert compiled.compiled == (find_compiler() is not None)
    assert not vm.compiled
    assert compiled.n_features == 11
    assert compiled.feature_names[-1] == "T"
    assert compiled.feature_names[:5] == ("a12", "a13", "a14", "b13", "b14")


def test_compiled_and_virtual_machine_agree(compiled, vm):
    X = _samples(2500, seed=1)  # 2500 = 2 full chunks of 1024 + a partial one
    a = compiled.evaluate_array(X)
    b = vm.evaluate_array(X)
    assert _rel(a, b) < TOL_SAME_GRAPH


def test_matches_foundation_function(vm, evaluator):
    X = _samples(300, seed=2)
    av = evaluator.averages
    cfg = Config()
    qAB = np.concatenate([evaluator.qA, evaluator.qB])
    f = av.of_free.map(X.shape[0])
    outs = f(X[:, :-1].T, X[:, -1:].T, qAB, np.asarray(cfg.task.force), cfg.arm.to_vector(),
             cfg.drive.to_vector())
    ref = np.column_stack([np.asarray(outs[AVERAGE_NAMES.index(k)]).ravel()
                           for k in BATCH_OUTPUTS])
    assert _rel(vm.evaluate_array(X), ref) < TOL_FOUNDATION


def test_matches_closed_form_dynamics(compiled, evaluator):
    X = _samples(400, seed=3)
    ref = closed_form_averages(X, Config(), evaluator)
    assert _rel(compiled.evaluate_array(X), ref) < TOL_CLOSED_FORM


def test_random_subset_agrees_with_single_sample_evaluation(compiled, evaluator):
    X = _samples(5000, seed=4)
    res = compiled.evaluate(X)
    idx = np.random.default_rng(5).choice(X.shape[0], 15, replace=False)
    bmap = evaluator.averages.bmap
    for i in idx:
        traj = FourierTrajectory.from_free(bmap, X[i, :-1], X[i, -1], evaluator.qA, evaluator.qB)
        one = evaluator.evaluate(traj)
        assert (one.phi12_avg > 0) == (res.labels[i] == 1)
        assert abs(one.phi12_avg - res.phi12_avg[i]) <= TOL_SINGLE * max(1, abs(one.phi12_avg))
        assert abs(one.E1_avg - res.E1_avg[i]) <= TOL_SINGLE * abs(one.E1_avg)
        assert abs(one.E2_avg - res.E2_avg[i]) <= TOL_SINGLE * abs(one.E2_avg)


def test_chunk_size_does_not_change_bytes(vm, model):
    X = _samples(700, seed=6)
    other = BatchEvaluator.from_config(model=model, chunk=256, compile=False)
    assert vm.evaluate_array(X).tobytes() == other.evaluate_array(X).tobytes()


def test_labels_are_sign_of_phi12(vm):
    res = vm.evaluate(_samples(200, seed=7))
    assert set(np.unique(res.labels)) <= {-1, 1}
    assert np.array_equal(res.labels == 1, res.phi12_avg > 0)


def test_empty_batch(vm):
    assert vm.evaluate_array(np.empty((0, 11))).shape == (0, 3)


@pytest.mark.parametrize("bad, match", [
    (np.zeros((5, 10)), "shape"),
    (np.full((5, 11), np.nan), "finite"),
    (np.column_stack([np.zeros((3, 10)), [1.0, 0.0, 2.0]]), "T"),
])
def test_bad_input(vm, bad, match):
    with pytest.raises(InputError, match=match):
        vm.evaluate(bad)


def test_bad_chunk(model):
    with pytest.raises(InputError, match="classify.chunk"):
        BatchEvaluator.from_config(model=model, chunk=10)


def test_falls_back_to_vm_without_compiler(model, monkeypatch, caplog):
    monkeypatch.setattr(batch_mod, "find_compiler", lambda: None)
    with caplog.at_level(logging.WARNING, logger="ecd_opt.batch"):
        ev = BatchEvaluator.from_config(model=model, chunk=256)
    assert not ev.compiled
    assert any("virtual machine" in r.getMessage() for r in caplog.records)


def test_falls_back_to_vm_when_compilation_fails(model, monkeypatch, caplog):
    monkeypatch.setattr(batch_mod, "find_compiler", lambda: "/nonexistent/cc")
    with caplog.at_level(logging.WARNING, logger="ecd_opt.batch"):
        ev = BatchEvaluator.from_config(model=model, chunk=256)
    assert not ev.compiled
    assert any("JIT compilation failed" in r.getMessage() for r in caplog.records)
    X = _samples(10, seed=8)
    assert np.all(np.isfinite(ev.evaluate_array(X)))


def test_labels_are_converged_in_N(vm, model):
    """N = 64 vs 2N: the averages agree far below the smallest |phi12_avg| (no sign flips)."""
    import dataclasses

    from ecd_opt.config.core import QuadratureSettings

    cfg = dataclasses.replace(Config(), quadrature=QuadratureSettings(128))
    fine = BatchEvaluator.from_config(cfg, model=model, chunk=1024, compile=False)
    X = _samples(3000, seed=9)
    a, b = vm.evaluate(X), fine.evaluate(X)
    gap = np.abs(a.phi12_avg - b.phi12_avg)
    assert gap.max() < TOL_CONVERGED * np.abs(b.phi12_avg).max()
    assert np.all(gap < np.abs(b.phi12_avg))
    assert np.array_equal(a.labels, b.labels)


def test_compiled_library_keeps_subnormal_arithmetic(compiled):
    """The JIT flags must not switch the process to flush-to-zero (as -ffast-math would)."""
    assert compiled is not None
    tiny = np.array([1e-310]) * np.array([1.0])
    assert tiny[0] != 0.0


def test_progress_bar_is_silent_off_terminal(vm, capsys):
    vm.evaluate(_samples(300, seed=10), progress=True)
    assert capsys.readouterr().err == ""
