"""Sign-vector classification of a chain: two links unchanged, labels exact, band consistent.

References: for two links the chain path must give :func:`classify_phi12`'s numbers
(the QDA accuracy 0.96320 at ``eps = 0`` on the default 2,000,000 samples, seed 0,
``docs/classification.md``); a label is the sign of the exact cycle average, so it
equals the sign of the same average on a grid 4x finer (the chain model's
:class:`~ecd_opt.evaluate.Evaluator`, an independent route to the number); the
sign vector is predicted where no interface abstains, so its coverage and its
abstained share add up to 1 (definition, ``ecd_opt.classify.sign_vector``).
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from ecd_opt.batch import BatchEvaluator
from ecd_opt.classify.band import predict_band
from ecd_opt.classify.chain_dataset import load_chain_dataset, make_chain_dataset
from ecd_opt.classify.chain_pipeline import classify_chain
from ecd_opt.classify.pipeline import classify_phi12
from ecd_opt.classify.polynomial import QuadraticPolynomial
from ecd_opt.classify.sign_vector import class_codes, class_names, sign_vector_metrics
from ecd_opt.cli.main import main
from ecd_opt.config.core import Config
from ecd_opt.errors import InputError
from ecd_opt.evaluate import Evaluator
from ecd_opt.parallel import SerialExecutor

#: QDA held-out accuracy at eps = 0, 2,000,000 samples, seed 0 (docs/classification.md)
PAPER_PATH_ACCURACY = 0.963
#: a label's average: the batch kernel (N = 64) against the model on 4N nodes, relative
#: to the sample's energy scale sum(E_avg) / T (spectral quadrature: far below 1e-9)
TOL_AVERAGE = 1e-9
#: rows of the dense-grid check (issue: 1,000)
DENSE_SAMPLES = 1000

#: the arm of examples/three_link.toml with a task (postures by the tip orientations)
THREE_LINK = """
[arm]
links = [
    { m = 2.0, I = 0.06, l = 0.6, lc = 0.3 },
    { m = 1.5, I = 0.03125, l = 0.5, lc = 0.25 },
    { m = 0.8, I = 0.01, l = 0.35, lc = 0.15 },
]

