"""Figures of ecd_opt (the only package that imports matplotlib).

Every function takes data (or a result) and ``ax=None``, draws, and returns
the axes (or figure); none calls ``plt.show()``. One sub-module per topic.
"""

from __future__ import annotations

from ._variation import plot_det_h, plot_witness

__all__: list[str] = []
__all__ += ["plot_det_h", "plot_witness"]
