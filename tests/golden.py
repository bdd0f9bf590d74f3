"""Golden results of the main job, stored before a restructuring of the code.

Each case below is a small but complete run of the main job (gamma or a
given weight, the screen, the multi-start, the landscape, refinement, the
fine-grid check, cross-seeding) on a distinct path through the code: the
default problem, an electrical drive, a spring co-design and a two-point
sweep. Their figures were stored as exact binary64 values (``float.hex``)
in ``tests/data/golden.json`` by ``python tests/golden.py --write`` on the
code before the efficiency solve was split into stages (commit c55ed86); a
later restructuring must reproduce them bit for bit
(``tests/test_golden.py``).

Bit-for-bit equality needs the same floating-point environment (the CPU's
vector units pick BLAS and MUMPS kernels), so the file also records the
machine and library versions; on another environment the test compares at
:data:`OTHER_ENV_RTOL` instead.
"""

from __future__ import annotations

import json
import platform
import sys
import tempfile
from pathlib import Path
from typing import Any

#: where the golden values live
GOLDEN = Path(__file__).with_name("data") / "golden.json"
#: relative tolerance when the floating-point environment differs from the stored one
OTHER_ENV_RTOL = 1e-7

#: reduced search settings shared by the quick cases (every stage still runs)
_QUICK = """
[solve]
starts = 1
screen_budget = 600
polish = 1
"""

CASES: dict[str, str] = {
    "default": "",
    "electrical": """
[drive]
model = "electrical"
R = [1.0, 1.0]
k = [0.1, 0.1]
gear = [50.0, 50.0]
regen = 0.3
""" + _QUICK,
    "springs": """
[springs]
stiffness_max = [40.0, 40.0]
rest_range = [[-3.0, 3.0], [-3.0, 3.0]]
[drive]
viscous = [0.05, 0.05]
""" + _QUICK + "gamma = 2.2\n",
}

#: the sweep case: two forces on the quick default
SWEEP = _QUICK + """
gamma = 2.2
[sweep]
"task.force" = [[0.0, -3.0], [0.0, -5.0]]
"""


def environment() -> dict[str, str]:
    """What decides the last bits: CPU, Python, numpy and CasADi versions."""
    import casadi
    import numpy

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "python": platform.python_version(), "numpy": numpy.__version__,
            "casadi": casadi.__version__}


def _hex(x: Any) -> Any:
    if isinstance(x, (list, tuple)):
        return [_hex(y) for y in x]
    if x is None:
        return None
    return float(x).hex()


def _optimum(r: Any) -> dict[str, Any]:
    return {"success": bool(r.success), "eta": _hex(r.eta), "E_in": _hex(r.E_in),
            "T": _hex(r.T), "z": _hex(list(r.z)), "phi12_avg": _hex(r.phi12_avg),
            "eta_nodes": _hex(r.eta_nodes), "spring": _hex(list(r.spring)),
            "points": int(r.stats["points"])}


def job_case(text: str, starts: int | None = None) -> dict[str, Any]:
    """The golden figures of the main job on ``text`` (TOML added to the default)."""
    from ecd_opt.config.core import load_config
    from ecd_opt.job import run_job

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.toml"
        path.write_text(text)
        cfg = load_config(path)
    job = run_job(cfg, starts=starts)
    return {"gamma": _hex(job.gamma), "with_ecd": _optimum(job.with_ecd),
            "without_ecd": _optimum(job.without_ecd)}


def sweep_case() -> list[dict[str, Any]]:
    """The golden rows of a two-point serial sweep."""
    from ecd_opt.config.core import load_config
    from ecd_opt.sweep.runner import run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sweep.toml"
        path.write_text(SWEEP)
        res = run_sweep(load_config(path), out=Path(tmp) / "out", plots=False)
        rows = sorted(res.rows, key=lambda r: r["point"])
    return [{"point": r["point"], "eta": _hex(r["eta"]), "eta_free": _hex(r["eta_free"]),
             "T": _hex(r["T"]), "phi12_avg": _hex(r["phi12_avg"])} for r in rows]


def compute() -> dict[str, Any]:
    """Every case (the default with two starts, as the shared test fixture solves it)."""
    out: dict[str, Any] = {"default": job_case("", starts=2)}
    for name, text in CASES.items():
        if name != "default":
            out[name] = job_case(text)
    out["sweep"] = sweep_case()
    return out


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/golden.py --write")
    GOLDEN.parent.mkdir(exist_ok=True)
    data = {"environment": environment(), "cases": compute()}
    GOLDEN.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {GOLDEN}")
