"""
A small sweep of the force F: how eta and the price of the second law change
============================================================================

One EfficiencyProblem is built once; each force is a new config passed to
``solve`` (the force is an NLP parameter, nothing is rebuilt). For each F the
optimum with and without the ECD constraints is solved, and once more with a
stricter ECD class ``phi12_avg >= 2 W``; the two are cross-seeded, so the
price of the second law compares optima, and it is printed with the
statement tolerance (``ecd_opt.efficiency.tolerance``). The figure shows the
efficiencies and the measurable prices. Output in ``./ecd-examples/force_sweep/``.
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
from ecd_opt.efficiency.pair import cross_seed, solve_pair  # noqa: E402
from ecd_opt.efficiency.statements import binding_rows, price_of_second_law  # noqa: E402

out = Path("ecd-examples") / "force_sweep"
base = Config()
gamma = solve_gamma(base).gamma_21  # gamma_21 does not depend on the task force
problem = EfficiencyProblem.build(base)
FORCES = (2.0, 5.0, 8.0, 12.0)
PHI_STRICT = 2.0  # [W]


def sweep_point(F: float, starts: int = 2) -> dict:
    """The pair of optima at force ``F`` (cross-seeded) and the pair with ``phi_min = 2 W``.

    The price compares optima, not two basins: the solve without ECD is
    cross-seeded from each ECD optimum (``cross_seed``), so ``eta_without >=
    eta_with`` holds and a price inside the statement tolerance is "no
    measurable price", never a negative number.
    """
    cfg = base.updated(task={"force": (0.0, -F)})
    pair = solve_pair(cfg, gamma, starts=starts, problem=problem)
    strict_cfg = cfg.updated(solve={"phi_min": PHI_STRICT})
    strict = problem.solve(gamma, config=strict_cfg, starts=1,
                           initial=[(pair.with_ecd.z, pair.with_ecd.T)])
    strict, free, _ = cross_seed(problem, gamma, strict, pair.without_ecd, config=strict_cfg)
    ecd, free, _ = cross_seed(problem, gamma, pair.with_ecd, free, config=cfg)
    return {"F": F, "with_ecd": ecd, "without_ecd": free, "strict": strict,
            "price": price_of_second_law(ecd, free),
            "price_strict": price_of_second_law(strict, free),
            "rows": binding_rows(ecd, free), "rows_strict": binding_rows(strict, free)}


def binds(rows: dict) -> str:
    """The ECD rows that shape the answer, or "none"."""
    return ", ".join(k for k, r in rows.items() if r["binds"]) or "none"


if __name__ == "__main__":
    # %% Sweep: F pushes down with 2 .. 12 N
    points = []
    for F in FORCES:
        pt = sweep_point(F)
        points.append(pt)
        a, b, c = pt["with_ecd"], pt["without_ecd"], pt["strict"]
        print(f"F = {F:5.1f} N  eta with ECD {a.eta:.5f}  without {b.eta:.5f}  "
              f"price: {pt['price']['statement']}, binds: {binds(pt['rows'])}")
        print(f"{'':12s}phi_min = {PHI_STRICT:g} W: eta {c.eta:.5f}, price: "
              f"{pt['price_strict']['statement']}, binds: {binds(pt['rows_strict'])}  "
              f"T {a.T:.3f} s  verified {a.success and b.success and c.success}")

    # %% Figure: eta and the price of the second law against F (0 where not measurable)
    Fs = np.array([p["F"] for p in points])

    def price(key: str) -> np.ndarray:
        return np.array([p[key]["delta_eta"] if p[key]["measurable"] else 0.0
                         for p in points])

    bound = np.array([p["price"]["bound"] for p in points])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    a1.plot(Fs, [p["with_ecd"].eta for p in points], "o-", label="with ECD")
    a1.plot(Fs, [p["without_ecd"].eta for p in points], "s--", label="without ECD")
    a1.plot(Fs, [p["strict"].eta for p in points], "^:", label="with ECD, phi_min = 2 W")
    a1.set_ylabel("eta [-]")
    a1.legend()
    a2.fill_between(Fs, 0.0, bound, color="0.85", label="no measurable price")
    a2.plot(Fs, price("price"), "o-", label="phi_min = 0")
    a2.plot(Fs, price("price_strict"), "^:", label="phi_min = 2 W")
    a2.legend()
    a2.set_xlabel("F [N] (downward)")
    a2.set_ylabel("price: eta_without - eta_with")
    fig.tight_layout()
    print("wrote", save_figure(fig, out / "force_sweep.png", dpi=90))
