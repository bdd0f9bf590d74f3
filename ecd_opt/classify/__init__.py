"""Sign classification of ``avg(phi12)`` with a quadratic model and a tolerance band.

Notation
--------
``X = (z, T)`` the paper's features (free Fourier coefficients [rad], period
[s]); ``y = sign(avg(phi12))``; ``f(X)`` the exported quadratic polynomial;
``eps`` the half width of the tolerance band.

Modules: :mod:`.dataset` (seeded samples labelled exactly), :mod:`.qda` and
:mod:`.logistic` (the two quadratic models), :mod:`.polynomial` (the paper's
explicit ``f(X)``), :mod:`.band` (coverage and accuracy per ``eps``),
:mod:`.pipeline` (the whole classification). A chain of ``n`` links:
:mod:`.chain_dataset` (every interface average ``phi_{i,i+1}_avg``),
:mod:`.sign_vector` (the joint metrics of the sign vector, ``2^(n-1)``
classes) and :mod:`.chain_pipeline` (one quadratic per interface).
"""

from .band import BandMetrics, band_metrics, predict_band
from .chain_dataset import ChainDataset, load_chain_dataset, make_chain_dataset
from .chain_pipeline import ChainClassificationResult, InterfaceClassification, classify_chain
from .dataset import PhiDataset, load_dataset, make_dataset, sample_features
from .logistic import LogisticModel, fit_logistic
from .pipeline import ClassificationResult, classify_phi12, fit_classifier
from .polynomial import QuadraticPolynomial
from .qda import QDAModel, fit_qda
from .sign_vector import SignVectorMetrics, sign_vector_metrics

__all__ = ["BandMetrics", "ChainClassificationResult", "ChainDataset", "ClassificationResult",
           "InterfaceClassification", "LogisticModel", "PhiDataset", "QDAModel",
           "QuadraticPolynomial", "SignVectorMetrics", "band_metrics", "classify_chain",
           "classify_phi12", "fit_classifier", "fit_logistic", "fit_qda", "load_chain_dataset",
           "load_dataset", "make_chain_dataset", "make_dataset", "predict_band", "sample_features",
           "sign_vector_metrics"]
