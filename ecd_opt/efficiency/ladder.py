"""The levels of a harmonic continuation: which harmonics, on how many nodes.

Notation
--------
``m`` harmonics of the joint Fourier series, ``m_0 =``
:data:`~ecd_opt.config.core.BASE_HARMONICS` (4, the paper's) those of the
global solve; ``N`` the configured quadrature nodes (``quadrature.points``),
``N(m)`` the nodes of a level with ``m`` harmonics; the fine verification
grid of a level has ``fine_factor N(m)`` nodes.

The *ladder* from ``m_0`` to ``m_max`` is ``m_0``, then every number of the
form ``2^k`` or ``3 2^(k-1)`` above it (4, 6, 8, 12, 16, 24, 32, 48, 64: each
level has 4/3 or 3/2 times the harmonics of the one below), then ``m_max``
if it is not one of them.

The *node rule*: ``N(m) = N 2^j`` with the least ``j >= 0`` that makes
``N(m) > 4 m``: the configured nodes, doubled until they exceed ``4 m``
(with the default ``N = 64``: 64 nodes up to 15 harmonics, 128 up to 31,
256 up to 63); the fine grid of a level has ``fine_factor N(m)`` nodes
(1,024, 2,048, 4,096). The periodic trapezoid rule on ``N`` nodes
integrates a trigonometric polynomial of degree below ``N`` exactly, so
``N > 4 m`` keeps the quadratic terms of the energies exact (the bound
``quadrature.points >= 4 m + 1`` of a config). The error that decides the
nodes of a verified optimum comes from the kinks of ``[P]^+`` and falls as
``N^-2`` whatever ``m``, so refinement (:mod:`ecd_opt.efficiency.refine`),
not the rule, adds nodes where they are needed; and because every level's
node counts are ``N`` doubled, a level is solved on exactly the node count
where the level below was verified, starting from its multipliers (the
node rows are the same rows).
"""

from __future__ import annotations

import dataclasses

from ..config.core import Config, FourierSettings, QuadratureSettings
from ..errors import InputError

__all__ = ["harmonic_ladder", "next_rung", "rung_points", "rung_config"]

#: the largest number of harmonics of a level
_TOP = 64


def harmonic_ladder(base: int, top: int) -> tuple[int, ...]:
    """The harmonics of every level from ``base`` to ``top`` (see the module notes).

    Parameters
    ----------
    base : int
        Harmonics of the first level (2 to 64).
    top : int
        Harmonics of the last level (``base`` to 64).

    Returns
    -------
    tuple of int
        Increasing, ``base`` first and ``top`` last.
    """
    if not 2 <= base <= top <= _TOP:
        raise InputError(f"harmonics: a ladder needs 2 <= base <= top <= {_TOP}, got base = "
                         f"{base}, top = {top}")
    steps = sorted({k for e in range(7) for k in (2**e, 3 * 2 ** (e - 1) if e else 1)})
    return (base, *(k for k in steps if base < k < top), *((top,) if top > base else ()))


def next_rung(harmonics: int, top: int) -> int | None:
    """The level above ``harmonics`` on the ladder to ``top`` (``None`` at or above ``top``).

    Parameters
    ----------
    harmonics : int
        Harmonics of a level.
    top : int
        Harmonics of the last level.

    Returns
    -------
    int or None
    """
    if harmonics >= top:
        return None
    return harmonic_ladder(harmonics, top)[1]


def rung_points(harmonics: int, points: int) -> int:
    """Nodes ``N(m)`` of a level with ``harmonics`` harmonics (the node rule).

    Parameters
    ----------
    harmonics : int
        ``m``.
    points : int
        The configured nodes ``N``.

    Returns
    -------
    int
        ``N 2^j`` with the least ``j >= 0`` such that it exceeds ``4 m``.
    """
    n = int(points)
    while n <= 4 * harmonics:
        n *= 2
    return n


def rung_config(config: Config, harmonics: int) -> Config:
    """``config`` at one level of its continuation: ``harmonics`` harmonics on ``N(m)`` nodes.

    The level's config has a fixed number of harmonics (not ``"auto"``);
    ``max_harmonics`` and ``harmonics_rtol`` are kept.

    Parameters
    ----------
    config : Config
        The run (its ``quadrature.points`` is ``N``).
    harmonics : int
        ``m`` of the level.

    Returns
    -------
    Config
    """
    f = config.fourier
    fourier = FourierSettings(harmonics=harmonics, max_harmonics=max(f.max_harmonics, harmonics),
                              harmonics_rtol=f.harmonics_rtol)
    if harmonics == f.harmonics and not f.auto:
        return config
    return dataclasses.replace(
        config, fourier=fourier,
        quadrature=QuadratureSettings(rung_points(harmonics, config.quadrature.points)))
