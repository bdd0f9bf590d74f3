"""Any motion is a first-class result (issue 22): series, figures and files of an evaluation.

References: the evaluation of a solve's own optimum (its coefficients, period
and spring) must give the solve's own time series (both are the cycle-average
graph at the same nodes: equal to 1e-12); ``plot()`` of an optimum, an
evaluation and a series is one dict of the figures ``ecd-opt solve`` writes.
"""

from __future__ import annotations

import json
import re

import matplotlib.pyplot as plt
import numpy as np
import pytest

import ecd_opt
from ecd_opt.cli.main import main
from ecd_opt.evaluate import Evaluator
from ecd_opt.series import CYCLE_FIGURES, SERIES_NAMES

#: the evaluation's series against the solve's own
SAME = 1e-12
#: a reference to a script, a stylesheet or a font fetched over the network
REMOTE = re.compile(r"""<script[^>]*\bsrc=["']?(?:https?:)?//"""
                    r"""|<link[^>]*\bhref=["']?(?:https?:)?//"""
                    r"""|@import\s+(?:url\()?["']?(?:https?:)?//|url\(["']?(?:https?:)?//""",
                    re.I)


def remote_references(html: str) -> list[str]:
    """The places in ``html`` that would fetch a script, style or font from the network."""
    return [m.group(0) for m in REMOTE.finditer(html)]


def test_remote_reference_finder():
    assert remote_references('<link rel="stylesheet" href="https://cdn.x/fa.css">')
    assert remote_references("<script src='//cdn.x/m.js'></script>")
    assert remote_references("<style>@font-face{src:url(https://f.x/a.woff)}</style>")
    assert not remote_references('<a href="https://github.com/x">x</a><script src="_static/m.js">')


def test_series_of_a_solves_optimum_is_the_solves_series(default_job, model):
    opt = default_job.with_ecd
    ev = Evaluator.from_config(opt.config, model=model, fine_factor=opt.config.solve.fine_factor)
    res = ev.evaluate(opt.trajectory, spring=opt.spring)
    mine, theirs = res.series(), opt.series()
    for key in SERIES_NAMES:
        a, b = getattr(mine, key), getattr(theirs, key)
        assert a.shape == b.shape
        assert np.max(np.abs(a - b)) <= SAME * max(1.0, float(np.max(np.abs(b)))), key
    assert list(mine.columns()) == list(theirs.columns())
    assert mine.to_pandas().shape == theirs.to_pandas().shape
    assert res.eta == pytest.approx(opt.eta, rel=1e-9)
    assert np.array_equal(res.c, opt.c) and res.config is opt.config


def test_plot_returns_the_documented_figures(default_job, evaluator):
    opt = default_job.with_ecd
    figs = opt.plot()
    assert list(figs) == [*CYCLE_FIGURES, "landscape"]
    legend = [t.get_text() for t in figs["path"].axes[0].get_legend().get_texts()]
    assert "arm at A" in legend and any(x.startswith("F_ext") for x in legend)
    plt.close("all")
    res = evaluator.evaluate(evaluator.default_trajectory())
    figs = res.plot()
    assert list(figs) == list(CYCLE_FIGURES)
    legend = [t.get_text() for t in figs["path"].axes[0].get_legend().get_texts()]
    assert "motion: out A -> B" in legend and any(x.startswith("F_ext") for x in legend)
    plt.close("all")
    assert list(res.plot(names=["path"])) == ["path"]
    assert list(opt.plot(names=["landscape", "joints"])) == ["joints", "landscape"]
    plt.close("all")
    _, ax = plt.subplots()
    for obj in (opt, res, res.series()):
        with pytest.raises(TypeError, match="plot_path"):
            obj.plot(ax=ax)
    assert res.series().plot_path(ax=ax) is ax
    plt.close("all")


