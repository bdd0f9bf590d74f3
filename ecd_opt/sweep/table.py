"""Rows of a sweep: one per point, the resume journal, ``sweep.csv`` and ``sweep.json``.

Notation
--------
Per point (:data:`RESULT_COLUMNS`, after ``point`` and the swept dotted
keys): ``eta`` and ``eta_free`` [-], the verified efficiency optimum with
and without the ECD constraints; ``price`` [-] ``= eta_free - eta``, the
price of the second law; ``T`` [s], ``phi12_avg`` [W], ``E1_avg``,
``E2_avg`` [J] and ``energy_ratio = E1_avg / E2_avg`` [-] of the ECD
optimum; ``gamma`` [-] the second-law weight used and ``gamma_21`` [-] the
computed sup-ratio (empty when ``solve.gamma`` is given); ``local_optima``
the number of distinct local optima among the converged starts of the ECD
solve; with ``[springs]`` on, ``spring_stiffness`` [N m/rad] and
``spring_rest`` [rad] (per joint) of the ECD optimum's spring,
``eta_rigid`` [-] the rigid arm's optimum on the same task and ``saving``
[-] ``= 1 - E_in / E_in_rigid`` (empty without springs); ``success``,
``status`` and ``message`` of the point's job;
``seconds`` its wall time and ``worker`` the ``host:pid`` that solved it.
Figures of an optimum that is not verified are left empty (``null``): an
unverified iterate is not a result.

The journal ``sweep.rows.jsonl`` in the output folder has a header line
(the fingerprint of the base config and the swept keys) and then one JSON
row per finished point, appended and flushed as each point finishes, so an
interrupted sweep resumes where it stopped. JSON keeps every float exactly.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from .._io import to_jsonable, write_json, write_text
from ..errors import InputError

__all__ = ["JOURNAL_NAME", "RESULT_COLUMNS", "SweepJournal", "columns", "error_row",
           "fingerprint", "point_row", "write_tables"]

JOURNAL_NAME = "sweep.rows.jsonl"

#: columns after ``point`` and the swept keys
RESULT_COLUMNS: tuple[str, ...] = (
    "eta", "eta_free", "price", "T", "phi12_avg", "E1_avg", "E2_avg", "energy_ratio",
    "gamma", "gamma_21", "local_optima", "spring_stiffness", "spring_rest", "eta_rigid",
    "saving", "success", "status", "message", "seconds", "worker",
)

_ETA_RTOL = 1e-6  # starts whose node eta agree to this are one local optimum ...
_T_RTOL = 1e-4  # ... if their periods agree to this


def columns(keys: Sequence[str]) -> tuple[str, ...]:
    """All columns of a sweep over ``keys``."""
    return ("point", *keys, *RESULT_COLUMNS)


def _num(x: Any) -> float | None:
    try:
        f = float(x)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def count_local_optima(result: Any) -> int:
    """Distinct local optima of an efficiency result's converged starts.

    Uses the result's own ``local_optima`` when it has them; otherwise
    starts are one optimum when their node ``eta`` agree to 1e-6 and their
    ``T`` to 1e-4 (relative).
    """
    own = getattr(result, "local_optima", None)
    if own is not None:
        return len(own)
    reps: list[tuple[float, float]] = []
    for s in result.starts:
        if not s.success or not math.isfinite(s.eta_nodes):
            continue
        if not any(abs(s.eta_nodes - e) <= _ETA_RTOL * abs(e) and abs(s.T - t) <= _T_RTOL * t
                   for e, t in reps):
            reps.append((s.eta_nodes, s.T))
    return len(reps)


def point_row(index: int, values: dict[str, Any], job: Any, *, seconds: float,
              worker: str) -> dict[str, Any]:
    """The row of one solved point from its :class:`~ecd_opt.job.JobResult`."""
    a, b = job.with_ecd, job.without_ecd
    ok = a.success
    gres = job.gamma_result
    row: dict[str, Any] = {"point": index, **values}
    row.update({
        "eta": _num(a.eta) if ok else None,
        "eta_free": _num(b.eta) if b.success else None,
        "price": _num(job.price.get("delta_eta")),
        "T": _num(a.T) if ok else None,
        "phi12_avg": _num(a.phi12_avg) if ok else None,
        "E1_avg": _num(a.E1_avg) if ok else None,
        "E2_avg": _num(a.E2_avg) if ok else None,
        "energy_ratio": _num(a.energy_ratio) if ok else None,
        "gamma": _num(job.gamma),
        "gamma_21": _num(gres.gamma_21) if gres is not None else None,
        "local_optima": count_local_optima(a),
        **_spring_columns(getattr(job, "springs", None)),
        "success": bool(job.success),
        "status": str(getattr(job.status, "value", job.status)),
        "message": str(job.message),
        "seconds": float(seconds),
        "worker": worker,
    })
    return row


def _spring_columns(s: dict[str, Any] | None) -> dict[str, Any]:
    if not s:
        return {"spring_stiffness": None, "spring_rest": None, "eta_rigid": None,
                "saving": None}
    return {"spring_stiffness": [_num(k) for k in s["stiffness"]],
            "spring_rest": [_num(q) for q in s["rest"]], "eta_rigid": _num(s.get("eta_rigid")),
            "saving": _num(s.get("saving"))}


def error_row(index: int, values: dict[str, Any], exc: BaseException, *, seconds: float,
              worker: str) -> dict[str, Any]:
    """The row of a point whose solve raised ``exc`` (``status = "error"``)."""
    row: dict[str, Any] = {"point": index, **values}
    row.update({c: None for c in RESULT_COLUMNS})
    row.update({"local_optima": 0, "success": False, "status": "error",
                "message": f"{type(exc).__name__}: {exc}", "seconds": float(seconds),
                "worker": worker})
    return row


def fingerprint(base: dict[str, Any], keys: Sequence[str]) -> str:
    """SHA-256 of the base config (without ``[sweep]``) and the swept keys."""
    text = json.dumps({"config": to_jsonable(base), "keys": list(keys)}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class SweepJournal:
    """The append-only journal of finished rows in an output folder.

    Use :meth:`open`, which reads the rows already there, then
    :meth:`append` each new row; :meth:`close` at the end.
    """

    def __init__(self, path: Path, fp: str, keys: Sequence[str]) -> None:
        self.path = path
        self.fingerprint = fp
        self.keys = tuple(keys)
        self._fh: IO[str] | None = None

    @classmethod
    def read_rows(cls, path: Path, fp: str) -> list[dict[str, Any]]:
        """The rows of an existing journal (``[]`` if there is none).

        Raises
        ------
        InputError
            If the journal belongs to a sweep of another base config or
            other swept keys. A torn last line (a killed run) is dropped.
        """
        if not path.exists():
            return []
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except OSError as exc:
            raise InputError(f"{path} cannot be read: {exc.strerror or exc}") from None
        if not lines:
            return []
        try:
            head = json.loads(lines[0])
        except json.JSONDecodeError:
            head = {}
        if head.get("fingerprint") != fp:
            raise InputError(f"{path} holds rows of another sweep (different config or swept "
                             "keys); use another --out or remove that file")
        rows = []
        for line in lines[1:]:
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue  # a line torn by a kill
        return rows

    def open(self, rows: Iterable[dict[str, Any]]) -> None:
        """Rewrite the journal with its header and ``rows`` (atomically), then append."""
        head = json.dumps({"fingerprint": self.fingerprint, "keys": list(self.keys)})
        text = "".join(_line(r) for r in rows)
        write_text(self.path, head + "\n" + text)
        self._fh = open(self.path, "a", encoding="utf-8")

    def append(self, row: dict[str, Any]) -> None:
        """Append one row and push it to disk."""
        if self._fh is None:
            raise RuntimeError("journal is not open")
        self._fh.write(_line(row))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        """Close the file."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _line(row: dict[str, Any]) -> str:
    return json.dumps(to_jsonable(row), allow_nan=False) + "\n"


def _cell(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return repr(x)
    if isinstance(x, (list, tuple, dict)):
        return json.dumps(x)
    return str(x)


def write_tables(out: Path, keys: Sequence[str], rows: Sequence[dict[str, Any]],
                 meta: dict[str, Any]) -> list[Path]:
    """Write ``sweep.csv`` and ``sweep.json`` (rows in point order) atomically."""
    cols = columns(keys)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    doc = {**meta, "keys": list(keys), "columns": list(cols), "rows": list(rows)}
    return [write_text(out / "sweep.csv", buf.getvalue()), write_json(out / "sweep.json", doc)]
