"""Read and write trajectory JSON files.

Notation
--------
``n`` joints (2 for the two-link arm, up to 6 for a chain), ``m`` harmonics.
A trajectory file is one JSON object with ``T`` [s] (in ``[1e-3, 1e4]``) and
either ``z`` (the free coefficients, ``n (2m + 1) - 4 n`` numbers, for the
configured task: ``2 (2m + 1) - 8`` for two links) or full coefficients
``a`` (``n`` rows of ``m + 1``, ``a_i0`` first) and ``b`` (``n`` rows of
``m``), which need no task. Every coefficient is a JSON number (not a
string or boolean) in ``[-1e3, 1e3]`` [rad]. The number of joints comes
from the boundary map of the configured arm.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from . import _validate as v
from ._io import write_json
from .errors import InputError
from .fourier import BoundaryMap, FourierTrajectory

__all__ = ["read_trajectory", "parse_trajectory", "write_trajectory"]


def parse_trajectory(
    data: Any, bmap: BoundaryMap, qA: np.ndarray, qB: np.ndarray
) -> FourierTrajectory:
    """Build a trajectory of ``bmap.joints`` joints from a parsed JSON object (see the module
    docstring)."""
    if not isinstance(data, dict):
        raise InputError("trajectory must be a JSON object with T and z, or T, a and b")
    allowed = {"T", "z", "a", "b"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise InputError(f"unknown trajectory key(s): {', '.join(unknown)}; allowed: T, z, a, b")
    if "T" not in data:
        raise InputError("trajectory.T (period, s, > 0) is missing")
    T = v.period("trajectory.T", data["T"])
    has_z, has_ab = "z" in data, ("a" in data or "b" in data)
    if has_z == has_ab:
        raise InputError("trajectory must give either z or both a and b")
    m, n = bmap.basis.harmonics, bmap.joints
    if has_z:
        z = v.array("trajectory.z", data["z"], (bmap.n_free,), v.COEFFICIENT_MAX)
        return FourierTrajectory.from_free(bmap, z, T, qA, qB)
    if "a" not in data or "b" not in data:
        raise InputError("trajectory must give both a and b (or z)")
    a = _rows("trajectory.a", data["a"], (n, m + 1), m)
    b = _rows("trajectory.b", data["b"], (n, m), m)
    return FourierTrajectory(a=a, b=b, T=T)


def _rows(name: str, value: Any, shape: tuple[int, int], harmonics: int) -> np.ndarray:
    """Coefficients, one row per joint; a wrong shape's message says what the rows are."""
    try:
        return v.array(name, value, shape, v.COEFFICIENT_MAX)
    except InputError as exc:
        if "must have shape" not in str(exc):
            raise
        raise InputError(f"{exc} (one row per joint of the {shape[0]}-link arm, "
                         f"fourier.harmonics = {harmonics})") from None


def read_trajectory(
    path: str | os.PathLike[str], bmap: BoundaryMap, qA: np.ndarray, qB: np.ndarray
) -> FourierTrajectory:
    """Read a trajectory JSON file; missing, unreadable or malformed files raise."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"trajectory file {str(p)!r} cannot be read: {exc}") from None
    try:
        data = json.loads(text)
    except ValueError as exc:  # JSONDecodeError, or an integer literal over Python's digit limit
        raise InputError(f"trajectory file {str(p)!r} is not valid JSON: {exc}") from None
    return parse_trajectory(data, bmap, qA, qB)


def write_trajectory(path: str | os.PathLike[str], traj: FourierTrajectory) -> Path:
    """Write ``{"T", "a", "b"}`` atomically."""
    return write_json(path, traj.to_dict())
