"""Hostile input, interrupts and races against the CLI (the catalogue of issue 10).

Every hostile row: the exit code, exactly one line on stderr naming the key,
nothing written. The must-succeed rows are valid extremes (``tb_fraction``
0.25 and 0.75, ``elbow = -1``, ``harmonics = 2``, a point next to the
workspace boundary, negative ``--at`` angles). References: the allowed
ranges in the docstrings of the config tables; the positive part of
``cos(w (t - c)) - cos(w d)`` integrates to ``2 sin(w d) / w - 2 d cos(w d)``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from ecd_opt._rundir import MANIFEST
from ecd_opt.cli.main import main

#: near machine precision of the exact positive part on a resolved excursion
TOL_EXACT = 1e-13
#: a concurrent second run must give up long before the first one finishes [s]
AT_ONCE = 3.0

HUGE = "9" * 400
ZEROS = [0.0] * 10  # the free coefficients of the default 4 harmonics


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _cases() -> list[tuple[str, dict[str, str], list[str], int, str]]:
    """``(id, files, argv, exit code, key on stderr)``; ``{name}`` in argv is a file's path."""
    traj = {"T": 2.0, "z": ZEROS}

    def t(**kw: object) -> str:
        return json.dumps({**traj, **kw})

    ev = ["evaluate", "--config", "{c.toml}", "--trajectory", "{t.json}"]
    good = {"c.toml": "", "t.json": t()}
    rows = [
        # 1: strings and booleans are not numbers
        ("m1-str", {**good, "c.toml": '[arm]\nm1 = "2.0"\n'}, ev, 2, "arm.m1"),
        ("m1-bool", {**good, "c.toml": "[arm]\nm1 = true\n"}, ev, 2, "arm.m1"),
        ("force-bool", {**good, "c.toml": "[task]\nforce = [true, false]\n"}, ev, 2,
         "task.force[0]"),
        ("R-str", {**good, "c.toml": '[drive]\nR = "1"\n'}, ev, 2, "drive.R"),
        ("tau-bool", {**good, "c.toml": "[solve]\ntau_max = true\n"}, ev, 2, "solve.tau_max"),
        ("eps-bool", {**good, "c.toml": "[classify]\neps = [true]\n"}, ev, 2, "classify.eps[0]"),
        ("T-str", {**good, "t.json": t(T="2")}, ev, 2, "trajectory.T"),
        ("T-bool", {**good, "t.json": t(T=True)}, ev, 2, "trajectory.T"),
        ("z-str", {**good, "t.json": t(z=["0"] * 10)}, ev, 2, "trajectory.z[0]"),
        ("elbow-bool", {**good, "c.toml": "[task]\nelbow = true\n"}, ev, 2, "task.elbow"),
        # 2: huge integer literals
        ("m1-400-digits", {**good, "c.toml": f"[arm]\nm1 = {HUGE}\n"}, ev, 2, "arm.m1"),
        ("m1-5000-digits", {**good, "c.toml": "[arm]\nm1 = " + "9" * 5000 + "\n"}, ev, 2,
         "config file"),
        ("T-400-digits", {**good, "t.json": f'{{"T": {HUGE}, "z": {ZEROS}}}'}, ev, 2,
         "trajectory.T"),
        ("T-5000-digits", {**good, "t.json": '{"T": ' + "9" * 5000 + "}"}, ev, 2,
         "trajectory file"),
        # 3: values whose results would overflow
        ("m1-1e308", {**good, "c.toml": "[arm]\nm1 = 1e308\n"}, ev, 2, "arm.m1"),
        ("H-1e308", {**good, "c.toml": "[arm]\nH = 1e308\n"}, ev, 2, "arm.H"),
        ("force-1e308", {**good, "c.toml": "[task]\nforce = [1e308, 1e308]\n"}, ev, 2,
         "task.force[0]"),
        ("k-denormal", {**good, "c.toml": '[drive]\nmodel = "electrical"\nk = 5e-324\n'},
         ev, 2, "drive.k[0]"),
        ("T-denormal", {**good, "t.json": t(T=5e-324)}, ev, 2, "trajectory.T"),
        ("z-1e300", {**good, "t.json": t(z=[1e300] + ZEROS[1:])}, ev, 2, "trajectory.z"),
        # 4: extreme finite values
        ("T-1e-300", {**good, "t.json": t(T=1e-300)}, ev, 2, "trajectory.T"),
        ("solve-T-tiny", {**good, "c.toml": "[solve]\nT_min = 1e-300\nT_max = 1e-299\n"}, ev, 2,
         "solve.T_min"),
        ("gamma-amplitude", {**good, "c.toml": "[gamma]\namplitude = 1e308\n"}, ev, 2,
         "gamma.amplitude"),
        ("horizon-1e308", {}, ["variation", "--horizon", "1e308"], 2, "horizon"),
        ("samples-1e14", {}, ["classify", "--samples", "100000000000000", "--out", "o"], 2,
         "samples"),
        # 5: runs for ever
        ("horizon-1e5", {}, ["variation", "--horizon", "1e5"], 2, "horizon"),
        ("solve-too-big", {"c.toml": "[fourier]\nharmonics = 64\n[quadrature]\npoints = 512\n"},
         ["solve", "--config", "{c.toml}", "--out", "o"], 2, "fourier.harmonics"),
        # 6: output paths checked before the work
        ("out-through-file", {"f": "x"}, ["solve", "--out", "{f}/sub"], 2, "--out"),
        ("out-proc", {}, ["solve", "--out", "/proc/ecd-opt-x"], 2, "--out"),
        ("out-long-name", {}, ["solve", "--out", "n" * 300], 2, "--out"),
        ("classify-out-file", {"f": "x"}, ["classify", "--out", "{f}"], 2, "--out"),
        ("gamma-plot-through-file", {"f": "x"}, ["gamma", "--plot", "{f}/x.png"], 2, "--plot"),
        ("gamma-plot-format", {}, ["gamma", "--plot", "w.xyz"], 2, "--plot"),
        ("variation-plot-proc", {}, ["variation", "--plot", "/proc/x.png"], 2, "--plot"),
        ("out-user-files", {"o/mine.txt": "keep"}, ["solve", "--out", "o"], 2, "--out"),
        # 9: an empty folder name
        ("out-empty", {}, ["solve", "--out", ""], 2, "--out"),
        ("classify-out-empty", {}, ["classify", "--out", ""], 2, "--out"),
        # 12: the classify minimum names the option
        ("samples-10", {}, ["classify", "--samples", "10", "--out", "o"], 2, "--samples"),
        # 13: --at takes two numbers
        ("at-three", {}, ["variation", "--at", "1,2,3"], 2, "--at"),
        ("at-word", {}, ["variation", "--at", "x", "y"], 2, "--at"),
    ]
    ok = [
        ("tb-0.25", {**good, "c.toml": "[task]\ntb_fraction = 0.25\n"}, ev, 0, ""),
        ("tb-0.75", {**good, "c.toml": "[task]\ntb_fraction = 0.75\n"}, ev, 0, ""),
        ("elbow-minus", {**good, "c.toml": "[task]\nelbow = -1\n"}, ev, 0, ""),
        ("harmonics-2", {"c.toml": "[fourier]\nharmonics = 2\n", "t.json": t(z=[0.1, -0.1])},
         ev, 0, ""),
        ("near-singular-A", {**good, "c.toml": "[task]\nA = [1.79999, 0.0]\n"}, ev, 0, ""),
        ("extreme-arm", {"c.toml": ("[arm]\nm1 = 1e4\nm2 = 1e-3\nI1 = 1e-9\ng = 250.0\n"
                                    "[task]\nforce = [1e6, -1e6]\n"),
                         "t.json": t(T=1e-3, z=[1e3] * 10)}, ev, 0, ""),
        # negative angles parse (the hanging extremal, to the residual tolerance EL_ATOL)
        ("at-negative-comma", {}, ["variation", "--at", "-1.570796,0", "--horizon", "1"], 0, ""),
        ("at-negative-pair", {}, ["variation", "--at", "-1.570796", "0", "--horizon", "1"], 0,
         ""),

    ]
    return rows + ok


