"""Figures of ecd_opt (the only package that imports matplotlib).

Every function takes data (or a result) and ``ax=None``, draws, and returns
the axes (or figure); none calls ``plt.show()``. One sub-module per topic.
An ``MPLBACKEND`` that names no matplotlib backend falls back to Agg with a
warning (:func:`ecd_opt.plotting._backend.ensure_backend`), before any
sub-module imports matplotlib.
"""

# ruff: noqa: E402 - the sub-modules are imported after the backend is settled
from __future__ import annotations

from ._backend import ensure_backend as _ensure_backend

_ensure_backend()

from ._animation import (
    animate_cycle,
    realtime_frames,
    save_gif,
    write_cycle_animations,
    write_cycle_gif,
    write_cycle_html,
)
from ._arm import (
    arm_points,
    cumulative_input_energy,
    input_energy_of,
    legend_outside,
    plot_arm_path,
    plot_cumulative_energy,
    plot_eta_vs_T,
    plot_torque_speed,
)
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
from ._files import save_and_close
from ._harmonics import plot_harmonics, write_harmonics_figure
from ._landscape import plot_landscape, write_landscape_figure
from ._samples import plot_sample_fit, plot_torque_mismatch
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
__all__ += ["arm_points", "cumulative_input_energy", "input_energy_of", "legend_outside",
            "plot_arm_path",
            "plot_cumulative_energy", "plot_eta_vs_T", "plot_torque_speed", "realtime_frames",
            "write_cycle_html", "write_cycle_animations", "save_and_close"]
__all__ += ["SPRING_FIGURE_NAMES", "plot_spring_energy", "plot_spring_torques",
            "write_spring_figures"]
__all__ += ["plot_landscape", "write_landscape_figure"]
__all__ += ["plot_harmonics", "write_harmonics_figure"]
__all__ += ["plot_sweep_eta", "plot_sweep_heatmap"]
__all__ += ["plot_sample_fit", "plot_torque_mismatch"]
