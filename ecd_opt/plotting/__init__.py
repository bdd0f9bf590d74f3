"""Figures of ecd_opt (the only package that imports matplotlib).

Every function takes data (or a result) and ``ax=None``, draws, and returns
the axes (or figure); none calls ``plt.show()``. One sub-module per topic.
"""

from __future__ import annotations

from ._animation import animate_cycle, save_gif, write_cycle_gif
from ._classify import plot_band_metrics, plot_decision_band
from ._cycle import (
    cycle_figures,
    plot_ee_path,
    plot_energies,
    plot_joint_angles,
    plot_joint_powers,
    plot_joint_speeds,
    plot_torques,
    write_cycle_figures,
)
from ._landscape import plot_landscape, write_landscape_figure
from ._springs import (
    SPRING_FIGURE_NAMES,
    plot_spring_energy,
    plot_spring_torques,
    write_spring_figures,
)
from ._sweep import plot_sweep_eta, plot_sweep_heatmap
from ._variation import plot_det_h, plot_gamma_starts, plot_witness

__all__: list[str] = []
__all__ += ["plot_det_h", "plot_gamma_starts", "plot_witness"]
__all__ += ["animate_cycle", "cycle_figures", "plot_ee_path", "plot_energies",
            "plot_joint_angles", "plot_joint_powers", "plot_joint_speeds", "plot_torques",
            "save_gif", "write_cycle_figures", "write_cycle_gif"]
__all__ += ["plot_band_metrics", "plot_decision_band"]
__all__ += ["SPRING_FIGURE_NAMES", "plot_spring_energy", "plot_spring_torques",
            "write_spring_figures"]
__all__ += ["plot_landscape", "write_landscape_figure"]
__all__ += ["plot_sweep_eta", "plot_sweep_heatmap"]
