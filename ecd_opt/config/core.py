"""TOML configuration of a run.

Tables (every key optional; the defaults are the paper's arm and the default
task of ``docs/conventions.md``):

- ``[arm]``: ``m1 m2 I1 I2 l1 l2 lc1 lc2 H g`` (:class:`~ecd_opt.params.ArmParams`)
- ``[task]``: ``A = [x, y]``, ``B = [x, y]``, ``force = [fx, fy]``, ``elbow``,
  ``tb_fraction`` (:class:`~ecd_opt.task.Task`)
- ``[fourier]``: ``harmonics`` (a number or ``"auto"``), ``max_harmonics``,
  ``harmonics_rtol`` (:class:`FourierSettings`)
- ``[quadrature]``: ``points`` (:class:`QuadratureSettings`)
- ``[drive]``: ``model``, ``R``, ``k``, ``gear``, ``regen``, ``rotor_inertia``,
  ``viscous``, ``coulomb``, ``v_s``, ``bus`` of the drive that defines the
  input energy (:class:`~ecd_opt.config.drive.DriveParams`);
  ``[efficiency]`` is accepted as the old name of this table (not both)
- ``[springs]``: ``stiffness``, ``rest`` or ``stiffness_max``, ``rest_range``
  (:class:`~ecd_opt.config.springs.SpringSettings`)
- ``[solve]``: bounds, constraints, multi-start and verification of the
  efficiency NLP (:class:`~ecd_opt.config.solve.SolveSettings`)
- ``[gamma]``: ``starts``, ``seed``, ``T_min``, ``T_max``, ``amplitude``,
  ``coefficient_bound`` of the gamma NLP (:class:`~ecd_opt.gamma.GammaSettings`)
- ``[classify]``: ``samples``, ``seed``, ``z_range``, ``T_range``, ``test_fraction``,
  ``eps``, ``model``, ``logistic_samples``, ``chunk``, ``compile`` of the sign
  classification (:class:`~ecd_opt.config.classify.ClassifySettings`)
- ``[sweep]``: grids over dotted config keys, ``"arm.m2" = [0.5, 1.0]``, for
  ``ecd-opt sweep`` (:class:`~ecd_opt.config.sweep.SweepSettings`)

Unknown tables and keys are errors naming them.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import _validate as v
from ..errors import InputError
from ..params import ArmParams
from ..task import Task
from .classify import ClassifySettings
from .drive import DriveParams
from .gamma import GammaSettings
from .solve import SolveSettings
from .springs import SpringSettings
from .sweep import SweepSettings

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: old name of the [drive] table, still accepted
_OLD_DRIVE = "efficiency"
#: harmonics of the global efficiency solve (the paper's 4); more are reached by continuation
BASE_HARMONICS = 4
#: the value of ``fourier.harmonics`` that asks for a harmonic continuation
AUTO = "auto"
#: default quadrature nodes: N vs 2N agree to ~1e-12 relative on the default task
DEFAULT_POINTS = 64
#: most nodes of the fine verification grid, ``solve.fine_factor * quadrature.points`` (the
#: largest grid the cycle averages are built on)
FINE_MAX = 1 << 16

__all__ = ["AUTO", "BASE_HARMONICS", "DEFAULT_POINTS", "FINE_MAX", "TABLE_TYPES", "Config",
           "FourierSettings", "QuadratureSettings", "build_table", "load_config"]


@dataclass(frozen=True)
class FourierSettings:
    """``[fourier]``: the harmonics ``m`` of the joint Fourier series, or ``"auto"``.

    With ``harmonics = "auto"`` the efficiency solve is global at
    :data:`BASE_HARMONICS` (the paper's 4) and then continued to more
    harmonics, each level started from the one below, until the verified
    ``eta`` gains less than ``harmonics_rtol`` (relative) or
    ``max_harmonics`` is reached (:mod:`ecd_opt.efficiency.continuation`).
    With a number, ``max_harmonics`` bounds the one level above it that
    ``ecd-opt solve`` tries from its optimum ("what more harmonics would
    give").

    Attributes
    ----------
    harmonics : int or "auto"
        Harmonics ``m`` per joint (2 to 64; the paper's 4), or ``"auto"``;
        read back as the harmonics of the first level (:data:`BASE_HARMONICS`
        with ``"auto"``).
    max_harmonics : int
        Most harmonics a continuation goes to (:data:`BASE_HARMONICS` to 64;
        default 16).
    harmonics_rtol : float
        ``"auto"`` stops at the first level whose verified ``eta`` gains less
        than this over the level below (relative, in ``(0, 0.1]``; default 1e-3).
    auto : bool
        Whether ``harmonics`` was ``"auto"`` (not a key of its own).
    """

    harmonics: int = BASE_HARMONICS
    max_harmonics: int = 16
    harmonics_rtol: float = 1e-3
    auto: bool = field(init=False, default=False)

    def __post_init__(self) -> None:
        auto = isinstance(self.harmonics, str) and self.harmonics == AUTO
        if isinstance(self.harmonics, str) and not auto:
            raise InputError(f'fourier.harmonics must be an integer from 2 to 64 or "{AUTO}", '
                             f"got {self.harmonics!r}")
        m = BASE_HARMONICS if auto else v.integer("fourier.harmonics", self.harmonics, 2, 64)
        object.__setattr__(self, "harmonics", m)
        object.__setattr__(self, "auto", auto)
        object.__setattr__(self, "max_harmonics", v.integer(
            "fourier.max_harmonics", self.max_harmonics, BASE_HARMONICS, 64))
        rtol = v.number("fourier.harmonics_rtol", self.harmonics_rtol)
        if not 0.0 < rtol <= 0.1:
            raise InputError(f"fourier.harmonics_rtol must be in (0, 0.1], got {rtol!r}")
        object.__setattr__(self, "harmonics_rtol", rtol)

    def to_dict(self) -> dict[str, Any]:
        """The table's keys as in a TOML file (``harmonics = "auto"`` when it was)."""
        return {"harmonics": AUTO if self.auto else self.harmonics,
                "max_harmonics": self.max_harmonics, "harmonics_rtol": self.harmonics_rtol}


@dataclass(frozen=True)
class QuadratureSettings:
    """``[quadrature]``: ``points`` N of the periodic trapezoid rule (>= 4 m + 1).

    Attributes
    ----------
    points : int
        Trapezoid nodes ``N`` per period (>= 4 m + 1 and >= 8).
    """

    points: int = DEFAULT_POINTS

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", v.integer("quadrature.points", self.points, 8, 1 << 16))


@dataclass(frozen=True)
class Config:
    """A whole run configuration; every table has its defaults (``docs/conventions.md``).

    ``efficiency`` is a read-only alias of ``drive`` (the table's old name).
    Each table is its settings object or a mapping of its keys, validated
    at construction as in a TOML file (``Config(solve={"starts": 4})``);
    anything else raises :class:`~ecd_opt.errors.InputError`.

    Attributes
    ----------
    arm : ArmParams
        ``[arm]``: masses, inertias, lengths, ``H``, ``g``.
    task : Task
        ``[task]``: points ``A``, ``B``, force, elbow branch, ``tb_fraction``.
    fourier : FourierSettings
        ``[fourier]``: harmonics.
    quadrature : QuadratureSettings
        ``[quadrature]``: nodes.
    drive : DriveParams
        ``[drive]``: the input-energy model.
    solve : SolveSettings
        ``[solve]``: the efficiency NLP.
    gamma : GammaSettings
        ``[gamma]``: the sup-ratio NLP.
    classify : ClassifySettings
        ``[classify]``: the sign classification.
    sweep : SweepSettings
        ``[sweep]``: the parameter sweep.
    """

    arm: ArmParams = field(default_factory=ArmParams)
    task: Task = field(default_factory=Task)
    fourier: FourierSettings = field(default_factory=FourierSettings)
    quadrature: QuadratureSettings = field(default_factory=QuadratureSettings)
    drive: DriveParams = field(default_factory=DriveParams)
    solve: SolveSettings = field(default_factory=SolveSettings)
    gamma: GammaSettings = field(default_factory=GammaSettings)
    classify: ClassifySettings = field(default_factory=ClassifySettings)
    sweep: SweepSettings = field(default_factory=SweepSettings)
    springs: SpringSettings = field(default_factory=SpringSettings)

    def __post_init__(self) -> None:
        for name, kind in TABLE_TYPES.items():
            value = getattr(self, name)
            if isinstance(value, kind):
                continue
            if isinstance(value, Mapping):  # a table given as its keys, validated as in a file
                object.__setattr__(self, name, build_table(name, value))
                continue
            raise InputError(f"Config.{name} must be an instance of {kind.__name__} or a "
                             f"mapping of the keys of [{name}], got {_show(value)}")
        lo = 4 * self.fourier.harmonics + 1
        if self.quadrature.points < lo:
            raise InputError(
                f"quadrature.points must be >= 4 * fourier.harmonics + 1 = {lo}, "
                f"got {self.quadrature.points}"
            )
        fine = self.solve.fine_factor * self.quadrature.points
        if fine > FINE_MAX:
            raise InputError(
                f"solve.fine_factor x quadrature.points = {self.solve.fine_factor} x "
                f"{self.quadrature.points} = {fine} nodes of the fine verification grid; at "
                f"most {FINE_MAX} are allowed (lower one of them)")

    def updated(self, **tables: Mapping[str, Any]) -> Config:
        """A copy with some keys of some tables changed (validated like a TOML file).

        ``cfg.updated(solve={"phi_min": 2.0}, task={"force": (0.0, -8.0)})``;
        ``efficiency`` is accepted as the old name of ``drive`` (not both).
        """
        if _OLD_DRIVE in tables:
            if "drive" in tables:
                raise InputError(f"updated: both drive and {_OLD_DRIVE} (the old name of "
                                 "drive) are given; give only drive")
            tables = {("drive" if k == _OLD_DRIVE else k): t for k, t in tables.items()}
        unknown = sorted(set(tables) - set(TABLE_TYPES))
        if unknown:
            raise InputError(f"unknown config table(s): {', '.join(unknown)}; "
                             f"allowed: {', '.join(sorted(TABLE_TYPES))}")
        changes: dict[str, Any] = {}
        for name, keys in tables.items():
            if not isinstance(keys, Mapping):
                raise InputError(f"updated: {name} must be a mapping of the keys of [{name}] "
                                 f"to change, got {_show(keys)}")
            if TABLE_TYPES[name] is SweepSettings:
                changes[name] = SweepSettings.from_table({**self.sweep.to_dict(), **keys})
                continue
            _check_keys(name, keys)
            try:
                changes[name] = dataclasses.replace(getattr(self, name), **dict(keys))
            except InputError:
                raise
            except (TypeError, ValueError) as exc:
                raise InputError(f"[{name}]: {exc}") from None
        return dataclasses.replace(self, **changes)

    @property
    def efficiency(self) -> DriveParams:
        """The ``[drive]`` table under its old name."""
        return self.drive

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Config:
        """Build from a parsed TOML mapping; unknown tables or keys are errors.

        ``[efficiency]`` is read as ``[drive]`` (its old name); giving both is an error.
        """
        if _OLD_DRIVE in data:
            if "drive" in data:
                raise InputError(f"config has both [drive] and [{_OLD_DRIVE}] (the old name of "
                                 "[drive]); give only [drive]")
            data = {("drive" if k == _OLD_DRIVE else k): t for k, t in data.items()}
        unknown = sorted(set(data) - set(TABLE_TYPES))
        if unknown:
            raise InputError(
                f"unknown config table(s): {', '.join(unknown)}; "
                f"allowed: {', '.join(TABLE_TYPES)}"
            )
        kwargs: dict[str, Any] = {}
        for name, table in data.items():
            if not isinstance(table, Mapping):
                raise InputError(f"config entry {name!r} must be a table [{name}]")
            kwargs[name] = build_table(name, table)
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping of all tables (round-trips through :meth:`from_dict`)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            obj = getattr(self, f.name)
            if isinstance(obj, SweepSettings) and not obj.grid:
                continue  # no sweep: the table is left out
            d = obj.to_dict() if hasattr(obj, "to_dict") else dataclasses.asdict(obj)
            out[f.name] = {k: (list(x) if isinstance(x, tuple) else x) for k, x in d.items()}
        return out


#: the class of each config table, in the order of :class:`Config`'s fields
TABLE_TYPES: dict[str, type] = {
    "arm": ArmParams, "task": Task, "fourier": FourierSettings,
    "quadrature": QuadratureSettings, "drive": DriveParams, "solve": SolveSettings,
    "gamma": GammaSettings, "classify": ClassifySettings, "sweep": SweepSettings,
    "springs": SpringSettings,
}


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_keys(name: str, table: Mapping[str, Any]) -> None:
    kind = TABLE_TYPES[name]
    allowed = [f.name for f in dataclasses.fields(kind) if f.init]
    bad = sorted(str(k) for k in set(table) - set(allowed))
    if bad:
        raise InputError(
            f"unknown key(s) in [{name}]: {', '.join(bad)}; allowed: {', '.join(allowed)}"
        )


def build_table(name: str, table: Mapping[str, Any]) -> Any:
    """The config table ``name`` (``"arm"``, ``"solve"``...) from its keys, validated.

    Parameters
    ----------
    name : str
        A key of :data:`TABLE_TYPES`.
    table : mapping
        The table's keys, as in a TOML file (unknown keys are errors).

    Returns
    -------
    object
        An instance of ``TABLE_TYPES[name]``.

    Raises
    ------
    InputError
        For an unknown table or key, or a value out of range.
    """
    if name not in TABLE_TYPES:
        raise InputError(f"unknown config table {name!r}; allowed: {', '.join(TABLE_TYPES)}")
    kind = TABLE_TYPES[name]
    if kind is SweepSettings:  # its keys are dotted config keys, not fields
        return SweepSettings.from_table(table)
    _check_keys(name, table)
    try:
        return kind(**dict(table))
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"[{name}]: {exc}") from None


def load_config(path: str | os.PathLike[str] | None = None) -> Config:
    """Read a TOML config file; ``None`` gives the embedded default.

    Parameters
    ----------
    path : path-like, optional
        The TOML file; ``None`` for the embedded default.

    Returns
    -------
    Config
        The validated configuration.

    Raises
    ------
    InputError
        For a missing or unreadable file, malformed TOML, unknown tables or
        keys, or any value out of range.
    """
    if path is None:
        return Config()
    p = Path(path)
    try:
        text = p.read_bytes()
    except OSError as exc:
        raise InputError(f"config file {str(p)!r} cannot be read: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:  # also an integer over the digit limit
        raise InputError(f"config file {str(p)!r} is not valid TOML: {exc}") from None
    return Config.from_dict(data)
