"""The points of a design sweep, every one validated before any work starts.

Notation
--------
``[sweep]`` lists a grid of values per dotted key ``"table.key"``
(:class:`~ecd_opt.config.sweep.SweepSettings`); a *point* is one
combination, the full product in ``itertools.product`` order (the last key
varies fastest), numbered from 0. Each point is a whole :class:`Config`:
the base config (the file without its ``[sweep]`` table) with the point's
values put in. On a chain the arm's keys include one field of one link,
``"arm.links.<i>.<key>"``, and the number of links, ``"arm.n_links"``
(:mod:`ecd_opt.sweep.keys`).

:func:`expand_grid` checks, in this order, and raises
:class:`~ecd_opt.errors.InputError` naming the key, the value and the
allowed range at the first problem: the table is there and not empty;
each key names an existing table and key (``sweep`` itself cannot be
swept; ``efficiency.*`` is read as ``drive.*``, the table's old name);
each value alone is accepted by its table (type, length, range), or, for
a key that needs another swept key (``springs.rest_range`` needs
``springs.stiffness_max``), with the first values of the other swept keys;
each combination of the swept keys of one table is accepted by that table;
each combination of the values that a cross-table check reads is valid: a
config (``quadrature.points >= 4 m + 1``, a fine grid of at most
:data:`~ecd_opt.config.core.FINE_MAX` nodes), a problem ``ecd-opt solve``
accepts (``harmonics x points`` at most
:data:`~ecd_opt.config.size.SIZE_MAX`, the fine grid finer than the refined
nodes) and a valid efficiency problem (``W_out > 0``, A and B reachable
within the joint limits). So the time taken grows with the distinct values of the keys
that are checked together, not with the number of points; a sweep over
``arm.n_links``, which changes the per-joint lists of other tables too, is
checked point by point.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..config.core import Config, build_table
from ..config.size import check_solve_size
from ..config.sweep import SweepSettings, canonical, identity, thaw
from ..errors import InputError
from ..params import ArmParams
from .keys import N_LINKS, arm_keys, check_arm_keys, point_mapping, split, table_mapping

__all__ = ["SweepPoint", "expand_grid", "sweepable_keys"]


@dataclass(frozen=True)
class SweepPoint:
    """One point of the grid.

    Attributes
    ----------
    index : int
        Position in the product (0-based).
    values : dict
        ``{dotted key: value}`` of the swept keys (TOML / JSON form).
    config : Config
        The whole configuration of the point (without a ``[sweep]`` table).
    """

    index: int
    values: dict[str, Any]
    config: Config

    @property
    def key(self) -> str:
        """The identity of :attr:`values` (equal numbers alike): the point across runs."""
        return identity(self.values)


def sweepable_keys(config: Config | None = None) -> dict[str, tuple[str, ...]]:
    """``{table: keys}`` that a sweep may set on ``config`` (default: the default config);
    every config table but ``sweep``, ``[arm]`` with its link keys
    (:func:`ecd_opt.sweep.keys.arm_keys`)."""
    base = Config() if config is None else config
    out = {}
    for f in dataclasses.fields(Config):
        if f.name == "sweep":
            continue
        if f.name == "arm":
            out["arm"] = arm_keys(base)
            continue
        kind = type(getattr(base, f.name))
        out[f.name] = tuple(g.name for g in dataclasses.fields(kind) if g.init)
    return out


_split = split  # the (table, name) of a dotted key


def _lengths(arm: Any) -> tuple[str, ...]:
    """The link lengths of an arm (all that the task's reach depends on), as texts."""
    if isinstance(arm, ArmParams):
        return (repr(arm.l1), repr(arm.l2))
    return tuple(repr(link.l) for link in arm.links)


#: the fields a check reads of a table: their names, a projection of the table object, or
#: ``None`` (the whole table)
_Fields = dict[str, tuple[str, ...] | Callable[[Any], Any] | None]
#: cross-table checks of a point, each with the fields of every table it reads: the
#: combinations of only these are checked, not every point
_FIELDS_SOLVE_SIZE: _Fields = {
    "fourier": None, "quadrature": None, "solve": ("fine_factor", "max_refinements")}
_FIELDS_EFFICIENCY: _Fields = {
    "task": None, "arm": _lengths,
    "solve": ("q_min", "q_max", "keep_elbow", "elbow_margin")}


def _check_solve_size(cfg: Config) -> None:
    # Config itself checks points >= 4 m + 1 and the fine grid; these are solve's own limits
    check_solve_size(cfg, warn=False)
    st = cfg.solve
    if st.fine_factor < 2 ** (st.max_refinements + 1):
        raise InputError(f"solve.fine_factor must be >= 2^(max_refinements + 1) = "
                         f"{2 ** (st.max_refinements + 1)}, got {st.fine_factor}")


def _check_efficiency(cfg: Config) -> None:
    # the cheap checks of EfficiencyProblem.build (W_out > 0, A and B reachable within the
    # joint limits), done here before any build
    from ..efficiency.problem import check_efficiency_task

    check_efficiency_task(cfg)


def _where(keys: list[str], values: list[tuple[Any, ...]], idx: dict[int, int]) -> str:
    return ", ".join(f"\"{keys[i]}\" = {canonical(values[i][j])}" for i, j in sorted(idx.items()))


class _Tables:
    """The table objects of the grid: each distinct combination of a table's swept values."""

    def __init__(self, base: Config, keys: list[str], values: list[tuple[Any, ...]]) -> None:
        self.base, self.keys, self.values = base, keys, values
        self.columns: dict[str, list[int]] = {}
        for i, key in enumerate(keys):
            self.columns.setdefault(_split(key)[0], []).append(i)
        self.objects: dict[str, dict[tuple[int, ...], Any]] = {}

    def build(self) -> None:
        """Build (and so validate) every table object; the first bad one raises."""
        base = self.base.to_dict()
        for table, cols in self.columns.items():
            built = {}
            for combo in itertools.product(*(range(len(self.values[i])) for i in cols)):
                changes = {_split(self.keys[i])[1]: self.values[i][j]
                           for i, j in zip(cols, combo)}
                try:
                    built[combo] = build_table(
                        table, table_mapping(table, base.get(table, {}), changes))
                except InputError as exc:
                    where = _where(self.keys, self.values, dict(zip(cols, combo)))
                    raise InputError(f"sweep: {where}: {exc}") from None
            self.objects[table] = built

    def of_point(self, combo: tuple[int, ...]) -> dict[str, Any]:
        """``{table: object}`` of the swept tables at the point ``combo`` (value indices)."""
        return {t: self.objects[t][tuple(combo[i] for i in cols)]
                for t, cols in self.columns.items()}

    def check(self, fields: _Fields, check: Callable[[Config], None]) -> None:
        """Run ``check`` once per distinct combination of the ``fields`` it reads."""
        options: list[list[tuple[dict[int, int], Any]]] = []
        names: list[str] = []
        for table, wanted in fields.items():
            if table not in self.columns:
                continue
            cols = self.columns[table]
            seen: dict[Any, tuple[dict[int, int], Any]] = {}
            for combo, obj in self.objects[table].items():
                proj = (obj if wanted is None else wanted(obj) if callable(wanted)
                        else tuple(repr(getattr(obj, f)) for f in wanted))
                seen.setdefault(proj, (dict(zip(cols, combo)), obj))
            options.append(list(seen.values()))
            names.append(table)
        for pick in itertools.product(*options):
            idx = {i: j for where, _obj in pick for i, j in where.items()}
            try:
                check(dataclasses.replace(self.base, **{t: o for t, (_w, o) in zip(names, pick)}))
            except InputError as exc:
                raise InputError(f"sweep: {_where(self.keys, self.values, idx) or 'every point'}"
                                 f": {exc}") from None


def expand_grid(config: Config) -> list[SweepPoint]:
    """Every point of ``config.sweep``, each a validated config.

    Parameters
    ----------
    config : Config
        A config with a ``[sweep]`` table.

    Returns
    -------
    list of SweepPoint
        The grid points in order, each with its validated config.

    Raises
    ------
    InputError
        For a missing or empty ``[sweep]`` table, an unknown key, a value
        its table rejects, or a point that is not a valid efficiency
        problem (see the module docstring).

    Notes
    -----
    The checks take time in proportion to the number of distinct values of
    each table and of the keys that a cross-table check reads together
    (``fourier.harmonics`` with ``quadrature.points``; the task with the
    link lengths and joint limits), not to the number of points: a grid of
    10^5 points over independent keys is checked in well under a second.
    """
    grid = config.sweep.grid
    if not grid:
        raise InputError("sweep: the config has no [sweep] table with a grid; add e.g. "
                         "[sweep] \"arm.m2\" = [0.5, 1.0, 2.0]")
    allowed = sweepable_keys()
    tables = [_split(k)[0] for k, _ in grid]
    if len(set(zip(tables, (_split(k)[1] for k, _ in grid)))) < len(grid):
        raise InputError("sweep: a key is given under both [drive] and its old name "
                         "[efficiency]; give it once")
    for key, _ in grid:
        table, name = _split(key)
        if table not in allowed:
            raise InputError(f"sweep: unknown key \"{key}\": no table [{table}]; tables: "
                             f"{', '.join(allowed)}")
        if table != "arm" and name not in allowed[table]:
            raise InputError(f"sweep: unknown key \"{key}\": [{table}] has no key {name!r}; "
                             f"allowed: {', '.join(allowed[table])}")
    check_arm_keys(config, [_split(k)[1] for k, _ in grid if _split(k)[0] == "arm"])
    base = dataclasses.replace(config, sweep=SweepSettings())
    keys = [k for k, _ in grid]
    values = [tuple(thaw(x) for x in vals) for _, vals in grid]
    _check_each_value(base, keys, values)
    tabs = _Tables(base, keys, values)
    tabs.build()
    combos = list(itertools.product(*(range(len(v)) for v in values)))
    if f"arm.{N_LINKS}" in keys:  # the other tables' per-joint lists follow the links
        return _points_by_links(base, keys, values, combos)
    tabs.check(_FIELDS_SOLVE_SIZE, _check_solve_size)
    tabs.check(_FIELDS_EFFICIENCY, _check_efficiency)
    points = []
    for i, combo in enumerate(combos):
        try:
            cfg = dataclasses.replace(base, **tabs.of_point(combo))
        except InputError as exc:
            where = _where(keys, values, dict(enumerate(combo)))
            raise InputError(f"sweep: {where}: {exc}") from None
        points.append(SweepPoint(index=i, values={k: values[c][j] for c, (k, j) in
                                                  enumerate(zip(keys, combo))}, config=cfg))
    return points


def _points_by_links(base: Config, keys: list[str], values: list[tuple[Any, ...]],
                     combos: list[tuple[int, ...]]) -> list[SweepPoint]:
    """The points of a sweep over ``arm.n_links``, each config built and checked alone.

    The number of links changes the per-joint lists of other tables
    (:func:`ecd_opt.sweep.keys.point_mapping`), so the checks run per point, not per
    table combination.
    """
    d = base.to_dict()
    points = []
    for i, combo in enumerate(combos):
        vals = {k: values[c][j] for c, (k, j) in enumerate(zip(keys, combo))}
        try:
            cfg = Config.from_dict(point_mapping(d, vals))
            for check in (_check_solve_size, _check_efficiency):
                check(cfg)
        except InputError as exc:
            raise InputError(f"sweep: {_where(keys, values, dict(enumerate(combo)))}: {exc}"
                             ) from None
        points.append(SweepPoint(index=i, values=vals, config=cfg))
    return points


def _check_each_value(base: Config, keys: list[str], values: list[tuple[Any, ...]]) -> None:
    """Each value alone in its table (or with the first values of its table's other keys)."""
    d = base.to_dict()
    for i, key in enumerate(keys):
        table, name = _split(key)
        others = {_split(k)[1]: values[c][0] for c, k in enumerate(keys)
                  if c != i and _split(k)[0] == table}
        for val in values[i]:
            try:
                build_table(table, table_mapping(table, d.get(table, {}), {name: val}))
            except InputError as exc:
                try:  # a key that needs another swept key (springs.rest_range)
                    build_table(table, table_mapping(table, d.get(table, {}),
                                                     {**others, name: val}))
                except InputError:
                    raise InputError(f"sweep: \"{key}\" = {canonical(val)}: {exc}") from None
