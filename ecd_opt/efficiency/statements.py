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
    return {"with_ecd": row(with_ecd), "without_ecd": row(without_ecd), "delta_eta": d_eta,
            "relative": d_eta / without_ecd.eta if both and without_ecd.eta else float("nan"),
            "bound": bound, "measurable": measurable, "statement": text}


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
    violation = {"ecd_class": _get(a, "phi_min") - _get(b, "phi12_avg") if b.success
                 else float("nan"), "second_law": _get(b, "second_law") if b.success
                 else float("nan")}
    e_scale = abs(_get(b, "E1_avg", 0.0)) + abs(_get(b, "E2_avg", 0.0))
    scale = {"ecd_class": AVG_ATOL, "second_law": AVG_ATOL * max(1.0, e_scale)}
    out: dict[str, dict[str, Any]] = {}
    for name in ECD_ROWS:
        active = bool(a.success and getattr(a, "ecd", True) and a.active.get(name, False))
        lam = float(getattr(a, "multipliers", {}).get(name, 0.0))
        shapes = abs(lam) > tol_lam or violation[name] > scale[name]
        met_sym = bool(active and symmetric and name == "ecd_class" and _get(a, "phi_min") == 0)
        out[name] = {"active": active, "binds": bool(active and measurable and shapes),
                     "multiplier": lam, "relaxed_violation": float(violation[name]),
                     "met_by_symmetry": met_sym}
    return out
