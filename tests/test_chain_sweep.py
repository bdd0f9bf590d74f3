"""``ecd-opt sweep`` and :func:`run_sweep` on chains of 3 to 6 links.

References: a sweep point is the main job of its config (:func:`ecd_opt.job.run_job` with
``periods = 0``, as a sweep point runs it), so its ``eta``, ``eta_free``, ``gamma_21``
and per-interface prices are the job's to :data:`JOB_RTOL`; a point of
``arm.n_links = 2`` is the two-link arm of the first two link tables (the same
:class:`~ecd_opt.params.ArmParams`, the same job); the keys of one link and of the
number of links put their values where ``[arm] links`` has them.
"""

from __future__ import annotations

import csv
import json
import math
import warnings

import pytest

from ecd_opt.cli.main import main
from ecd_opt.config.core import Config, load_config
from ecd_opt.errors import InputError
from ecd_opt.job import run_job
from ecd_opt.params import ArmParams
from ecd_opt.sweep import point as _point
from ecd_opt.sweep.grid import expand_grid
from ecd_opt.sweep.runner import run_sweep
from ecd_opt.sweep.table import columns

#: a sweep point against the job of its config (the same computation: bitwise in practice)
JOB_RTOL = 1e-12

#: a small three-link problem with free postures (the tip at A and B; ~2 s a point)
CHAIN = """
[arm]
links = [
    { m = 1.0, I = 0.1, l = 0.6, lc = 0.3 },
    { m = 1.2, I = 0.1, l = 0.7, lc = 0.3 },
    { m = 0.5, I = 0.05, l = 0.4, lc = 0.2 },
]
[task]
A = [1.0, -0.8]
B = [1.0, 0.4]
[fourier]
harmonics = 2
[quadrature]
points = 32
[solve]
starts = 1
screen = "random"
screen_budget = 100
polish = 1
fine_factor = 8
max_refinements = 0
eta_rtol = 0.01
[gamma]
starts = 2
"""

#: the same chain with a fourth link listed (for arm.n_links) and per-joint limits
FOUR = CHAIN.replace("    { m = 0.5, I = 0.05, l = 0.4, lc = 0.2 },\n",
                     "    { m = 0.5, I = 0.05, l = 0.4, lc = 0.2 },\n"
                     "    { m = 0.3, I = 0.02, l = 0.3, lc = 0.15 },\n"
                     ).replace("starts = 1\n", "starts = 1\ntau_max = [50.0, 40.0, 30.0, 20.0]\n"
                               "phi_min = [0.0, 0.5, \"free\"]\n", 1)


