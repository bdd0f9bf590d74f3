"""The main job: gamma, both optima, the price of the second law, the files.

References: ``gamma_21 = 1.64 / 0.75`` (``docs/conventions.md`` section 6); the
relaxation order ``eta_without >= eta_with``; ``trajectory.npz`` against an
independent re-evaluation of the returned coefficients; the GIF's frame
count read back with Pillow.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from PIL import Image
from references import GAMMA_21

from ecd_opt.config.core import Config
from ecd_opt.job import price_of_second_law, run_job
from ecd_opt.reports import FIGURE_NAMES, write_job_outputs

GAMMA_RTOL = 1e-6
ETA_RTOL = 1e-3
SERIES_RTOL = 1e-10
STARTS = 2


@pytest.fixture(scope="module")
def job(default_job):
    """``run_job(Config(), starts=2)`` (the session fixture of conftest)."""
    return default_job


@pytest.fixture(scope="module")
def outdir(job, tmp_path_factory):
    out = tmp_path_factory.mktemp("job") / "results"
    write_job_outputs(job, out)
    return out


def test_job_succeeds_with_computed_gamma(job):
    assert job.success, job.summary()
    assert job.gamma_source == "computed"
    assert job.gamma == pytest.approx(GAMMA_21, rel=GAMMA_RTOL)
    assert job.with_ecd.success and job.without_ecd.success
    assert job.without_ecd.eta >= job.with_ecd.eta * (1 - ETA_RTOL)
    assert any("cannot bind" in n or "can never bind" in n for n in job.notes)


def test_price_of_second_law(job):
    p = job.price
    assert p == price_of_second_law(job.with_ecd, job.without_ecd)
    assert p["delta_eta"] == pytest.approx(job.without_ecd.eta - job.with_ecd.eta, abs=0)
    for side, res in (("with_ecd", job.with_ecd), ("without_ecd", job.without_ecd)):
        assert p[side]["eta"] == res.eta and p[side]["T"] == res.T
        assert p[side]["energy_ratio"] == pytest.approx(res.E1_avg / res.E2_avg, rel=1e-12)
    text = job.summary()
    assert "with ECD" in text and "without ECD" in text and "price" in text


def test_result_json_has_every_field(outdir, job):
    d = json.loads((outdir / "result.json").read_text())
    assert d["success"] is True and d["gamma_21"] == pytest.approx(GAMMA_21, rel=GAMMA_RTOL)
    for side in ("with_ecd", "without_ecd"):
        r = d[side]
        for key in ("success", "status", "message", "stats", "E1_avg", "E2_avg", "phi12_avg",
                    "E_in", "W_out", "eta", "T", "z", "c", "starts", "constraint_slacks",
                    "verification", "energy_ratio", "gamma"):
            assert key in r, key
        assert len(r["starts"]) >= STARTS
        assert all("status" in s for s in r["starts"])
        assert "iterations" in r["stats"]
    assert d["with_ecd"]["eta"] == pytest.approx(job.with_ecd.eta, rel=1e-15)
    assert d["config"]["solve"]["T_max"] == 10.0


def test_trajectory_npz_matches_an_independent_evaluation(outdir, job, model):
    data = np.load(outdir / "trajectory.npz")
    for key in ("t", "q", "dq", "ddq", "tau", "joint_power", "phi12", "E1", "E2", "ee",
                "free_q", "free_tau"):
        assert key in data.files, key
    traj = job.with_ecd.trajectory
    t = data["t"]
    assert t.size == 16 * 64 and t[-1] < traj.T
    q, dq, ddq = traj.evaluate(t)
    np.testing.assert_allclose(data["q"], q, rtol=SERIES_RTOL, atol=1e-12)
    np.testing.assert_allclose(data["dq"], dq, rtol=SERIES_RTOL, atol=1e-12)
    cfg = Config()
    tau = np.asarray(model.inverse_dynamics.map(t.size)(q, dq, ddq, np.asarray(cfg.task.force),
                                                         cfg.arm.to_vector()))
    np.testing.assert_allclose(data["tau"], tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(data["joint_power"], tau * dq, rtol=1e-9, atol=1e-9)
    E1 = np.asarray(model.energies.map(t.size)(q, dq, cfg.arm.to_vector())[4]).ravel()
    np.testing.assert_allclose(data["E1"], E1, rtol=1e-12)
    assert float(np.mean(data["phi12"])) == pytest.approx(job.with_ecd.phi12_avg, abs=1e-9)


def test_figures_and_gif(outdir):
    for name in FIGURE_NAMES:
        p = outdir / name
        assert p.is_file() and p.stat().st_size > 1000, name
    with Image.open(outdir / "cycle.gif") as im:  # real-time playback, >= 480 px
        assert min(im.size) >= 480
        total = 0
        for k in range(im.n_frames):
            im.seek(k)
            total += im.info["duration"]
    data = np.load(outdir / "trajectory.npz")
    assert total / 1000 == pytest.approx(float(data["T"]), rel=0.02)


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_side_process_writes_the_same_figures(outdir, job, tmp_path):
    """The cycle figures drawn in a second process are the serial ones, byte for byte."""
    out = tmp_path / "side"
    paths = write_job_outputs(job, out, side_process=True)
    assert sorted(p.name for p in paths) == sorted(p.name for p in outdir.iterdir())
    for name in ("joints.png", "torques.png", "cycle.gif", "eta_T.png"):
        assert (out / name).read_bytes() == (outdir / name).read_bytes(), name
    uid = re.compile(rb"[0-9a-f]{32}")  # the jshtml player's random element id
    assert uid.sub(b"", (out / "cycle.html").read_bytes()) == uid.sub(
        b"", (outdir / "cycle.html").read_bytes())


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_given_gamma_skips_gamma_solve(model):
    cfg = Config.from_dict({"solve": {"gamma": 3.0, "starts": 1}})
    res = run_job(cfg, model=model, periods=0)  # no eta_T stage: this is about gamma
    assert res.gamma_source == "config" and res.gamma == 3.0 and res.gamma_result is None
    assert res.to_dict()["gamma_21"] is None


def test_near_free_motion_is_reported():
    """A lossless spring-loaded optimum with E_in -> 0 gets a note saying why."""
    from types import SimpleNamespace

    from ecd_opt.job import NEAR_FREE, _notes

    free = SimpleNamespace(success=False, E_in=1.2e-4, W_out=6.0, eta=6.0 / 1.2e-4)
    notes = _notes(None, 2.0, free, free)
    assert len(notes) == 1 and notes[0].startswith("near-free motion: the optimum needs")
    assert "drive.viscous" in notes[0]
    normal = SimpleNamespace(success=False, E_in=6.0 / 0.5, W_out=6.0, eta=0.5)
    assert _notes(None, 2.0, normal, normal) == []
    edge = SimpleNamespace(success=False, E_in=NEAR_FREE * 6.0, W_out=6.0, eta=1e3)
    assert _notes(None, 2.0, edge, edge) == []
