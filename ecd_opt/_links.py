"""The arm of a chain analysis as a chain, and the vector of its leading links (private).

Notation
--------
``p = (m_1..m_n, I_1..I_n, l_1..l_n, lc_1..lc_n, H, g)`` the chain vector of
:meth:`ecd_opt.params.ChainParams.to_vector` (the two-link arm's vector is the
same for ``n = 2``). The energy ``E_k = K_k + V_k`` of link ``k`` depends only on
the joints ``1..k`` and on the parameters of links ``1..k``, ``H`` and ``g``: an
analysis of links ``1..k`` of a longer chain runs on the chain of its first ``k``
links, whose vector :func:`leading_links` cuts out.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import _validate as v
from .params import MIN_LINKS, ArmParams, ChainParams

__all__ = ["as_chain", "leading_links"]


def as_chain(arm: ArmParams | ChainParams | None) -> ChainParams:
    """``arm`` as a chain (``None``: the paper's two-link arm).

    Parameters
    ----------
    arm : ArmParams, ChainParams or None
        The arm.

    Returns
    -------
    ChainParams
        The same numbers (``to_vector()`` unchanged).
    """
    if arm is None:
        return ChainParams.from_arm(ArmParams())
    if isinstance(arm, ArmParams):
        return ChainParams.from_arm(arm)
    return arm


def leading_links(p: NDArray[np.float64], k: int) -> NDArray[np.float64]:
    """The vector of the chain of the first ``k`` links of the chain vector ``p``.

    Parameters
    ----------
    p : ndarray (4 n + 2,)
        A chain vector.
    k : int
        Leading links kept, ``2 <= k <= n``.

    Returns
    -------
    ndarray (4 k + 2,)
        ``(m_1..m_k, I_1..I_k, l_1..l_k, lc_1..lc_k, H, g)``.
    """
    p = np.asarray(p, dtype=float).ravel()
    n = (p.size - 2) // 4
    k = v.integer("links kept", k, MIN_LINKS, n)
    blocks = [p[j * n:j * n + k] for j in range(4)]
    return np.concatenate([*blocks, p[4 * n:]])