def test_top_level_dir_shows_only_public_names():
    names = dir(ecd_opt)
    for private in ("Any", "TYPE_CHECKING", "annotations", "importlib"):
        assert private not in names
    assert {"fit_samples", "evaluate_samples", "Evaluator", "__version__"} <= set(names)
    assert set(ecd_opt.__all__) <= set(names)
    for name in ecd_opt.__all__:
        assert getattr(ecd_opt, name) is not None


def test_evaluate_out_writes_the_files_of_a_solve(tmp_path, capsys):
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps({"T": 2.0, "z": [0.05] + [0.0] * 9}))
    out = tmp_path / "ev"
    assert main(["evaluate", "--trajectory", str(traj), "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == json.loads((out / "evaluation.json").read_text())
    assert doc["trajectory"]["T"] == 2.0 and "config" in doc and len(doc["c"]) == 18
    names = {p.name for p in out.iterdir()}
    expected = {"evaluation.json", "trajectory.npz", *(f"{n}.png" for n in CYCLE_FIGURES),
                "cycle.gif", "cycle.html"}
    assert names == expected | {".ecd-opt-run.json"}
    manifest = json.loads((out / ".ecd-opt-run.json").read_text())
    assert manifest["command"] == "evaluate"
    with np.load(out / "trajectory.npz") as z:
        assert set(SERIES_NAMES) | {"T"} == set(z.files)
    assert not remote_references((out / "cycle.html").read_text())  # plays offline
    assert (out / "cycle.html").read_text().count("<svg") == 9  # the player's icons
    # a second run replaces its own files; a folder with a user's file is refused
    assert main(["evaluate", "--trajectory", str(traj), "--out", str(out), "--no-plots"]) == 0
    assert {p.name for p in out.iterdir()} == {"evaluation.json", "trajectory.npz",
                                               ".ecd-opt-run.json"}
    capsys.readouterr()
    (out / "notes.txt").write_text("mine")
    assert main(["evaluate", "--trajectory", str(traj), "--out", str(out)]) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine"


def test_evaluate_out_is_checked_before_the_work(tmp_path, capsys):
    traj = tmp_path / "t.json"
    traj.write_text(json.dumps({"T": 0, "z": [0.0] * 10}))
    out = tmp_path / "ev"
    assert main(["evaluate", "--trajectory", str(traj), "--out", str(out)]) == 2
    assert not out.exists()
    assert main(["evaluate", "--trajectory", str(traj), "--no-plots"]) == 2
    assert capsys.readouterr().err.count("\n") == 2


def test_reprs_round_floats_as_the_summary_does(evaluator):
    from ecd_opt import ArmParams, Task
    from ecd_opt._repr import rounded

    assert "lc1=0.16," in repr(ArmParams())  # the default is 0.2 * 0.8 = 0.16000000000000003
    assert repr(Task()).startswith("Task(A=(1.0, -0.8), B=(1.0, 0.4)")
    traj = evaluator.trajectory(np.linspace(-0.1, 0.1, 10) / 3, 2.0)
    numbers = re.findall(r"-?\d+\.\d+(?:e-?\d+)?", repr(traj))
    assert numbers and all(len(x.lstrip("-").split("e")[0].replace(".", "").lstrip("0")) <= 6
                           for x in numbers), repr(traj)
    assert rounded({"a": (1 / 3, [2 / 3])}) == "{'a': (0.333333, [0.666667])}"
    assert rounded(np.array([1 / 3, np.inf])) == "array([0.333333, inf])"


def test_an_optimum_plots_with_the_free_optimum_overlaid(default_job):
    job = default_job
    figs = job.with_ecd.plot(names=["path", "landscape"], free=job.without_ecd)
    labels = [t.get_text() for t in figs["path"].axes[0].get_legend().get_texts()]
    assert "without ECD" in labels and "with ECD: out A -> B" in labels
    labels = [t.get_text() for t in figs["landscape"].axes[0].get_legend().get_texts()]
    assert "with ECD" in labels and "without ECD" in labels
    assert list(job.plot()) == [*CYCLE_FIGURES, "landscape"]  # the job's: its ECD optimum's
    plt.close("all")
