"""The batch and screen evaluators of chains of 3 and 4 links.

References: the chain model's cycle averages (``build_cycle_averages(build_chain_model(n))``,
its Euler-Lagrange graph) evaluated sample by sample, to 1e-12 on every backend; the chain
model's (and the two-link model's) power flow at random states for the Newton-Euler node,
to 1e-12; the same bytes for any chunk size, call split and thread count; the averages'
node series and input energy for the screen's figures, and the least-squares spring
written out in numpy.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt import _simd
from ecd_opt._newton_euler import link_power_flow
from ecd_opt.averages import average_names, build_cycle_averages
from ecd_opt.batch import (
    BATCH_OUTPUTS,
    SCREEN_OUTPUTS,
    SCREEN_PARAMS,
    SCREEN_SPRING_PARAMS,
    BatchEvaluator,
    ScreenEvaluator,
    batch_outputs,
    find_compiler,
    screen_outputs,
    screen_params,
    screen_spring,
)
from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.model import build_arm_model, build_chain_model
from ecd_opt.task import chain_tip

#: batch evaluator (any backend) against the chain model's averages, relative to max(1, |x|)
TOL_AVERAGES = 1e-12
#: Newton-Euler node against the Euler-Lagrange model, relative to max(1, |x|)
TOL_NODE = 1e-12
#: screen figures against the averages' node series (the same graph, other order)
TOL_SCREEN = 1e-12
HARMONICS, POINTS = 3, 24  # two harmonics give time-symmetric motions: phi_avg = 0
BACKENDS = ("vm", "jit", "simd")
needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine")


def chain_config(n: int, seed: int = 0, **drive: object) -> Config:
    """A random chain of ``n`` links with postures at A and B and a force at the tip."""
    rng = np.random.default_rng(seed)
    links = []
    for _ in range(n):
        length = float(rng.uniform(0.3, 0.7))
        links.append({"m": float(rng.uniform(0.5, 2.0)), "I": float(rng.uniform(0.01, 0.1)),
                      "l": length, "lc": float(length * rng.uniform(0.3, 0.6))})
    qA = rng.uniform(-1.0, 1.0, n)
    qB = qA + rng.uniform(-0.5, 0.5, n)
    lengths = [link["l"] for link in links]
    task = {"A": chain_tip(qA, lengths).tolist(), "B": chain_tip(qB, lengths).tolist(),
            "qA": qA.tolist(), "qB": qB.tolist(), "force": [3.0, -2.0]}
    return Config.from_dict({"arm": {"links": links}, "task": task, "drive": dict(drive),
                             "fourier": {"harmonics": HARMONICS},
                             "quadrature": {"points": POINTS}})


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def _samples(n_free: int, rows: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.3, 0.3, (rows, n_free)), rng.uniform(1.0, 5.0, rows)])


@pytest.fixture(scope="module")
def chains():
    """Per number of links: the config, its averages and postures (built once)."""
    out = {}
    for n in (3, 4):
        cfg = chain_config(n, seed=n)
        av = build_cycle_averages(build_chain_model(n), harmonics=HARMONICS, points=POINTS,
                                  tb_fraction=cfg.task.tb_fraction)
        qA, qB = cfg.task.joint_endpoints(cfg.arm)
        out[n] = (cfg, av, np.concatenate([qA, qB]))
    return out


@pytest.fixture(scope="module")
def evaluators(chains):
    """``get(n, backend)``: the batch evaluator (chunk 256), built on first use."""
    built: dict[tuple[int, str], BatchEvaluator] = {}

    def get(n: int, backend: str) -> BatchEvaluator:
        if backend != "vm" and find_compiler() is None:
            pytest.skip("no C compiler on this machine")
        if (n, backend) not in built:
            built[n, backend] = BatchEvaluator.from_config(chains[n][0], backend=backend,
                                                           chunk=256)
        return built[n, backend]

    return get


def reference_averages(cfg: Config, av, qAB: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``(phi_avg, E_avg)`` of each row of ``X``, one call of the chain model's averages each."""
    names = average_names(cfg.n_links)
    rows = []
    for x in X:
        res = av.of_free(x[:-1], x[-1], qAB, np.asarray(cfg.task.force), cfg.arm.to_vector(),
                         cfg.drive.to_vector())
        rows.append(np.concatenate([np.asarray(res[names.index(k)]).ravel()
                                    for k in ("phi_avg", "E_avg")]))
    return np.array(rows)


