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

A sweep whose points include a chain of ``n > 2`` links (at most ``n``,
:func:`columns` with ``n_links``) has per interface and per link more
columns, each beside its two-link column: ``price_12`` ... ``price_<n-1><n>``
[1/W] after ``price``, the price of each interface's ECD class row (Ipopt's
multiplier of the row ``phi_{i,i+1}_avg >= phi_min_i`` at the ECD optimum,
the result's ``multipliers["ecd_class_<i><i+1>"]``, ``"ecd_class"`` on a
two-link point: the rate of ``E_in / W_out`` per watt of the bound; 0 for
a free interface); ``phi23_avg`` ... ``phi<n-1><n>_avg`` [W] after
``phi12_avg``; ``E3_avg`` ... ``E<n>_avg`` [J] after ``E2_avg``. A point of
fewer links has no such interface or link: its cells are empty (``null``
in JSON, NaN in :meth:`~ecd_opt.sweep.runner.SweepResult.to_pandas`).
``gamma_21`` of a chain is that of its first interface, as
:func:`~ecd_opt.job.run_job` computes it. The two-link table has none of
these columns.

The journal ``sweep.rows.jsonl`` in the output folder has a header line
(the fingerprint of the base config and the swept keys) and then one JSON
row per finished point, appended and flushed as each point finishes, so an
interrupted sweep resumes where it stopped. JSON keeps every float exactly.
The journal only grows: a rerun appends, never rewrites (a grid that lost a
value keeps that value's rows), and an interrupted point writes no row.
``.ecd-opt-sweep.json`` lists the files the sweep wrote in the folder
(:func:`record_files`, updated before they are written); a sweep writes
only into a folder that holds nothing else (:func:`check_sweep_folder`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import logging
import math
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from .._io import to_jsonable, write_json, write_text
from .._rundir import MANIFEST, SWEEP_MANIFEST, foreign_entries
from ..errors import InputError

__all__ = ["JOURNAL_NAME", "RESULT_COLUMNS", "TABLE_NAMES", "SweepJournal",
           "chain_columns", "chain_row", "check_sweep_folder", "columns", "error_row",
           "fingerprint", "point_row", "record_files", "sweep_files", "write_tables"]

_log = logging.getLogger(__name__)

JOURNAL_NAME = "sweep.rows.jsonl"
#: the tables of a sweep
TABLE_NAMES: tuple[str, ...] = ("sweep.csv", "sweep.json")

#: columns after ``point`` and the swept keys
RESULT_COLUMNS: tuple[str, ...] = (
    "eta", "eta_free", "price", "T", "phi12_avg", "E1_avg", "E2_avg", "energy_ratio",
    "gamma", "gamma_21", "local_optima", "spring_stiffness", "spring_rest", "eta_rigid",
    "saving", "success", "status", "message", "seconds", "worker",
)

_ETA_RTOL = 1e-6  # starts whose node eta agree to this are one local optimum ...
_T_RTOL = 1e-4  # ... if their periods agree to this


def chain_columns(n_links: int) -> dict[str, tuple[str, ...]]:
    """The columns a chain of up to ``n_links`` links adds, by the column they follow."""
    return {"price": tuple(f"price_{i}{i + 1}" for i in range(1, n_links)),
            "phi12_avg": tuple(f"phi{i}{i + 1}_avg" for i in range(2, n_links)),
            "E2_avg": tuple(f"E{k}_avg" for k in range(3, n_links + 1))}


def columns(keys: Sequence[str], n_links: int = 2) -> tuple[str, ...]:
    """All columns of a sweep over ``keys`` whose points have at most ``n_links`` links."""
    if n_links <= 2:
        return ("point", *keys, *RESULT_COLUMNS)
    extra = chain_columns(n_links)
    out: list[str] = []
    for c in RESULT_COLUMNS:
        out += [c, *extra.get(c, ())]
    return ("point", *keys, *out)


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
              worker: str, chain: bool = False) -> dict[str, Any]:
    """The row of one solved point from its :class:`~ecd_opt.job.JobResult`.

    ``chain``: the sweep has chains, so the row gets the per-interface and per-link
    columns (:func:`chain_row`).
    """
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
        "gamma_21": (_num(gres.gamma_21) if gres is not None else
                     _num(job.gamma) if job.gamma_source == "computed" else None),
        "local_optima": count_local_optima(a),
        **_spring_columns(getattr(job, "springs", None)),
        "success": bool(job.success),
        "status": str(getattr(job.status, "value", job.status)),
        "message": str(job.message),
        "seconds": float(seconds),
        "worker": worker,
    })
    if chain:
        row.update(chain_row(a))
    return row


