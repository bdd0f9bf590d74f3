"""Dotted sweep keys: which a config has, and how a point's values go into its tables.

Notation
--------
A dotted key is ``"table.name"`` (``"arm.m2"``, ``"solve.tau_max"``; the
table ``efficiency`` is read as ``drive``, its old name). The ``[arm]``
table of a chain of ``n`` links (``links = [{m, I, l, lc}, ...]``) also has

- ``"arm.links.<i>.<key>"``: one field (``m``, ``I``, ``l``, ``lc``) of the
  link ``arm.links[i]``, ``i`` 0-based (``"arm.links.0.m"`` is the mass of
  link 1, the link at the shoulder);
- ``"arm.n_links"``: the chain of the first ``n`` tables of ``[arm] links``
  (``n`` from 2 to 6 and at most the number of tables given), with ``H``
  and ``g`` of the config's arm (``H`` stays the reference level of the
  whole listed chain unless ``"arm.H"`` is swept too) and, of every
  per-joint list of ``[drive]``, ``[springs]`` and ``[solve]`` that has
  one entry per listed link, the first ``n`` entries (of a ``solve.phi_min``
  list with one entry per listed interface, the first ``n - 1``). A point
  with ``n = 2`` is the two-link arm of those two links. Postures
  (``task.qA``, ``task.qB``) and tip orientations (``task.phi_A``,
  ``task.phi_B``) fit one number of links: without them the NLP chooses
  the postures.

These keys exist on the two-link arm too (its links 0 and 1, ``n_links = 2``
only); the two-link keys ``m1 ... lc2`` and the link keys are two forms of
one arm and are not swept together.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .. import _validate as v
from ..config.core import Config
from ..errors import InputError
from ..params import LINK_KEYS, MAX_LINKS, MIN_LINKS, ArmParams

__all__ = ["N_LINKS", "check_arm_keys", "link_count", "point_mapping", "split", "table_mapping"]

#: the key that sweeps the number of links
N_LINKS = "n_links"
#: old table names accepted in dotted keys (``"efficiency.R"`` sets ``[drive] R``)
_ALIASES = {"efficiency": "drive"}
#: the per-joint lists of the tables other than ``[arm]`` (one entry per joint)
_JOINT_LISTS: dict[str, tuple[str, ...]] = {
    "drive": ("R", "k", "gear", "rotor_inertia", "viscous", "coulomb"),
    "springs": ("stiffness", "rest", "stiffness_max", "rest_range"),
    "solve": ("tau_max", "speed_max", "q_min", "q_max"),
}
_TWO_LINK = tuple(k for k in ArmParams.field_names() if k not in ("H", "g"))


def split(key: str) -> tuple[str, str]:
    """``(table, name)`` of a dotted key (``name`` may be ``"links.0.m"``)."""
    table, name = key.split(".", 1)
    return _ALIASES.get(table, table), name


def _link_key(name: str) -> tuple[int, str] | None:
    """``(i, field)`` of ``"links.<i>.<field>"``, else ``None``."""
    parts = name.split(".")
    if len(parts) == 3 and parts[0] == "links" and parts[1].isdigit():
        return int(parts[1]), parts[2]
    return None


def _links_form(name: str) -> bool:
    return name in ("links", N_LINKS) or _link_key(name) is not None


def link_count(arm: Mapping[str, Any]) -> int:
    """Number of links of an ``[arm]`` mapping (2 for the two-link keys)."""
    links = arm.get("links")
    return len(links) if isinstance(links, Sequence) and not isinstance(links, str) else 2


def arm_keys(config: Config) -> tuple[str, ...]:
    """The names of ``[arm]`` a sweep may set on ``config``'s arm (for messages)."""
    n = config.n_links
    own = (*ArmParams.field_names(), "links") if n == 2 else ("links", "H", "g")
    return (*own, N_LINKS, *(f"links.{i}.{k}" for i in range(n) for k in LINK_KEYS))