# -- names and layouts ---------------------------------------------------------------------------

def test_output_names_and_parameter_layouts():
    assert batch_outputs(2) == BATCH_OUTPUTS
    assert batch_outputs(3) == ("phi12_avg", "phi23_avg", "E1_avg", "E2_avg", "E3_avg")
    assert screen_outputs(2) == SCREEN_OUTPUTS
    assert screen_outputs(3)[:6] == ("E_in", "phi12_avg", "phi23_avg", "E1_avg", "E2_avg",
                                     "E3_avg")
    assert screen_outputs(3)[6:] == ("tau1_peak", "tau2_peak", "tau3_peak", "dq1_peak",
                                     "dq2_peak", "dq3_peak", "q1_min", "q1_max", "q2_min",
                                     "q2_max", "q3_min", "q3_max")
    assert (screen_params(2), screen_params(2, springs=True)) == (SCREEN_PARAMS,
                                                                   SCREEN_SPRING_PARAMS)
    # (qAB, F, p, drive) = 6 + 2 + 14 + 27, then rest_lo, rest_hi, k_max (3 each)
    assert (screen_params(3), screen_params(3, springs=True)) == (49, 58)
    for bad in (1, 7):
        with pytest.raises(InputError, match="number of links"):
            batch_outputs(bad)


# -- the Newton-Euler node -------------------------------------------------------------------------

@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_newton_euler_node_equals_the_euler_lagrange_model(n):
    import casadi as ca

    model = build_arm_model() if n == 2 else build_chain_model(n)
    rng = np.random.default_rng(10 + n)
    L = np.tril(np.ones((n, n)))
    for _ in range(5):
        p = rng.uniform(0.2, 1.5, 4 * n + 2)
        F = rng.normal(0.0, 3.0, 2)
        q, dq, ddq = rng.normal(0.0, 1.5, (3, n))
        phi, E = link_power_flow(tuple(ca.SX(L @ x) for x in (q, dq, ddq)), F, p)
        ref = model.power_flow(q=q, dq=dq, ddq=ddq, F=F, p=p)
        assert _rel(np.asarray(ca.evalf(phi)).ravel(), np.asarray(ref["phi"]).ravel()) < TOL_NODE
        assert _rel(np.asarray(ca.evalf(E)).ravel(), np.asarray(ref["E"]).ravel()) < TOL_NODE


# -- the batch evaluator ---------------------------------------------------------------------------

@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [3, 4])
def test_batch_equals_the_chain_models_averages(n, backend, chains, evaluators):
    cfg, av, qAB = chains[n]
    ev = evaluators(n, backend)
    assert ev.backend == backend and ev.n_links == n and ev.outputs == batch_outputs(n)
    X = _samples(ev.n_features - 1, 40, seed=n)
    ref = reference_averages(cfg, av, qAB, X)
    assert _rel(ev.evaluate_array(X), ref) < TOL_AVERAGES
    res = ev.evaluate(X)
    assert res.n_links == n and res.phi_avg.shape == (40, n - 1) and res.E_avg.shape == (40, n)
    assert res.phi12_avg.tobytes() == res.phi_avg[:, 0].tobytes()
    assert res.E2_avg.tobytes() == res.E_avg[:, 1].tobytes()
    phi_ref = ref[:, :n - 1]
    assert np.abs(phi_ref).min() > 1e-6  # every sign is well defined
    assert np.array_equal(res.sign_vectors, np.where(phi_ref > 0, 1, -1))
    assert np.array_equal(res.labels, res.sign_vectors[:, 0])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [3, 4])
