"""The public surface: the curated top level, lazy imports, and the one result contract.

Every result type is built once (cheaply where possible) and checked for
``success``/``status``/``message``/``stats``, a JSON round trip of
``to_dict()`` with ``allow_nan=False`` whose keys are attribute names, a
``summary()``, a ``repr`` of at most 10 lines and, where a figure exists,
``plot()``.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import warnings

import matplotlib.pyplot as plt
import numpy as np
import pytest

import ecd_opt
from ecd_opt.config.core import Config
from ecd_opt.errors import ConvergenceWarning, SolverError
from ecd_opt.result import REPR_LINES, ResultContract, StartRecord
from ecd_opt.status import SolveStatus

#: contract fields every result has
CORE = ("success", "status", "message", "stats")
#: the groups of the top level (docs of ecd_opt/__init__.py)
GROUPS = {"model": "build_arm_model", "task": "Task", "evaluate": "Evaluator",
          "gamma": "solve_gamma", "variation": "jacobi_test", "classify": "classify_phi12",
          "efficiency": "solve_efficiency", "job": "run_job"}


# -- the top level ----------------------------------------------------------------------


def test_top_level_is_curated_and_resolves():
    assert 15 <= len(ecd_opt.__all__) <= 25
    assert len(set(ecd_opt.__all__)) == len(ecd_opt.__all__)
    for group, name in GROUPS.items():
        assert name in ecd_opt.__all__, group
    for name in ecd_opt.__all__:
        assert getattr(ecd_opt, name) is not None, name
    assert set(dir(ecd_opt)) >= set(ecd_opt.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        ecd_opt.nonexistent  # noqa: B018


def test_subpackages_stay_reachable():
    from ecd_opt.classify import QuadraticPolynomial
    from ecd_opt.variation import static_extremals

    assert ecd_opt.classify.QuadraticPolynomial is QuadraticPolynomial
    assert ecd_opt.variation.static_extremals is static_extremals


@pytest.mark.parametrize("code", [
    "import ecd_opt",
    "import ecd_opt; ecd_opt.load_config(None); ecd_opt.Config(); ecd_opt.ArmParams()",
    "from ecd_opt.config import load_config; load_config(None)",
])
def test_import_loads_no_casadi(code):
    out = subprocess.run(
        [sys.executable, "-c", f"{code}; import sys; print('casadi' in sys.modules)"],
        capture_output=True, text=True, check=True).stdout.strip()
    assert out == "False"


# -- the contract, type by type ---------------------------------------------------------


def check_contract(r: ResultContract, *, plot: bool = False) -> dict:
    """Fields, JSON round trip, keys = attribute names, summary, repr, plot."""
    for name in CORE:
        assert hasattr(r, name), (type(r).__name__, name)
    assert isinstance(r.success, bool)
    assert isinstance(r.status, SolveStatus)
    assert isinstance(r.message, str)
    assert isinstance(r.stats, dict)
    d = r.to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text) == d
    for key in d:
        assert hasattr(r, key), (type(r).__name__, key)
    for f in dataclasses.fields(r):  # every field is written unless excluded on purpose
        assert f.name in d or f.name in r._json_exclude, (type(r).__name__, f.name)
    assert d["status"] == r.status.value and d["success"] == r.success
    assert isinstance(r.summary(), str) and r.summary()
    lines = repr(r).splitlines()
    assert 1 <= len(lines) <= REPR_LINES, repr(r)
    assert lines[0].startswith(type(r).__name__)
    if plot:
        out = r.plot()
        figs = list(out.values()) if isinstance(out, dict) else [out.figure]
        assert figs
        _, ax = plt.subplots()
        assert r.plot(ax=ax) is ax
        plt.close("all")
    return d


def test_cycle_evaluation(evaluator):
    r = evaluator.evaluate(evaluator.default_trajectory())
    d = check_contract(r)
    assert r.success and d["eta"] == pytest.approx(r.eta, rel=0, abs=0)


def test_gamma_result_and_start_records(model):
    from ecd_opt.gamma import solve_gamma

    r = solve_gamma(starts=2, model=model)
    d = check_contract(r, plot=True)
    assert d["n_failed"] == r.n_failed and "T_immaterial" not in d
    for s in r.starts:
        assert isinstance(s, StartRecord)
        ds = check_contract(s)
        assert "x" not in ds and ds["ratio"] == pytest.approx(s.ratio, rel=1e-15)


def test_gamma12_witness(model):
    from ecd_opt.witness import gamma12_witness

    r = gamma12_witness(model=model)
    d = check_contract(r, plot=True)
    assert r.success and d["unbounded"] is True and "increasing" not in d


def test_jacobi_result():
    from ecd_opt.variation.jacobi import jacobi_test

    r = jacobi_test(np.eye(2), -np.diag([1.0, 4.0]), 5.0)  # det h = sin t sin 2t / 2
    d = check_contract(r, plot=True)
    assert d["conjugate_point"] == pytest.approx(np.pi / 2, rel=1e-8)
    assert d["closed_form"]["conjugate_point"] == pytest.approx(np.pi / 2, rel=1e-12)
    assert "t" not in d and r.status is SolveStatus.SOLVED


def test_static_point_analysis(model):
    from ecd_opt.variation.static_point import analyse_static_point

    r = analyse_static_point(model=model)
    d = check_contract(r, plot=True)
    assert d["ratio"] == pytest.approx(r.ratio, rel=1e-15) and "E1_over_E2" not in d
    assert d["verdict"] == r.verdict and d["horizon"] == r.jacobi.b
    assert all("E1_over_E2" not in e for e in d["extremals"])


def test_classification_result(model):
    from ecd_opt.batch import BatchEvaluator
    from ecd_opt.classify.pipeline import classify_phi12

    vm = BatchEvaluator.from_config(model=model, chunk=1024, compile=False)
    r = classify_phi12(samples=2000, seed=1, eps=(0.0, 1.0), evaluator=vm)
    d = check_contract(r, plot=True)
    assert "dataset" not in d and len(d["per_eps"]) == 2


def test_job_efficiency_and_verification(default_job):
    job = default_job
    d = check_contract(job)
    assert d["price_of_second_law"] == json.loads(json.dumps(d["price_of_second_law"]))
    assert d["gamma_21"] == pytest.approx(job.gamma_result.gamma_21, rel=1e-15)
    assert "problem" not in d
    for res in (job.with_ecd, job.without_ecd):
        dr = check_contract(res)
        assert "config" not in dr and res.config is not None
        check_contract(res.verification)
        assert res.verification.success == res.verification.passed
        check_contract(res.verification.evaluation)
        for s in res.starts:
            check_contract(s)
    assert d["with_ecd"] == job.with_ecd.to_dict()


def test_verification_status_when_a_check_fails(default_job):
    rep = default_job.with_ecd.verification
    bad = dataclasses.replace(rep, success=False,
                              checks=tuple(dataclasses.replace(c, ok=False) for c in rep.checks))
    assert bad.status is SolveStatus.UNVERIFIED and not bad.passed
    assert "failed checks" in bad.message and bad.to_dict()["failures"]


# -- strict ------------------------------------------------------------------------------


def test_strict_raises_instead_of_warning(model):
    from ecd_opt.variation.jacobi import jacobi_test

    cfg = Config.from_dict({"gamma": {"starts": 1}})
    # one Ipopt iteration cannot converge: a warning, or SolverError with strict=True
    from ecd_opt.gamma import GammaProblem

    prob = GammaProblem.build(model=model, ipopt_options={"max_iter": 1})
    with pytest.warns(ConvergenceWarning):
        r = prob.solve(settings=cfg.gamma)
    assert not r.success
    with pytest.raises(SolverError):
        prob.solve(settings=cfg.gamma, strict=True)
    with warnings.catch_warnings():  # a successful integration neither warns nor raises
        warnings.simplefilter("error")
        assert jacobi_test(np.eye(2), np.eye(2), 1.0, strict=True).success


def test_run_job_strict_raises_on_failure(model):
    from ecd_opt.job import run_job

    cfg = Config.from_dict({"solve": {"gamma": 2.0, "starts": 1, "max_iter": 1}})
    with pytest.raises(SolverError, match="ecd-opt job"):
        run_job(cfg, model=model, strict=True)


# -- the efficiency result as the hub (acceptance) ---------------------------------------


def test_solve_efficiency_default_plot_and_pandas(tmp_path):
    pd = pytest.importorskip("pandas")
    from ecd_opt import solve_efficiency

    r = solve_efficiency(starts=2)  # gamma_21 computed, as the CLI does
    assert r.success and r.gamma == pytest.approx(1.64 / 0.75, rel=1e-6)
    figs = r.plot()
    assert set(figs) == {"joints", "torques", "powers", "energies", "path", "torque_speed",
                         "input_energy", "landscape"}  # the figures of ecd-opt solve (issue 22)
    plt.close("all")
    s = r.series()
    df = s.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns[:11]) == ["t", "q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "tau1",
                                     "tau2", "P1", "P2"]
    M = r.config.solve.fine_factor * r.config.quadrature.points
    assert len(df) == M and s.t.size == M
    # the series is the trajectory: its mean phi12 is the result's, q matches the Fourier series
    assert float(df["phi12"].mean()) == pytest.approx(r.phi12_avg, abs=1e-9)
    q, _, _ = r.trajectory.evaluate(s.t)
    assert np.max(np.abs(q - s.q)) < 1e-12
    path = s.to_csv(tmp_path / "cycle.csv")
    back = pd.read_csv(path)
    assert list(back.columns) == list(df.columns)
    assert np.allclose(back.to_numpy(), df.to_numpy(), rtol=1e-15, atol=0)
    small = r.series(points=64)
    assert small.t.size == 64 and np.allclose(small.q[:, ::16], s.q[:, ::256], atol=1e-12)


def test_to_pandas_without_pandas_says_what_to_install(default_job, monkeypatch, tmp_path):
    s = default_job.with_ecd.series(points=32)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"ecd_opt\[pandas\]"):
        s.to_pandas()
    text = s.to_csv(tmp_path / "c.csv").read_text().splitlines()  # CSV needs no pandas
    assert text[0].split(",")[:3] == ["t", "q1", "q2"] and len(text) == 33
