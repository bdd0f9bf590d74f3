"""The reproduction's section beyond the paper: its analyses on a three-link chain.

Notation
--------
The arm of ``examples/three_link.toml`` (:data:`THREE_LINK_LINKS`: per link
mass ``m`` [kg], inertia ``I`` about its centre of mass [kg m^2], length
``l`` [m], centre of mass ``lc`` [m] from its joint), moving between the
tip points ``A`` and ``B`` [m] with the tip orientations ``phi_A``,
``phi_B`` [rad] (:data:`THREE_LINK_TASK`). Interface ``i`` joins links ``i``
and ``i + 1``; ``gamma_{b,a} = sup avg(E_a) / avg(E_b)`` [-]
(:mod:`ecd_opt.chain_gamma`); ``P = 1/2 F_dqdq``, ``Q = 1/2 F_qq`` of ``F =
E_{i+1} / E_i`` at the interface's best static extremal, with Jacobi's
verdict (:mod:`ecd_opt.variation.chain_point`); the sign vector of the
interface averages ``phi_{i,i+1}_avg`` [W] classified by one quadratic per
interface on :data:`CHAIN_SAMPLES` samples (:mod:`ecd_opt.classify.chain_pipeline`);
the efficiency optimum ``eta = W_out / E_in`` [-] of the chain's task with and without
the ECD rows (:func:`ecd_opt.job.run_job`, ``gamma_21`` from the gamma table) and the
interface classes (the signs of ``phi_{i,i+1}_avg``) of both optima.

:func:`reproduce_chain` runs the four steps and returns a
:class:`ChainReproduction`, whose :meth:`~ChainReproduction.markdown` is the
section of ``reproduction.md``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .chain_gamma import ChainGammaResult, solve_chain_gamma
from .classify.chain_pipeline import ChainClassificationResult, classify_chain
from .config.core import Config
from .efficiency.verification import AVG_ATOL
from .job import JobResult, run_job
from .variation.chain_point import ChainPointAnalysis, analyse_chain_static_point

__all__ = ["ChainReproduction", "reproduce_chain", "three_link_config", "CHAIN_SAMPLES",
           "THREE_LINK_LINKS", "THREE_LINK_TASK"]

logger = logging.getLogger(__name__)

#: samples of the chain's sign-vector classification
CHAIN_SAMPLES = 200_000
#: the links of ``examples/three_link.toml`` (and ``examples/three_link.urdf``)
THREE_LINK_LINKS: tuple[dict[str, float], ...] = (
    {"m": 2.0, "I": 0.06, "l": 0.6, "lc": 0.3},
    {"m": 1.5, "I": 0.03125, "l": 0.5, "lc": 0.25},
    {"m": 0.8, "I": 0.01, "l": 0.35, "lc": 0.15},
)
#: the chain's task: tip points [m] and tip orientations ``q1 + q2 + q3`` [rad] at A and B
THREE_LINK_TASK: dict[str, Any] = {"A": [0.9, -0.5], "B": [0.9, 0.4], "phi_A": -0.5,
                                   "phi_B": 0.5}

Progress = Callable[[str], None]


def three_link_config(base: Config | None = None) -> Config:
    """The three-link arm and task with the Fourier, quadrature, gamma and classify tables of
    ``base``.

    Parameters
    ----------
    base : Config, optional
        Its ``fourier``, ``quadrature``, ``gamma``, ``classify`` tables and the
        task's force are kept (default: the embedded config).

    Returns
    -------
    Config
        The chain of :data:`THREE_LINK_LINKS` on :data:`THREE_LINK_TASK`.
    """
    d = (Config() if base is None else base).to_dict()
    task = {**THREE_LINK_TASK, "force": d["task"]["force"],
            "tb_fraction": d["task"]["tb_fraction"]}
    return Config.from_dict({"arm": {"links": [dict(x) for x in THREE_LINK_LINKS]},
                             "task": task, **{k: d[k] for k in ("fourier", "quadrature",
                                                                "gamma", "classify")}})


@dataclass(frozen=True)
class ChainReproduction:
    """The three-link section: gamma per interface, ``P``, ``Q``, the sign vector.

    Attributes
    ----------
    config : Config
        The chain's run (:func:`three_link_config`).
    gamma : ChainGammaResult
        Both ratios of every interface.
    static : tuple of ChainPointAnalysis
        Per interface, ``P``, ``Q`` and Jacobi's verdict at its best static extremal.
    classification : ChainClassificationResult
        The sign-vector classification.
    job : JobResult or None
        The efficiency optimum with and without ECD (``None``: not solved).
    seconds : dict of str to float
        Wall time of each step [s] (``gamma``, ``variation``, ``classification``,
        ``efficiency``).
    """

    config: Config = field(repr=False)
    gamma: ChainGammaResult = field(repr=False)
    static: tuple[ChainPointAnalysis, ...] = field(repr=False)
    classification: ChainClassificationResult = field(repr=False)
    job: JobResult | None = field(default=None, repr=False)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Every gamma row confirmed, every Jacobi test run, every fit converged, both
        optima verified (when solved)."""
        return bool(self.gamma.success and all(s.success for s in self.static)
                    and self.classification.success
                    and (self.job is None or self.job.success))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``gamma`` (table), ``variation`` (per interface), ``classification``."""
        return {
            "n_links": self.config.n_links, "success": self.success, "seconds": self.seconds,
            "gamma": self.gamma.table,
            "variation": [{"interface": s.interface, "q": s.q.tolist(), "ratio": s.ratio,
                           "P": s.P.tolist(), "Q": s.Q.tolist(),
                           "P_eigenvalues": s.P_eigenvalues.tolist(),
                           "conjugate_point": s.conjugate_point, "verdict": s.verdict}
                          for s in self.static],
            "classification": self.classification.to_dict(),
            "efficiency": None if self.job is None else {
                which: {"success": o.success, "eta": o.eta, "T": o.T, "E_in": o.E_in,
                        "phi_avg": [float(x) for x in o.phi_avg],
                        "classes": _signs(o.phi_avg)}
                for which, o in (("with_ecd", self.job.with_ecd),
                                 ("without_ecd", self.job.without_ecd))},
        }

    def markdown(self) -> str:
        """The section of ``reproduction.md`` (a level-2 heading and its tables)."""
        cfg, cls = self.config, self.classification
        links = ", ".join(f"(m {x['m']:g} kg, I {x['I']:g} kg m^2, l {x['l']:g} m, lc "
                          f"{x['lc']:g} m)" for x in THREE_LINK_LINKS)
        t = cfg.task
        lines = [
            "## A three-link chain (beyond the paper)", "",
            f"The arm of `examples/three_link.toml`: links {links}; task A = "
            f"({t.A[0]:g}, {t.A[1]:g}) m -> B = ({t.B[0]:g}, {t.B[1]:g}) m with tip "
            f"orientations {t.phi_A:g} and {t.phi_B:g} rad. The paper has no chain: every "
            "number here is ours.", "",
            "### gamma per interface", "",
            "| gamma | ratio | sup | finite | where / witness |",
            "| --- | --- | --- | --- | --- |",
        ]
        for r in self.gamma.rows:
            sup = f"{r.sup:.9g}" if r.finite else "unbounded"
            lines.append(f"| {r.label} | E{r.numerator}/E{r.denominator} | {sup} | "
                         f"{'finite' if r.finite else 'unbounded'} | {_where(r)} |")
        lines += ["", "### Second variation at the static extremal", "",
                  "| interface | F | q [rad] | E_i/E_(i+1) | P | Q | eig P | conjugate "
                  "point | verdict |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for s in self.static:
            i = s.interface
            cp = "none" if s.conjugate_point is None else f"{s.conjugate_point:.6g} s"
            if not s.integrated:
                cp = "not integrated (P singular)"
            lines.append(
                f"| {i} | E{i + 1}/E{i} | {_vec(s.q)} | {s.ratio:.9g} | `{_mat(s.P)}` | "
                f"`{_mat(s.Q)}` | {_vec(s.P_eigenvalues, '.4g')} | {cp} on [0, "
                f"{s.horizon:g}] s | {s.verdict} |")
        k = cfg.n_links - 1
        head = " | ".join(f"phi{i}{i + 1} coverage | phi{i}{i + 1} accuracy"
                          for i in range(1, k + 1))
        lines += ["", f"### Sign-vector classification ({cls.samples:,} samples, "
                      f"{cls.model}, {cls.n_test:,} held out)", "",
                  f"| eps | {head} | sign-vector coverage | sign-vector accuracy |",
                  "| --- " * (2 * k + 3) + "|"]
        for j, *per in zip(cls.joint, *(x.per_eps for x in cls.interfaces)):
            cells = " | ".join(f"{m.coverage:.4f} | {_acc(m.accuracy)}" for m in per)
            lines.append(f"| {j.eps:g} | {cells} | {j.coverage:.4f} | {_acc(j.accuracy)} |")
        m0 = min(cls.joint, key=lambda m: m.eps)
        acc = m0.class_accuracy()
        lines += ["", f"Sign vectors (`+`: phi_avg > 0 at that interface) at eps = "
                      f"{m0.eps:g}:", "", "| class | held-out share | accuracy |",
                  "| --- | --- | --- |"]
        for c, name in enumerate(m0.classes):
            lines.append(f"| `{name}` | {m0.frequency[c] / m0.samples:.4f} | "
                         f"{_acc(acc[c])} |")
        if self.job is not None:
            a, b = self.job.with_ecd, self.job.without_ecd
            lines += ["", f"### Efficiency optimum (gamma_21 = {self.job.gamma:.9g}, "
                          f"{cfg.fourier.harmonics} harmonics)", "",
                      "The multi-start optimum with and without the ECD rows "
                      "(`phi_min = 0` on every interface); a class `0` is an average within "
                      f"{AVG_ATOL:g} W of zero.", "",
                      "| | eta | T [s] | E_in [J] | " + " | ".join(
                          f"phi{i}{i + 1}_avg [W]" for i in range(1, k + 1))
                      + " | interface classes | verified |",
                      "| --- " * (k + 6) + "|"]
            for name, opt in (("with ECD", a), ("without ECD", b)):
                phis = " | ".join(f"{float(x):.4g}" for x in opt.phi_avg)
                ok = "yes" if opt.success else opt.status.value
                lines.append(f"| {name} | {opt.eta:.6g} | {opt.T:.4g} | {opt.E_in:.6g} | "
                             f"{phis} | `{_signs(opt.phi_avg)}` | {ok} |")
        secs = ", ".join(f"{k} {x:.1f} s" for k, x in self.seconds.items())
        lines += ["", f"Wall time: {secs}."]
        return "\n".join(lines) + "\n"


def _signs(phi: Any) -> str:
    """The sign vector of interface averages: ``+``, ``-``, or ``0`` within the verification's
    tolerance :data:`~ecd_opt.efficiency.verification.AVG_ATOL` of zero (a time-symmetric
    motion's averages vanish)."""
    return "".join("0" if abs(float(x)) <= AVG_ATOL else "+" if float(x) > 0.0 else "-"
                   for x in phi)


def _acc(x: float | None) -> str:
    return "-" if x is None else f"{x:.4f}"


def _vec(x: NDArray[Any], fmt: str = ".6f") -> str:
    return "(" + ", ".join(f"{float(a):{fmt}}" for a in np.real(x)) + ")"


def _mat(M: NDArray[np.float64]) -> str:
    return "[" + ", ".join("[" + ", ".join(f"{x:.4f}" for x in row) + "]" for row in M) + "]"


def _where(r: Any) -> str:
    if r.attained == "static":
        return f"at rest at q = {_vec(r.posture[:r.interface + 1])}"
    if r.attained == "fast motions":
        return f"fast small oscillations (kinetic bound {r.kinetic_bound:.6g})"
    w = r.witnesses[0]
    return f"{w.family} witness: ratio {w.ratio[0]:.4g} -> {w.ratio[-1]:.4g}"


def reproduce_chain(
    base: Config | None = None,
    *,
    samples: int = CHAIN_SAMPLES,
    starts: int | None = None,
    efficiency: bool = True,
    progress: Progress | None = None,
) -> ChainReproduction:
    """Gamma per interface, ``P``, ``Q`` with Jacobi's verdict and the sign vector of the chain.

    Parameters
    ----------
    base : Config, optional
        Settings kept for the chain (:func:`three_link_config`).
    samples : int
        Samples of the classification (default :data:`CHAIN_SAMPLES`).
    starts : int, optional
        Multi-start count of the efficiency solves (default ``solve.starts``).
    efficiency : bool
        Solve the efficiency optimum too.
    progress : callable, optional
        Called with one line per finished step.

    Returns
    -------
    ChainReproduction
        Never raises on non-convergence (check ``success``).
    """
    say: Progress = progress if progress is not None else (lambda s: logger.info("%s", s))
    cfg = three_link_config(base)
    seconds = {}
    t0 = time.perf_counter()
    g = solve_chain_gamma(cfg)
    seconds["gamma"] = time.perf_counter() - t0
    say(f"three links, gamma per interface: finite {', '.join(g.finite_labels) or 'none'} "
        f"({seconds['gamma']:.1f} s)")
    t0 = time.perf_counter()
    static = tuple(analyse_chain_static_point(None, cfg.arm, interface=i)
                   for i in range(1, cfg.n_links))
    seconds["variation"] = time.perf_counter() - t0
    say("three links, second variation: " + "; ".join(
        f"interface {s.interface} {s.verdict}" for s in static))
    t0 = time.perf_counter()
    cls = classify_chain(cfg, samples=samples)
    seconds["classification"] = time.perf_counter() - t0
    say(f"three links, sign vector: {cls.samples:,} samples, accuracy at eps = 0 "
        f"{cls.accuracy if cls.accuracy is not None else float('nan'):.4f} "
        f"({seconds['classification']:.1f} s)")
    job = None
    if efficiency:
        t0 = time.perf_counter()
        g21 = next((r.sup for r in g.rows if r.label == "gamma_21" and r.finite), None)
        # the multi-start optimum (no eta_T stage: ecd-opt solve on the chain draws it)
        job = run_job(cfg.updated(solve={"gamma": g21}) if g21 is not None else cfg,
                      starts=starts, periods=0)
        seconds["efficiency"] = time.perf_counter() - t0
        say(f"three links, efficiency optimum: eta = {job.with_ecd.eta:.6g} with ECD "
            f"(classes {_signs(job.with_ecd.phi_avg)}), {job.without_ecd.eta:.6g} without "
            f"({_signs(job.without_ecd.phi_avg)}), {job.status.value} "
            f"({seconds['efficiency']:.1f} s)")
    return ChainReproduction(config=cfg, gamma=g, static=static, classification=cls,
                             job=job, seconds=seconds)