def test_chunk_size_split_and_threads_do_not_change_bytes(n, backend, chains, evaluators):
    ev = evaluators(n, backend)
    other = BatchEvaluator.from_config(chains[n][0], backend=backend, chunk=1024, threads=1)
    X = _samples(ev.n_features - 1, 1100, seed=20 + n)  # 4 chunks of 256 and a rest
    whole = ev.evaluate_array(X)
    assert whole.tobytes() == other.evaluate_array(X).tobytes()
    parts = np.vstack([ev.evaluate_array(X[:333]), ev.evaluate_array(X[333:334]),
                       ev.evaluate_array(X[334:])])
    assert parts.tobytes() == whole.tobytes()


def test_one_sincos_per_link_and_node(evaluators):
    """The absolute angles' sin and cos are taken once each per node, nothing else.

    At ``t = 0`` and ``t = t_b = T / 2`` (nodes 0 and ``N / 2``) the postures are
    the task's: constants, so no trigonometry is left there.
    """
    import casadi as ca

    f = evaluators(3, "vm").function
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    assert ops.count(ca.OP_SIN) == ops.count(ca.OP_COS) == 3 * (POINTS - 2)


def test_two_links_through_the_chain_model():
    """A two-link config with the chain model of two links: the two-link evaluator's numbers."""
    X = _samples(10, 50, seed=5)
    a = BatchEvaluator.from_config(Config(), backend="vm", chunk=256).evaluate_array(X)
    b = BatchEvaluator.from_config(Config(), model=build_chain_model(2), backend="vm",
                                   chunk=256).evaluate_array(X)
    assert _rel(b, a) < TOL_AVERAGES


def test_bad_chain_inputs(chains):
    links = [{"m": 1.0, "I": 0.1, "l": 0.5, "lc": 0.25}] * 3
    with pytest.raises(InputError, match="task"):
        BatchEvaluator.from_config(Config.from_dict({"arm": {"links": links}}))
    with pytest.raises(InputError, match="model"):
        BatchEvaluator.from_config(chains[3][0], model=build_arm_model(), backend="vm")
    with pytest.raises(InputError, match="BatchAverages"):
        from ecd_opt.batch import BatchAverages

        BatchAverages(phi_avg=np.zeros((3, 2)), E_avg=np.zeros((3, 2)))


@needs_cc
def test_the_kernel_cache_key_holds_the_number_of_links(chains, monkeypatch, tmp_path):
    from ecd_opt import batch
    from ecd_opt.fourier import BoundaryMap, FourierBasis

    monkeypatch.setenv(_simd.CACHE_ENV, str(tmp_path))
    cfg, _, qAB = chains[3]
    bmap = BoundaryMap(FourierBasis(HARMONICS, 3), cfg.task.tb_fraction)
    node, table = batch._chain_node_loop(bmap, POINTS, qAB, cfg)
    for tag in ("links=3", "links=3", "links=4"):
        assert _simd.SimdKernel.compile_node_loop(node, table, find_compiler(),
                                                  tag=tag) is not None
    assert len(list(tmp_path.glob("simd-*.so"))) == 2  # the same tag hits the cache


# -- the screen evaluator --------------------------------------------------------------------------

def _drive_config(n: int) -> Config:
    return chain_config(n, seed=n, model="electrical", regen=0.5, bus="shared",
                        viscous=[0.05, 0.0, 0.02, 0.01][:n], rotor_inertia=1e-5)


def _node_series(av, cfg: Config, qAB: np.ndarray, x: np.ndarray, drive: np.ndarray):
    c = av.bmap.coefficients(x[:-1], qAB[:cfg.n_links], qAB[cfg.n_links:])
    out = av.nodes(c, x[-1], np.asarray(cfg.task.force), cfg.arm.to_vector(), drive)
    return {k: np.asarray(val) for k, val in zip(av.nodes.name_out(), out)}


