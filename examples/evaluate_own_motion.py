"""
Evaluate your own motion: ECD quantities, efficiency, time series and figures
=============================================================================

Any cyclic A -> B -> A motion of the arm is a result like an optimum: its
cycle averages, efficiency and checks (``CycleEvaluation``), its time series
(the columns of ``trajectory.npz``) and the figures ``ecd-opt solve`` draws.
Run: ``python examples/evaluate_own_motion.py`` (a few seconds; writes
``ecd-examples/evaluate_own_motion/``).
"""

# %%
# Build the evaluator once
# ------------------------
# The embedded default config: the paper's arm, the task A = (1.0, -0.8) m
# -> B = (1.0, 0.4) m against 5 N pushing down, 4 harmonics per joint.
from pathlib import Path

import numpy as np

from ecd_opt import Evaluator, FourierTrajectory, load_config

out = Path("ecd-examples") / "evaluate_own_motion"
out.mkdir(parents=True, exist_ok=True)
config = load_config(None)
ev = Evaluator.from_config(config)
print("free coefficients z:", ", ".join(ev.averages.bmap.free_names()))

# %%
# A motion by its free coefficients
# ---------------------------------
# ``z`` are the Fourier coefficients left free once the arm starts at rest at
# A, is at B at rest at ``t_b = T / 2`` and returns: any ``z`` is a motion of
# the task. Here a little of the second cosine harmonic of the shoulder.
z = np.zeros(ev.averages.bmap.n_free)
z[0] = 0.05  # a12 [rad]
res = ev.evaluate_free(z, T=2.0)
print(res.summary())

# %%
# Any periodic motion by its full coefficients
# --------------------------------------------
# Full coefficients need no task; the boundary residual then says how far the
# motion is from starting at A and reaching B at rest.
cosine = ev.default_trajectory()  # z = 0: the plain cosine A -> B -> A
a = cosine.a.copy()
a[1, 2] = 0.03  # some second harmonic at the elbow
mine = FourierTrajectory(a=a, b=cosine.b, T=2.4)
other = ev.evaluate(mine)
print(f"eta {other.eta:.4f}, phi12_avg {other.phi12_avg:.4g} W, "
      f"boundary residual {other.boundary_residual:.3g} rad")

# %%
# The time series: the same columns as a solve's
# ----------------------------------------------
# ``to_pandas()`` gives a DataFrame (with pandas installed); ``to_csv()``
# needs nothing.
series = res.series()
print(series, "columns:", ", ".join(series.columns()))
print("written:", series.to_csv(out / "motion.csv"))
print(f"max |tau1| = {np.max(np.abs(series.tau[0])):.3f} N m, "
      f"mean phi12 = {np.mean(series.phi12):.3g} W")

# %%
# The figures of ``ecd-opt solve``
# --------------------------------
# ``plot()`` returns them as a dict by name: joints, torques, powers,
# energies, path (the arm at A and B, the direction of travel, the force),
# torque_speed and input_energy.
figures = res.plot()
print(", ".join(figures))

# sphinx_gallery_thumbnail_number = 5
