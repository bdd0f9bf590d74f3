"""Physical parameters of the two-link planar arm and of planar chains of 2 to 6 links.

Notation
--------
``m1, m2`` link masses [kg]; ``I1, I2`` link inertias about their centres of
mass [kg m^2]; ``l1, l2`` link lengths [m]; ``lc1, lc2`` distances from each
joint to its link's centre of mass [m]; ``H`` the reference level of the
potential energy [m] (``V_i`` is measured from ``H`` below the shoulder);
``g`` gravitational acceleration [m/s^2].

The parameter vector ``p`` used by every CasADi Function is
``(m1, m2, I1, I2, l1, l2, lc1, lc2, H, g)`` in that order
(:data:`PARAM_NAMES`).

A chain of ``n`` links (:class:`ChainParams`, ``n = 2..6``) has link ``i``
(1-based in formulas, 0-based in ``links[i]``) with ``m_i, I_i, l_i, lc_i``
as above; its vector is ``p = (m_1..m_n, I_1..I_n, l_1..l_n, lc_1..lc_n, H, g)``
(``4 n + 2`` numbers, :func:`chain_param_names`), for ``n = 2`` exactly
:data:`PARAM_NAMES`. The lowest possible centre-of-mass depth below the
shoulder is ``h_min = max_i (l_1 + ... + l_{i-1} + lc_i)``; ``H > h_min``
keeps every link's energy positive.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from ._repr import RoundedRepr
from .errors import InputError

__all__ = ["ArmParams", "ChainParams", "LinkParams", "PARAM_NAMES", "chain_param_names",
           "two_link_arm"]

PARAM_NAMES: tuple[str, ...] = ("m1", "m2", "I1", "I2", "l1", "l2", "lc1", "lc2", "H", "g")

#: allowed ranges ``(lo, hi]`` of the positive parameters: a gram to ten tonnes, a
#: millimetre to a hundred metres, gravity of a small moon to ten times Jupiter's;
#: wide enough for any arm, narrow enough that every energy and power stays finite
RANGES: dict[str, tuple[float, float]] = {
    "m1": (1e-3, 1e4), "m2": (1e-3, 1e4), "I1": (1e-9, 1e4), "I2": (1e-9, 1e4),
    "l1": (1e-3, 1e2), "l2": (1e-3, 1e2), "g": (1e-2, 250.0),
}
#: ``H`` may exceed its lower bound ``max(lc1, l1 + lc2)`` by at most this many ``l1 + l2``
H_SPAN = 100.0
#: allowed ranges of a chain link's mass, inertia and length: those of the two-link arm
LINK_RANGES: dict[str, tuple[float, float]] = {
    "m": RANGES["m1"], "I": RANGES["I1"], "l": RANGES["l1"]}
#: fewest and most links of a chain
MIN_LINKS, MAX_LINKS = 2, 6
#: the keys of one link (``LinkParams`` fields, one entry of ``[arm] links``)
LINK_KEYS: tuple[str, ...] = ("m", "I", "l", "lc")


@dataclass(frozen=True, repr=False)
class ArmParams(RoundedRepr):
    """Physical parameters of the arm; the default is the paper's arm.

    Parameters
    ----------
    m1, m2 : float
        Link masses [kg], in ``[1e-3, 1e4]``.
    I1, I2 : float
        Link moments of inertia about the centres of mass [kg m^2], in
        ``[1e-9, 1e4]``.
    l1, l2 : float
        Link lengths [m], in ``[1e-3, 100]``.
    lc1, lc2 : float or None
        Joint-to-centre-of-mass distances [m], in ``(0, l_i]``. ``None``
        gives the paper's ``0.2 l1`` and ``0.25 l2``.
    H : float or None
        Potential-energy reference level [m]. ``None`` gives ``l1 + l2``.
        Must satisfy ``H > lc1`` and ``H > l1 + lc2`` so that both link
        energies stay positive in every configuration (the paper's bound
        divides by them), and ``H <= max(lc1, l1 + lc2) + 100 (l1 + l2)``.
    g : float
        Gravitational acceleration [m/s^2], in ``[0.01, 250]``.

    Raises
    ------
    InputError
        When a value is non-finite or outside its range; the message names it.
    """

    m1: float = 1.0
    m2: float = 1.0
    I1: float = 1.0
    I2: float = 1.0
    l1: float = 0.8
    l2: float = 1.0
    lc1: float | None = None
    lc2: float | None = None
    H: float | None = None
    g: float = 9.81

    def __post_init__(self) -> None:
        for name, (lo, hi) in RANGES.items():
            object.__setattr__(self, name, v.number(f"arm.{name}", getattr(self, name), lo, hi))
        l1, l2 = self.l1, self.l2
        lc1 = 0.2 * l1 if self.lc1 is None else v.finite("arm.lc1", self.lc1)
        lc2 = 0.25 * l2 if self.lc2 is None else v.finite("arm.lc2", self.lc2)
        if not 0.0 < lc1 <= l1:
            raise InputError(f"arm.lc1 must be in (0, l1] = (0, {l1}], got {lc1!r}")
        if not 0.0 < lc2 <= l2:
            raise InputError(f"arm.lc2 must be in (0, l2] = (0, {l2}], got {lc2!r}")
        H = l1 + l2 if self.H is None else v.finite("arm.H", self.H)
        h_min = max(lc1, l1 + lc2)
        if not H > h_min:
            raise InputError(
                f"arm.H must be > max(lc1, l1 + lc2) = {h_min} so that both link "
                f"energies stay positive, got {H!r}"
            )
        if H > h_min + H_SPAN * (l1 + l2):
            raise InputError(
                f"arm.H must be in ({h_min:g}, {h_min + H_SPAN * (l1 + l2):g}] (at most "
                f"{H_SPAN:g} (l1 + l2) above max(lc1, l1 + lc2)), got {H!r}"
            )
        object.__setattr__(self, "lc1", lc1)
        object.__setattr__(self, "lc2", lc2)
        object.__setattr__(self, "H", H)

    def to_vector(self) -> NDArray[np.float64]:
        """Return ``p`` in the order of :data:`PARAM_NAMES`."""
        return np.array([float(getattr(self, n)) for n in PARAM_NAMES])

    @classmethod
    def from_vector(cls, p: Any) -> ArmParams:
        """Build from a vector in the order of :data:`PARAM_NAMES`."""
        arr = v.array("arm vector", p, (len(PARAM_NAMES),))
        return cls(**{n: float(x) for n, x in zip(PARAM_NAMES, arr)})

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (all values resolved)."""
        return {k: float(x) for k, x in asdict(self).items()}

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names accepted by the constructor (and by the ``[arm]`` table)."""
        return tuple(f.name for f in fields(cls))


def chain_param_names(n: int) -> tuple[str, ...]:
    """Names of the chain vector ``p`` of ``n`` links, in its order.

    Parameters
    ----------
    n : int
        Number of links, 2 to 6.

    Returns
    -------
    tuple of str
        ``("m1", ..., "mn", "I1", ..., "In", "l1", ..., "ln", "lc1", ..., "lcn", "H", "g")``;
        for ``n = 2`` exactly :data:`PARAM_NAMES`.
    """
    n = v.integer("number of links", n, MIN_LINKS, MAX_LINKS)
    return tuple(f"{k}{i + 1}" for k in LINK_KEYS for i in range(n)) + ("H", "g")


def _link_values(name: str, *values: Any) -> tuple[float, float, float, float]:
    """``(m, I, l, lc)`` validated, messages naming ``name.m`` ... (``arm.links[2].lc``)."""
    m, inertia, length, lc = values
    m_ = v.number(f"{name}.m", m, *LINK_RANGES["m"])
    I_ = v.number(f"{name}.I", inertia, *LINK_RANGES["I"])
    l_ = v.number(f"{name}.l", length, *LINK_RANGES["l"])
    lc_ = v.finite(f"{name}.lc", lc)
    if not 0.0 < lc_ <= l_:
        raise InputError(f"{name}.lc must be in (0, l] = (0, {l_:g}], got {lc_!r}")
    return m_, I_, l_, lc_


@dataclass(frozen=True)
class LinkParams:
    """One link of a planar chain.

    Parameters
    ----------
    m : float
        Mass [kg], in ``[1e-3, 1e4]``.
    I : float
        Moment of inertia about the centre of mass, axis z [kg m^2], in ``[1e-9, 1e4]``.
    l : float
        Length [m] (joint to the next joint, or to the tip), in ``[1e-3, 100]``.
    lc : float
        Joint-to-centre-of-mass distance along the link [m], in ``(0, l]``.

    Raises
    ------
    InputError
        When a value is not a finite number or outside its range; the message names it.
    """

    m: float
    I: float  # noqa: E741 (the link's inertia, named as in the [arm] table)
    l: float  # noqa: E741 (the link's length, named as in the [arm] table)
    lc: float

    def __post_init__(self) -> None:
        for key, x in zip(LINK_KEYS, _link_values("link", self.m, self.I, self.l, self.lc)):
            object.__setattr__(self, key, x)

    @classmethod
    def from_mapping(cls, table: Any, name: str = "link") -> LinkParams:
        """Build from a mapping ``{m, I, l, lc}`` (one entry of ``[arm] links``).

        Parameters
        ----------
        table : mapping
            The four keys ``m``, ``I``, ``l``, ``lc``, each required.
        name : str
            The entry's name in messages (``"arm.links[2]"``).

        Returns
        -------
        LinkParams
            The validated link.

        Raises
        ------
        InputError
            For a non-mapping, a missing or unknown key, or a value out of range.
        """
        if not isinstance(table, Mapping):
            raise InputError(f"{name} must be a table {{m = .., I = .., l = .., lc = ..}}, "
                             f"got {v.show(table)}")
        unknown = sorted(str(k) for k in set(table) - set(LINK_KEYS))
        if unknown:
            raise InputError(f"unknown key(s) in {name}: {', '.join(unknown)}; allowed: "
                             f"{', '.join(LINK_KEYS)}")
        missing = [k for k in LINK_KEYS if k not in table]
        if missing:
            raise InputError(f"{name} lacks the key(s) {', '.join(missing)} (each link needs "
                             f"{', '.join(LINK_KEYS)})")
        return cls(*_link_values(name, *(table[k] for k in LINK_KEYS)))

    def to_dict(self) -> dict[str, float]:
        """Return ``{m, I, l, lc}`` as a plain dict."""
        return {k: float(getattr(self, k)) for k in LINK_KEYS}


@dataclass(frozen=True)
class ChainParams:
    """Physical parameters of a planar serial chain of 2 to 6 links.

    Parameters
    ----------
    links : sequence of LinkParams (or of mappings ``{m, I, l, lc}``)
        The links from the base (shoulder) to the tip, 2 to 6 of them; stored as a tuple.
    H : float or None
        Potential-energy reference level [m] below the shoulder. ``None`` gives
        ``l_1 + ... + l_n``. Must exceed the lowest possible centre-of-mass depth
        ``h_min = max_i (l_1 + ... + l_{i-1} + lc_i)`` so that every link energy stays
        positive, and be at most ``h_min + 100 (l_1 + ... + l_n)``.
    g : float
        Gravitational acceleration [m/s^2], in ``[0.01, 250]``.

    Raises
    ------
    InputError
        When a value is out of range; the message names it (``arm.links[2].lc``).
    """

    links: tuple[LinkParams, ...]
    H: float | None = None
    g: float = 9.81

    def __post_init__(self) -> None:
        links = self.links
        if isinstance(links, (str, bytes, Mapping)) or not isinstance(links, Sequence):
            raise InputError(f"arm.links must be a list of {MIN_LINKS} to {MAX_LINKS} links "
                             f"{{m, I, l, lc}}, got {v.show(links)}")
        if not MIN_LINKS <= len(links) <= MAX_LINKS:
            raise InputError(f"arm.links must have {MIN_LINKS} to {MAX_LINKS} entries, got "
                             f"{len(links)}")
        out = []
        for i, link in enumerate(links):
            if isinstance(link, LinkParams):
                out.append(link)
            else:
                out.append(LinkParams.from_mapping(link, f"arm.links[{i}]"))
        object.__setattr__(self, "links", tuple(out))
        object.__setattr__(self, "g", v.number("arm.g", self.g, *RANGES["g"]))
        total = sum(k.l for k in out)
        h_min = self.h_min
        H = total if self.H is None else v.finite("arm.H", self.H)
        if not H > h_min:
            raise InputError(
                f"arm.H must be > max_i (l_1 + ... + l_(i-1) + lc_i) = {h_min} (the lowest "
                f"centre-of-mass depth) so that every link energy stays positive, got {H!r}")
        if H > h_min + H_SPAN * total:
            raise InputError(
                f"arm.H must be in ({h_min:g}, {h_min + H_SPAN * total:g}] (at most "
                f"{H_SPAN:g} (l_1 + ... + l_n) above the lowest centre-of-mass depth), "
                f"got {H!r}")
        object.__setattr__(self, "H", H)

    @property
    def n_links(self) -> int:
        """Number of links ``n``."""
        return len(self.links)

    @property
    def h_min(self) -> float:
        """Lowest possible centre-of-mass depth below the shoulder [m]."""
        depth, lowest = 0.0, 0.0
        for link in self.links:
            lowest = max(lowest, depth + link.lc)
            depth += link.l
        return lowest

    @property
    def param_names(self) -> tuple[str, ...]:
        """Names of :meth:`to_vector`'s entries (:func:`chain_param_names`)."""
        return chain_param_names(self.n_links)

    def to_vector(self) -> NDArray[np.float64]:
        """Return ``p = (m_1..m_n, I_1..I_n, l_1..l_n, lc_1..lc_n, H, g)``."""
        cols = [float(getattr(link, k)) for k in LINK_KEYS for link in self.links]
        return np.array(cols + [cast(float, self.H), float(self.g)])

    @classmethod
    def from_vector(cls, p: Any) -> ChainParams:
        """Build from a vector in the order of :meth:`to_vector` (``n`` from its length).

        Parameters
        ----------
        p : array_like, shape (4 n + 2,)
            The chain vector, ``n = 2..6``.

        Returns
        -------
        ChainParams
            The validated parameters.

        Raises
        ------
        InputError
            For a length that is not ``4 n + 2`` with ``n`` in 2..6, or a value out of range.
        """
        flat = np.asarray(p, dtype=float).ravel() if isinstance(p, np.ndarray) else p
        size = len(flat) if isinstance(flat, (Sequence, np.ndarray)) else -1
        n, rest = divmod(size - 2, 4)
        if rest or not MIN_LINKS <= n <= MAX_LINKS:
            raise InputError(f"chain vector must have 4 n + 2 entries with n in "
                             f"[{MIN_LINKS}, {MAX_LINKS}] (10 to 26), got {v.show(p)}")
        arr = v.array("chain vector", flat, (4 * n + 2,))
        links = tuple(LinkParams(*(float(arr[j * n + i]) for j in range(4))) for i in range(n))
        return cls(links=links, H=float(arr[4 * n]), g=float(arr[4 * n + 1]))

    @classmethod
    def from_arm(cls, arm: ArmParams) -> ChainParams:
        """The two-link arm as a chain of 2 links (the same numbers, the same vector).

        Parameters
        ----------
        arm : ArmParams
            The two-link arm.

        Returns
        -------
        ChainParams
            ``n = 2``, with ``to_vector()`` equal to ``arm.to_vector()``.
        """
        return cls.from_vector(arm.to_vector())

    def to_arm(self) -> ArmParams:
        """The chain of 2 links as :class:`ArmParams` (the same numbers).

        Returns
        -------
        ArmParams
            With ``to_vector()`` equal to this chain's.

        Raises
        ------
        InputError
            Unless the chain has exactly 2 links.
        """
        if self.n_links != 2:
            raise InputError(f"arm: a chain of {self.n_links} links is not a two-link arm")
        return ArmParams.from_vector(self.to_vector())

    def to_dict(self) -> dict[str, Any]:
        """``{"links": [{m, I, l, lc}, ...], "H": .., "g": ..}`` (the ``[arm]`` table)."""
        return {"links": [link.to_dict() for link in self.links],
                "H": cast(float, self.H), "g": float(self.g)}


def two_link_arm(arm: ArmParams | ChainParams | None, where: str) -> ArmParams:
    """The arm of an entry point that takes the two-link arm only (until chains reach it).

    Parameters
    ----------
    arm : ArmParams, ChainParams or None
        The arm; ``None`` is the default two-link arm.
    where : str
        The entry point, for the message (``"ecd-opt solve"``, ``"run_job"``).

    Returns
    -------
    ArmParams
        ``arm`` itself, the default, or a chain of two links as the equal two-link arm.

    Raises
    ------
    InputError
        For a chain of 3 or more links: ``arm: a chain of 3 links is not supported by
        ecd-opt solve yet (two links only)``.
    """
    if arm is None:
        return ArmParams()
    if isinstance(arm, ArmParams):
        return arm
    if arm.n_links == 2:
        return arm.to_arm()
    raise InputError(f"arm: a chain of {arm.n_links} links is not supported by {where} yet "
                     "(two links only)")