@pytest.mark.parametrize("n", [3, 4])
def test_screen_figures_equal_the_averages_node_series(n):
    cfg = _drive_config(n)
    av = build_cycle_averages(build_chain_model(n), harmonics=HARMONICS, points=POINTS,
                              tb_fraction=cfg.task.tb_fraction)
    scr = ScreenEvaluator.from_averages(av, chunk=8, threads=1)
    assert scr.n_links == n and scr.outputs == screen_outputs(n)
    assert scr.n_par == screen_params(n)
    qA, qB = cfg.task.joint_endpoints(cfg.arm)
    qAB, drive = np.concatenate([qA, qB]), cfg.drive.to_vector()
    par = np.concatenate([qAB, cfg.task.force, cfg.arm.to_vector(), drive, [7.0, 8.0]])
    X = _samples(av.bmap.n_free, 19, seed=30 + n)  # 2 chunks and a rest
    fig = scr.evaluate(X, par)
    assert fig.shape == (19, len(screen_outputs(n)))
    names = average_names(n)
    for row, x in zip(fig, X):
        nd = _node_series(av, cfg, qAB, x, drive)
        E_in = av.of_free(x[:-1], x[-1], qAB, cfg.task.force, cfg.arm.to_vector(),
                          drive)[names.index("E_in_electrical")]
        tau, dq, q = nd["motor_torque"], nd["dq"], nd["q"]
        want = [float(E_in), *nd["phi"].mean(1), *nd["E"].mean(1), *np.abs(tau).max(1),
                *np.abs(dq).max(1), *np.column_stack([q.min(1), q.max(1)]).ravel()]
        assert _rel(row, np.array(want)) < TOL_SCREEN
    # any call size: the same bytes
    one = np.vstack([np.asarray(scr.function(x, par[:scr.n_par])).T for x in X[:2]])
    assert one.tobytes() == fig[:2].tobytes()
    for size in (1, 7, 8, 9):
        assert scr.evaluate(X[:size], par).tobytes() == fig[:size].tobytes()
    with pytest.raises(InputError, match="par"):
        scr.evaluate(X, par[:10])


def test_screen_with_springs_uses_each_motions_least_squares_spring():
    n = 3
    cfg = chain_config(n, seed=3, model="electrical", R=2.0, k=0.5, gear=20.0)
    av = build_cycle_averages(build_chain_model(n), harmonics=HARMONICS, points=POINTS,
                              tb_fraction=cfg.task.tb_fraction)
    scr = ScreenEvaluator.from_averages(av, chunk=8, threads=1, springs=True)
    assert scr.n_par == screen_params(n, springs=True)
    qA, qB = cfg.task.joint_endpoints(cfg.arm)
    qAB, drive = np.concatenate([qA, qB]), cfg.drive.to_vector()
    lo, hi, k_max = np.array([-1.0, -2.0, -0.5]), np.array([1.0, 2.0, 0.5]), np.full(3, 30.0)
    par = np.concatenate([qAB, cfg.task.force, cfg.arm.to_vector(), drive, lo, hi, k_max])
    X = _samples(av.bmap.n_free, 12, seed=40)
    fig = scr.evaluate(X, par)
    R = drive[0:3]
    kt = drive[3:6] * drive[6:9]
    used = 0
    for row, x in zip(fig, X):
        nd = _node_series(av, cfg, qAB, x, drive)
        a, q, dq = nd["motor_torque"], nd["q"], nd["dq"]
        rows = []
        for i in range(n):  # least squares a_i + k q_i - kq ~ 0, then the documented clipping
            (k, _), *_ = np.linalg.lstsq(np.column_stack([q[i], -np.ones(q.shape[1])]), -a[i],
                                         rcond=None)
            k = min(max(k, 0.0), k_max[i])
            kq = min(max(np.mean(a[i]) + k * np.mean(q[i]), k * lo[i]), k * hi[i])
            rows.append(a[i] + k * q[i] - kq)
        tau_s = np.array(rows)
        assert _rel(tau_s, screen_spring(a, q, k_max, lo, hi)) < 1e-9

        def energy(tau: np.ndarray, x=x, dq=dq) -> float:  # per axis, no regeneration
            P = tau * dq + R[:, None] * (tau / kt[:, None]) ** 2
            return float(x[-1] * np.maximum(P, 0.0).sum() / P.shape[1])

        E_s, E_0 = energy(tau_s), energy(a)
        best = tau_s if E_s < E_0 else a
        used += E_s < E_0
        assert row[0] == pytest.approx(min(E_s, E_0), rel=1e-9)
        assert _rel(row[1 + 2 * n - 1:1 + 3 * n - 1], np.abs(best).max(1)) < TOL_SCREEN
    assert used >= 3