def _config(tmp_path, text, name="chain.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _job(cfg):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_job(cfg, periods=0)  # as a sweep point runs it


def _close(a, b):
    return a is not None and math.isclose(a, b, rel_tol=JOB_RTOL, abs_tol=0.0)


@pytest.fixture()
def counted(monkeypatch):
    """Count the points the serial backend solves (the real solve runs)."""
    calls = []
    real = _point.solve_point

    def count(task):
        calls.append(task.index)
        return real(task)

    monkeypatch.setattr(_point, "solve_point", count)
    return calls


@pytest.fixture()
def no_solves(monkeypatch):
    def boom(task):
        raise AssertionError("a point was solved")

    monkeypatch.setattr(_point, "solve_point", boom)


# -- the keys of a chain: no solve --------------------------------------------------------

def test_one_link_s_field_and_per_joint_lists_go_where_the_links_have_them(tmp_path):
    spec = CHAIN + """[sweep]
"arm.links.1.m" = [0.8, 2.0]
"solve.tau_max" = [[50.0, 40.0, 30.0]]
"solve.phi_min" = [[0.0, "free"]]
"""
    pts = expand_grid(load_config(_config(tmp_path, spec)))
    assert [p.config.arm.links[1].m for p in pts] == [0.8, 2.0]
    assert all(p.config.arm.links[0].m == 1.0 and p.config.arm.links[2].m == 0.5 for p in pts)
    assert pts[0].config.solve.tau_max == (50.0, 40.0, 30.0)
    assert pts[0].config.solve.phi_min == (0.0, "free")
    # a bare dotted key is the same sweep
    bare = CHAIN + "[sweep]\narm.links.1.m = [0.8, 2.0]\n"
    assert [p.values for p in expand_grid(load_config(_config(tmp_path, bare, "b.toml")))] \
        == [{"arm.links.1.m": 0.8}, {"arm.links.1.m": 2.0}]
    # the two-link arm has links 0 and 1 too: the same numbers as its keys m1 ... lc2
    two = expand_grid(Config(sweep={"arm.links.1.m": [0.5]}))[0].config
    assert two.arm == ArmParams(m2=0.5)
    # and a whole list of links makes a two-link base a chain (H and g of the base kept)
    link = {"m": 1.0, "I": 0.1, "l": 0.7, "lc": 0.3}
    pts = expand_grid(Config(task={"A": [1.0, -0.8], "B": [1.0, 0.4]},
                             sweep={"arm.links": [[link] * 2, [link] * 3]}))
    assert [p.config.n_links for p in pts] == [2, 3] and pts[1].config.arm.H == ArmParams().H


def test_n_links_takes_the_first_link_tables_and_their_joints(tmp_path):
    cfg = load_config(_config(tmp_path, FOUR + '[sweep]\n"arm.n_links" = [2, 3, 4]\n'))
    pts = expand_grid(cfg)
    assert [p.config.n_links for p in pts] == [2, 3, 4]
    listed = cfg.arm
    two = pts[0].config.arm
    a, b = listed.links[:2]
    assert two == ArmParams(m1=a.m, m2=b.m, I1=a.I, I2=b.I, l1=a.l, l2=b.l, lc1=a.lc, lc2=b.lc,
                            H=listed.H, g=listed.g)
    assert pts[1].config.arm.links == listed.links[:3] and pts[1].config.arm.H == listed.H
    assert [p.config.solve.tau_max for p in pts] == [(50.0, 40.0), (50.0, 40.0, 30.0),
                                                     (50.0, 40.0, 30.0, 20.0)]
    assert [p.config.solve.phi_min for p in pts] == [0.0, (0.0, 0.5), (0.0, 0.5, "free")]
    assert columns(("arm.n_links",), 4)[:8] == ("point", "arm.n_links", "eta", "eta_free",
                                                "price", "price_12", "price_23", "price_34")


BAD_CHAIN_SPECS = [
    ('"arm.n_links" = [2, 4]', '"arm.n_links" = 4', "allowed 2 to 3"),
    ('"arm.n_links" = [3, 7]', '"arm.n_links" = 7', "[2, 6]"),
    ('"arm.n_links" = [1]', '"arm.n_links" = 1', "[2, 6]"),
    ('"arm.n_links" = [2.5]', "arm.n_links", "integer"),
    ('"arm.links.3.m" = [1.0]', '"arm.links.3.m"', "arm.links[2]"),
    ('"arm.links.1.mass" = [1.0]', '"arm.links.1.mass"', "m, I, l, lc"),
    ('"arm.links.x.m" = [1.0]', "arm.links.x.m", "arm.links.<i>.<key>"),
    ('"arm.m2" = [1.0]', '"arm.m2"', "links.0.m"),
    ('"arm.links.0.m" = [-1.0]', '"arm.links.0.m" = -1.0', "arm.links[0].m"),
    ('"arm.links" = [[{ m = 1.0, I = 0.1, l = 0.6, lc = 0.3 }]]\n"arm.links.0.m" = [1.0]',
     '"arm.links"', "sweep one of them"),
    ('"solve.phi_min" = [[0.0, 0.0, 0.0]]', '"solve.phi_min"', "n - 1 = 2"),
    ('"solve.tau_max" = [[1.0, 2.0]]', '"solve.tau_max"', "the arm has 3 joints"),
    ('"task.elbow" = [[1, 1, 1]]', '"task.elbow"', "task.elbow"),
]


@pytest.mark.parametrize("spec, where, match", BAD_CHAIN_SPECS)
def test_bad_chain_keys_exit_2_one_line_naming_the_key(tmp_path, capsys, no_solves, spec,
                                                        where, match):
    cfg = _config(tmp_path, CHAIN + "[sweep]\n" + spec + "\n")
    out = tmp_path / "out"
    code = main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert where in err and match in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    with pytest.raises(InputError, match="sweep"):
        run_sweep(load_config(cfg))


# -- solved sweeps --------------------------------------------------------------------------

def test_cli_chain_sweep_writes_its_table_and_resumes(tmp_path, capsys, counted):
    out = tmp_path / "out"
    one = _config(tmp_path, CHAIN + '[sweep]\n"arm.links.1.m" = [1.2]\n')
    assert main(["-q", "sweep", "--config", str(one), "--scheduler", "serial",
                 "--out", str(out)]) == 0
    assert counted == [0]
    capsys.readouterr()
    # the grid grows by a value: only the new point is solved, the first is the journal's
    two = _config(tmp_path, CHAIN + '[sweep]\n"arm.links.1.m" = [1.2, 0.8]\n', "two.toml")
    counted.clear()
    assert main(["-q", "sweep", "--config", str(two), "--scheduler", "serial",
                 "--out", str(out), "--json"]) == 0
    assert counted == [1]
    doc = json.loads(capsys.readouterr().out)
    assert doc["stats"]["reused"] == 1 and doc["stats"]["computed"] == 1
    with open(out / "sweep.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [r["arm.links.1.m"] for r in table] == ["1.2", "0.8"]
    assert all(r["success"] == "true" and float(r["eta"]) > 0 for r in table)
    for c in ("price_12", "price_23", "phi23_avg", "E3_avg", "gamma_21"):
        assert all(r[c] != "" for r in table), c
    assert (out / "eta_vs_arm.links.1.m.png").stat().st_size > 0


def test_n_links_sweep_points_are_the_jobs_of_their_arms(tmp_path):
    """The sweep over ``arm.n_links`` of the three-link chain: its two-link point is the
    two-link arm's job, its three-link point the chain's, and the columns of interface 23
    and link 3 are empty for the two-link point."""
    cfg = load_config(_config(tmp_path, CHAIN + '[sweep]\n"arm.n_links" = [2, 3]\n'))
    res = run_sweep(cfg)
    assert res.success, res.summary()
    two, three = res.rows
    pts = expand_grid(cfg)
    a, b = cfg.arm.links[:2]
    arm = ArmParams(m1=a.m, m2=b.m, I1=a.I, I2=b.I, l1=a.l, l2=b.l, lc1=a.lc, lc2=b.lc,
                    H=cfg.arm.H, g=cfg.arm.g)
    assert pts[0].config.arm == arm
    job2 = _job(Config.from_dict({**pts[0].config.to_dict(), "arm": arm.to_dict()}))
    job3 = _job(pts[1].config)
    for row, job in ((two, job2), (three, job3)):
        assert _close(row["eta"], job.with_ecd.eta) and _close(row["eta_free"], job.without_ecd.eta)
        assert _close(row["gamma_21"], job.gamma) and row["status"] == job.status.value
    assert _close(two["price_12"], job2.with_ecd.multipliers["ecd_class"])
    for i, name in enumerate(("price_12", "price_23")):  # the job's price per interface
        assert _close(three[name], job3.price["interfaces"][i]["multiplier"])
    assert _close(three["phi23_avg"], job3.with_ecd.phi_avg[1])
    assert _close(three["E3_avg"], job3.with_ecd.E_avg[2])
    assert two["price_23"] is None and two["phi23_avg"] is None and two["E3_avg"] is None
    frame = res.to_pandas()
    assert list(frame.columns) == list(columns(res.keys, 3))
    assert math.isnan(frame["E3_avg"][0]) and frame["E3_avg"][1] == three["E3_avg"]


@pytest.mark.slow  # worker processes and a Dask cluster
def test_a_chain_sweep_is_the_same_on_processes_and_dask(tmp_path):
    distributed = pytest.importorskip("distributed")
    cfg = load_config(_config(tmp_path, CHAIN + '[sweep]\n"arm.links.2.m" = [0.5, 0.3]\n'))
    serial = run_sweep(cfg, backend="serial")
    procs = run_sweep(cfg, backend="processes", workers=2)
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0",
                                       scheduler_kwargs={"dashboard": False})
    try:
        dask = run_sweep(cfg, backend=cluster.scheduler_address)
    finally:
        cluster.close()
    assert serial.success
    same = [c for c in serial.columns if c not in ("seconds", "worker")]
    for other in (procs, dask):
        assert [{c: r[c] for c in same} for r in other.rows] == \
            [{c: r[c] for c in same} for r in serial.rows]


@pytest.mark.slow  # six points on two worker processes (about half a minute)
def test_a_larger_chain_sweep_over_links_and_a_link_s_mass(tmp_path, capsys):
    spec = FOUR.replace('0.5, "free"', '0.0, "free"') + \
        '[sweep]\n"arm.n_links" = [2, 3, 4]\n"arm.links.3.m" = [0.3, 0.6]\n'
    out = tmp_path / "out"
    code = main(["-q", "sweep", "--config", str(_config(tmp_path, spec)), "--scheduler",
                 "processes", "--workers", "2", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    with open(out / "sweep.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [(r["arm.n_links"], r["arm.links.3.m"]) for r in table] == [
        (n, m) for n in ("2", "3", "4") for m in ("0.3", "0.6")]
    for r in table:
        n = int(r["arm.n_links"])
        assert r["success"] == "true" and float(r["eta"]) > 0
        for i in range(1, 4):  # the interfaces of the point's chain, blank beyond
            assert (r[f"price_{i}{i + 1}"] != "") == (i < n)
        assert (r["E4_avg"] != "") == (n == 4) and (r["phi34_avg"] != "") == (n == 4)
    # the mass of link 4 is no part of the chains of 2 and 3 links: the same optimum
    assert table[0]["eta"] == table[1]["eta"] and table[2]["eta"] == table[3]["eta"]
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["columns"] == list(columns(("arm.n_links", "arm.links.3.m"), 4))
    assert doc["rows"][0]["E3_avg"] is None
    for name in ("eta_vs_arm.n_links.png", "eta_vs_arm.links.3.m.png", "heatmap.png"):
        assert (out / name).stat().st_size > 0


def test_a_journal_row_with_a_bad_chain_number_is_skipped(tmp_path):
    from ecd_opt.sweep.table import SweepJournal

    path = tmp_path / "sweep.rows.jsonl"
    good = {"point": 0, "success": True, "status": "solved", "eta": 0.5, "price_23": -1e-3,
            "phi23_avg": 0.0, "E3_avg": 8.0}
    bad = {**good, "point": 1, "price_23": "cheap"}
    path.write_text("\n".join(json.dumps(x) for x in ({"fingerprint": "f"}, good, bad)) + "\n")
    assert SweepJournal.read_rows(path, "f") == [good]
