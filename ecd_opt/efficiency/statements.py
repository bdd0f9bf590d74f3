"""What the main job may say about its pair of optima, within the statement tolerance.

Notation
--------
``eta_with``, ``eta_without`` [-] the fine-grid efficiencies of the optimum
with and without the ECD rows; the *price of the second law* ``delta eta =
eta_without - eta_with`` [-]; ``bound`` [-] the statement tolerance of the
pair (:mod:`ecd_opt.efficiency.tolerance`); ``phi12_avg`` [W], ``phi_min``
[W] the ECD class row ``phi12_avg >= phi_min``; the second-law row
``phi12_avg (E1_avg - gamma E2_avg) <= 0`` [W J]; ``lambda`` Ipopt's
multiplier of a row.

Rules:

- The price is *measurable* when ``delta eta > bound``; inside
  ``[-bound, bound]`` it is "no measurable price (|delta eta| < bound)",
  never a negative number; below ``-bound`` the optimum without ECD is a
  worse local optimum (it cannot be lower: the ECD optimum is feasible
  without ECD), and no price is stated.
- An ECD row *binds* (shapes the answer) only when it is active at the ECD
  optimum, the price is measurable, and either its multiplier is nonzero
  (``|lambda| > solve.tol``) or the optimum without ECD violates it (by more
  than the fine-grid check's ``AVG_ATOL``). An active row that does not is
  *met*; at a time-symmetric ECD optimum (:mod:`ecd_opt.symmetry`) the class
  row with ``phi_min = 0`` is *met by symmetry*: ``phi12_avg = 0`` exactly
  for any such motion.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..config.solve import SolveSettings
from .problem import EfficiencyResult
from .tolerance import EtaTolerance, eta_tolerance
from .verification import AVG_ATOL

__all__ = ["price_of_second_law", "binding_rows", "pair_tolerance", "ECD_ROWS"]

#: the rows the ECD constraints add to the efficiency NLP
ECD_ROWS: tuple[str, ...] = ("ecd_class", "second_law")


def _get(r: Any, name: str, default: float = float("nan")) -> float:
    """A figure of a result (``default`` where a partial result, e.g. a stand-in, lacks it)."""
    return float(getattr(r, name, default))


def pair_tolerance(with_ecd: EfficiencyResult) -> EtaTolerance:
    """The statement tolerance of a pair: of the ECD optimum's ``[solve]`` settings."""
    cfg = getattr(with_ecd, "config", None)
    return eta_tolerance(cfg.solve if cfg is not None else SolveSettings())


def price_of_second_law(with_ecd: EfficiencyResult, without_ecd: EfficiencyResult,
                        tolerance: EtaTolerance | None = None) -> dict[str, Any]:
    """Side-by-side figures of the two optima, ``eta_without - eta_with`` and what it means.

    Parameters
    ----------
    with_ecd, without_ecd : EfficiencyResult
        The pair.
    tolerance : EtaTolerance, optional
        Default: :func:`pair_tolerance`.

    Returns
    -------
    dict
        ``with_ecd``, ``without_ecd`` (``success``, ``eta``, ``T``, ``phi12_avg``,
        ``energy_ratio``, ``E_in``), ``delta_eta`` and ``relative`` (NaN, ``null`` in
        JSON, unless both optima are verified: a difference of unverified iterates
        means nothing), ``bound`` [-] the tolerance of the comparison, ``measurable``
        (``delta_eta > bound``; ``None`` unless both verified) and ``statement``, the
        sentence the job prints (module notes).
    """
    def row(r: EfficiencyResult) -> dict[str, Any]:
        return {"success": r.success, **{k: _get(r, k) for k in
                                          ("eta", "T", "phi12_avg", "energy_ratio", "E_in")}}

    tol = pair_tolerance(with_ecd) if tolerance is None else tolerance
    both = with_ecd.success and without_ecd.success
    d_eta = _get(without_ecd, "eta") - _get(with_ecd, "eta") if both else float("nan")
    bound = tol.bound(with_ecd.eta, without_ecd.eta) if both else float("nan")
    if not both:
        measurable, text = None, ("not available (an optimum is not verified; result.json "
                                  "holds the solver's last iterates)")
    elif abs(d_eta) <= bound:
        measurable, text = False, f"no measurable price (|delta eta| < {bound:.2g})"
    elif d_eta > bound:
        measurable = True
        share = 100 * d_eta / without_ecd.eta
        text = f"delta eta = {d_eta:.3g} ({share:.3g}% of eta without ECD; tolerance {bound:.2g})"
    else:
        measurable = None
        text = (f"not available: the optimum without ECD is {-d_eta:.2g} below the ECD one, "
                f"beyond the tolerance {bound:.2g} (a worse local optimum of the relaxed "
                "problem)")
    out = {"with_ecd": row(with_ecd), "without_ecd": row(without_ecd), "delta_eta": d_eta,
           "relative": d_eta / without_ecd.eta if both and without_ecd.eta else float("nan"),
           "bound": bound, "measurable": measurable, "statement": text}
    if getattr(with_ecd, "n_links", 2) != 2:
        out["interfaces"] = interface_prices(with_ecd, without_ecd)
    return out


