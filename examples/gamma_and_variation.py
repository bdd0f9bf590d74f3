"""
gamma_21, the gamma_12 witness and Jacobi's condition, from one energy graph
============================================================================

Run: ``MPLBACKEND=Agg python examples/gamma_and_variation.py`` (figures are
written next to this file's working directory as PNG).
"""

# %% Build the arm model once and reuse it everywhere
import numpy as np

from ecd_opt import (
    ArmParams,
    analyse_static_point,
    build_arm_model,
    gamma12_witness,
    jacobi_test,
    solve_gamma,
)
from ecd_opt.variation import build_second_variation, static_extremals

model = build_arm_model()

# %% gamma_21 over free Fourier trajectories: the static hanging point, 1.64 / 0.75
free = solve_gamma(model=model, starts=8, seed=0)
print(free.summary())
print("paper: 1.64 / 0.75 =", 1.64 / 0.75)

# %% gamma_21 over trajectories through the task's A and B
task = solve_gamma(model=model, task_constrained=True)
print(task.summary())

# %% gamma_12 is unbounded: hold link 1, spin link 2 faster
wit = gamma12_witness(model=model, omegas=[1, 2, 5, 10, 20, 50, 100, 200])
print(wit.summary())
wit.plot().figure.savefig("gamma12_witness.png")

# %% Static extremals grad(V2/V1) = 0 and their kind
sv = build_second_variation(model)
for e in static_extremals(variation=sv):
    print(f"q = ({e.q[0]: .4f}, {e.q[1]: .4f})  E1/E2 = {e.ratio:.6f}  {e.kind} of V2/V1")

# %% P, Q and the Jacobi test at the hanging point (paper: no conjugate point)
hang = analyse_static_point([-np.pi / 2, 0.0], horizon=10.0, variation=sv)
print(hang.summary())
hang.plot().figure.savefig("det_h_hanging.png")

# %% At the upright point P is indefinite and a conjugate point appears
top = analyse_static_point([np.pi / 2, 0.0], horizon=5.0, variation=sv)
print(top.summary())

# %% The scalar check: P = 1, Q = -1 has its first conjugate point at pi
print(jacobi_test([[1.0]], [[-1.0]], 10.0).conjugate_point, np.pi)

# %% Another arm: the free sup is still the best static extremal
arm = ArmParams(m1=1.3, m2=0.8, I1=0.6, I2=0.9, l1=0.7, l2=0.9)
print(static_extremals(arm, variation=sv)[0].ratio)

# sphinx_gallery_thumbnail_path = '_static/det_h.png'
