"""eta and wall time against the harmonics, this library against an older one, in one run.

Usage::

    python benchmarks/bench_harmonics.py --old-python /tmp/venv-hbase/bin/python \\
        [--harmonics 4,6,8,12,16] [--drives mechanical,electrical] [--repeat 3]
    python benchmarks/bench_harmonics.py --old-python ... --cli [--repeat 4]
    python benchmarks/bench_harmonics.py --pivtol [--repeat 3]
    python benchmarks/bench_harmonics.py --auto [--drives ...]

Each measurement is a fresh process started from an empty temporary folder
(``python -c``; the library is the one the interpreter imports: give an
older checkout its own virtual environment, e.g. ``git worktree add
/tmp/h-base <commit>`` installed into ``/tmp/venv-hbase``), alternating old
and new for every case and repeat, so both see the same machine. Reported:
medians over the repeats.

Default mode: the efficiency solve with ECD (``EfficiencyProblem.build(cfg)``
then ``.solve(gamma_21)``, the default search) at ``m`` harmonics on
``N(m)`` nodes (the node rule of ``ecd_opt.efficiency.ladder``: 64 up to 15
harmonics, 128 at 16; the older library needs ``quadrature.points >= 4 m +
1`` and gets the same nodes), on the mechanical default and the electrical
default (``[drive] model = "electrical"``: R = 1, k = 0.1, gear = 50): the
verified ``eta``, build and solve seconds, and the ratio of the solve to the
4-harmonic one of the same library.

``--cli``: ``ecd-opt solve`` on the embedded default (figures included),
wall seconds of the whole command, old against new (the new one also solves
the next level once and prints it).

``--pivtol``: the new library's continuation solve at 16 harmonics with
MUMPS's pivot threshold at Ipopt's default (1e-6) against the package's
1e-8 (``MANY_HARMONICS_OPTIONS``): Ipopt iterations and milliseconds per
iteration, and the 4-harmonic NLP at 256 nodes with both.

``--auto``: the main job with ``harmonics = "auto"`` (new library only): the
``eta`` against ``m`` table and the wall seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

GAMMA_21 = 1.64 / 0.75
DRIVES = {"mechanical": {}, "electrical": {"model": "electrical"}}

SOLVE = """
import json, time, warnings
t0 = time.perf_counter()
from ecd_opt.config.core import Config
from ecd_opt.efficiency.problem import EfficiencyProblem
warnings.simplefilter("ignore")
tables = json.loads({tables!r})
cfg = Config.from_dict(tables)
t = time.perf_counter(); prob = EfficiencyProblem.build(cfg); tb = time.perf_counter() - t
t = time.perf_counter(); r = prob.solve({gamma!r}); ts = time.perf_counter() - t
print(json.dumps({{"eta": r.eta, "success": r.success, "build": tb, "solve": ts,
                  "points": r.stats["points"], "import": t0}}))
"""

PIVTOL = """
import json, time, warnings
import numpy as np
from ecd_opt.config.core import Config
from ecd_opt.efficiency.problem import EfficiencyProblem
from ecd_opt.efficiency.ladder import rung_config
warnings.simplefilter("ignore")
out = {{}}
base = Config.from_dict({{"drive": {{"model": "electrical"}}, "solve": {{"gamma": {gamma!r}}}}})
low = EfficiencyProblem.build(base).solve({gamma!r})
for piv in (1e-6, 1e-8):
    cfg = rung_config(base, 16)
    prob = EfficiencyProblem.build(cfg, chain=False, ipopt_options={{"mumps_pivtol": piv}})
    prob.nlp_at(1)
    r = prob.continue_from(low, {gamma!r}, config=cfg)
    s = [x for x in r.starts if x.origin == "lower_harmonics"][0]
    out[f"m16 {{piv:g}}"] = [s.iterations, s.seconds, r.eta]
    p4 = EfficiencyProblem.build(base, ipopt_options={{"mumps_pivtol": piv}})
    inst = p4.instance({gamma!r})
    nlp = inst.nlp(2)
    o = inst.solve_at(nlp, np.zeros(inst.n_free), 3.0)
    out[f"m4 {{piv:g}}"] = [o.iterations, o.seconds, 1 / o.f]
