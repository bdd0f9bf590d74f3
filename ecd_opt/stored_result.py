"""Reading back what ``ecd-opt solve`` wrote: the config and the optima of ``result.json``.

Notation
--------
``result.json`` holds ``config`` (every table of the run) and the two
optima ``with_ecd`` and ``without_ecd``, each with the period ``T`` [s],
the free coefficients ``z`` and the full coefficients ``c`` [rad] (the
layout of :attr:`ecd_opt.fourier.FourierTrajectory.c`) and the parallel
``spring = (k1, k2, k1 q01, k2 q02)`` [N m/rad, N m] the solve used (zeros
for the rigid arm, the optimum's own spring when co-designed). Evaluating
an optimum with the stored config and spring reproduces the solve's
``eta``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from .config.core import Config
from .config.springs import ANGLE_MAX, STIFFNESS_MAX
from .errors import InputError
from .fourier import FourierTrajectory

__all__ = ["OPTIMA", "is_result_document", "read_json_file", "stored_config",
           "stored_spring", "stored_trajectory"]

#: the optima stored in ``result.json``
OPTIMA: tuple[str, ...] = ("with_ecd", "without_ecd")

Which = Literal["with_ecd", "without_ecd"]


def read_json_file(path: str | os.PathLike[str], what: str) -> Any:
    """Parse a JSON file; a missing, unreadable or malformed file raises InputError.

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        How to name it in the error (e.g. ``"trajectory file"``).

    Returns
    -------
    object
        The parsed document.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} {str(p)!r} cannot be read: {exc}") from None
    try:
        return json.loads(text)
    except ValueError as exc:  # JSONDecodeError, or an integer over Python's digit limit
        raise InputError(f"{what} {str(p)!r} is not valid JSON: {exc}") from None


def is_result_document(data: Any) -> bool:
    """Whether a parsed JSON object is a ``result.json`` of ``ecd-opt solve``.

    Parameters
    ----------
    data : object
        A parsed JSON document.

    Returns
    -------
    bool
        True when it holds ``config`` and both optima.
    """
    return isinstance(data, dict) and "config" in data and all(k in data for k in OPTIMA)


def stored_config(data: Any, source: str = "result.json") -> Config:
    """The config stored in a ``result.json`` document.

    Parameters
    ----------
    data : object
        The parsed ``result.json``.
    source : str
        File name for error messages.

    Returns
    -------
    Config
        The configuration of the run that wrote it.
    """
    if not isinstance(data, dict) or not isinstance(data.get("config"), dict):
        raise InputError(f"{source}: no stored config (expected the 'config' table of an "
                         "ecd-opt solve result.json)")
    return Config.from_dict(data["config"])


def stored_trajectory(data: Any, which: Which = "with_ecd",
                      source: str = "result.json", joints: int = 2) -> FourierTrajectory:
    """One optimum of a ``result.json`` document as a trajectory.

    Parameters
    ----------
    data : object
        The parsed ``result.json``.
    which : {"with_ecd", "without_ecd"}
        Which optimum.
    source : str
        File name for error messages.
    joints : int
        Joints ``n`` of the arm (its config's ``n_links``).

    Returns
    -------
    FourierTrajectory
        From the stored full coefficients ``c`` and period ``T``.

    Raises
    ------
    InputError
        Unless ``T`` is a period in ``[1e-3, 1e4]`` s and ``c`` a list of
        ``2 (2m + 1)`` numbers in ``[-1e3, 1e3]`` rad, as in a trajectory file.
    """
    if which not in OPTIMA:
        raise InputError(f"--which must be one of {', '.join(OPTIMA)}, got {which!r}")
    opt = data.get(which) if isinstance(data, dict) else None
    if not isinstance(opt, dict) or "c" not in opt or "T" not in opt:
        raise InputError(f"{source}: {which} has no stored trajectory (T and c)")
    try:
        T = v.period(f"{which}.T", opt["T"])
        raw = opt["c"]
        n = len(raw) if isinstance(raw, list) else -1
        if n < 5 * joints or n % joints or (n // joints) % 2 != 1:
            raise InputError(f"{which}.c must be a list of {joints} (2m + 1) numbers with "
                             f"m >= 2 [rad], got {v.show(raw)}")
        c = v.array(f"{which}.c", raw, (n,), v.COEFFICIENT_MAX)
        return FourierTrajectory.from_coefficients(c, T, joints)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{source}: {exc}") from None


def stored_spring(data: Any, which: Which = "with_ecd",
                  source: str = "result.json", joints: int = 2) -> NDArray[np.float64] | None:
    """The parallel spring ``(k1, k2, k1 q01, k2 q02)`` stored with one optimum
    (``(k1..kn, k1 q01..kn q0n)`` of ``joints`` joints).

    ``None`` when the document stores none (a result written before springs
    existed); zeros for the rigid arm.

    Raises
    ------
    InputError
        If the stored spring is not four finite numbers within the ranges of
        a ``[springs]`` table (``0 <= k <= 1e6`` N m/rad, ``|q0| <= 1e3`` rad).
    """
    opt = data.get(which) if isinstance(data, dict) else None
    raw = opt.get("spring") if isinstance(opt, dict) else None
    if raw is None:
        return None
    name = f"{which}.spring"
    n = joints
    try:
        sp = v.array(name, raw, (2 * n,))
    except InputError:
        what = "(k1, k2, k1 q01, k2 q02)" if n == 2 else "(k1..kn, k1 q01..kn q0n)"
        raise InputError(f"{source}: {name} must be {2 * n} finite numbers {what} "
                         f"[N m/rad, N m], got {v.show(raw)}") from None
    for i in range(n):  # as in a [springs] table: 0 <= k <= STIFFNESS_MAX, |q0| <= ANGLE_MAX
        k, kq = float(sp[i]), float(sp[n + i])
        try:
            v.nonnegative(f"{name}[{i}] (k{i + 1})", k, STIFFNESS_MAX)
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from None
        if abs(kq) > k * ANGLE_MAX * (1 + 1e-12):
            raise InputError(f"{source}: {name}[{n + i}] (k{i + 1} q0{i + 1}) = {kq!r} means a "
                             f"rest angle beyond +-{ANGLE_MAX:g} rad (or a spring of zero "
                             "stiffness with a torque)")
    return sp
