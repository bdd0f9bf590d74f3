"""The paper's whole pipeline in one call, compared number by number.

Notation
--------
A *row* compares one published quantity: ``paper`` (the value printed in
Fathizadeh & Richter, arXiv 2410.21185, or what its text states), ``ours``
(computed here), ``abs_diff = |ours - paper|`` when both are numbers, and a
one-line ``note`` where they differ. Quantities: the classification setup
(samples, features ``X = (z, T)``, the ``eps = 4`` band figure), ``gamma_21
= sup avg(E1) / avg(E2)`` [-], ``gamma_12`` (unbounded), the static
extremum ``q = (-pi/2, 0)`` [rad], ``P = 1/2 F_dqdq`` and ``Q = 1/2 F_qq``
at it (``F = E2 / E1``), Jacobi's conjugate-point test and the efficiency
optimum ``eta = W_out / E_in`` [-] of the default task. Beyond the paper, a
section on the three-link chain of ``examples/three_link.toml``
(:mod:`ecd_opt.reproduce_chain`): gamma per interface, ``P``, ``Q`` at its
static extremal with Jacobi's verdict and the sign-vector classification.

:func:`reproduce` runs every step (classification, gamma, witness, second
variation, the efficiency job, the chain) and returns a :class:`Reproduction`;
:func:`write_reproduction` writes ``reproduction.md`` and its figures (as one
unit, like every run of the package).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._io import write_text
from .classify.pipeline import ClassificationResult, classify_phi12
from .config.core import Config
from .gamma import GammaResult, solve_gamma
from .job import JobResult, run_job
from .model import build_arm_model
from .params import two_link_arm
from .reproduce_chain import CHAIN_SAMPLES, ChainReproduction, reproduce_chain
from .variation.static_point import PAPER_P, PAPER_Q, StaticPointAnalysis, analyse_static_point
from .witness import Gamma12Witness, gamma12_witness

__all__ = ["ReproductionRow", "Reproduction", "reproduce", "write_reproduction",
           "write_reproduction_files", "PAPER_SAMPLES", "PAPER_EPS", "REPRODUCTION_FIGURES",
           "REPRODUCE_COMMAND", "COMPILE_MIN_SAMPLES"]

logger = logging.getLogger(__name__)

#: training samples of the paper's classification
PAPER_SAMPLES = 2_000_000
#: half width of the tolerance band in the paper's Fig. 2
PAPER_EPS = 4.0
#: below this many samples the classification skips compiling its batch kernel
#: (building it takes longer than evaluating a small dataset without it)
COMPILE_MIN_SAMPLES = 200_000
#: the command recorded in the manifest of a reproduction's folder
REPRODUCE_COMMAND = "reproduce"
#: figures written beside ``reproduction.md``
REPRODUCTION_FIGURES: tuple[str, ...] = ("band.png", "coverage.png", "witness.png",
                                         "det_h.png", "path.png")

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ReproductionRow:
    """One published quantity against ours.

    Attributes
    ----------
    section : str
        The paper's step (``classification``, ``gamma``, ``second variation``,
        ``efficiency``).
    quantity : str
        What is compared, with its unit.
    paper : float or str or None
        The paper's printed value (a number), its statement (a string), or
        ``None`` where the paper gives none.
    ours : float or str
        Our value.
    abs_diff : float or None
        ``|ours - paper|`` when both are numbers.
    note : str
        One line where they differ (empty when they agree).
    """

    section: str
    quantity: str
    paper: float | str | None
    ours: float | str
    abs_diff: float | None
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """``{quantity, paper, ours, abs_diff, note, section}``."""
        return {"quantity": self.quantity, "paper": self.paper, "ours": self.ours,
                "abs_diff": self.abs_diff, "note": self.note, "section": self.section}


@dataclass(frozen=True)
class Reproduction:
    """Every step of the paper, run on its parameters, with the comparison.

    Attributes
    ----------
    rows : tuple of ReproductionRow
        The published numbers against ours.
    beyond : tuple of (str, str)
        Per method of the paper: what this package does beyond it.
    classification : ClassificationResult
        The sign classification of ``avg(phi12)``.
    gamma : GammaResult
        The multi-start ``gamma_21`` solve.
    witness : Gamma12Witness
        The ``gamma_12`` witness family.
    static : StaticPointAnalysis
        ``P``, ``Q`` and the Jacobi test at the static extremum.
    job : JobResult
        The efficiency optimum with and without ECD on the default task.
    config : Config
        The configuration of the run.
    chain : ChainReproduction or None
        The three-link section (``None`` when skipped).
    """

    rows: tuple[ReproductionRow, ...]
    beyond: tuple[tuple[str, str], ...]
    classification: ClassificationResult = field(repr=False)
    gamma: GammaResult = field(repr=False)
    witness: Gamma12Witness = field(repr=False)
    static: StaticPointAnalysis = field(repr=False)
    job: JobResult = field(repr=False)
    config: Config = field(repr=False)
    chain: ChainReproduction | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        """All solves converged and both optima are verified (and the chain's steps)."""
        return bool(self.classification.success and self.gamma.success
                    and self.static.jacobi.success and self.job.success
                    and (self.chain is None or self.chain.success))

    def to_dict(self) -> dict[str, Any]:
        """``{"rows": [...], "beyond": [...], "chain": {...} or None, "success": bool}``
        (the ``--json`` output)."""
        return {"rows": [r.to_dict() for r in self.rows],
                "beyond": [{"method": m, "beyond": b} for m, b in self.beyond],
                "chain": None if self.chain is None else self.chain.to_dict(),
                "success": self.success}

    def markdown(self, figures: tuple[str, ...] = REPRODUCTION_FIGURES) -> str:
        """``reproduction.md``: the comparison table, what we add, the figures.

        Parameters
        ----------
        figures : tuple of str
            File names of the figures to link (relative to the markdown file).

        Returns
        -------
        str
            The markdown document.
        """
        lines = ["# Reproduction of Fathizadeh & Richter (arXiv 2410.21185)", "",
                 "Every published number against ours, on the paper's arm "
                 f"(classification: {self.classification.samples:,} samples).", "",
                 "| step | quantity | paper | ours | abs. diff. | note |",
                 "| --- | --- | --- | --- | --- | --- |"]
        for r in self.rows:
            lines.append(f"| {r.section} | {r.quantity} | {_cell(r.paper)} | {_cell(r.ours)} "
                         f"| {_cell(r.abs_diff, '.2g')} | {_cell(r.note)} |")
        if self.chain is not None:
            lines += ["", self.chain.markdown().rstrip()]
        lines += ["", "## Beyond the paper", ""]
        lines += [f"- **{m}**: {b}" for m, b in self.beyond]
        lines += ["", "## Figures", ""]
        captions = {
            "band.png": f"f(X) of 100 held-out samples with the band eps = {PAPER_EPS:g} "
                        "(the paper's Fig. 2)",
            "coverage.png": "coverage and accuracy against eps",
            "witness.png": "gamma_12 witness: avg(E2)/avg(E1) grows with the spin of link 2",
            "det_h.png": "det h(t) of the integrated Jacobi system: no zero after t = 0",
            "path.png": "the most efficient cycle of the default task (with and without ECD)",
        }
        lines += [f"![{captions.get(f, f)}]({f})" for f in figures]
        return "\n".join(lines) + "\n"


def _cell(x: float | str | None, fmt: str = ".6g") -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x.replace("|", "\\|")  # a table cell: a bar would end it
    if float(x).is_integer() and abs(x) >= 1e4:
        return f"{x:,.0f}"
    return f"{x:{fmt}}"


def _row(section: str, quantity: str, paper: float | str | None, ours: float | str,
         note_if_differs: str = "", digits: int | None = None) -> ReproductionRow:
    """A row; numbers agree when ``ours`` rounds to ``paper`` at ``digits`` decimals."""
    if isinstance(paper, (int, float)) and isinstance(ours, (int, float)):
        diff = abs(float(ours) - float(paper))
        agree = (round(float(ours), digits) == round(float(paper), digits)
                 if digits is not None else math.isclose(float(ours), float(paper),
                                                         rel_tol=1e-6, abs_tol=1e-12))
        return ReproductionRow(section, quantity, float(paper), float(ours), diff,
                               "" if agree else note_if_differs)
    return ReproductionRow(section, quantity, paper, ours, None, note_if_differs)


def _beyond(cls: ClassificationResult, g: GammaResult, st: StaticPointAnalysis,
            job: JobResult) -> tuple[tuple[str, str], ...]:
    n_ext = len(st.extremals)
    return (
        ("classification", "labels from exact cycle averages of the CasADi graph (compiled "
         f"batch evaluator), held-out metrics at every eps ({len(cls.per_eps)} values: coverage, "
         "accuracy, confusion counts), QDA or logistic quadratic exported as the paper's "
         "polynomial f(X)"),
        ("gamma", f"gamma_21 solved as a multi-start NLP ({len(g.starts)} Ipopt starts) over "
         "periodic trajectories, confirming the static sup; gamma_12 shown unbounded by an "
         "explicit witness family"),
        ("second variation", "P and Q from CasADi Hessians of the same energy graph; the "
         "Jacobi system integrated (not the sinh shortcut) with a closed-form cross-check; "
         f"all {n_ext} static extremals found and classified; Euler-Lagrange residual reported"),
        ("efficiency", "the paper states no optimum: we solve the efficiency NLP (Fourier "
         "cycles, exact boundary elimination, epigraph of the positive parts), verify it on a "
         f"{job.config.solve.fine_factor}x finer grid and report the price of the second law "
         "(eta without ECD minus eta with ECD)"),
    )


def reproduce(
    config: Config | None = None,
    *,
    samples: int | None = None,
    starts: int | None = None,
    progress: Progress | None = None,
    chain: bool = True,
) -> Reproduction:
    """Run the paper's pipeline on its parameters and compare.

    Parameters
    ----------
    config : Config, optional
        The run (default: the embedded one, the paper's arm and the default
        task).
    samples : int, optional
        Classification samples (default :data:`PAPER_SAMPLES`, the paper's
        2,000,000).
    starts : int, optional
        Multi-start count of the efficiency solves (default ``solve.starts``).
    progress : callable, optional
        Called with one line per finished step (the CLI prints it on stderr).
    chain : bool
        Also run the three-link section (:func:`ecd_opt.reproduce_chain.reproduce_chain`)
        on ``min(samples, CHAIN_SAMPLES)`` samples (200,000 by default).

    Returns
    -------
    Reproduction
        The comparison rows and every intermediate result; never raises on
        non-convergence (check ``success``).
    """
    cfg = Config() if config is None else config
    say: Progress = progress if progress is not None else (lambda s: logger.info("%s", s))
    n = PAPER_SAMPLES if samples is None else samples
    eps = tuple(sorted(set(cfg.classify.eps) | {PAPER_EPS}))
    model = build_arm_model()
    cls_cfg = cfg
    if n < COMPILE_MIN_SAMPLES and cfg.classify.compile:  # the kernel build would dominate
        cls_cfg = dataclasses.replace(cfg, classify=dataclasses.replace(cfg.classify,
                                                                        compile=False))
    cls = classify_phi12(cls_cfg, samples=n, eps=eps)
    say(f"classification: {cls.samples:,} samples, {cls.seconds:.1f} s")
    g = solve_gamma(cfg, model=model)
    say(f"gamma_21: {g.gamma_21:.9g} ({g.status.value})")
    wit = gamma12_witness(cfg.arm, model=model)
    say("gamma_12 witness: done")
    st = analyse_static_point(None, cfg.arm, with_extremals=True, model=model)
    say(f"second variation at q = ({st.q[0]:.6f}, {st.q[1]:.6f}): conjugate point "
        f"{'none' if st.conjugate_point is None else st.conjugate_point}")
    job_cfg = cfg if cfg.solve.gamma is not None else dataclasses.replace(
        cfg, solve=dataclasses.replace(cfg.solve, gamma=g.gamma_21))
    job = run_job(job_cfg, starts=starts, model=model, progress=progress)
    say(f"efficiency optimum: eta = {job.with_ecd.eta:.6g} ({job.status.value})")
    three = (reproduce_chain(cfg, samples=min(n, CHAIN_SAMPLES), starts=starts, progress=say)
             if chain else None)
    return Reproduction(rows=_rows(cfg, cls, g, wit, st, job),
                        beyond=_beyond(cls, g, st, job), classification=cls, gamma=g,
                        witness=wit, static=st, job=job, config=cfg, chain=three)


def _rows(cfg: Config, cls: ClassificationResult, g: GammaResult, wit: Gamma12Witness,
          st: StaticPointAnalysis, job: JobResult) -> tuple[ReproductionRow, ...]:
    band = {m.eps: m for m in cls.per_eps}[PAPER_EPS]
    n_free = cls.dataset.X.shape[1] - 1
    E1, E2 = st.E1, st.E2
    rows = [
        _row("classification", "training samples", PAPER_SAMPLES, cls.samples,
             f"run with --samples {cls.samples}; the default is the paper's 2,000,000"),
        _row("classification", "Fourier coefficients (2 (2m + 1), m = 4)", 18,
             2 * (2 * cfg.fourier.harmonics + 1)),
        _row("classification", "independent features X = (z, T)", 11, n_free + 1),
        _row("classification", "band half width eps of Fig. 2", PAPER_EPS, band.eps),
        _row("classification", "coverage at eps = 4 (held-out share kept)", None,
             band.coverage, "the paper prints no coverage"),
        _row("classification", "accuracy on the covered share at eps = 4", None,
             band.accuracy if band.accuracy is not None else "nothing covered",
             "the paper prints no accuracy"),
        _row("gamma", "gamma_21 = sup avg(E1)/avg(E2)", 1.64 / 0.75, g.gamma_21,
             "the multi-start NLP did not reach the static sup", digits=5),
        _row("gamma", "E1 / E2 at the static extremum", 1.64 / 0.75, E1 / E2, digits=5),
        _row("gamma", "gamma_12 = sup avg(E2)/avg(E1)", "unbounded",
             f"unbounded: ratio {wit.ratio.min():.3g} ... {wit.ratio.max():.3g} for spin "
             f"{wit.omega.min():.3g} ... {wit.omega.max():.3g} rad/s"
             if wit.unbounded else f"not shown increasing (max {wit.ratio.max():.3g})",
             "" if wit.unbounded else "the witness family did not grow"),
        _row("second variation", "static extremum q1 [rad]", -math.pi / 2, float(st.q[0]),
             "another extremal has a larger E1/E2", digits=6),
        _row("second variation", "static extremum q2 [rad]", 0.0, float(st.q[1]),
             "another extremal has a larger E1/E2", digits=6),
    ]
    for name, paper, ours in (("P", PAPER_P, st.P), ("Q", PAPER_Q, st.Q)):
        for i, j in ((0, 0), (0, 1), (1, 1)):
            note = ""
            if name == "P" and (i, j) == (0, 1):
                note = ("the paper's 0.040 is a rounding slip: exact 1.2625 / (2 * 16.0884) "
                        f"= {ours[0, 1]:.4f}")
            rows.append(_row("second variation", f"{name}{i + 1}{j + 1} at (-pi/2, 0)",
                             paper[i][j], float(ours[i, j]), note, digits=3))
    rows.append(_row("second variation", "P positive definite", "yes",
                     "yes" if st.jacobi.P_definiteness == "positive definite"
                     else st.jacobi.P_definiteness))
    cf = st.jacobi.closed_form
    lam = ", ".join(f"{float(np.real(x)):.4g}" for x in np.sort(np.real(st.PinvQ_eigenvalues)))
    rows.append(_row(
        "second variation", "conjugate point of t = 0 (Jacobi test)",
        "none (h = c sinh(t))",
        f"none on [0, {st.jacobi.b:g}] s (integrated)"
        if st.conjugate_point is None else f"{st.conjugate_point:.6g} s",
        f"same verdict; h is not c sinh(t) but combines sinh(sqrt(lambda) t) with "
        f"lambda = eig(P^-1 Q) = {lam} 1/s^2"
        + ("" if cf is None else f" (closed form agrees: {st.jacobi.closed_form_agrees})")))
    rows.append(_row("second variation", "verdict", "minimum of 1/J", st.verdict,
                     "" if "minimum" in st.verdict else "Jacobi's condition fails"))
    a, b = job.with_ecd, job.without_ecd
    no_opt = "the paper states no optimum (nor a task: ours is A = (1.0, -0.8) m -> " \
             "B = (1.0, 0.4) m against 5 N)"
    rows += [
        _row("efficiency", "eta with ECD (default task)", None,
             a.eta if a.success else f"not verified ({a.status.value})", no_opt),
        _row("efficiency", "T of the optimum [s]", None,
             a.T if a.success else f"not verified ({a.status.value})", "not given"),
        _row("efficiency", "eta without ECD", None,
             b.eta if b.success else f"not verified ({b.status.value})", "not given"),
        _row("efficiency", "price of the second law (delta eta)", None,
             # a number only where it is measurable (beyond the job's tolerance), else the
             # job's own statement: never a negative price
             job.price["delta_eta"] if job.price.get("measurable")
             else job.price.get("statement", "not available"), "not given"),
    ]
    return tuple(rows)


def write_reproduction(rep: Reproduction, out_dir: str | Path) -> list[Path]:
    """Write ``reproduction.md`` and its figures into ``out_dir``, as one unit.

    Written like every run of the package (:mod:`ecd_opt._rundir`): the
    folder is checked first (an earlier reproduction there is replaced,
    anything else refused), locked, the files are written into a stage
    and moved in whole, with their manifest.

    Parameters
    ----------
    rep : Reproduction
        From :func:`reproduce`.
    out_dir : str or Path
        Output folder (created).

    Returns
    -------
    list of Path
        The written files, ``reproduction.md`` first.

    Raises
    ------
    InputError
        For a folder that cannot be written, holds other files, or is in use.
    """
    from ._rundir import run_folder

    with run_folder(out_dir, option="out_dir", command=REPRODUCE_COMMAND) as stage:
        staged = write_reproduction_files(rep, stage)
        final = Path(out_dir).absolute()
        paths = [final / p.relative_to(stage) for p in staged]
    return paths


def write_reproduction_files(rep: Reproduction, folder: str | Path) -> list[Path]:
    """Write ``reproduction.md`` and its figures into ``folder`` as they are (no staging).

    For a folder the caller has prepared (the stage of a run folder);
    :func:`write_reproduction` is the safe way to write a reproduction.

    Parameters
    ----------
    rep : Reproduction
        From :func:`reproduce`.
    folder : str or Path
        Destination folder (created).

    Returns
    -------
    list of Path
        The written files, ``reproduction.md`` first.
    """
    from .plotting import plot_arm_path, save_and_close
    from .series import trajectory_series

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_text(out / "reproduction.md", rep.markdown())]
    axes = {
        "band.png": rep.classification.plot_band(eps=PAPER_EPS),
        "coverage.png": rep.classification.plot_metrics(),
        "witness.png": rep.witness.plot(),
        "det_h.png": rep.static.plot(),
    }
    cfg = rep.job.config
    series = trajectory_series(rep.job.with_ecd, config=cfg).as_dict()
    free = trajectory_series(rep.job.without_ecd, config=cfg).as_dict()
    arm = two_link_arm(cfg.arm, "the reproduction's figures")
    axes["path.png"] = plot_arm_path(series, cfg.task.A, cfg.task.B, l1=arm.l1,
                                     l2=arm.l2, force=cfg.task.force,
                                     free=free if rep.job.without_ecd.success else None)
    for name, ax in axes.items():
        paths.append(save_and_close(ax, out / name, dpi=110, bbox_inches="tight"))
    return paths
