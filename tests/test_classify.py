"""Quadratic classifiers, the explicit polynomial, the tolerance band, the pipeline."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from ecd_opt.batch import BatchEvaluator
from ecd_opt.classify.band import band_metrics, predict_band
from ecd_opt.classify.dataset import make_dataset
from ecd_opt.classify.logistic import fit_logistic
from ecd_opt.classify.pipeline import classify_phi12, fit_classifier
from ecd_opt.classify.polynomial import QuadraticPolynomial, quadratic_features
from ecd_opt.classify.qda import fit_qda
from ecd_opt.errors import ConvergenceWarning, InputError, SolverError
from ecd_opt.status import SolveStatus

#: polynomial vs log-posterior ratio (issue: 1e-10)
TOL_POSTERIOR = 1e-10
#: algebraic identities (standardisation round trip, JSON round trip)
TOL_ALGEBRA = 1e-11
#: coefficients recovered from 400k synthetic samples (statistical error ~ 1/sqrt(n))
TOL_RECOVER = 0.03
#: share of synthetic test points on the same side of the fitted and true boundary
MIN_AGREE = 0.995


@pytest.fixture(scope="module")
def vm(model):
    return BatchEvaluator.from_config(model=model, chunk=2048, compile=False)


@pytest.fixture(scope="module")
def data(vm):
    return make_dataset(samples=20000, seed=21, evaluator=vm)


def _synthetic(n: int, seed: int = 0):
    """Two Gaussians in 3-D with known means, covariances, priors."""
    rng = np.random.default_rng(seed)
    mu = [np.array([0.5, -0.2, 1.0]), np.array([-0.3, 0.4, 0.8])]
    S = [np.array([[1.0, 0.3, 0.1], [0.3, 0.8, -0.2], [0.1, -0.2, 0.5]]),
         np.array([[0.6, -0.1, 0.0], [-0.1, 1.2, 0.25], [0.0, 0.25, 0.7]])]
    prior = 0.35
    pos = rng.random(n) < prior
    X = np.where(pos[:, None], rng.multivariate_normal(mu[0], S[0], n),
                 rng.multivariate_normal(mu[1], S[1], n))
    y = np.where(pos, 1, -1).astype(np.int8)

    def true_f(Z):
        return (np.log(prior / (1 - prior)) + multivariate_normal(mu[0], S[0]).logpdf(Z)
                - multivariate_normal(mu[1], S[1]).logpdf(Z))

    return X, y, true_f


def _true_polynomial(true_f, n: int) -> np.ndarray:
    """Coefficients (L0, L1, L2, L3) of a quadratic by exact interpolation."""
    # f is quadratic: recover its coefficients by least squares on random points (exact)
    Z = np.random.default_rng(99).normal(size=(200, n))
    Phi = np.hstack([np.ones((200, 1)), quadratic_features(Z)])
    coef, *_ = np.linalg.lstsq(Phi, true_f(Z), rcond=None)
    return coef


def _poly_vector(p: QuadraticPolynomial) -> np.ndarray:
    return np.concatenate([[p.L0], p.L1, p.L2, p.L3])


def test_polynomial_equals_log_posterior_ratio(data):
    n = data.n_train
    m = fit_qda(data.X[:n], data.labels[:n], feature_names=data.feature_names)
    Xt = data.X[n:]
    direct = (np.log(m.priors[0] / m.priors[1])
              + multivariate_normal(m.means[0], m.covariances[0]).logpdf(Xt)
              - multivariate_normal(m.means[1], m.covariances[1]).logpdf(Xt))
    f = m.polynomial(Xt)
    assert np.max(np.abs(f - direct)) < TOL_POSTERIOR * max(1.0, np.abs(direct).max())
    assert np.max(np.abs(m.log_posterior_ratio(Xt) - direct)) < TOL_POSTERIOR * max(
        1.0, np.abs(direct).max())
    # the class statistics are the plain sample ones (independent numpy route)
    pos = data.X[:n][data.labels[:n] == 1]
    assert np.allclose(m.means[0], pos.mean(0), rtol=0, atol=1e-12)
    assert np.allclose(m.covariances[0], np.cov(pos.T), rtol=0, atol=1e-12)
    assert m.priors[0] == pytest.approx(pos.shape[0] / n, rel=1e-15)


def test_qda_recovers_known_boundary():
    X, y, true_f = _synthetic(400_000)
    m = fit_qda(X, y)
    truth = _true_polynomial(true_f, 3)
    fitted = _poly_vector(m.polynomial)
    assert np.max(np.abs(fitted - truth)) < TOL_RECOVER * max(1.0, np.abs(truth).max())
    Xt, _, _ = _synthetic(50_000, seed=1)
    agree = np.mean(np.sign(m.polynomial(Xt)) == np.sign(true_f(Xt)))
    assert agree > MIN_AGREE


def test_logistic_recovers_known_boundary():
    X, y, true_f = _synthetic(200_000, seed=2)
    m = fit_logistic(X, y)
    assert m.success and m.status is SolveStatus.SOLVED
    Xt, _, _ = _synthetic(50_000, seed=3)
    agree = np.mean(np.sign(m.polynomial(Xt)) == np.sign(true_f(Xt)))
    assert agree > 0.99
    # the score is the log-odds: same polynomial, up to statistical error
    truth = _true_polynomial(true_f, 3)
    assert np.max(np.abs(_poly_vector(m.polynomial) - truth)) < 3 * TOL_RECOVER * max(
        1.0, np.abs(truth).max())


def test_logistic_non_convergence_is_reported():
    X, y, _ = _synthetic(5000, seed=4)
    with pytest.warns(ConvergenceWarning):
        m = fit_logistic(X, y, max_iter=1)
    assert not m.success and m.status is SolveStatus.MAX_ITERATIONS and m.message
    with warnings.catch_warnings(), pytest.raises(SolverError):
        warnings.simplefilter("ignore", ConvergenceWarning)
        fit_logistic(X, y, max_iter=1, strict=True)


def test_polynomial_paper_order_and_json_round_trip(data, tmp_path):
    n = data.n_train
    m = fit_qda(data.X[:n], data.labels[:n], feature_names=data.feature_names)
    p = m.polynomial
    d = p.to_dict()
    assert d["L3_pairs"][:3] == [["a12", "a13"], ["a12", "a14"], ["a12", "b13"]]
    assert d["L3_pairs"][-1] == ["b24", "T"] and len(d["L3"]) == 55
    # f(X) from L0..L3 alone, written out term by term as in the paper
    x = data.X[n + 5]
    terms = p.L0 + sum(p.L1[i] * x[i] for i in range(11)) + sum(
        p.L2[i] * x[i] ** 2 for i in range(11))
    terms += sum(c * x[i] * x[j] for c, (i, j) in zip(p.L3, itertools.combinations(range(11), 2)))
    assert p(x)[0] == pytest.approx(terms, rel=TOL_ALGEBRA, abs=TOL_ALGEBRA)
    path = p.save(tmp_path / "model.json", model="qda")
    back = QuadraticPolynomial.load(path)
    assert np.array_equal(back(data.X[n:]), p(data.X[n:]))
    assert back.feature_names == p.feature_names


def test_from_standardized_identity():
    rng = np.random.default_rng(5)
    n = 4
    A = rng.normal(size=(n, n))
    b, c = rng.normal(size=n), 0.7
    mean, scale = rng.normal(size=n), rng.uniform(0.5, 2.0, n)
    p = QuadraticPolynomial.from_standardized(c, b, A, mean, scale, tuple("abcd"))
    X = rng.normal(size=(50, n))
    U = (X - mean) / scale
    g = c + U @ b + np.einsum("ij,jk,ik->i", U, A, U)
    assert np.max(np.abs(p(X) - g)) < TOL_ALGEBRA * max(1.0, np.abs(g).max())


def test_bad_polynomial_input(tmp_path):
    with pytest.raises(InputError, match="L3"):
        QuadraticPolynomial(0.0, np.zeros(2), np.zeros(2), np.zeros(3), ("a", "b"))
    with pytest.raises(InputError, match="missing"):
        QuadraticPolynomial.from_dict({"L0": 1.0})
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(InputError, match="not valid JSON"):
        QuadraticPolynomial.load(tmp_path / "bad.json")


def test_too_few_samples_in_a_class():
    rng = np.random.default_rng(6)
    X = rng.normal(size=(200, 11))
    y = -np.ones(200, dtype=np.int8)
    y[:5] = 1
    with pytest.raises(InputError, match="needs at least n_features \\+ 1 = 12"):
        fit_qda(X, y)
    with pytest.raises(InputError, match="no samples"):
        fit_logistic(X, -np.ones(200, dtype=np.int8))


def test_singular_and_constant_features():
    rng = np.random.default_rng(7)
    X = rng.normal(size=(300, 3))
    X[:, 2] = X[:, 0] + X[:, 1]
    y = np.where(rng.random(300) < 0.5, 1, -1)
    with pytest.raises(InputError, match="singular"):
        fit_qda(X, y)
    X[:, 2] = 1.0
    with pytest.raises(InputError, match="constant"):
        fit_qda(X, y)
    with pytest.raises(InputError, match="labels"):
        fit_qda(X, np.zeros(300))
    with pytest.raises(InputError, match="classify.model"):
        fit_classifier(X, y, model="svm")


def test_band_metrics_against_brute_force():
    rng = np.random.default_rng(8)
    f = rng.normal(scale=3.0, size=2000)
    y = np.where(f + rng.normal(size=2000) > 0, 1, -1)
    eps = (0.0, 0.5, 1.0, 2.0, 4.0, 50.0)
    got = band_metrics(f, y, eps)
    for m, e in zip(got, eps):
        tp = fp = tn = fn = ab = 0
        for fi, yi in zip(f, y):
            if fi > e:
                tp, fp = tp + (yi == 1), fp + (yi == -1)
            elif fi < -e:
                tn, fn = tn + (yi == -1), fn + (yi == 1)
            else:
                ab += 1
        assert (m.true_pos, m.false_pos, m.true_neg, m.false_neg, m.abstained) == (
            tp, fp, tn, fn, ab)
        assert m.coverage == (2000 - ab) / 2000
        assert m.accuracy == ((tp + tn) / (2000 - ab) if ab < 2000 else None)
    cov = [m.coverage for m in got]
    assert cov == sorted(cov, reverse=True)
    assert got[-1].accuracy is None and got[-1].to_dict()["accuracy"] is None
    assert list(predict_band([3.0, -3.0, 0.5, -0.5], 1.0)) == [1, -1, 0, 0]


@pytest.mark.parametrize("eps", [(-1.0,), (0.0, float("nan")), ()])
def test_band_rejects_bad_eps(eps):
    with pytest.raises(InputError, match="eps"):
        band_metrics([1.0, -1.0], [1, -1], eps)


def test_pipeline_result_contract(vm):
    r = classify_phi12(samples=20000, seed=21, eps=(0.0, 1.0, 4.0), evaluator=vm)
    assert r.success and r.status is SolveStatus.SOLVED and r.model == "qda"
    assert (r.samples, r.n_train, r.n_test) == (20000, 16000, 4000)
    d = r.to_dict()
    assert {"samples", "seconds", "per_eps"} <= set(d)
    assert [e["eps"] for e in d["per_eps"]] == [0.0, 1.0, 4.0]
    assert {"eps", "coverage", "accuracy", "confusion"} <= set(d["per_eps"][0])
    # the metrics are those of the exported polynomial on the held-out rows
    X, y = r.dataset.X[r.n_train:], r.dataset.labels[r.n_train:]
    acc = np.mean(np.where(r.polynomial(X) > 0, 1, -1) == y)
    assert d["per_eps"][0]["accuracy"] == pytest.approx(acc, abs=0)
    assert 0.9 < acc < 1.0
    assert "coverage" in r.summary()


def test_pipeline_figures(vm):
    r = classify_phi12(samples=3000, seed=2, evaluator=vm)
    ax = r.plot_band()
    assert len(ax.collections) >= 2 and ax.get_ylabel() == "$f(X)$"
    ax2 = r.plot_metrics()
    assert len(ax2.lines) == 2
    assert np.allclose(ax2.lines[0].get_ydata(), [m.coverage for m in r.per_eps])


@pytest.mark.slow
def test_logistic_is_more_accurate_than_qda(vm):
    """At eps = 0 on 200k samples (2M: 0.9697 vs 0.9632, see docs/classification.md)."""
    q = classify_phi12(samples=200_000, seed=3, eps=(0.0,), evaluator=vm)
    lg = classify_phi12(samples=200_000, seed=3, eps=(0.0,), model="logistic", evaluator=vm)
    assert lg.success
    assert lg.per_eps[0].accuracy > q.per_eps[0].accuracy
