"""The points of a design sweep, every one validated before any work starts.

Notation
--------
``[sweep]`` lists a grid of values per dotted key ``"table.key"``
(:class:`~ecd_opt.config.sweep.SweepSettings`); a *point* is one
combination, the full product in ``itertools.product`` order (the last key
varies fastest), numbered from 0. Each point is a whole :class:`Config`:
the base config (the file without its ``[sweep]`` table) with the point's
values put in.

:func:`expand_grid` checks, in this order, and raises
:class:`~ecd_opt.errors.InputError` naming the key, the value and the
allowed range at the first problem: the table is there and not empty;
each key names an existing table and key (``sweep`` itself cannot be
swept; ``efficiency.*`` is read as ``drive.*``, the table's old name);
each value alone is accepted by its table (type, length, range), or, for
a key that needs another swept key (``springs.rest_range`` needs
``springs.stiffness_max``), with the first values of the other swept keys;
each combination is a valid config (e.g. ``quadrature.points >= 4 m + 1``)
and a valid efficiency problem (``W_out > 0``, A and B reachable, the fine
grid finer than the refined nodes).
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
from dataclasses import dataclass
from typing import Any

from ..config.core import Config
from ..config.sweep import canonical, thaw
from ..errors import InputError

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
        """Canonical JSON of :attr:`values`: identifies the point across runs."""
        return canonical(self.values)


def sweepable_keys() -> dict[str, tuple[str, ...]]:
    """``{table: keys}`` that a sweep may set (every config table but ``sweep``)."""
    base = Config()
    out = {}
    for f in dataclasses.fields(Config):
        if f.name == "sweep":
            continue
        kind = type(getattr(base, f.name))
        out[f.name] = tuple(g.name for g in dataclasses.fields(kind) if g.init)
    return out


#: old table names accepted in dotted keys (``"efficiency.R"`` sets ``[drive] R``)
_ALIASES = {"efficiency": "drive"}


def _split(key: str) -> tuple[str, str]:
    table, name = key.split(".")
    return _ALIASES.get(table, table), name


def _with(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    d = copy.deepcopy(base)
    for key, val in changes.items():
        table, name = _split(key)
        d.setdefault(table, {})[name] = val
    return d


def _check_efficiency(cfg: Config) -> None:
    # the cheap checks of EfficiencyProblem.build, done here before any build
    from ..efficiency.problem import check_efficiency_task

    check_efficiency_task(cfg)
    cfg.task.joint_endpoints(cfg.arm)
    st = cfg.solve
    if st.fine_factor < 2 ** (st.max_refinements + 1):
        raise InputError(f"solve.fine_factor must be >= 2^(max_refinements + 1) = "
                         f"{2 ** (st.max_refinements + 1)}, got {st.fine_factor}")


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
        if name not in allowed[table]:
            raise InputError(f"sweep: unknown key \"{key}\": [{table}] has no key {name!r}; "
                             f"allowed: {', '.join(allowed[table])}")
    base = config.to_dict()
    base.pop("sweep", None)
    first = {k: thaw(vals[0]) for k, vals in grid}
    for key, grid_values in grid:
        for val in grid_values:
            try:
                Config.from_dict(_with(base, {key: thaw(val)}))
            except InputError as exc:
                try:  # a key that needs another swept key (springs.rest_range)
                    Config.from_dict(_with(base, {**first, key: thaw(val)}))
                except InputError:
                    raise InputError(f"sweep: \"{key}\" = {canonical(val)}: {exc}") from None
    keys = [k for k, _ in grid]
    points = []
    for i, combo in enumerate(itertools.product(*(vals for _, vals in grid))):
        values = {k: thaw(x) for k, x in zip(keys, combo)}
        where = ", ".join(f"{k} = {canonical(x)}" for k, x in values.items())
        try:
            cfg = Config.from_dict(_with(base, values))
            _check_efficiency(cfg)
        except InputError as exc:
            raise InputError(f"sweep: point {i} ({where}): {exc}") from None
        points.append(SweepPoint(index=i, values=values, config=cfg))
    return points
