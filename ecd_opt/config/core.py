"""TOML configuration of a run.

Tables (every key optional; the defaults are the paper's arm and the default
task of ``docs/conventions.md``):

- ``[arm]``: ``m1 m2 I1 I2 l1 l2 lc1 lc2 H g`` (:class:`~ecd_opt.params.ArmParams`)
- ``[task]``: ``A = [x, y]``, ``B = [x, y]``, ``force = [fx, fy]``, ``elbow``,
  ``tb_fraction`` (:class:`~ecd_opt.task.Task`)
- ``[fourier]``: ``harmonics`` (:class:`FourierSettings`)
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
import difflib
import os
import sys
from collections.abc import Iterable, Mapping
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
#: default quadrature nodes: N vs 2N agree to ~1e-12 relative on the default task
DEFAULT_POINTS = 64
#: most nodes of the fine verification grid, ``solve.fine_factor * quadrature.points`` (the
#: largest grid the cycle averages are built on)
FINE_MAX = 1 << 16

__all__ = ["DEFAULT_POINTS", "FINE_MAX", "TABLE_TYPES", "Config", "FourierSettings",
           "QuadratureSettings", "build_table", "load_config", "resolve_config", "did_you_mean"]


@dataclass(frozen=True)
class FourierSettings:
    """``[fourier]``: ``harmonics`` m of the joint Fourier series (2 to 64).

    Attributes
    ----------
    harmonics : int
        Harmonics ``m`` per joint (2 to 64; the paper's 4).
    """

    harmonics: int = 4

    def __post_init__(self) -> None:
        object.__setattr__(self, "harmonics", v.integer("fourier.harmonics", self.harmonics, 2, 64))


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
                             f"allowed: {', '.join(sorted(TABLE_TYPES))}"
                             f"{did_you_mean(unknown, TABLE_TYPES)}")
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
                f"allowed: {', '.join(TABLE_TYPES)}{did_you_mean(unknown, TABLE_TYPES)}"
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
            f"{did_you_mean(bad, allowed)}"
        )


def did_you_mean(bad: Iterable[str], allowed: Iterable[str]) -> str:
    """``"; did you mean 'phi_min'?"`` for the closest allowed name of each bad one ('' if none)."""
    choices = list(allowed)
    pairs = [(b, m[0]) for b in bad if (m := difflib.get_close_matches(str(b), choices, 1, 0.6))]
    if not pairs:
        return ""
    return "; did you mean " + ", ".join(f"{m!r} for {b!r}" if len(pairs) > 1 else repr(m)
                                         for b, m in pairs) + "?"


def resolve_config(config: Config | str | os.PathLike[str] | None = None, *,
                   table: str = "solve", **overrides: Any) -> Config:
    """The config a Python solve function works on: given, read from a path, or the default,
    with keyword ``overrides`` of the keys of one ``table`` (validated like a file).

    Parameters
    ----------
    config : Config, path-like or None
        A config, a TOML file (read with :func:`load_config`) or ``None`` (the default).
    table : str
        The table the overrides change (``"solve"``, ``"gamma"``, ``"classify"`` ...).
    **overrides
        Keys of that table, e.g. ``starts=2, T_max=6.0`` for ``[solve]``; ``None`` values
        are ignored.

    Raises
    ------
    InputError
        For a value that is none of these, an unreadable file, or an unknown or out-of-range
        key (the message the command line prints, with the closest allowed key).
    """
    if config is None:
        cfg = Config()
    elif isinstance(config, Config):
        cfg = config
    elif isinstance(config, (str, os.PathLike)):
        cfg = load_config(config)
    else:
        raise InputError(f"config must be a Config, the path of a TOML file or None, got "
                         f"{type(config).__name__}")
    given = {k: x for k, x in overrides.items() if x is not None}
    return cfg.updated(**{table: given}) if given else cfg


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
        raise InputError(f"unknown config table {name!r}; allowed: {', '.join(TABLE_TYPES)}"
                         f"{did_you_mean([name], TABLE_TYPES)}")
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
