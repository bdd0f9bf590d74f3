"""
Sign classification of avg(phi12) with the paper's quadratic discriminant
=========================================================================

Run as a script (``python examples/classify_phi12.py [SAMPLES]``) or cell by
cell. The default of 50,000 samples takes a few seconds; the paper's
2,000,000 take about 8 s (``ecd-opt classify`` does the same from the shell).
"""

# %% Imports and settings
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ecd_opt import BatchEvaluator, Config, classify_phi12
from ecd_opt.classify import QuadraticPolynomial

SAMPLES = int(sys.argv[1]) if len(sys.argv) > 1 else 50_000
OUT = Path("classify_phi12_out")  # relative to the working directory
OUT.mkdir(exist_ok=True)
config = Config()

# %% Build the batch evaluator once (compiled to C when a compiler is present)
evaluator = BatchEvaluator.from_config(config)
print(f"compiled: {evaluator.compiled}, threads: {evaluator.threads}, "
      f"features: {', '.join(evaluator.feature_names)}")

# %% The paper's model: Gaussian class densities (QDA)
qda = classify_phi12(config, samples=SAMPLES, evaluator=evaluator)
print(qda.summary())

# %% The discriminative alternative: logistic regression on the quadratic features
logistic = classify_phi12(config, samples=SAMPLES, model="logistic", evaluator=evaluator)
print(logistic.summary())
better = "logistic" if logistic.per_eps[0].accuracy > qda.per_eps[0].accuracy else "qda"
print(f"more accurate at eps = 0: {better}")

# %% The explicit polynomial f(X) = L0 + L1.x + L2.x^2 + L3.(x_i x_j), saved and reloaded
path = qda.polynomial.save(OUT / "model.json", model="qda")
poly = QuadraticPolynomial.load(path)
X_test = qda.dataset.X[qda.n_train:]
assert np.array_equal(poly(X_test), qda.test_f)
print(f"L0 = {poly.L0:.4f}; largest |L2|: "
      f"{poly.feature_names[int(np.argmax(np.abs(poly.L2)))]}")

# %% Figures: f(X) of 100 test points with the band eps = 4, coverage/accuracy vs eps
for name, ax in (("band.png", qda.plot_band(eps=4.0)), ("coverage.png", qda.plot_metrics())):
    ax.figure.tight_layout()
    ax.figure.savefig(OUT / name, dpi=120)
print(f"figures and model in {OUT}")

# sphinx_gallery_thumbnail_path = '_static/band.png'
