"""TOML configuration of a run.

Tables (every key optional; the defaults are the paper's arm and the default
task of ``docs/conventions.md``):

- ``[arm]``: the two-link keys ``m1 m2 I1 I2 l1 l2 lc1 lc2 H g``
  (:class:`~ecd_opt.params.ArmParams`); or a chain of 2 to 6 links,
  ``links = [{m = .., I = .., l = .., lc = ..}, ...]`` with optional ``H``, ``g``
  (:class:`~ecd_opt.params.ChainParams`); or ``urdf = "file.urdf"`` with
  ``joints = [...]``, optional ``tip`` (a link name or a length [m]), ``H``, ``g``
  (:func:`ecd_opt.urdf.read_urdf`; a relative path is relative to the TOML file's folder).
  Two links given as ``links`` or ``urdf`` are the same :class:`~ecd_opt.params.ArmParams`
  as the two-link keys; 3 to 6 give a :class:`~ecd_opt.params.ChainParams`
- ``[task]``: ``A = [x, y]``, ``B = [x, y]``, ``force = [fx, fy]``, ``elbow`` (a sign,
  or for a chain one sign per joint 2..n), ``tb_fraction`` (:class:`~ecd_opt.task.Task`)
- ``[fourier]``: ``harmonics`` (a number or ``"auto"``), ``max_harmonics``,
  ``harmonics_rtol`` (:class:`FourierSettings`)
- ``[quadrature]``: ``points`` (:class:`QuadratureSettings`)
- ``[drive]``: ``model``, ``R``, ``k``, ``gear``, ``regen``, ``rotor_inertia``,
  ``viscous``, ``coulomb``, ``v_s``, ``bus`` of the drive that defines the
  input energy (:class:`~ecd_opt.config.drive.DriveParams`);
  ``[efficiency]`` is accepted as the old name of this table (not both)
- ``[springs]``: ``stiffness``, ``rest`` or ``stiffness_max``, ``rest_range``
  (:class:`~ecd_opt.config.springs.SpringSettings`)
- ``[ecd]``: ``spring_energy``, ``rotor_energy``, the link the drive's stored
  energy is booked to (:class:`~ecd_opt.config.ecd.EcdSettings`)
- ``[solve]``: bounds, constraints, multi-start and verification of the
  efficiency NLP (:class:`~ecd_opt.config.solve.SolveSettings`)
- ``[gamma]``: ``starts``, ``seed``, ``T_min``, ``T_max``, ``amplitude``,
  ``coefficient_bound`` of the gamma NLP (:class:`~ecd_opt.gamma.GammaSettings`)
- ``[classify]``: ``samples``, ``seed``, ``z_range``, ``T_range``, ``test_fraction``,
  ``eps``, ``model``, ``logistic_samples``, ``chunk``, ``compile`` of the sign
  classification (:class:`~ecd_opt.config.classify.ClassifySettings`)
- ``[sweep]``: grids over dotted config keys, ``"arm.m2" = [0.5, 1.0]``, for
  ``ecd-opt sweep`` (:class:`~ecd_opt.config.sweep.SweepSettings`); on a chain
  also ``"arm.links.<i>.<key>"`` and ``"arm.n_links"``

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
from .._repr import RoundedRepr
from ..errors import InputError
from ..params import ArmParams, ChainParams, two_link_arm
from ..task import Task
from .classify import ClassifySettings
from .drive import DriveParams
from .ecd import EcdSettings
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

__all__ = ["ARM_KEYS", "AUTO", "BASE_HARMONICS", "DEFAULT_POINTS", "FINE_MAX", "TABLE_TYPES",
           "Config", "FourierSettings", "QuadratureSettings", "build_arm", "build_table",
           "load_config", "resolve_config", "did_you_mean", "require_two_links"]


@dataclass(frozen=True, repr=False)
class FourierSettings(RoundedRepr):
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


@dataclass(frozen=True, repr=False)
class QuadratureSettings(RoundedRepr):
    """``[quadrature]``: ``points`` N of the periodic trapezoid rule (>= 4 m + 1).

    Attributes
    ----------
    points : int
        Trapezoid nodes ``N`` per period (>= 4 m + 1 and >= 8).
    """

    points: int = DEFAULT_POINTS

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", v.integer("quadrature.points", self.points, 8, 1 << 16))


@dataclass(frozen=True, repr=False)
class Config(RoundedRepr):
    """A whole run configuration; every table has its defaults (``docs/conventions.md``).

    ``efficiency`` is a read-only alias of ``drive`` (the table's old name).
    Each table is its settings object or a mapping of its keys, validated
    at construction as in a TOML file (``Config(solve={"starts": 4})``);
    anything else raises :class:`~ecd_opt.errors.InputError`.

    Attributes
    ----------
    arm : ArmParams or ChainParams
        ``[arm]``: masses, inertias, lengths, ``H``, ``g``: the two-link arm, or a chain of
        3 to 6 links (a :class:`~ecd_opt.params.ChainParams` of 2 links is stored as the
        equal :class:`~ecd_opt.params.ArmParams`).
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
    springs : SpringSettings
        ``[springs]``: parallel joint springs.
    ecd : EcdSettings
        ``[ecd]``: the booking of the springs' and rotors' energy (drive or link).
    """

    arm: ArmParams | ChainParams = field(default_factory=ArmParams)
    task: Task = field(default_factory=Task)
    fourier: FourierSettings = field(default_factory=FourierSettings)
    quadrature: QuadratureSettings = field(default_factory=QuadratureSettings)
    drive: DriveParams = field(default_factory=DriveParams)
    solve: SolveSettings = field(default_factory=SolveSettings)
    gamma: GammaSettings = field(default_factory=GammaSettings)
    classify: ClassifySettings = field(default_factory=ClassifySettings)
    sweep: SweepSettings = field(default_factory=SweepSettings)
    springs: SpringSettings = field(default_factory=SpringSettings)
    ecd: EcdSettings = field(default_factory=EcdSettings)

    def __post_init__(self) -> None:
        if isinstance(self.arm, ChainParams) and self.arm.n_links == 2:
            object.__setattr__(self, "arm", self.arm.to_arm())  # two links: the two-link arm
        for name, kind in TABLE_TYPES.items():
            value = getattr(self, name)
            if isinstance(value, kind) or (name == "arm" and isinstance(value, ChainParams)):
                continue
            if isinstance(value, Mapping):  # a table given as its keys, validated as in a file
                object.__setattr__(self, name, build_table(name, value))
                continue
            kinds = "ArmParams or ChainParams" if name == "arm" else kind.__name__
            raise InputError(f"Config.{name} must be an instance of {kinds} or a "
                             f"mapping of the keys of [{name}], got {_show(value)}")
        n = self.n_links  # per-joint settings: one value for all joints or one per joint
        if n != 2 and not self.ecd.default:
            raise InputError(f"ecd: booking the drive's energy to the links is implemented for "
                             f"two links; the arm has {n} (use spring_energy = rotor_energy "
                             '= "drive")')
        object.__setattr__(self, "task", self.task.for_joints(n))
        object.__setattr__(self, "drive", self.drive.for_joints(n))
        object.__setattr__(self, "springs", self.springs.for_joints(n))
        object.__setattr__(self, "solve", self.solve.for_joints(n))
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
            if name == "arm" and (isinstance(self.arm, ChainParams) or set(keys) & _CHAIN_KEYS):
                changes[name] = _updated_arm(self.arm, keys)
                continue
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

    @property
    def n_links(self) -> int:
        """Number of links of the arm (2 for the two-link arm)."""
        return 2 if isinstance(self.arm, ArmParams) else self.arm.n_links

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *,
                  base: str | os.PathLike[str] | None = None) -> Config:
        """Build from a parsed TOML mapping; unknown tables or keys are errors.

        ``[efficiency]`` is read as ``[drive]`` (its old name); giving both is an error.
        ``base`` is the folder a relative ``[arm] urdf`` path is read from (default: the
        working directory; :func:`load_config` gives the TOML file's folder).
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
            kwargs[name] = (build_arm(table, base=base) if name == "arm"
                            else build_table(name, table))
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
    "springs": SpringSettings, "ecd": EcdSettings,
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
    if name == "arm":
        return build_arm(table)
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
    return Config.from_dict(data, base=p.parent)


#: the keys of the two-link shorthand of ``[arm]`` (``H`` and ``g`` are shared by all forms)
_TWO_LINK_KEYS = frozenset(ArmParams.field_names()) - {"H", "g"}
#: the keys of ``[arm]`` that make a chain (``links``) or read one (``urdf`` ...)
_CHAIN_KEYS = frozenset({"links", "urdf", "joints", "tip"})
#: every key of ``[arm]``, in the order messages list them
ARM_KEYS: tuple[str, ...] = (*ArmParams.field_names(), "links", "urdf", "joints", "tip")


def build_arm(table: Mapping[str, Any], *, base: str | os.PathLike[str] | None = None
              ) -> ArmParams | ChainParams:
    """The ``[arm]`` table: the two-link keys, ``links``, or ``urdf`` with ``joints``.

    Parameters
    ----------
    table : mapping
        The keys of ``[arm]`` (see the module docstring); unknown keys are errors.
    base : path-like, optional
        The folder a relative ``urdf`` path is read from (default: the working directory).

    Returns
    -------
    ArmParams or ChainParams
        :class:`~ecd_opt.params.ArmParams` for the two-link keys and for a chain of two
        links (the same numbers); :class:`~ecd_opt.params.ChainParams` for 3 to 6 links.

    Raises
    ------
    InputError
        For an unknown key, the two-link keys together with ``links`` or ``urdf``,
        ``links`` and ``urdf`` together, ``joints`` or ``tip`` without ``urdf``, or any
        value out of range (named, e.g. ``arm.links[2].lc``).
    """
    if not isinstance(table, Mapping):
        raise InputError(f"[arm] must be a table of keys, got {_show(table)}")
    bad = sorted(str(k) for k in set(table) - set(ARM_KEYS))
    if bad:
        raise InputError(f"unknown key(s) in [arm]: {', '.join(bad)}; allowed: "
                         f"{', '.join(ARM_KEYS)}{did_you_mean(bad, ARM_KEYS)}")
    given = set(table)
    if "links" in given and "urdf" in given:
        raise InputError("[arm]: give links or urdf, not both")
    chain = given & {"links", "urdf"}
    two = sorted(given & _TWO_LINK_KEYS)
    if chain and two:
        raise InputError(f"[arm]: the two-link keys ({', '.join(two)}) cannot be given with "
                         f"{next(iter(chain))}; describe the arm one way")
    if given & {"joints", "tip"} and "urdf" not in given:
        raise InputError(f"[arm]: {' and '.join(sorted(given & {'joints', 'tip'}))} belong to "
                         "urdf (the joints of the chain in a URDF file); add urdf = \"file.urdf\"")
    shared = {k: table[k] for k in ("H", "g") if k in table}
    try:
        if "links" in given:
            arm = ChainParams(links=_links(table["links"]), **shared)
        elif "urdf" in given:
            arm = _from_urdf(table, base, shared)
        else:
            return ArmParams(**dict(table))
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"[arm]: {exc}") from None
    return arm.to_arm() if arm.n_links == 2 else arm


def _links(links: Any) -> Any:
    if isinstance(links, (str, bytes)) or not isinstance(links, (list, tuple)):
        raise InputError(f"arm.links must be a list of 2 to 6 tables {{m, I, l, lc}}, got "
                         f"{_show(links)}")
    return tuple(links)


def _from_urdf(table: Mapping[str, Any], base: str | os.PathLike[str] | None,
               shared: Mapping[str, Any]) -> ChainParams:
    from ..urdf import read_urdf  # the optional reader; imports no computational module

    path = table["urdf"]
    if not isinstance(path, str) or not path:
        raise InputError(f"arm.urdf must be the path of a URDF file, got {_show(path)}")
    if "joints" not in table:
        raise InputError("[arm]: urdf needs joints = [...], the names of the chain's "
                         "revolute joints from the base")
    joints = table["joints"]
    if isinstance(joints, (str, bytes)) or not isinstance(joints, (list, tuple)) or not all(
            isinstance(j, str) for j in joints):
        raise InputError(f"arm.joints must be a list of joint names, got {_show(joints)}")
    full = Path(path) if base is None or Path(path).is_absolute() else Path(base) / path
    return read_urdf(full, list(joints), table.get("tip"), **shared)


def _updated_arm(arm: ArmParams | ChainParams, keys: Mapping[str, Any]) -> ArmParams | ChainParams:
    """``[arm]`` with ``keys`` changed: a new ``links`` or ``urdf`` replaces the geometry."""
    merged = dict(arm.to_dict())
    if set(keys) & {"links", "urdf"}:
        merged = {k: x for k, x in merged.items() if k == "g"}
    return build_arm({**merged, **keys})


def require_two_links(config: Config | ArmParams | ChainParams | None, where: str) -> None:
    """Refuse a chain of more than two links at an entry point that takes two only.

    Parameters
    ----------
    config : Config, ArmParams, ChainParams or None
        The run's config (or its arm); ``None`` is the default two-link arm.
    where : str
        The entry point, for the message (``"ecd-opt solve"``, ``"run_job"``).

    Raises
    ------
    InputError
        ``arm: a chain of 3 links is not supported by ecd-opt solve yet (two links only)``
        (:func:`~ecd_opt.params.two_link_arm`).
    """
    two_link_arm(config.arm if isinstance(config, Config) else config, where)
