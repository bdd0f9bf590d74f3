"""How large an efficiency problem may be: harmonics times nodes.

Notation
--------
``m`` the harmonics (``fourier.harmonics``), ``N`` the quadrature nodes
(``quadrature.points``). The efficiency NLP unrolls ``N`` nodes of a
series of ``m`` harmonics, so its size grows with ``m x N`` and its run time
faster (``50 x 256`` took more than 500 s). :func:`check_solve_size` refuses
``m x N`` above :data:`SIZE_MAX` and warns above :data:`SIZE_WARN`; the
``ecd-opt solve`` command and every point of a sweep apply it before any work.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from .core import Config

__all__ = ["SIZE_DEFAULT", "SIZE_MAX", "SIZE_WARN", "check_solve_size"]

#: ``harmonics x points`` of the default config, and the sizes that warn / are refused
SIZE_DEFAULT, SIZE_WARN, SIZE_MAX = 4 * 64, 2048, 16384

_log = logging.getLogger(__name__)


def check_solve_size(config: Config, *, warn: bool = True) -> None:
    """Refuse ``harmonics x points`` above :data:`SIZE_MAX`; warn above :data:`SIZE_WARN`.

    Parameters
    ----------
    config : Config
        The run.
    warn : bool
        Log a warning for a size above :data:`SIZE_WARN`.

    Raises
    ------
    InputError
        Naming both keys, for a size above :data:`SIZE_MAX`.
    """
    m, n = config.fourier.harmonics, config.quadrature.points
    size = m * n
    if size > SIZE_MAX:
        raise InputError(
            f"fourier.harmonics x quadrature.points = {m} x {n} = {size} is more than solve "
            f"handles in reasonable time (at most {SIZE_MAX}; the default is 4 x 64)")
    if warn and size > SIZE_WARN:
        _log.warning("fourier.harmonics x quadrature.points = %d x %d is %.0f times the "
                     "default size: expect a run of many minutes", m, n, size / SIZE_DEFAULT)