print(json.dumps(out))
"""

AUTO = """
import json, time, warnings
t0 = time.perf_counter()
from ecd_opt.config.core import Config
from ecd_opt.job import run_job
warnings.simplefilter("ignore")
cfg = Config.from_dict(json.loads({tables!r}))
t = time.perf_counter(); job = run_job(cfg); tj = time.perf_counter() - t
h = job.harmonics
print(json.dumps({{"levels": [lv.to_dict() for lv in h.levels], "message": h.message,
                  "verdict": h.verdict, "seconds": tj, "eta_free": job.without_ecd.eta}}))
"""


def run(python: str, code: str, timeout: float = 3600) -> tuple[dict, float]:
    """Run ``code`` with ``python`` in an empty folder; its last stdout line as JSON, and the
    wall seconds of the process."""
    with tempfile.TemporaryDirectory() as cwd:
        env = {k: x for k, x in os.environ.items() if k != "PYTHONPATH"}
        env.setdefault("MPLBACKEND", "Agg")
        t = time.perf_counter()
        proc = subprocess.run([python, "-c", code], cwd=cwd, env=env, capture_output=True,
                              text=True, timeout=timeout, check=False)
        wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"{python} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1]), wall


def node_rule(m: int, points: int = 64) -> int:
    """``N(m)``: the configured nodes doubled until they exceed ``4 m``."""
    n = points
    while n <= 4 * m:
        n *= 2
    return n


def solve_mode(args: argparse.Namespace) -> None:
    pythons = {"new": args.new_python}
    if args.old_python:
        pythons = {"old": args.old_python, "new": args.new_python}
    rows: dict[tuple[str, str, int], list[dict]] = {}
    for rep in range(args.repeat):
        for drive in args.drives.split(","):
            for m in (int(x) for x in args.harmonics.split(",")):
                tables = {"drive": DRIVES[drive], "fourier": {"harmonics": m},
                          "quadrature": {"points": node_rule(m)},
                          "solve": {"gamma": GAMMA_21}}
                for name, py in (pythons.items() if rep % 2 == 0
                                 else reversed(list(pythons.items()))):
                    out, wall = run(py, SOLVE.format(tables=json.dumps(tables), gamma=GAMMA_21))
                    out["wall"] = wall
                    rows.setdefault((drive, name, m), []).append(out)
                    print(f"  rep {rep} {drive:10s} {name} m={m:2d}: eta {out['eta']:.6f} "
                          f"solve {out['solve']:6.1f} s", file=sys.stderr, flush=True)
    print("| drive | library | m | N | eta (verified) | build s | solve s | solve / m=4 |"
          " process s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (drive, name, m), outs in sorted(rows.items(), key=lambda kv: (kv[0][0], kv[0][1],
                                                                        kv[0][2])):
        med = {k: statistics.median(o[k] for o in outs) for k in ("build", "solve", "wall")}
        base = statistics.median(o["solve"] for o in rows[(drive, name, 4)]) \
            if (drive, name, 4) in rows else float("nan")
        etas = sorted({round(o["eta"], 6) for o in outs})
        ok = "" if all(o["success"] for o in outs) else " (not verified)"
        print(f"| {drive} | {name} | {m} | {outs[0]['points']} | "
              f"{', '.join(f'{e:.6f}' for e in etas)}{ok} | {med['build']:.1f} | "
              f"{med['solve']:.1f} | {med['solve'] / base:.2f} | {med['wall']:.1f} |")


def cli_mode(args: argparse.Namespace) -> None:
    code = ("import subprocess, sys, time, json, os\n"
            "t = time.perf_counter()\n"
            "p = subprocess.run([os.path.join(os.path.dirname(sys.executable), 'ecd-opt'),"
            " 'solve', '-q', '--json'], capture_output=True, text=True)\n"
            "st = json.loads(p.stdout)['stats']\n"
            "print(json.dumps({'wall': time.perf_counter() - t, 'rc': p.returncode,"
            " 'next': st.get('harmonics_seconds', 0.0), 'job': st['seconds']}))\n")
    walls: dict[str, list[float]] = {"old": [], "new": []}
    probe: list[float] = []
    for rep in range(args.repeat):
        order = [("old", args.old_python), ("new", args.new_python)]
        for name, py in (order if rep % 2 == 0 else order[::-1]):
            out, _ = run(py, code)
            walls[name].append(out["wall"])
            if name == "new":
                probe.append(out["next"] / out["wall"])
            print(f"  rep {rep} {name}: {out['wall']:.1f} s rc {out['rc']}, the next level "
                  f"{out['next']:.1f} s of the job's {out['job']:.1f} s", file=sys.stderr,
                  flush=True)
    old, new = statistics.median(walls["old"]), statistics.median(walls["new"])
    print("| library | `ecd-opt solve` wall s (median) | runs |")
    print("|---|---|---|")
    for name in ("old", "new"):
        print(f"| {name} | {statistics.median(walls[name]):.1f} | "
              f"{', '.join(f'{w:.1f}' for w in walls[name])} |")
    print(f"\nnew / old = {new / old:.3f}; the next level's share of the new command's wall "
          f"time: median {statistics.median(probe):.1%} ({', '.join(f'{x:.1%}' for x in probe)})")


def pivtol_mode(args: argparse.Namespace) -> None:
    rows: dict[str, list[list[float]]] = {}
    for _ in range(args.repeat):
        out, _ = run(args.new_python, PIVTOL.format(gamma=GAMMA_21))
        for k, x in out.items():
            rows.setdefault(k, []).append(x)
    print("| NLP | mumps_pivtol | iterations | ms / iteration (median) | eta |")
    print("|---|---|---|---|---|")
    for k, xs in rows.items():
        what, piv = k.split()
        ms = statistics.median(1e3 * s / max(i, 1) for i, s, _ in xs)
        print(f"| {what} | {piv} | {', '.join(str(int(i)) for i, _, _ in xs)} | {ms:.1f} | "
              f"{xs[0][2]:.6f} |")


def auto_mode(args: argparse.Namespace) -> None:
    for drive in args.drives.split(","):
        tables = {"drive": DRIVES[drive], "fourier": {"harmonics": "auto"},
                  "solve": {"gamma": GAMMA_21}}
        out, wall = run(args.new_python, AUTO.format(tables=json.dumps(tables)))
        print(f"\n{drive} drive, harmonics = \"auto\": {out['seconds']:.1f} s in the job "
              f"({wall:.1f} s the process)")
        print("| m | N | eta | gain | eta without ECD | peak torque [N m] | above base | "
              "held | s |")
        print("|---|---|---|---|---|---|---|---|---|")
        for lv in out["levels"]:
            gain = f"{100 * lv['gain']:+.3f}%" if math.isfinite(lv["gain"] or math.nan) else ""
            free = (f"{lv['eta_free']:.6f}" if math.isfinite(lv["eta_free"] or math.nan)
                    else "")
            print(f"| {lv['harmonics']} | {lv['points']} | {lv['eta']:.6f} | {gain} | {free} | "
                  f"{lv['tau_peak'][0]:.3g}, {lv['tau_peak'][1]:.3g} | "
                  f"{100 * lv['torque_high_share']:.2g}% | {'yes' if lv['held'] else ''} | "
                  f"{lv['seconds']:.1f} |")
        print(f"\n{out['message']}\n\n{out['verdict']}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old-python", default=None, help="interpreter of the older library")
    ap.add_argument("--new-python", default=sys.executable)
    ap.add_argument("--harmonics", default="4,6,8,12,16")
    ap.add_argument("--drives", default="mechanical,electrical")
    ap.add_argument("--repeat", type=int, default=3)
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--cli", action="store_true", help="ecd-opt solve, old against new")
    mode.add_argument("--pivtol", action="store_true", help="MUMPS pivot threshold")
    mode.add_argument("--auto", action="store_true", help='harmonics = "auto" (new only)')
    args = ap.parse_args(argv)
    if args.cli:
        if not args.old_python:
            ap.error("--cli needs --old-python")
        cli_mode(args)
    elif args.pivtol:
        pivtol_mode(args)
    elif args.auto:
        auto_mode(args)
    else:
        solve_mode(args)


if __name__ == "__main__":
    main()
