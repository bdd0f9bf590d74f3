"""
Measured samples: fit a cycle, evaluate it, compare the measured torques with the model
=======================================================================================

A log of joint angles (and torques) over one or more cycles becomes a
periodic Fourier series, whose ECD quantities and efficiency are evaluated
like those of any motion. The log here is made up: the default task's cosine
motion with a little extra harmonic, 2.5 cycles sampled at 200 Hz, angles
with 1 mrad of noise, torques 3% too large on joint 1. Run:
``python examples/measured_samples.py`` (a few seconds; writes
``ecd-examples/measured_samples/``).
"""

# %%
# A measured log as CSV
# ---------------------
# Columns ``t`` [s], ``q1``, ``q2`` [rad] and optionally ``tau1``, ``tau2``
# [N m]; any order, ``#`` starts a comment.
from pathlib import Path

import numpy as np

from ecd_opt import Evaluator, evaluate_samples, fit_samples, load_config
from ecd_opt.samples import read_samples

out = Path("ecd-examples") / "measured_samples"
out.mkdir(parents=True, exist_ok=True)
config = load_config(None)
ev = Evaluator.from_config(config)
truth = ev.trajectory([0.05, 0, 0, 0, 0, 0, 0, 0.03, 0, 0], T=1.6)
rng = np.random.default_rng(0)
t = np.arange(0.0, 2.5 * truth.T, 1 / 200) + 12.0  # the log's clock starts at 12 s
q = truth.evaluate(t - 12.0)[0] + 1e-3 * rng.standard_normal((2, t.size))
tau = ev.motor_series(truth, t - 12.0)["motor_torque"] * np.array([[1.03], [1.0]])
log = out / "log.csv"
rows = np.column_stack([t, q.T, tau.T])
log.write_text("# a made-up log\nt,q1,q2,tau1,tau2\n"
               + "\n".join(",".join(f"{x:.6f}" for x in r) for r in rows) + "\n")
samples = read_samples(log, joints=2)
print(samples)

# %%
# Fit a periodic Fourier series
# -----------------------------
# The period is estimated (a frequency grid, then Gauss-Newton), the number of
# harmonics chosen by the Bayesian information criterion; the report gives the
# residual per joint and the postures A (first sample) and B (at ``t_b``).
fit = fit_samples(samples.t, samples.q)
print(fit.summary())
print(f"period error {fit.T - truth.T:+.2e} s")

# %%
# Evaluate the fitted motion like any motion
# ------------------------------------------
# The task is the motion's own (A and B where the fit puts the arm); the arm,
# force and drive are the config's. With measured torques, their difference
# to the model's inverse dynamics along the fit.
res = evaluate_samples(fit, config, tau=samples.tau)
print(res.summary())
exact = ev.evaluate(truth)
print(f"eta of the log {res.eta:.5f}, of the true motion {exact.eta:.5f}")

# %%
# Figures: the fit and the torques, and the motion's own
# ------------------------------------------------------
figures = res.plot(names=["fit", "torque_mismatch", "path", "energies"])
print(", ".join(figures))

# %%
# The same from the shell
# -----------------------
# ``ecd-opt evaluate --samples ecd-examples/measured_samples/log.csv --out
# ecd-examples/measured_samples/run`` prints these reports and writes
# ``evaluation.json``, ``trajectory.npz``, the figures of ``ecd-opt solve``,
# ``fit.png`` and ``torque_mismatch.png``.

# sphinx_gallery_thumbnail_number = 3
