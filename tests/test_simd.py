"""SIMD kernels generated from SX Functions: polynomial sin/cos and agreement with CasADi."""

from __future__ import annotations

import logging

import casadi as ca
import numpy as np
import pytest

from ecd_opt._simd import LANES, SimdKernel, generate_c, poly_sincos
from ecd_opt.batch import BatchEvaluator, find_compiler

#: max abs error of the polynomial sin/cos (Taylor remainder at pi/4 plus rounding)
TOL_TRIG = 3e-16
#: relative agreement of two evaluations of one graph (FMA contraction may differ)
TOL_SAME_GRAPH = 1e-12

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine")


def test_poly_sincos_accuracy():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], list(poly_sincos(x)))
    xs = np.concatenate([np.linspace(-1e4, 1e4, 400_001), np.linspace(-7, 7, 100_001),
                         np.pi / 4 * np.arange(-40, 41)])
    s, c = (np.asarray(o).ravel() for o in f.map(xs.size)(xs[None, :]))
    assert np.max(np.abs(s - np.sin(xs))) < TOL_TRIG
    assert np.max(np.abs(c - np.cos(xs))) < TOL_TRIG


def _toy() -> ca.Function:
    x = ca.SX.sym("x", 3)
    s, c = poly_sincos(x[0] * x[1])
    y = ca.vertcat(s * x[2] - c / (1 + x[1] ** 2), -x[0] + 2 * x[2], ca.floor(x[1]))
    return ca.Function("toy", [x], [y])


@needs_cc
@pytest.mark.parametrize("n", [1, LANES - 1, LANES, 5 * LANES + 3])
@pytest.mark.parametrize("threads", [1, 2])
def test_kernel_matches_casadi(n, threads):
    f = _toy()
    kern = SimdKernel.compile(f, find_compiler())
    assert kern is not None
    rng = np.random.default_rng(n)
    X = np.ascontiguousarray(rng.normal(0, 3, (n, 3)))
    Y = np.empty((n, 3))
    kern.run(X, Y, threads)
    ref = np.asarray(f.map(n)(X.T)).T
    np.testing.assert_allclose(Y, ref, rtol=TOL_SAME_GRAPH, atol=TOL_SAME_GRAPH)


def test_unsupported_instruction_is_refused(caplog):
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.exp(x)])
    with pytest.raises(ValueError, match="no vector form"):
        generate_c(f)
    with caplog.at_level(logging.WARNING, logger="ecd_opt._simd"):
        assert SimdKernel.compile(f, "gcc") is None
    assert any("no SIMD kernel" in r.getMessage() for r in caplog.records)


def test_broken_compiler_gives_none(caplog):
    with caplog.at_level(logging.WARNING, logger="ecd_opt._simd"):
        assert SimdKernel.compile(_toy(), "/nonexistent/cc") is None
    assert caplog.records


@needs_cc
def test_backends_agree(model):
    rng = np.random.default_rng(4)
    X = np.column_stack([rng.uniform(-0.5, 0.5, (777, 10)), rng.uniform(0.5, 5.0, 777)])
    simd = BatchEvaluator.from_config(model=model, chunk=256, backend="simd")
    jit = BatchEvaluator.from_config(model=model, chunk=256, backend="jit")
    vm = BatchEvaluator.from_config(model=model, chunk=256, backend="vm")
    assert (simd.backend, jit.backend, vm.backend) == ("simd", "jit", "vm")
    assert simd.compiled and jit.compiled and not vm.compiled
    ref = vm.evaluate_array(X)
    scale = np.maximum(1.0, np.abs(ref))
    for ev in (simd, jit):
        assert np.max(np.abs(ev.evaluate_array(X) - ref) / scale) < TOL_SAME_GRAPH
    # the kernel against the VM of its own (polynomial-trig) graph
    own = np.asarray(simd.function.map(X.shape[0])(X.T)).T
    assert np.max(np.abs(simd.evaluate_array(X) - own) / scale) < TOL_SAME_GRAPH


def test_simd_falls_back_to_jit(model, monkeypatch, caplog):
    monkeypatch.setattr(SimdKernel, "compile", classmethod(lambda cls, f, cc, lanes=16: None))
    with caplog.at_level(logging.WARNING, logger="ecd_opt.batch"):
        ev = BatchEvaluator.from_config(model=model, chunk=256)
    if find_compiler() is not None:
        assert ev.backend == "jit"
        assert any("falling back to CasADi's JIT" in r.getMessage() for r in caplog.records)


def test_bad_backend(model):
    from ecd_opt.errors import InputError

    with pytest.raises(InputError, match="backend"):
        BatchEvaluator.from_config(model=model, backend="gpu")  # type: ignore[arg-type]
