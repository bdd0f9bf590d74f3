"""Dataset: seeded reproducibility, ranges, the .npz file, and [classify] validation."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ecd_opt.batch import BatchEvaluator
from ecd_opt.classify.dataset import load_dataset, make_dataset, sample_features
from ecd_opt.config.classify import ClassifySettings
from ecd_opt.config.core import Config, load_config
from ecd_opt.errors import InputError

#: samples of the small datasets of this module
N_SMALL = 3000


@pytest.fixture(scope="module")
def vm(model):
    return BatchEvaluator.from_config(model=model, chunk=1024, compile=False)


def test_same_seed_same_bytes_other_seed_differs(vm):
    a = make_dataset(samples=N_SMALL, seed=11, evaluator=vm)
    b = make_dataset(samples=N_SMALL, seed=11, evaluator=vm)
    c = make_dataset(samples=N_SMALL, seed=12, evaluator=vm)
    for k in ("X", "phi12_avg", "E1_avg", "E2_avg"):
        assert getattr(a, k).tobytes() == getattr(b, k).tobytes()
        assert getattr(a, k).tobytes() != getattr(c, k).tobytes()
    assert np.array_equal(a.labels, b.labels)


def test_sampling_ranges_and_shape():
    s = ClassifySettings(samples=20000, seed=3, z_range=(-0.2, 0.3), T_range=(1.0, 2.0))
    X = sample_features(s, 10)
    assert X.shape == (20000, 11)
    assert X[:, :10].min() >= -0.2 and X[:, :10].max() < 0.3
    assert X[:, 10].min() >= 1.0 and X[:, 10].max() < 2.0
    # uniform: mean (lo + hi) / 2 within 5 standard errors
    se = 0.5 / np.sqrt(12 * 20000)
    assert np.all(np.abs(X[:, :10].mean(0) - 0.05) < 5 * se)


def test_default_settings_are_the_papers():
    s = Config().classify
    assert s.samples == 2_000_000
    assert s.z_range == (-0.5, 0.5) and s.T_range == (0.5, 5.0)
    assert s.eps == (0.0, 0.5, 1.0, 2.0, 4.0)
    assert s.model == "qda"


def test_npz_round_trip(vm, tmp_path):
    d = make_dataset(samples=500, seed=1, evaluator=vm)
    path = d.save(tmp_path / "data.npz")
    with np.load(path, allow_pickle=False) as raw:
        assert {"X", "phi12_avg", "E1_avg", "E2_avg", "config"} <= set(raw.files)
        assert raw["X"].shape == (500, 11)
    back = load_dataset(path)
    assert back.X.tobytes() == d.X.tobytes()
    assert back.phi12_avg.tobytes() == d.phi12_avg.tobytes()
    assert back.feature_names == d.feature_names
    assert back.n_test == d.n_test == 100
    assert back.config["classify"]["samples"] == 500
    assert Config.from_dict(back.config) == dataclasses.replace(
        Config(), classify=ClassifySettings(samples=500, seed=1))


def test_load_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot be read"):
        load_dataset(tmp_path / "nope.npz")


def test_classify_table_from_toml(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[classify]\nsamples = 1234\nseed = 7\nT_range = [1.0, 3.0]\n"
                 "eps = [0, 1]\nmodel = \"logistic\"\n")
    c = load_config(p).classify
    assert (c.samples, c.seed, c.T_range, c.eps, c.model) == (1234, 7, (1.0, 3.0), (0.0, 1.0),
                                                              "logistic")
    p.write_text("[classify]\nsample = 3\n")
    with pytest.raises(InputError, match="unknown key"):
        load_config(p)


@pytest.mark.parametrize("kwargs, match", [
    ({"samples": 0}, "classify.samples"),
    ({"samples": -5}, "classify.samples"),
    ({"samples": 2.5}, "classify.samples"),
    ({"seed": -1}, "classify.seed"),
    ({"z_range": (0.5, -0.5)}, "classify.z_range"),
    ({"z_range": (0.1, 0.1)}, "classify.z_range"),
    ({"T_range": (5.0, 0.5)}, "classify.T_range"),
    ({"T_range": (0.0, 5.0)}, "classify.T_range"),
    ({"T_range": (1.0,)}, "classify.T_range"),
    ({"test_fraction": 1.0}, "classify.test_fraction"),
    ({"eps": (0.0, -1.0)}, "classify.eps"),
    ({"eps": ()}, "classify.eps"),
    ({"model": "svm"}, "classify.model"),
    ({"chunk": 1}, "classify.chunk"),
    ({"logistic_samples": 5}, "classify.logistic_samples"),
    ({"compile": "yes"}, "classify.compile"),
])
def test_bad_settings(kwargs, match):
    with pytest.raises(InputError, match=match):
        ClassifySettings(**kwargs)


def test_make_dataset_rejects_bad_override(vm):
    with pytest.raises(InputError, match="classify.samples"):
        make_dataset(samples=0, evaluator=vm)


def test_stats_and_config_record_the_run(vm):
    d = make_dataset(samples=300, seed=5, evaluator=vm)
    assert d.stats["compiled"] is False and d.stats["points"] == 64
    assert json.loads(json.dumps(d.config))["classify"]["seed"] == 5
