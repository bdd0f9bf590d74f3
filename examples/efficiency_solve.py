"""
One efficiency solve on the default task, with its figures
==========================================================

Computes gamma_21, the most efficient A -> B -> A cycle with the ECD
constraints, verifies it on the fine grid and draws the cycle. Figures go to
``./ecd-examples/efficiency_solve/``. Runs in about 10 s.
"""

# %% Set-up: the embedded default config (the paper's arm, the default task)
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from ecd_opt import Config, EfficiencyProblem, solve_gamma  # noqa: E402
from ecd_opt.cycle_files import write_cycle_files  # noqa: E402

out = Path("ecd-examples") / "efficiency_solve"
config = Config()

# %% gamma_21 = sup E1_avg / E2_avg (static hanging arm: 1.64 / 0.75)
gamma = solve_gamma(config)
print(gamma.summary().splitlines()[0])

# %% The efficiency NLP, built once, solved with the ECD constraints
problem = EfficiencyProblem.build(config)
result = problem.solve(gamma.gamma_21, starts=4)
print(result.summary())

# %% What the fine-grid verification checked
for check in result.verification.checks:
    print(f"  {check.name:22s} {check.value:12.4g} {check.kind} {check.bound:<8.4g} "
          f"(tol {check.tolerance:.1e}) "
          f"{'ok' if check.ok else 'FAILED'}")

# %% The fine-grid time series of the optimum (the arrays of trajectory.npz)
series = result.series()
print(series, "columns:", ", ".join(series.columns()))
series.to_csv(out / "trajectory.csv")

# %% Figures of the optimal cycle (result.plot() returns them as a dict of figures)
paths = write_cycle_files(out, series)
print("wrote", ", ".join(p.name for p in paths), "to", out)

# sphinx_gallery_thumbnail_path = '_static/path.png'