def interface_prices(with_ecd: EfficiencyResult, without_ecd: EfficiencyResult
                     ) -> list[dict[str, Any]]:
    """A chain's price of the second law per interface ``i, i + 1``.

    Each row: the interface average with and without ECD [W], its class
    bound [W] (``None``: free), Ipopt's multiplier of its class row at the ECD
    optimum (the rate of ``E_in / W_out`` per watt of the bound, 0 when it does
    not bind) and whether it binds (within ``1e-5`` W).
    """
    n = with_ecd.n_links
    st = with_ecd.config.solve if with_ecd.config is not None else None
    bounds = st.interface_bounds(n) if st is not None else np.full(n - 1, np.nan)
    rows = []
    for i in range(n - 1):
        key = f"ecd_class_{i + 1}{i + 2}"
        lo = float(bounds[i])
        phi = float(with_ecd.phi_avg[i]) if with_ecd.phi_avg.size else float("nan")
        rows.append({
            "interface": f"{i + 1}{i + 2}", "phi_avg_with_ecd": phi,
            "phi_avg_without_ecd": (float(without_ecd.phi_avg[i]) if without_ecd.phi_avg.size
                                    else float("nan")),
            "phi_min": lo if np.isfinite(lo) else None,
            "multiplier": float(with_ecd.multipliers.get(key, 0.0)),
            "binds": bool(np.isfinite(lo) and phi - lo <= 1e-5)})
    return rows


def _class_bounds(r: Any) -> NDArray[np.float64]:
    """The class bounds of ``r``'s rows [W]: ``phi_min`` for two links, one per interface of
    a chain (``-inf`` for a free one)."""
    n, cfg = getattr(r, "n_links", 2), getattr(r, "config", None)
    if n != 2 and cfg is not None:
        return np.asarray(cfg.solve.interface_bounds(n), float)
    return np.array([_get(r, "phi_min")])


def _interface_averages(r: Any) -> NDArray[np.float64]:
    """``phi12_avg`` for two links, the interface averages of a chain [W]."""
    if getattr(r, "n_links", 2) != 2:
        return np.asarray(r.phi_avg, float)
    return np.array([_get(r, "phi12_avg")])


def binding_rows(with_ecd: EfficiencyResult, without_ecd: EfficiencyResult, *,
                 symmetric: bool = False, tolerance: EtaTolerance | None = None
                 ) -> dict[str, dict[str, Any]]:
    """Whether each ECD row is active, binds, or is met by symmetry (module notes).

    Parameters
    ----------
    with_ecd, without_ecd : EfficiencyResult
        The pair.
    symmetric : bool
        The ECD optimum is time-symmetric about ``t_b`` (:func:`ecd_opt.symmetry.time_symmetry`).
    tolerance : EtaTolerance, optional
        Default: :func:`pair_tolerance`.

    Returns
    -------
    dict
        By row (:data:`ECD_ROWS`): ``active``, ``binds``, ``multiplier``,
        ``relaxed_violation`` (how far the optimum without ECD is outside the row,
        positive outside [W], [W J]; NaN unless it is verified) and
        ``met_by_symmetry``.
    """
    a, b = with_ecd, without_ecd
    tol = pair_tolerance(a) if tolerance is None else tolerance
    both = a.success and b.success
    measurable = both and tol.above(b.eta, a.eta)
    tol_lam = tol.tol
    lo = _class_bounds(a)
    bounded = np.isfinite(lo)
    gap = (float(np.max(lo[bounded] - _interface_averages(b)[bounded])) if bounded.any()
           else float("nan"))
    violation = {"ecd_class": gap if b.success else float("nan"),
                 "second_law": _get(b, "second_law") if b.success else float("nan")}
    e_scale = abs(_get(b, "E1_avg", 0.0)) + abs(_get(b, "E2_avg", 0.0))
    scale = {"ecd_class": AVG_ATOL, "second_law": AVG_ATOL * max(1.0, e_scale)}
    out: dict[str, dict[str, Any]] = {}
    for name in ECD_ROWS:
        active = bool(a.success and getattr(a, "ecd", True) and a.active.get(name, False))
        lam = float(getattr(a, "multipliers", {}).get(name, 0.0))
        shapes = abs(lam) > tol_lam or violation[name] > scale[name]
        met_sym = bool(active and symmetric and name == "ecd_class" and bounded.any()
                       and np.all(lo[bounded] == 0.0))
        out[name] = {"active": active, "binds": bool(active and measurable and shapes),
                     "multiplier": lam, "relaxed_violation": float(violation[name]),
                     "met_by_symmetry": met_sym}
    return out
