"""``ecd-opt classify``: sign classification of avg(phi12) (dataset, fit, metrics, figures).

Writes into ``--out DIR``: ``dataset.npz`` (arrays ``X``, ``phi12_avg``,
``E1_avg``, ``E2_avg`` and the config), ``model.json`` (the polynomial
``L0, L1, L2, L3`` in the paper's order plus the fit), ``metrics.json``
(``samples``, ``seconds``, ``per_eps``...), ``band.png`` (``f(X)`` of 100
test samples with the band of the largest ``eps``, like the paper's Fig. 2)
and ``coverage.png`` (coverage and accuracy against ``eps``). The folder is
replaced as a whole when every file is written, and locked during the run.

A chain of ``n > 2`` links (a ``--config`` with ``[arm] links`` and the
postures of its task) is classified by sign vector
(:func:`ecd_opt.classify.chain_pipeline.classify_chain`): ``dataset.npz``
holds ``X``, ``phi_avg`` and ``E_avg``, each interface ``i`` has its
``model_phi{i}{i+1}.json`` and ``band_phi{i}{i+1}.png``, ``metrics.json`` the
per-interface and the joint metrics; the text output is a table per interface
and the sign vector's coverage, accuracy and classes.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .._io import save_figure, write_json
from .._rundir import run_folder
from ..classify.chain_pipeline import ChainClassificationResult, classify_chain
from ..classify.pipeline import classify_phi12
from ..config.classify import CLASSIFIER_MODELS, eps_list
from ..errors import InputError
from ..parallel import open_executor
from ..params import MAX_LINKS
from ._common import add_config_argument, add_json_argument, config_from, emit, emit_json
from ._scheduler import add_scheduler_arguments, backend_from

NAME = "classify"
HELP = ("sign classification of avg(phi12) (a chain: the sign vector of every interface): "
        "dataset, quadratic fit, banded metrics")
#: every file a run writes: an existing folder of only these is an earlier run
OUTPUT_NAMES = ("dataset.npz", "model.json", "metrics.json", "band.png", "coverage.png")


def chain_output_names(n_links: int) -> tuple[str, ...]:
    """The files of a chain's run: dataset, metrics, per interface its model and band."""
    per = [f"phi{i}{i + 1}" for i in range(1, n_links)]
    return ("dataset.npz", "metrics.json", *(f"model_{p}.json" for p in per),
            *(f"band_{p}.png" for p in per))


#: every file name a run of any arm writes
KNOWN_NAMES = tuple(dict.fromkeys((*OUTPUT_NAMES, *chain_output_names(MAX_LINKS))))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``classify``."""
    add_config_argument(parser)
    parser.add_argument("--samples", type=int, metavar="N",
                        help="number of samples (default: [classify] samples, 2,000,000)")
    parser.add_argument("--seed", type=int, metavar="S", help="sampling seed")
    parser.add_argument("--eps", metavar="LIST",
                        help="comma-separated band half widths, e.g. 0,0.5,1,2,4")
    parser.add_argument("--model", choices=CLASSIFIER_MODELS, help="quadratic to fit")
    parser.add_argument("--out", metavar="DIR", default="classify-out",
                        help="output folder (default: classify-out)")
    add_scheduler_arguments(parser, None, "this process, threads over all cores; the "
                                          "other backends evaluate blocks of samples, bitwise "
                                          "the same dataset")
    add_json_argument(parser)


def parse_eps(text: str) -> tuple[float, ...]:
    """``"0,0.5,1"`` -> ``(0.0, 0.5, 1.0)``; raises InputError naming ``--eps``."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(f"--eps must be a comma-separated list of numbers >= 0, got {text!r}"
                         ) from None
    return eps_list("--eps", values)


def run(args: argparse.Namespace) -> int:
    """Run the pipeline, write the files and print the metrics."""
    cfg = config_from(args, chains=True)
    eps = parse_eps(args.eps) if args.eps is not None else None
    be = None
    if args.scheduler is not None or args.workers is not None:
        be = backend_from(args)  # checked before any folder is touched
        be.check_reachable()
    if cfg.n_links > 2:
        cfg.task.joint_endpoints(cfg.arm)  # a chain's postures: checked before the folder
        return _run_chain(args, cfg, eps, be)
    with run_folder(args.out, known=KNOWN_NAMES, command="classify") as stage:
        if be is None:
            res = classify_phi12(cfg, samples=args.samples, seed=args.seed, eps=eps,
                                 model=args.model, progress=sys.stderr.isatty())
        else:
            with open_executor(be) as ex:
                res = classify_phi12(cfg, samples=args.samples, seed=args.seed, eps=eps,
                                     model=args.model, progress=sys.stderr.isatty(),
                                     executor=ex)
        res.dataset.save(stage / "dataset.npz")
        res.fitted.polynomial.save(stage / "model.json", **{
            k: val for k, val in res.fitted.to_dict().items()
            if k not in res.fitted.polynomial.to_dict()})
        write_json(stage / "metrics.json", res.to_dict())
        for name, ax in (("band.png", res.plot_band()), ("coverage.png", res.plot_metrics())):
            fig = ax.figure
            fig.tight_layout()
            save_figure(fig, stage / name, dpi=120)
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
        emit(f"wrote dataset.npz, model.json, metrics.json, band.png, coverage.png in {args.out}")
    return 0 if res.success else 1


def _run_chain(args: argparse.Namespace, cfg: Any, eps: tuple[float, ...] | None,
               be: Any) -> int:
    """The sign-vector classification of a chain: files, then the tables."""
    with run_folder(args.out, known=KNOWN_NAMES, command="classify") as stage:
        kw: dict[str, Any] = {"samples": args.samples, "seed": args.seed, "eps": eps,
                              "model": args.model, "progress": sys.stderr.isatty()}
        if be is None:
            res = classify_chain(cfg, **kw)
        else:
            with open_executor(be) as ex:
                res = classify_chain(cfg, executor=ex, **kw)
        _write_chain(res, stage)
    if args.json:
        emit_json(res.to_dict())
    else:
        emit(res.summary())
        emit(f"wrote {', '.join(chain_output_names(res.n_links))} in {args.out}")
    return 0 if res.success else 1


def _write_chain(res: ChainClassificationResult, stage: Any) -> None:
    res.dataset.save(stage / "dataset.npz")
    for r in res.interfaces:
        tag = f"phi{r.interface}{r.interface + 1}"
        r.polynomial.save(stage / f"model_{tag}.json", interface=r.interface, **{
            k: val for k, val in r.fitted.to_dict().items()
            if k not in r.polynomial.to_dict()})
        fig = res.plot_band(r.interface).figure
        fig.tight_layout()
        save_figure(fig, stage / f"band_{tag}.png", dpi=120)
    write_json(stage / "metrics.json", res.to_dict())
