"""``ecd-opt classify`` in-process: files, JSON, exit codes, one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ecd_opt.classify.dataset import load_dataset
from ecd_opt.classify.polynomial import QuadraticPolynomial
from ecd_opt.cli.main import main

#: polynomial reloaded from model.json vs the metrics it produced
TOL_RELOAD = 0.0


@pytest.fixture()
def vm_config(tmp_path):
    p = tmp_path / "vm.toml"
    p.write_text("[classify]\ncompile = false\nchunk = 1024\n")
    return str(p)


def test_classify_writes_everything_and_prints_json(tmp_path, vm_config, capsys):
    out = tmp_path / "run"
    code = main(["classify", "--config", vm_config, "--samples", "4000", "--seed", "3",
                 "--eps", "0,1,4", "--out", str(out), "--json"])
    assert code == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["samples"] == 4000 and metrics["seconds"] > 0
    assert [e["eps"] for e in metrics["per_eps"]] == [0.0, 1.0, 4.0]
    for e in metrics["per_eps"]:
        assert {"eps", "coverage", "accuracy"} <= set(e)
    for name in ("dataset.npz", "model.json", "metrics.json", "band.png", "coverage.png"):
        assert (out / name).stat().st_size > 0
    assert json.loads((out / "metrics.json").read_text()) == metrics
    # model.json alone reproduces the held-out accuracy at eps = 0
    poly = QuadraticPolynomial.load(out / "model.json")
    data = load_dataset(out / "dataset.npz")
    X, y = data.X[data.n_train:], data.labels[data.n_train:]
    acc = np.mean(np.where(poly(X) > 0, 1, -1) == y)
    assert abs(acc - metrics["per_eps"][0]["accuracy"]) <= TOL_RELOAD
    assert json.loads((out / "model.json").read_text())["model"] == "qda"


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_classify_compiled_text_output(tmp_path, capsys):
    code = main(["classify", "--samples", "2000", "--model", "logistic",
                 "--out", str(tmp_path / "r")])
    assert code == 0
    text = capsys.readouterr().out
    assert "logistic" in text and "coverage" in text and "compiled" in text


@pytest.mark.parametrize("argv, match", [
    (["--samples", "0"], "classify.samples"),
    (["--samples", "-3"], "classify.samples"),
    (["--eps", "-1"], "--eps"),
    (["--eps", "a,b"], "--eps"),
    (["--seed", "-1"], "classify.seed"),
    (["--model", "svm"], "invalid choice"),
    (["--samples", "x"], "invalid int"),
    (["--samples", "10", "--config", "VM"], "needs at least"),
])
def test_bad_input_one_line_exit_2(tmp_path, vm_config, capsys, argv, match):
    argv = [vm_config if a == "VM" else a for a in argv]
    code = main(["classify", "--out", str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and match in err


def test_inverted_range_in_config(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[classify]\nT_range = [5.0, 0.5]\n")
    assert main(["classify", "--config", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "classify.T_range" in err
