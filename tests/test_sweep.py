"""``ecd-opt sweep`` and parallel datasets: identical on every backend, failures as rows,
resume after a kill, bad specs rejected before any work."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from ecd_opt import _cache
from ecd_opt.classify import dataset as dsm
from ecd_opt.cli.main import main
from ecd_opt.config.classify import ClassifySettings
from ecd_opt.config.core import Config, load_config
from ecd_opt.errors import InputError
from ecd_opt.parallel import in_worker, open_executor
from ecd_opt.sweep import point as _point
from ecd_opt.sweep.grid import expand_grid
from ecd_opt.sweep.runner import run_sweep
from ecd_opt.sweep.table import JOURNAL_NAME

#: a small efficiency problem that verifies without refinement, with a small seeded
#: random screen (a few seconds a point)
SMALL = """
[fourier]
harmonics = 2
[quadrature]
points = 48
[solve]
starts = 1
screen = "random"
screen_budget = 200
polish = 1
fine_factor = 8
max_refinements = 0
eta_rtol = 0.01
[gamma]
starts = 2
"""

#: the same with a given gamma (no gamma solve): the [solve] table gets gamma = 2.2
SMALL_FIXED_GAMMA = SMALL.replace("[gamma]", "gamma = 2.2\n[gamma]")

GRID = """
[sweep]
"arm.m2" = [0.5, 1.0]
"task.force" = [[0.0, -2.0], [0.0, -5.0]]
"""

#: columns that must agree bitwise between backends (all but seconds and worker)
SAME = ("point", "arm.m2", "task.force", "eta", "eta_free", "price", "T", "phi12_avg",
        "E1_avg", "E2_avg", "energy_ratio", "gamma", "gamma_21", "local_optima", "success",
        "status", "message")


def _config(tmp_path, text, name="sweep.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.fixture()
def no_solves(monkeypatch):
    """Fail the test if any point is solved."""
    def boom(task):
        raise AssertionError("a point was solved")

    monkeypatch.setattr(_point, "solve_point", boom)


@pytest.fixture()
def counted(monkeypatch):
    """Count the solves of the serial backend (the real solve runs)."""
    calls = []
    real = _point.solve_point

    def count(task):
        calls.append(task.index)
        return real(task)

    monkeypatch.setattr(_point, "solve_point", count)
    return calls


# -- bad specs: exit 2, one line, nothing written, no solve -------------------------------

BAD_SPECS = [
    ('"arm.mass" = [1.0, 2.0]', "unknown key \"arm.mass\""),
    ('"robot.m2" = [1.0]', "no table [robot]"),
    ('"arm.m2" = []', "empty grid"),
    ('"arm.m2" = 0.5', "must be a non-empty list"),
    ('"arm.m2" = ["heavy"]', "arm.m2"),
    ('"task.force" = [[0.0, -2.0, 1.0]]', "task.force"),
    ('"arm.m2" = [1.0, -1.0]', "\"arm.m2\" = -1.0"),
    ('"task.force" = [[0.0, -2.0], [0.0, 5.0]]', "W_out"),
    ('"arm.m2" = [1.0, 1.0]', "repeats the value"),
    ('"sweep.x" = [1]', "no table [sweep]"),
    ('"fourier.harmonics" = [2, 20]', "quadrature.points must be >="),
    ('"efficiency.R" = [1.0]\n"drive.R" = [2.0]', "give it once"),
    ('"drive.bus" = ["both"]', "drive.bus"),
    ('"drive.viscous" = [[0.1, -0.1]]', "drive.viscous"),
    ('"drive.v_s" = [0.0]', "drive.v_s"),
    ('"springs.stiffness_max" = [[-1.0, 0.0]]', "springs.stiffness_max"),
    ('"springs.rest_range" = [[[0.5, -0.5], [-1.0, 1.0]]]', "springs.rest_range"),
]


@pytest.mark.parametrize("spec, match", BAD_SPECS)
def test_bad_sweep_specs_exit_2_before_any_work(tmp_path, capsys, no_solves, spec, match):
    cfg = _config(tmp_path, SMALL + "[sweep]\n" + spec + "\n")
    out = tmp_path / "out"
    code = main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert match in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("args, match", [
    (["--workers", "0"], "--workers must be an integer in"),
    (["--workers", "two"], "--workers must be an integer"),
    (["--scheduler", "threads"], "--scheduler must be one of"),
    (["--scheduler", "tcp://127.0.0.1:1"], "tcp://127.0.0.1:1"),
])
def test_bad_backend_exit_2_before_any_work(tmp_path, capsys, no_solves, args, match):
    cfg = _config(tmp_path, SMALL + GRID)
    out = tmp_path / "out"
    code = main(["sweep", "--config", str(cfg), "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_the_drive_terms_and_springs_can_be_swept(tmp_path, no_solves):
    spec = SMALL + """[sweep]