def check_arm_keys(config: Config, names: Sequence[str]) -> None:
    """Raise :class:`InputError` unless every swept ``[arm]`` name exists on ``config``'s arm.

    Parameters
    ----------
    config : Config
        The base config.
    names : sequence of str
        The names after ``"arm."`` of the swept arm keys.
    """
    n = config.n_links
    for name in names:
        link = _link_key(name)
        if link is not None:
            i, key = link
            if i >= n:
                raise InputError(f"sweep: unknown key \"arm.{name}\": the arm has {n} links, "
                                 f"arm.links[0] to arm.links[{n - 1}] (0-based)")
            if key not in LINK_KEYS:
                raise InputError(f"sweep: unknown key \"arm.{name}\": a link has no key "
                                 f"{key!r}; allowed: {', '.join(LINK_KEYS)}")
        elif name not in arm_keys(config):
            raise InputError(f"sweep: unknown key \"arm.{name}\": [arm] has no key {name!r}; "
                             f"allowed: {', '.join(arm_keys(config))}")
    links = [x for x in names if _links_form(x) and x != N_LINKS]
    two = [x for x in names if x in _TWO_LINK]
    if links and two:
        raise InputError(f"sweep: \"arm.{two[0]}\" and \"arm.{links[0]}\" describe the arm in "
                         "two forms (the two-link keys and the links); sweep one form")
    if "links" in links and len(links) > 1:
        other = next(x for x in links if x != "links")
        raise InputError(f"sweep: \"arm.links\" and \"arm.{other}\" both set the links; sweep "
                         "one of them")


def _as_links(arm: Mapping[str, Any]) -> dict[str, Any]:
    """The two-link keys of ``[arm]`` as ``links`` (the same numbers), ``H`` and ``g`` kept."""
    out = {k: arm[k] for k in ("H", "g") if k in arm}
    out["links"] = [{"m": arm[f"m{i}"], "I": arm[f"I{i}"], "l": arm[f"l{i}"],
                     "lc": arm[f"lc{i}"]} for i in (1, 2)]
    return out


def _n_links(value: Any, count: int) -> int:
    n = v.integer("arm.n_links", value, MIN_LINKS, MAX_LINKS)
    if n > count:
        raise InputError(f"arm.n_links = {n} needs {n} tables in [arm] links, the config "
                         f"gives {count}: allowed {MIN_LINKS} to {count}")
    return n


def _arm_mapping(arm: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(arm)
    if any(_links_form(k) for k in changes) and "links" not in out:
        out = _as_links({**ArmParams().to_dict(), **out})
    for name, value in changes.items():
        link = _link_key(name)
        if name == N_LINKS:
            continue
        if link is None:
            out[name] = value
            continue
        i, key = link
        links = [dict(x) if isinstance(x, Mapping) else x for x in out["links"]]
        if i >= len(links) or not isinstance(links[i], dict):
            raise InputError(f"arm.links.{i}.{key}: [arm] links has no table arm.links[{i}] "
                             f"(allowed indices 0 to {len(links) - 1})")
        links[i][key] = value
        out["links"] = links
    if N_LINKS in changes:
        out["links"] = list(out["links"])[:_n_links(changes[N_LINKS], link_count(out))]
    return out


def table_mapping(table: str, base: Mapping[str, Any], changes: Mapping[str, Any]
                  ) -> dict[str, Any]:
    """The keys of one table: ``base`` with the swept ``changes`` (names after ``table.``).

    Raises
    ------
    InputError
        For an ``arm.n_links`` outside 2 to 6 or above the number of ``[arm] links``.
    """
    if table == "arm":
        return _arm_mapping(base, changes)
    return {**base, **changes}


def _fit_joints(mapping: dict[str, Any], listed: int, n: int) -> dict[str, Any]:
    """The per-joint lists of one entry per ``listed`` link cut to the first ``n``."""
    out = dict(mapping)
    for table, names in _JOINT_LISTS.items():
        t = dict(out.get(table, {}))
        for name in names:
            x = t.get(name)
            if isinstance(x, (list, tuple)) and len(x) == listed:
                t[name] = list(x)[:n]
        phi = t.get("phi_min")
        if table == "solve" and isinstance(phi, (list, tuple)) and len(phi) == listed - 1:
            t["phi_min"] = list(phi)[:n - 1]
        if t:
            out[table] = t
    return out


def point_mapping(base: Mapping[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """The config mapping of a point: ``base`` (a :meth:`Config.to_dict`) with its values.

    Parameters
    ----------
    base : mapping
        The base config's tables (no ``[sweep]``).
    values : mapping
        ``{dotted key: value}`` of the point.

    Returns
    -------
    dict
        The tables of the point, for :meth:`Config.from_dict`.
    """
    changes: dict[str, dict[str, Any]] = {}
    for key, value in values.items():
        table, name = split(key)
        changes.setdefault(table, {})[name] = value
    out = dict(base)
    for table, names in changes.items():
        out[table] = table_mapping(table, base.get(table, {}), names)
    arm = changes.get("arm", {})
    if N_LINKS in arm:  # the lists of one entry per listed link follow the links
        listed = table_mapping("arm", base.get("arm", {}),
                               {k: x for k, x in arm.items() if k != N_LINKS})
        out = _fit_joints(out, link_count(listed), link_count(out["arm"]))
    return out