def chain_row(result: Any) -> dict[str, Any]:
    """The per-interface prices and averages and the link energies of an ECD optimum.

    ``price_<i><i+1>`` [1/W], ``phi<i><i+1>_avg`` (from interface 23) [W] and
    ``E<k>_avg`` (from link 3) [J] of its links (module notes); empty (``None``)
    unless the optimum is verified.
    """
    n = result.n_links
    ok = result.success
    mult = result.multipliers
    out: dict[str, Any] = {}
    for i in range(1, n):
        name = "ecd_class" if n == 2 else f"ecd_class_{i}{i + 1}"
        out[f"price_{i}{i + 1}"] = _num(mult.get(name)) if ok else None
    for i in range(2, n):
        out[f"phi{i}{i + 1}_avg"] = _num(result.phi_avg[i - 1]) if ok else None
    for k in range(3, n + 1):
        out[f"E{k}_avg"] = _num(result.E_avg[k - 1]) if ok else None
    return out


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


#: result columns that hold a number or nothing (``null``) in a journal row
_NUMBER_COLUMNS = ("eta", "eta_free", "price", "T", "phi12_avg", "E1_avg", "E2_avg",
                   "energy_ratio", "gamma", "gamma_21", "eta_rigid", "saving", "seconds")

#: the number columns of a chain sweep (:func:`chain_columns`)
_CHAIN_NUMBER = re.compile(r"price_\d\d|phi\d\d_avg|E\d_avg")


def _is_row(row: Any) -> bool:
    """Whether a parsed journal line is a row this package wrote (else it is skipped)."""
    if not isinstance(row, dict):
        return False
    if not isinstance(row.get("success"), bool) or not isinstance(row.get("status"), str):
        return False
    for c in (*_NUMBER_COLUMNS, *(k for k in row if _CHAIN_NUMBER.fullmatch(str(k)))):
        x = row.get(c)
        if x is not None and (isinstance(x, bool) or not isinstance(x, (int, float))
                              or not math.isfinite(x)):
            return False
    return True


class SweepJournal:
    """The journal of finished rows in an output folder: it only ever grows.

    Use :meth:`open` (which creates it with its header, or checks the header
    of the one there), then :meth:`append` each new row; :meth:`close` at
    the end. Rows of points that are no longer in the grid stay in it (a
    later grid that has them again reuses them).
    """

    def __init__(self, path: Path, fp: str, keys: Sequence[str]) -> None:
        self.path = path
        self.fingerprint = fp
        self.keys = tuple(keys)
        self._fh: IO[str] | None = None

    @classmethod
    def check_header(cls, path: Path, fp: str) -> None:
        """Raise :class:`InputError` if the journal ``path`` is of another sweep."""
        cls.read_rows(path, fp, header_only=True)

    @classmethod
    def read_rows(cls, path: Path, fp: str, *, header_only: bool = False
                  ) -> list[dict[str, Any]]:
        """The rows of an existing journal (``[]`` if there is none).

        A line that is not a row (torn by a kill, ``null``, edited) is skipped
        with a log message: its point is solved again.

        Raises
        ------
        InputError
            If the journal belongs to a sweep of another base config or
            other swept keys, or cannot be read.
        """
        if not path.exists():
            return []
        try:
            with open(path, encoding="utf-8") as fh:
                head_line = fh.readline()
                rest = [] if header_only else fh.read().splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"{path} cannot be read: {getattr(exc, 'strerror', None) or exc}"
                             ) from None
        if not head_line:
            return []
        try:
            head = json.loads(head_line)
        except ValueError:
            head = None
        if not isinstance(head, dict) or head.get("fingerprint") != fp:
            raise InputError(f"{path} holds rows of another sweep (different config or swept "
                             "keys); use another --out or remove that file")
        rows = []
        for n, line in enumerate(rest, start=2):
            try:
                row = json.loads(line)
            except ValueError:
                row = None
            if _is_row(row):
                rows.append(row)
            elif line.strip():
                _log.info("%s line %d is not a row of this sweep: skipped", path, n)
        return rows

    def open(self) -> None:
        """Create the journal with its header (or keep the one there), then append to it."""
        head = json.dumps({"fingerprint": self.fingerprint, "keys": list(self.keys)})
        if not self.path.exists() or self.path.stat().st_size == 0:
            write_text(self.path, head + "\n")
        self._fh = open(self.path, "a", encoding="utf-8")
        with open(self.path, "rb") as fh:
            fh.seek(-1, os.SEEK_END)
            torn = fh.read(1) != b"\n"
        if torn:  # a line cut by a kill: the next row starts on a line of its own
            self._fh.write("\n")
            self._fh.flush()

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