"drive.viscous" = [[0.0, 0.0], [0.05, 0.02]]
"drive.bus" = ["per_axis", "shared"]
"springs.stiffness_max" = [[0.0, 0.0], [5.0, 5.0]]
"springs.rest_range" = [[[-1.0, 1.0], [-2.0, 2.0]]]
"""
    pts = expand_grid(load_config(_config(tmp_path, spec)))
    assert len(pts) == 8
    last = pts[-1].config
    assert last.drive.viscous == (0.05, 0.02) and last.drive.bus == "shared"
    assert last.springs.mode == "codesign" and last.springs.stiffness_max == (5.0, 5.0)
    assert last.springs.rest_range == ((-1.0, 1.0), (-2.0, 2.0))
    assert pts[0].config.drive.viscous == (0.0, 0.0) and pts[0].config.drive.bus == "per_axis"


def test_a_config_without_a_sweep_table_is_an_input_error(tmp_path, no_solves):
    with pytest.raises(InputError, match=r"no \[sweep\] table"):
        run_sweep(load_config(_config(tmp_path, SMALL)))


def test_grid_is_the_full_product_last_key_fastest(tmp_path):
    pts = expand_grid(load_config(_config(tmp_path, SMALL + GRID)))
    assert [p.values for p in pts] == [
        {"arm.m2": 0.5, "task.force": [0.0, -2.0]}, {"arm.m2": 0.5, "task.force": [0.0, -5.0]},
        {"arm.m2": 1.0, "task.force": [0.0, -2.0]}, {"arm.m2": 1.0, "task.force": [0.0, -5.0]}]
    assert pts[3].config.arm.m2 == 1.0 and pts[3].config.task.force == (0.0, -5.0)
    assert pts[0].config.fourier.harmonics == 2  # the base config is kept
    # bare dotted keys are a nested TOML table: the same sweep
    bare = SMALL + "[sweep]\narm.m2 = [0.5, 1.0]\ntask.force = [[0.0, -2.0], [0.0, -5.0]]\n"
    assert [p.values for p in expand_grid(load_config(_config(tmp_path, bare, "b.toml")))] == \
        [p.values for p in pts]
    assert Config.from_dict(load_config(_config(tmp_path, SMALL + GRID)).to_dict()).sweep.keys \
        == ("arm.m2", "task.force")
    # the drive table under its old name, as the issue writes it
    drive = SMALL + '[sweep]\n"efficiency.R" = [0.1, 1.0]\n"drive.model" = ["electrical"]\n'
    pts = expand_grid(load_config(_config(tmp_path, drive, "d.toml")))
    assert [p.config.drive.R for p in pts] == [(0.1, 0.1), (1.0, 1.0)]
    assert all(p.config.drive.model == "electrical" for p in pts)


# -- a failing point is a row ---------------------------------------------------------------

def test_an_infeasible_point_is_a_row_and_exit_1(tmp_path, capsys):
    cfg = _config(tmp_path, SMALL_FIXED_GAMMA + '[sweep]\n"solve.tau_max" = [100.0, 0.05]\n')
    out = tmp_path / "out"
    code = main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(out),
                 "--no-plots"])
    err = capsys.readouterr().err
    assert code == 1
    assert "1 of 2 points failed" in err
    rows = json.loads((out / "sweep.json").read_text())["rows"]
    assert rows[0]["success"] and rows[0]["eta"] > 0.3
    assert not rows[1]["success"] and rows[1]["status"] != "solved" and rows[1]["eta"] is None
    with open(out / "sweep.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [r["success"] for r in table] == ["true", "false"]
    assert table[1]["status"] == rows[1]["status"]


def test_a_point_that_raises_is_an_error_row(tmp_path, monkeypatch):
    def broken(*a, **k):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(_point, "run_job", broken)
    res = run_sweep(load_config(_config(tmp_path, SMALL + '[sweep]\n"arm.m2" = [1.0]\n')))
    assert not res.success and res.rows[0]["status"] == "error"
    assert "solver exploded" in res.rows[0]["message"]
    # the package's result contract
    assert len(repr(res).splitlines()) <= 10 and "FAILED" in repr(res).upper()
    d = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert {"success", "status", "message", "stats", "keys", "rows", "failed"} <= set(d)
    assert d["status"] == "failed" and d["failed"] == 1 and "1 of 1" in res.summary()


# -- kill and rerun: only the missing points are solved -----------------------------------

def test_killed_sweep_resumes_and_solves_only_missing_points(tmp_path, monkeypatch):
    cfg = load_config(_config(tmp_path, SMALL_FIXED_GAMMA
                              + '[sweep]\n"arm.m2" = [0.5, 1.0, 2.0]\n'))
    out = tmp_path / "out"
    real = _point.solve_point
    calls = []

    def dies_at_third(task):
        calls.append(task.index)
        if len(calls) == 3:
            raise KeyboardInterrupt  # Ctrl-C (or a kill) during the third point
        return real(task)

    monkeypatch.setattr(_point, "solve_point", dies_at_third)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, out=out, plots=False)
    assert not (out / "sweep.csv").exists()
    lines = (out / JOURNAL_NAME).read_text().splitlines()
    assert len(lines) == 1 + 2  # header and two finished rows
    with open(out / JOURNAL_NAME, "a") as fh:
        fh.write('{"point": 2, "arm.m2": 2.0, "eta"')  # a row torn by the kill

    again = []

    def count(task):
        again.append(task.index)
        return real(task)

    monkeypatch.setattr(_point, "solve_point", count)
    res = run_sweep(cfg, out=out, plots=False)
    assert again == [calls[2]]
    assert res.stats["computed"] == 1 and res.stats["reused"] == 2 and res.success
    assert [r["point"] for r in res.rows] == [0, 1, 2]
    # a third run solves nothing and writes the same table
    again.clear()
    res2 = run_sweep(cfg, out=out, plots=False)
    assert again == [] and [r["eta"] for r in res2.rows] == [r["eta"] for r in res.rows]


def test_a_journal_of_another_sweep_is_refused(tmp_path, no_solves):
    out = tmp_path / "out"
    out.mkdir()
    (out / JOURNAL_NAME).write_text('{"fingerprint": "other", "keys": ["arm.m2"]}\n')
    cfg = load_config(_config(tmp_path, SMALL + '[sweep]\n"arm.m2" = [1.0]\n'))
    with pytest.raises(InputError, match="another sweep"):
        run_sweep(cfg, out=out)


# -- every backend gives the same table and the same dataset -------------------------------

def test_serial_sweep_builds_each_nlp_once_and_writes_figures(tmp_path, counted):
    _cache.clear_cache()
    out = tmp_path / "out"
    res = run_sweep(load_config(_config(tmp_path, SMALL + GRID)), out=out)
    assert res.success and sorted(counted) == [0, 1, 2, 3]
    assert _cache.build_count("efficiency") == 1 and _cache.build_count("gamma") == 1
    for name in ("sweep.csv", "sweep.json", "eta_vs_arm.m2.png", "eta_vs_task.force.png",
                 "heatmap.png"):
        assert (out / name).stat().st_size > 0
    rows = res.rows
    assert all(r["eta_free"] >= r["eta"] * (1 - 1e-6) for r in rows)
    assert rows[2]["gamma_21"] == pytest.approx(1.64 / 0.75, rel=1e-6)  # the paper's arm
    _cache.clear_cache()


def _small_dataset(executor=None):
    cfg = Config(classify=ClassifySettings(samples=2500, seed=11, chunk=512, compile=False))
    return dsm.make_dataset(cfg, executor=executor)


@pytest.mark.slow
def test_backends_give_bitwise_identical_sweeps_and_datasets(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(dsm, "BLOCK_ROWS", 1000)  # three blocks, the last one partial
    cfg = load_config(_config(tmp_path, SMALL + GRID))
    serial = run_sweep(cfg, backend="serial")
    ref = _small_dataset()
    procs = run_sweep(cfg, backend="processes", workers=2)
    with open_executor("processes", 2) as ex:
        data_p = _small_dataset(ex)
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0",
                                       scheduler_kwargs={"dashboard": False})
    try:
        dask = run_sweep(cfg, backend=cluster.scheduler_address)
        with open_executor(cluster.scheduler_address) as ex:
            data_d = _small_dataset(ex)
            assert ex.submit(in_worker).result() is True
        local = run_sweep(cfg, backend="local", workers=2)
    finally:
        cluster.close()
    for other in (procs, dask, local):
        assert [{k: r[k] for k in SAME} for r in other.rows] == \
            [{k: r[k] for k in SAME} for r in serial.rows]
    assert len({r["worker"] for r in dask.rows} | {r["worker"] for r in procs.rows}) >= 2
    for data in (data_p, data_d):
        for name in ("X", "phi12_avg", "E1_avg", "E2_avg"):
            assert np.array_equal(getattr(data, name), getattr(ref, name)), name
        assert data.stats["blocks"] == 3


def test_sample_block_is_a_bitwise_slice_of_the_samples():
    st = ClassifySettings(samples=777, seed=5, z_range=(-0.3, 0.2), T_range=(0.7, 4.0))
    X = dsm.sample_features(st, 10)
    for a, b in ((0, 1), (100, 377), (776, 777), (0, 777)):
        assert np.array_equal(dsm.sample_block(st, 10, a, b), X[a:b])


def test_serial_executor_dataset_is_the_default_one():
    ref = _small_dataset()
    with open_executor("serial") as ex:
        data = _small_dataset(ex)
    assert np.array_equal(data.phi12_avg, ref.phi12_avg) and np.array_equal(data.X, ref.X)
    # the workers report their backend (compile = False: the virtual machine)
    assert data.stats["compiled"] is False and ref.stats["compiled"] is False


def test_out_that_is_a_file_exit_2_before_any_work(tmp_path, capsys, no_solves):
    cfg = _config(tmp_path, SMALL + GRID)
    (tmp_path / "taken").write_text("x")
    code = main(["sweep", "--config", str(cfg), "--scheduler", "serial",
                 "--out", str(tmp_path / "taken")])
    assert code == 2 and "is not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("args, match", [
    (["--workers", "0"], "--workers must be an integer in"),
    (["--scheduler", "tcp://127.0.0.1:1"], "tcp://127.0.0.1:1"),
])
def test_classify_bad_backend_exit_2_nothing_written(tmp_path, capsys, args, match):
    out = tmp_path / "cl"
    code = main(["classify", "--samples", "100", "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2 and match in err and not out.exists()


def test_reused_nlps_give_the_answer_of_a_fresh_solve(tmp_path, model):
    """A point solved on a worker's cached NLPs (refined levels built by an earlier
    point included) is bitwise the point solved by a fresh ``run_job``."""
    import warnings

    from ecd_opt.job import run_job

    text = SMALL.replace("points = 48", "points = 24").replace(
        "max_refinements = 0", "max_refinements = 1").replace("eta_rtol = 0.01", "eta_rtol = 0.002")
    cfg = load_config(_config(tmp_path, text + '[sweep]\n"arm.m2" = [1.0, 0.8]\n'))
    _cache.clear_cache()
    res = run_sweep(cfg)
    _cache.clear_cache()
    refined = []
    for p, row in zip(expand_grid(cfg), res.rows):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            job = run_job(p.config, model=model, periods=0)  # as a sweep point runs it
        assert row["eta"] == (job.with_ecd.eta if job.with_ecd.success else None)
        assert row["eta_free"] == (job.without_ecd.eta if job.without_ecd.success else None)
        assert row["status"] == job.status.value
        refined.append(job.with_ecd.stats["refinements"])
    assert refined[0] >= 1  # the second point ran on a level the first one built


@pytest.mark.slow  # a full solve in a subprocess or two: the long suite
def test_a_spring_sweep_reports_the_spring_and_the_saving(tmp_path):
    spec = SMALL_FIXED_GAMMA + """[drive]
model = "electrical"
R = 1.0
k = 1.0
gear = 1.0
[sweep]
"springs.stiffness_max" = [[0.0, 0.0], [5.0, 5.0]]
"springs.rest_range" = [[[-3.0, 3.0], [-3.0, 3.0]]]
"""
    out = tmp_path / "out"
    res = run_sweep(load_config(_config(tmp_path, spec)), out=out, plots=False)
    assert res.success
    none, free = res.rows
    for r in res.rows:
        assert r["eta_rigid"] is not None and r["saving"] is not None
        assert all(0.0 <= k <= 5.0 + 1e-9 for k in r["spring_stiffness"])
        assert r["eta"] >= r["eta_rigid"] * (1 - 1e-6)  # zero stiffness is feasible
    assert none["spring_stiffness"] == [0.0, 0.0]
    assert none["eta"] == pytest.approx(none["eta_rigid"], rel=1e-6)
    assert abs(none["saving"]) <= 1e-6
    assert free["saving"] > 0.0 and max(free["spring_stiffness"]) > 0.0
    with open(out / "sweep.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert json.loads(table[1]["spring_stiffness"]) == free["spring_stiffness"]
