"""
A small sweep of the force F: how eta and the price of the second law change
============================================================================

One EfficiencyProblem is built once; each force is a new config passed to
``solve`` (the force is an NLP parameter, nothing is rebuilt). For each F the
optimum with and without the ECD constraints is solved, and once more with a
stricter ECD class ``phi12_avg >= 2 W``; the figure shows the efficiencies
and the price of the second law. Output in ``./ecd-examples/force_sweep/``.
Runs in well under a minute.
"""

# %% Set-up
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ecd_opt import Config, EfficiencyProblem, solve_gamma  # noqa: E402
from ecd_opt._io import save_figure  # noqa: E402

out = Path("ecd-examples") / "force_sweep"
base = Config()
gamma = solve_gamma(base).gamma_21  # gamma_21 does not depend on the task force
problem = EfficiencyProblem.build(base)

# %% Sweep: F pushes down with 2 .. 12 N
forces = np.array([2.0, 5.0, 8.0, 12.0])
rows = []
for F in forces:
    cfg = base.updated(task={"force": (0.0, -F)})
    with_ecd = problem.solve(gamma, config=cfg, starts=2)
    without = problem.solve(gamma, config=cfg, ecd=False, starts=2,
                            initial=[(with_ecd.z, with_ecd.T)])
    strict = problem.solve(gamma, config=cfg.updated(solve={"phi_min": 2.0}), starts=1,
                           initial=[(with_ecd.z, with_ecd.T)])
    ok = with_ecd.success and without.success and strict.success
    rows.append((F, with_ecd.eta, without.eta, strict.eta, with_ecd.T, ok))
    print(f"F = {F:5.1f} N  eta with ECD {with_ecd.eta:.5f}  without {without.eta:.5f}  "
          f"price {without.eta - with_ecd.eta:+.2e}  (phi_min = 2 W: eta {strict.eta:.5f}, "
          f"price {without.eta - strict.eta:+.2e})  T {with_ecd.T:.3f} s  verified {ok}")

# %% Figure: eta and the price of the second law against F
data = np.array([r[:5] for r in rows])
fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
a1.plot(data[:, 0], data[:, 1], "o-", label="with ECD")
a1.plot(data[:, 0], data[:, 2], "s--", label="without ECD")
a1.plot(data[:, 0], data[:, 3], "^:", label="with ECD, phi_min = 2 W")
a1.set_ylabel("eta [-]")
a1.legend()
a2.plot(data[:, 0], data[:, 2] - data[:, 1], "o-", label="phi_min = 0")
a2.plot(data[:, 0], data[:, 2] - data[:, 3], "^:", label="phi_min = 2 W")
a2.legend()
a2.set_xlabel("F [N] (downward)")
a2.set_ylabel("price: eta_without - eta_with")
fig.tight_layout()
print("wrote", save_figure(fig, out / "force_sweep.png", dpi=90))