[task]
A = [0.9, -0.5]
B = [0.9, 0.4]
phi_A = -0.5
phi_B = 0.5
"""


@pytest.fixture(scope="module")
def three_toml(tmp_path_factory):
    path = tmp_path_factory.mktemp("chain") / "three.toml"
    path.write_text(THREE_LINK)
    return path


@pytest.fixture(scope="module")
def three_cfg(three_toml):
    from ecd_opt.config.core import load_config

    return load_config(three_toml)


@pytest.fixture(scope="module")
def three_ev(three_cfg):
    return BatchEvaluator.from_config(three_cfg)


@pytest.fixture(scope="module")
def three_result(three_cfg, three_ev):
    return classify_chain(three_cfg, samples=20000, seed=4, eps=(0.0, 0.5, 1.0, 4.0),
                          evaluator=three_ev)


def test_arm_is_the_shipped_three_link(three_cfg):
    from pathlib import Path

    from ecd_opt.config.core import load_config

    shipped = load_config(Path(__file__).resolve().parent.parent / "examples" /
                          "three_link.toml")
    assert three_cfg.arm == shipped.arm


def test_two_links_through_the_chain_path_is_classify_phi12(model):
    vm = BatchEvaluator.from_config(model=model, chunk=2048, compile=False)
    a = classify_chain(Config(), samples=20000, seed=21, eps=(0.0, 1.0, 4.0), evaluator=vm)
    b = classify_phi12(Config(), samples=20000, seed=21, eps=(0.0, 1.0, 4.0), evaluator=vm)
    assert a.n_links == 2 and len(a.interfaces) == 1
    one = a.interfaces[0]
    assert one.per_eps == b.per_eps
    np.testing.assert_array_equal(one.test_f, b.test_f)
    np.testing.assert_array_equal(a.dataset.X, b.dataset.X)
    np.testing.assert_array_equal(a.dataset.phi_avg[:, 0], b.dataset.phi12_avg)
    assert one.polynomial.to_dict() == b.polynomial.to_dict()
    # one interface: the sign vector is its sign, joint and banded metrics coincide
    for j, m in zip(a.joint, b.per_eps):
        assert (j.covered, j.correct, j.accuracy) == (
            m.covered, m.true_pos + m.true_neg, m.accuracy)


@pytest.mark.slow
def test_two_links_default_seed_accuracy():
    """The documented 96.3% (0.96320) of the default run, through the chain path."""
    r = classify_chain(Config(), eps=(0.0,))
    assert r.samples == 2_000_000
    assert round(r.interfaces[0].per_eps[0].accuracy, 3) == PAPER_PATH_ACCURACY
    assert r.accuracy == r.interfaces[0].per_eps[0].accuracy


def test_sign_vectors_equal_dense_grid_averages(three_cfg, three_ev):
    data = make_chain_dataset(
        Config.from_dict({**three_cfg.to_dict(),
                          "classify": {**three_cfg.classify.to_dict(),
                                       "samples": DENSE_SAMPLES, "seed": 11}}),
        evaluator=three_ev)
    ev = Evaluator.from_config(three_cfg, fine_factor=4)
    nf = data.X.shape[1] - 1
    qAB = np.concatenate([ev.qA, ev.qB])
    f = ev.fine.of_free.map(DENSE_SAMPLES)
    out = f.call({"z": data.X[:, :nf].T, "T": data.X[:, nf], "qAB": qAB,
                  "F": np.asarray(three_cfg.task.force), "p": three_cfg.arm.to_vector(),
                  "drive": ev.drive_vector()})
    phi = np.asarray(out["phi_avg"]).T  # (samples, 2)
    E = np.asarray(out["E_avg"]).T
    scale = E.sum(axis=1) / data.X[:, nf]
    assert np.max(np.abs(phi - data.phi_avg) / scale[:, None]) < TOL_AVERAGE
    np.testing.assert_array_equal(data.sign_vectors, np.where(phi > 0, 1, -1))
    assert len(np.unique(class_codes(data.sign_vectors))) == 4  # every class occurs


def test_band_and_coverage_consistent(three_result):
    r = three_result
    assert r.success and r.n_links == 3 and [x.interface for x in r.interfaces] == [1, 2]
    n = r.n_test
    for x in r.interfaces:
        for m in x.per_eps:
            assert m.samples == n and m.coverage + m.abstained / n == pytest.approx(1, abs=1e-15)
    for j, m1, m2 in zip(r.joint, *(x.per_eps for x in r.interfaces)):
        assert j.eps == m1.eps == m2.eps
        assert j.coverage + j.abstained / n == pytest.approx(1, abs=1e-15)
        assert j.covered <= min(m1.covered, m2.covered)
        assert int(j.confusion.sum()) == j.covered and int(j.frequency.sum()) == n
        assert j.correct == int(np.trace(j.confusion))
        # the joint covered set is the intersection of the interfaces' covered sets
        f = np.column_stack([x.test_f for x in r.interfaces])
        assert j.covered == int(np.sum(np.all(np.abs(f) > j.eps, axis=1)))
    zero = r.joint[0]
    assert zero.eps == 0 and zero.coverage == 1.0
    coverages = [j.coverage for j in r.joint]
    assert coverages == sorted(coverages, reverse=True)
    # the frequency table is that of the true held-out sign vectors
    true = class_codes(r.dataset.sign_vectors[r.n_train:])
    np.testing.assert_array_equal(zero.frequency, np.bincount(true, minlength=4))


def test_sign_vector_metrics_against_brute_force():
    rng = np.random.default_rng(5)
    f = rng.normal(scale=2.0, size=(600, 3))
    y = np.where(f + rng.normal(size=(600, 3)) > 0, 1, -1)
    names = class_names(3)
    assert names[0] == "+++" and names[-1] == "---" and len(names) == 8
    for m in sign_vector_metrics(f, y, (0.0, 0.7, 2.5)):
        conf = np.zeros((8, 8), dtype=int)
        covered = correct = 0
        for fi, yi in zip(f, y):
            pred = [int(predict_band([x], m.eps)[0]) for x in fi]
            if 0 in pred:
                continue
            covered += 1
            t, p = ("".join("+" if s > 0 else "-" for s in v) for v in (yi, pred))
            conf[names.index(t), names.index(p)] += 1
            correct += t == p
        assert (m.covered, m.correct) == (covered, correct)
        np.testing.assert_array_equal(m.confusion, conf)
        assert m.accuracy == (correct / covered if covered else None)
        d = m.to_dict()
        assert d["classes"] == list(names) and sum(d["frequency"]) == 600


@pytest.mark.parametrize("f, y", [
    (np.zeros((4, 2)), np.ones((4, 3))),
    (np.zeros(4), np.ones(4)),
    (np.zeros((4, 2)), np.zeros((4, 2))),
])
def test_sign_vector_metrics_rejects_bad_input(f, y):
    with pytest.raises(InputError, match="signs|shape"):
        sign_vector_metrics(f, y, (0.0,))


def test_parallel_dataset_is_the_serial_one(three_cfg, three_ev):
    cfg = Config.from_dict({**three_cfg.to_dict(),
                            "classify": {**three_cfg.classify.to_dict(), "samples": 3000}})
    a = make_chain_dataset(cfg, evaluator=three_ev)
    with SerialExecutor() as ex:
        b = make_chain_dataset(cfg, executor=ex)
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.phi_avg, b.phi_avg)
    np.testing.assert_array_equal(a.E_avg, b.E_avg)


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def test_cli_classify_a_chain(three_toml, tmp_path):
    rc, out, _ = _run(["classify", "--config", str(three_toml), "--samples", "6000",
                       "--eps", "0,1", "--out", str(tmp_path / "run")])
    assert rc == 0
    assert "interface 1 (phi12_avg > 0" in out and "interface 2 (phi23_avg > 0" in out
    assert "sign vector (4 classes" in out and "coverage" in out
    for name in ("dataset.npz", "metrics.json", "model_phi12.json", "model_phi23.json",
                 "band_phi12.png", "band_phi23.png"):
        assert (tmp_path / "run" / name).stat().st_size > 0, name
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert [x["interface"] for x in metrics["interfaces"]] == [1, 2]
    assert metrics["joint"][0]["classes"] == ["++", "+-", "-+", "--"]
    # each model file with the dataset alone reproduces its interface's accuracy at eps = 0
    data = load_chain_dataset(tmp_path / "run" / "dataset.npz")
    assert data.n_links == 3 and data.samples == 6000
    X = data.X[data.n_train:]
    for i, row in zip((1, 2), metrics["interfaces"]):
        poly = QuadraticPolynomial.load(tmp_path / "run" / f"model_phi{i}{i + 1}.json")
        acc = np.mean(np.where(poly(X) > 0, 1, -1) == data.labels(i)[data.n_train:])
        assert acc == row["per_eps"][0]["accuracy"]
    rc, out, _ = _run(["classify", "--config", str(three_toml), "--samples", "6000",
                       "--eps", "0", "--out", str(tmp_path / "run"), "--json"])
    assert rc == 0 and json.loads(out)["n_links"] == 3  # an earlier run is replaced


@pytest.mark.parametrize("extra, match", [
    (["--samples", "5"], "classify.samples"),
    (["--samples", "20"], "classify.samples"),
    (["--eps", "-1"], "--eps"),
])
def test_cli_chain_bad_input_exits_2_with_one_line(three_toml, tmp_path, extra, match):
    rc, out, err = _run(["classify", "--config", str(three_toml), *extra,
                         "--out", str(tmp_path / "bad")])
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and match in err
    assert not (tmp_path / "bad").exists()


def test_cli_chain_without_postures_exits_2(tmp_path):
    from pathlib import Path

    shipped = Path(__file__).resolve().parent.parent / "examples" / "three_link.toml"
    rc, out, err = _run(["classify", "--config", str(shipped), "--samples", "2000",
                         "--out", str(tmp_path / "r")])
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "task.phi_A" in err
    assert not (tmp_path / "r").exists()