def sweep_files(out: Path) -> set[str]:
    """The files a sweep wrote in ``out``: its manifest's list (empty when there is none).

    Raises
    ------
    InputError
        If the manifest is damaged.
    """
    path = out / SWEEP_MANIFEST
    if not path.exists():
        return set()
    try:
        man = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        man = None
    files = man.get("files") if isinstance(man, dict) else None
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise InputError(f"--out {str(out)!r}: its {SWEEP_MANIFEST} is damaged, so which files "
                         "are the sweep's is unknown; choose another folder")
    return set(files)


def record_files(out: Path, names: Iterable[str]) -> None:
    """Add ``names`` to the sweep manifest of ``out`` (before they are written)."""
    files = sweep_files(out)
    new = files | set(names)
    if new != files or not (out / SWEEP_MANIFEST).exists():
        write_text(out / SWEEP_MANIFEST, json.dumps({"command": "sweep",
                                                      "files": sorted(new)}, indent=2) + "\n")


def check_sweep_folder(out: Path, fp: str, names: Iterable[str] = (),
                       option: str = "--out") -> None:
    """Raise :class:`InputError` unless the sweep of fingerprint ``fp`` may write into ``out``.

    ``out`` may be absent, empty, or hold the same sweep (its journal, and
    files its manifest lists) and nothing else; a single run's folder, a
    user's file or a journal of another sweep is refused. ``names``: the
    files this sweep writes, accepted beside its own journal when there is no
    manifest yet (a folder of a version that wrote none).
    """
    if not out.is_dir():
        return
    if (out / MANIFEST).exists():
        raise InputError(f"{option} {str(out)!r} holds a run of ecd-opt (not a sweep); a sweep "
                         "never writes into a single run's folder: choose another folder")
    journal = out / JOURNAL_NAME
    SweepJournal.check_header(journal, fp)
    allowed = {JOURNAL_NAME, SWEEP_MANIFEST, *sweep_files(out)}
    if journal.is_file() and not (out / SWEEP_MANIFEST).exists():
        allowed |= set(names)
    bad = foreign_entries(out, allowed)
    if bad:
        more = f" and {len(bad) - 1} more" if len(bad) > 1 else ""
        raise InputError(f"{option} {str(out)!r} holds {bad[0]!r}{more}, which no ecd-opt "
                         "sweep there wrote (a sweep writes only beside its own files): move "
                         "it away or choose another folder")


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
                 meta: dict[str, Any], n_links: int = 2) -> list[Path]:
    """Write ``sweep.csv`` and ``sweep.json`` (rows in point order) atomically.

    ``n_links``: the most links of any point (:func:`columns`).
    """
    cols = columns(keys, n_links)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    doc = {**meta, "keys": list(keys), "columns": list(cols), "rows": list(rows)}
    return [write_text(out / "sweep.csv", buf.getvalue()), write_json(out / "sweep.json", doc)]