CASES = _cases()


@pytest.mark.parametrize("files, argv, code, key", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_cli_case(tmp_path, monkeypatch, capsys, files, argv, code, key):
    monkeypatch.chdir(tmp_path)
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    before = _files(tmp_path)
    args = list(argv)
    for name in files:
        args = [a.replace("{" + name + "}", str(tmp_path / name)) for a in args]
    assert main(args) == code
    out, err = capsys.readouterr()
    if code == 0:
        assert err == ""
        assert "nan" not in out.lower() and "inf " not in out.lower()
    else:
        assert err.count("\n") == 1 and key in err, err
        assert "Traceback" not in err
    assert _files(tmp_path) == before  # nothing written (the variation rows write nothing)


def test_non_finite_result_is_a_failure():
    from ecd_opt.cli._common import require_finite
    from ecd_opt.errors import NonFiniteResultError

    require_finite({"E_in": 1.0, "work": [1.0, 2.0]})
    with pytest.raises(NonFiniteResultError, match=r"work\[1\]"):
        require_finite({"E_in": 1.0, "work": [1.0, float("nan")]})


def test_large_solve_warns(caplog):
    from ecd_opt.config.core import load_config
    from ecd_opt.config.size import check_solve_size

    cfg_text = "[fourier]\nharmonics = 50\n[quadrature]\npoints = 256\n"
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "c.toml"
        p.write_text(cfg_text)
        with caplog.at_level(logging.WARNING):
            check_solve_size(load_config(p))
    assert "expect a run of many minutes" in caplog.text


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_destination(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert main(["solve", "--out", str(ro / "D")]) == 2
        assert "--out" in capsys.readouterr().err
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


# ---- run folders: one unit -------------------------------------------------------------

#: a verified solve in a few seconds: 2 harmonics, 32 nodes, one start, gamma given
SMALL_SOLVE = ("[fourier]\nharmonics = 2\n[quadrature]\npoints = 32\n"
               "[solve]\nstarts = 1\ngamma = 2.5\n")
#: the default problem without figures: 6.5 s on the 2-core machine, so that a second run
#: that gives up at once (after its imports, about 1.3 s beside the first) is seen to
#: (the small solve took 3.9 s there once the NLP's derivatives got faster)
LONG_SOLVE = "[solve]\ngamma = 2.5\n"


def _manifest_matches(folder: Path) -> None:
    import hashlib

    man = json.loads((folder / MANIFEST).read_text())
    assert man["complete"] is True
    names = {p.name for p in folder.iterdir()} - {MANIFEST}
    assert names == set(man["files"])
    for name, digest in man["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest


@pytest.mark.slow  # a whole job (about 10 s alone): the long suite
def test_earlier_run_is_replaced_not_mixed(tmp_path, capsys):
    # an earlier run: files its manifest lists (this one had figures, the new one has none)
    import hashlib

    out = tmp_path / "D"
    out.mkdir()
    files = {}
    for name in ("joints.png", "cycle.gif", "result.json"):
        (out / name).write_text("old")
        files[name] = hashlib.sha256(b"old").hexdigest()
    (out / MANIFEST).write_text(json.dumps({"command": "solve", "files": files}))
    cfg = tmp_path / "c.toml"
    cfg.write_text(SMALL_SOLVE)
    assert main(["solve", "--config", str(cfg), "--out", str(out), "--no-plots"]) == 0
    assert {p.name for p in out.iterdir()} == {"result.json", "trajectory.npz", MANIFEST}
    _manifest_matches(out)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_classify_over_a_folder_named_like_an_output(tmp_path, capsys):
    # issue 25: a folder named like an output is a user's folder, not an earlier run's file
    out = tmp_path / "o"
    (out / "band.png").mkdir(parents=True)
    (out / "band.png" / "notes.txt").write_text("mine")
    cfg = tmp_path / "c.toml"
    cfg.write_text("[classify]\ncompile = false\nchunk = 1024\n")
    assert main(["classify", "--config", str(cfg), "--samples", "400", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "band.png/" in err
    assert _files(out) == {"band.png", "band.png/notes.txt"}


def _spawn(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "ecd_opt", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
def test_two_concurrent_runs_one_fails_at_once(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(LONG_SOLVE)
    args = ["solve", "--config", str(cfg), "--out", "D", "--no-plots"]
    procs = [_spawn(args, tmp_path), _spawn(args, tmp_path)]
    done: dict[int, float] = {}
    t0 = time.monotonic()
    while len(done) < 2 and time.monotonic() - t0 < 300:
        for i, p in enumerate(procs):
            if i not in done and p.poll() is not None:
                done[i] = time.monotonic() - t0
        time.sleep(0.05)
    codes = [p.wait() for p in procs]
    errs = [p.stderr.read() for p in procs if p.stderr is not None]
    assert sorted(codes) == [0, 2], errs
    loser = codes.index(2)
    assert errs[loser].count("\n") == 1 and "in use by another" in errs[loser]
    assert done[loser] < done[1 - loser] - AT_ONCE
    _manifest_matches(tmp_path / "D")
    assert {p.name for p in (tmp_path / "D").iterdir()} == {"result.json", "trajectory.npz",
                                                           MANIFEST}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["D", "c.toml"]


def test_interrupt_exits_130_and_leaves_no_run(tmp_path):
    proc = _spawn(["solve", "-q", "--starts", "2", "--out", "D", "--no-plots"], tmp_path)
    t0 = time.monotonic()
    def staged() -> bool:  # the stage is inside the output folder (issue 25)
        with contextlib.suppress(OSError):
            return any(p.name.startswith(".ecd-opt-stage-") for p in (tmp_path / "D").iterdir())
        return False

    while not staged():
        assert proc.poll() is None and time.monotonic() - t0 < 60
        time.sleep(0.05)
    time.sleep(2.0)  # well into the work (the gamma solve runs Ipopt)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["ecd-opt solve: interrupted"]
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no folder, no stage, no lock


def test_bad_mplbackend_still_writes_figures(tmp_path):
    env = {**os.environ, "MPLBACKEND": "nosuchbackend"}
    proc = subprocess.run([sys.executable, "-m", "ecd_opt", "variation", "--horizon", "1",
                           "--plot", "h.png"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert (tmp_path / "h.png").stat().st_size > 0


@pytest.mark.slow  # several solves or a whole CLI run: the long suite
def test_solver_failure_prints_no_casadi_or_numpy_warnings(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(SMALL_SOLVE + "tau_max = [3.0, 3.0]\n")
    assert main(["solve", "--config", str(cfg), "--out", str(tmp_path / "D"),
                 "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "CasADi" not in err and "Warning" not in err


def test_casadi_warnings_go_to_the_log(capsys, caplog):
    import casadi as ca

    from ecd_opt._nlp import NlpSolver

    x = ca.SX.sym("x", 2)
    nlp = NlpSolver.build(x, ca.SX(0, 1), ca.log(x[0]) + x[1] ** 2, ca.SX(0, 1))
    with caplog.at_level(logging.INFO, logger="ecd_opt._nlp"):
        out = nlp.solve([-1.0, 1.0])
    assert not out.success
    assert capsys.readouterr().err == ""
    assert "NaN detected" in caplog.text


def test_the_optimum_is_never_outside_the_variable_bounds():
    # Ipopt relaxes bounds by bound_relax_factor; an active bound must come back exact
    import casadi as ca

    from ecd_opt._nlp import NlpSolver

    x = ca.SX.sym("x", 2)
    nlp = NlpSolver.build(x, ca.SX(0, 1), (x[0] - 3.0) ** 2 + (x[1] + 7.0) ** 2, ca.SX(0, 1))
    out = nlp.solve([0.5, 0.5], lbx=[0.0, -5.0], ubx=[5.0 / 3.0, 5.0])
    assert out.success
    assert out.x[0] == 5.0 / 3.0 and out.x[1] == -5.0
    raw = NlpSolver.build(x, ca.SX(0, 1), (x[0] - 3.0) ** 2 + (x[1] + 7.0) ** 2, ca.SX(0, 1),
                          ipopt_options={"honor_original_bounds": "no"})
    loose = raw.solve([0.5, 0.5], lbx=[0.0, -5.0], ubx=[5.0 / 3.0, 5.0])
    assert loose.x[0] > 5.0 / 3.0  # what Ipopt 3.14 returns without the projection


_CTRL_C_CHILD = """
import os, signal, threading, traceback
import casadi as ca
import numpy as np
from ecd_opt._nlp import NlpSolver

n = 1500
x = ca.SX.sym("x", n)
f = ca.sumsqr(ca.sin(x) * ca.cos(x[::-1])) + ca.sum1((x - 1) ** 4)
g = ca.vertcat(*[x[i] * x[i + 1] - 0.3 for i in range(n - 1)])
nlp = NlpSolver.build(x, ca.SX(0, 1), f, g,
                      ipopt_options={"max_iter": 100000, "tol": 1e-300, "acceptable_iter": 0})
done = threading.Event()


def ctrl_c():  # like a user pressing Ctrl-C until the program reacts
    while not done.wait(0.02):
        os.kill(os.getpid(), signal.SIGINT)


threading.Thread(target=ctrl_c, daemon=True).start()
try:
    nlp.solve(np.linspace(0.1, 1, n), lbg=0.0)
except KeyboardInterrupt as exc:
    done.set()
    where = traceback.extract_tb(exc.__traceback__)[-1]
    print("interrupted" if where.line == "raise KeyboardInterrupt" else f"elsewhere {where}",
          flush=True)
    os._exit(0)
done.set()
print("not interrupted", flush=True)
os._exit(1)
"""


def test_ctrl_c_inside_ipopt_is_an_interrupt():
    """CasADi turns SIGINT inside Ipopt into a status; the wrapper raises it again.

    Run in a child process: the signal goes to that process only, so a late or
    repeated delivery can never interrupt the test session itself. The child
    presses Ctrl-C every 20 ms until the solve returns, so a fast solve cannot
    finish before the first signal; the interrupt must come from the wrapper's
    re-raise, not from Python code around the solve.
    """
    proc = subprocess.run([sys.executable, "-c", _CTRL_C_CHILD], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0 and proc.stdout.strip() == "interrupted", proc.stderr


# ---- the exact positive part -----------------------------------------------------------

@pytest.mark.parametrize("frac", [0.25, 0.05])
def test_two_roots_in_one_interval(frac):
    from ecd_opt.quadrature import cycle_positive_integral_exact

    T, n = 2.0, 64
    h, w = T / n, 2 * np.pi / T
    d, c = frac * h, 10.5 * h  # a positive excursion of width 2 d inside [10 h, 11 h]

    def f(t):
        g = np.cos(w * (np.asarray(t) - c)) - np.cos(w * d)
        return np.vstack([g, -g])

    pos = 2 * np.sin(w * d) / w - 2 * d * np.cos(w * d)
    res = cycle_positive_integral_exact(f, T, n)
    assert res[0] == pytest.approx(pos, rel=1e-9)
    assert res[1] == pytest.approx(T * np.cos(w * d) + pos, rel=TOL_EXACT)
    # both grid ends of the interval are negative: a one-zero-per-interval rule sees nothing
    assert f(np.array([10 * h, 11 * h]))[0].max() < 0


#: an efficiency optimum of the default config (before the node-builder refactor) whose
#: joint powers have two sign excursions shorter than a fine-grid interval
HIDDEN_EXCURSIONS = {
    "z": [-0.07695692335913214, -0.019386350273606218, -0.017454772243547703,
          5.335463538370817e-10, -4.221554838229147e-10, -0.06983718996883151,
          -0.018804966367903308, -0.0010530611553693859, -1.3538232166316004e-08,
          4.20463088973134e-09],
    "T": 1.8735344689404045,
}


def test_e_in_counts_excursions_inside_one_interval(evaluator):
    """The optimum of issue 10: a one-zero-per-interval rule lost 5.4e-7 J of E_in."""
    from ecd_opt.quadrature import cycle_positive_integral_exact

    traj = evaluator.trajectory(HIDDEN_EXCURSIONS["z"], HIDDEN_EXCURSIONS["T"])
    n, T = evaluator.fine.points, traj.T

    def powers(t):
        return np.vstack(evaluator.powers(traj, t))[:2]

    def sign_changes(samples):
        y = powers(np.arange(samples + 1) * (T / samples))
        return int(np.count_nonzero(y[:, :-1] * y[:, 1:] < 0))

    assert sign_changes(8 * n) > sign_changes(n)  # zeros the grid of n intervals does not see
    e_in = evaluator.evaluate(traj).E_in
    ref = cycle_positive_integral_exact(powers, T, 8 * n).sum()  # every zero at a grid change
    assert e_in == pytest.approx(ref, rel=TOL_EXACT)


# ---- the SIMD kernel: cache and fall-back ------------------------------------------------

def _toy():
    import casadi as ca

    from ecd_opt._simd import poly_sincos

    x = ca.SX.sym("x", 3)
    s, _c = poly_sincos(x[0] * x[1])
    return ca.Function("toy", [x], [ca.vertcat(s * x[2], -x[0] + 2 * x[2], x[1])])


def test_kernel_cache_skips_the_compiler(tmp_path, monkeypatch):
    from ecd_opt import _simd
    from ecd_opt.batch import find_compiler

    cc = find_compiler()
    if cc is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(_simd.CACHE_ENV, str(tmp_path / "cache"))
    assert _simd.SimdKernel.compile(_toy(), cc) is not None
    assert len(list((tmp_path / "cache").glob("simd-*.so"))) == 1

    def no_compiler(*a, **k):
        raise AssertionError("compiled again")

    monkeypatch.setattr(_simd.subprocess, "run", no_compiler)
    kern = _simd.SimdKernel.compile(_toy(), cc)
    assert kern is not None
    X = np.ascontiguousarray(np.arange(48.0).reshape(16, 3) / 10)
    Y = np.empty((16, 3))
    kern.run(X, Y)
    np.testing.assert_allclose(Y[:, 1], -X[:, 0] + 2 * X[:, 2], rtol=1e-15)


def test_no_writable_temp_dir_falls_back(tmp_path, monkeypatch, caplog):
    from ecd_opt import _simd, batch

    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv(_simd.CACHE_ENV, str(blocker / "cache"))  # not creatable
    monkeypatch.setattr(tempfile, "tempdir", str(blocker / "tmp"))  # mkdtemp fails
    with caplog.at_level(logging.WARNING):
        assert _simd.SimdKernel.compile(_toy(), "gcc") is None
        import casadi as ca

        X = ca.SX.sym("X", 2)
        assert batch._jit(X, X * 2, "gcc", ["-O1"]) is None
    assert "could not be built" in caplog.text and "JIT compilation failed" in caplog.text


def test_folder_lock_is_exclusive_and_leaves_nothing(tmp_path, tmp_path_factory, capsys):
    from ecd_opt._rundir import lock_folder, run_folder
    from ecd_opt.errors import InputError

    out = tmp_path / "sub" / "D"
    with lock_folder(out):
        with pytest.raises(InputError, match="in use by another"), run_folder(out):
            pass
        cfg = tmp_path_factory.mktemp("cfg") / "sweep.toml"  # valid: only the lock refuses it
        cfg.write_text('[sweep]\n"arm.m2" = [1.0]\n')
        assert main(["sweep", "--config", str(cfg), "--out", str(out)]) == 2  # locked too
        assert "in use by another" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # no lock file, no stage, no created parent
