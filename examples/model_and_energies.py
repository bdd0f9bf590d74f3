"""
The symbolic two-link arm: dynamics, link energies and the power flow phi12
===========================================================================

Run: ``python examples/model_and_energies.py`` (writes PNG figures to
``ecd-examples/``). Each ``# %%`` cell can also be run on its own in an editor.
"""

# %% Build the model once: CasADi Functions derived from the link energies
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ecd_opt import ArmParams, Config, Evaluator, Task, build_arm_model  # noqa: E402

out = Path("ecd-examples")
out.mkdir(exist_ok=True)
arm = ArmParams()  # the paper's arm
model = build_arm_model()
p = arm.to_vector()
q_hang = np.array([-np.pi / 2, 0.0])
print("M(q) at the hanging point:\n", model.mass_matrix(q_hang, p))
K1, K2, V1, V2, E1, E2 = model.energies(q_hang, [0, 0], p)
print(f"hanging: E1 = {float(E1):.4f} J, E2 = {float(E2):.4f} J, "
      f"E1/E2 = {float(E1 / E2):.5f} (paper: 1.64/0.75 = {1.64 / 0.75:.5f})")

# %% A task trajectory: the built-in cosine A -> B -> A and one with extra harmonics
cfg = Config(task=Task())
ev = Evaluator.from_config(cfg, model=model)
rng = np.random.default_rng(0)
trajectories = {
    "cosine (z = 0)": ev.default_trajectory(),
    "with harmonics": ev.trajectory(rng.uniform(-0.15, 0.15, 10), 2.0),
}
for name, tr in trajectories.items():
    res = ev.evaluate(tr)
    print(f"\n{name}:\n{res.summary()}")

# %% Energies and the inter-link power along one cycle
fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
for name, tr in trajectories.items():
    t = np.linspace(0, tr.T, 400)
    q, dq, ddq = tr.evaluate(t)
    pf = {k: np.asarray(x) for k, x in model.power_flow.call(
        {"q": q, "dq": dq, "ddq": ddq, "F": np.asarray(cfg.task.force), "p": p}).items()}
    tau, phi12, E1, E2 = pf["tau"], pf["phi12"], pf["E1"], pf["E2"]
    axes[0].plot(t, E1[0], label=f"E1, {name}")
    axes[0].plot(t, E2[0], "--", label=f"E2, {name}")
    axes[1].plot(t, phi12[0], label=name)
    axes[2].plot(t, tau[0], label=f"tau1, {name}")
    axes[2].plot(t, tau[1], "--", label=f"tau2, {name}")
axes[0].set_ylabel("energy [J]")
axes[1].set_ylabel("phi12 [W]")
axes[2].set_ylabel("torque [N m]")
axes[2].set_xlabel("t [s]")
for ax in axes:
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "model_and_energies.png", dpi=100)
print(f"\nwrote {out / 'model_and_energies.png'}")
