"""The samples file: measured joint angles (and torques) as CSV.

Notation
--------
``K`` samples: times ``t`` [s], strictly increasing; angles ``q`` [rad] of
``n`` joints (``(n, K)``); optionally measured joint torques ``tau`` [N m]
(``(n, K)``).

A samples file has one header row naming the columns ``t``, ``q1`` ...
``qn`` and optionally ``tau1`` ... ``taun`` (any order, no other columns),
then one row per sample, numbers separated by commas; blank lines and lines
starting with ``#`` are skipped. Every value must be a finite number.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

__all__ = ["Samples", "read_samples", "parse_samples"]


@dataclass(frozen=True)
class Samples:
    """Measured samples of ``n`` joints (units in the module docstring).

    Attributes
    ----------
    t : ndarray (K,)
        Times [s], strictly increasing.
    q : ndarray (n, K)
        Joint angles [rad].
    tau : ndarray (n, K) or None
        Measured joint torques [N m].
    source : str
        Where they came from (a file name), for messages.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    tau: NDArray[np.float64] | None = None
    source: str = "samples"

    def __repr__(self) -> str:
        extra = ", with torques" if self.tau is not None else ""
        return (f"Samples({self.q.shape[0]} joints, {self.t.size} samples over "
                f"{self.t[-1] - self.t[0]:.6g} s{extra})")


def read_samples(path: str | os.PathLike[str], *, joints: int | None = None) -> Samples:
    """Read a samples CSV file (format in the module docstring).

    Parameters
    ----------
    path : path-like
        The CSV file.
    joints : int, optional
        The number of joints expected (``q1`` ... ``q<joints>`` must all be
        there); default: as many as the header names.

    Raises
    ------
    InputError
        Naming the file and the problem: unreadable, a missing or unknown
        column, a value that is not a finite number (row and column), ``t``
        not strictly increasing.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"samples file {str(p)!r} cannot be read: {exc}") from None
    return parse_samples(text, source=str(p), joints=joints)


def parse_samples(text: str, *, source: str = "samples", joints: int | None = None) -> Samples:
    """Parse the text of a samples CSV file (see :func:`read_samples`)."""
    rows = [(k + 1, line) for k, line in enumerate(text.splitlines())
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{source}: no header row (t, q1, q2, ...)")
    header = [h.strip() for h in rows[0][1].split(",")]
    index = _columns(header, source, joints)
    n = sum(1 for h in header if h.startswith("q"))
    data = np.empty((len(rows) - 1, len(header)))
    for r, (lineno, line) in enumerate(rows[1:]):
        cells = line.split(",")
        if len(cells) != len(header):
            raise InputError(f"{source}, line {lineno}: {len(cells)} values, the header "
                             f"names {len(header)} columns")
        for c, cell in enumerate(cells):
            try:
                x = float(cell)
            except ValueError:
                raise InputError(f"{source}, line {lineno}, column {header[c]}: "
                                 f"{cell.strip()!r} is not a number") from None
            if not math.isfinite(x):
                raise InputError(f"{source}, line {lineno}, column {header[c]}: "
                                 f"{cell.strip()} (every value must be a finite number)")
            data[r, c] = x
    t = data[:, index["t"]]
    q = np.stack([data[:, index[f"q{i}"]] for i in range(1, n + 1)])
    tau = (np.stack([data[:, index[f"tau{i}"]] for i in range(1, n + 1)])
           if "tau1" in index else None)
    return Samples(t=_times(t, source, [lineno for lineno, _ in rows[1:]]), q=q, tau=tau,
                   source=source)


def _columns(header: list[str], source: str, joints: int | None) -> dict[str, int]:
    """Column index by name; raises naming a missing, repeated or unknown column."""
    seen: dict[str, int] = {}
    for c, h in enumerate(header):
        if h in seen:
            raise InputError(f"{source}: column {h!r} appears twice in the header")
        seen[h] = c
    n_q = sum(1 for h in header if h.startswith("q") and h[1:].isdigit())
    n = n_q if joints is None else joints
    allowed = ["t", *(f"q{i}" for i in range(1, n + 1)), *(f"tau{i}" for i in range(1, n + 1))]
    unknown = [h for h in header if h not in allowed]
    if unknown:
        raise InputError(f"{source}: unknown column {unknown[0]!r}; the columns are t, "
                         f"q1 .. q{max(n, 1)} [rad] and optionally tau1 .. tau{max(n, 1)} [N m]")
    needed = ["t", *(f"q{i}" for i in range(1, max(n, 1) + 1))]
    if any(h.startswith("tau") for h in header):
        needed += [f"tau{i}" for i in range(1, n + 1)]
    missing = [h for h in needed if h not in seen]
    if missing:
        raise InputError(f"{source}: missing column {missing[0]} (the header has "
                         f"{', '.join(header)}; needed: {', '.join(needed)})")
    return seen


def _times(t: NDArray[np.float64], source: str, lines: list[int]) -> NDArray[np.float64]:
    if t.size < 4:
        raise InputError(f"{source}: {t.size} samples; at least 4 are needed")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(f"{source}, line {lines[k]}: t = {float(t[k])!r} s after "
                         f"{float(t[k - 1])!r} s; t must increase strictly")
    return t
