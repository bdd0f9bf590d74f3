"""Batch evaluation of the cycle averages of millions of feature vectors.

Notation
--------
``X = (z, T)``: one sample of the paper's features, ``z`` the free Fourier
coefficients [rad] and ``T`` the period [s]; a batch is a C-ordered array of
shape ``(n, n_features)``, which CasADi sees (zero-copy) as an
``n_features x n`` matrix, one column per sample. Per sample the evaluator
returns ``phi12_avg`` [W], ``E1_avg`` and ``E2_avg`` [J] (``docs/conventions.md``
section 4), computed by the periodic trapezoid rule on ``N`` nodes.

The per-sample CasADi Function is built from the foundation's graph with
the task end points ``qAB``, the force ``F`` and the arm ``p`` fixed as
constants and only the three outputs kept: the joint states at the nodes
``t_k = k T / N`` come from ``z`` through the boundary map ``c = S qAB + N_s
z`` and the Fourier basis at the nodes, which depends only on ``N`` and is
a constant; the pairs of nodes ``k`` and ``N - k`` share the even and odd
parts of the basis (``cos(j theta_{N-k}) = cos(j theta_k)``,
``sin(j theta_{N-k}) = -sin(j theta_k)``), which halves the products;
phase derivatives are scaled by ``w = 2 pi / T``. Then
:attr:`ecd_opt.model.ArmModel.power_flow` (its ``phi12``, ``E1``, ``E2``)
is mapped over the nodes and averaged exactly as :mod:`ecd_opt.averages`
does, followed by common-subexpression elimination. The trigonometric calls
dominate the cost; ``sin(q1 + q2)`` and ``cos(q1 + q2)`` are rebuilt from
those of ``q1`` and ``q2`` by the addition formulas (a replay of the node
Function's instructions), which leaves two ``sincos`` per node instead of
three. When a C compiler is found, the Function (with ``sin``/``cos`` as
the branch-free polynomial of :func:`ecd_opt._simd.poly_sincos`) is turned
into a SIMD kernel that evaluates one sample per vector lane
(:mod:`ecd_opt._simd`; about 3x CasADi's own JIT here, which evaluates one
sample per call with scalar arithmetic); failing that it is compiled by
CasADi's JIT, and failing that it runs on CasADi's virtual machine (a
warning is logged at each fall-back). The CasADi paths are mapped over
``chunk`` columns with ``threads`` worker threads; the kernel is called on
``chunk`` rows at a time, split between ``threads`` threads. Inputs and
outputs are handed over as memoryviews (``Function.buffer``), so no copy is
made except for the last, partial chunk.

A chain of ``n > 2`` links returns the ``n - 1`` interface averages
``phi_avg`` (``phi12_avg, phi23_avg, ...``: ``phi_{i,i+1}`` from link
``i + 1`` into link ``i``) and the ``n`` link energies ``E_avg`` (``E1_avg
.. En_avg``), :func:`batch_outputs`. Its per-node graph is not the chain
model's (whose symbolic mass matrix and Coriolis terms cost ``O(n^3)``
operations per node) but the Newton-Euler recursion of
:mod:`ecd_opt._newton_euler` in the absolute angles ``theta_i = q_1 + ... +
q_i`` (running sums of the joint states at each node): ``O(n)`` operations
and one ``sincos`` per link and node (no addition formulas are needed: the
recursion uses no relative angle), the same numbers as the chain model's
cycle averages to rounding. Its SIMD kernel loops over the nodes
(:func:`ecd_opt._simd.generate_node_loop_c`: the node's states from a table
of the basis at the nodes, then one node's instructions), so its source is
that of one node: compiled in about a second for any ``n`` and ``N``, and
faster per link pair than the unrolled two-link kernel. The JIT and the
virtual machine run the unrolled graph. The two-link arm keeps its own graph
and kernel above, bit for bit.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as v
from ._newton_euler import link_power_flow
from ._nodes import _CHOP, node_states
from ._simd import SimdKernel, poly_sincos
from .averages import CycleAverages, build_cycle_averages, bus_input_energy
from .config.core import Config
from .config.drive import DRIVE_SIZE, drive_layout
from .errors import InputError
from .fourier import BoundaryMap, FourierBasis
from .model import Model, build_arm_model
from .params import MAX_LINKS, MIN_LINKS

__all__ = ["BatchEvaluator", "BatchAverages", "BATCH_OUTPUTS", "ScreenEvaluator",
           "SCREEN_OUTPUTS", "SCREEN_PARAMS", "SCREEN_SPRING_PARAMS", "batch_outputs",
           "find_compiler", "screen_outputs", "screen_params", "screen_spring"]

_log = logging.getLogger(__name__)

SinCos = Callable[[ca.SX], tuple[ca.SX, ca.SX]]
Backend = Literal["auto", "simd", "jit", "vm"]

#: outputs per sample, in column order of :attr:`BatchEvaluator.evaluate_array`
BATCH_OUTPUTS: tuple[str, ...] = ("phi12_avg", "E1_avg", "E2_avg")
#: outputs per sample of :class:`ScreenEvaluator`, in column order: node-level input energy
#: of the drive model [J], the averages [W], [J], peaks of ``|tau_i|`` [N m] and ``|dq_i|``
#: [rad/s] and the range of each joint [rad], all at the ``N`` nodes
SCREEN_OUTPUTS: tuple[str, ...] = (
    "E_in", "phi12_avg", "E1_avg", "E2_avg", "tau1_peak", "tau2_peak", "dq1_peak", "dq2_peak",
    "q1_min", "q1_max", "q2_min", "q2_max",
)
#: length of the parameter vector of :class:`ScreenEvaluator`: ``(qAB, F, p, drive)``
SCREEN_PARAMS = 4 + 2 + 10 + DRIVE_SIZE
#: with co-designed springs: then ``rest_lo`` (2), ``rest_hi`` (2) [rad], ``k_max`` (2) [N m/rad]
SCREEN_SPRING_PARAMS = SCREEN_PARAMS + 6


def screen_outputs(n_links: int = 2) -> tuple[str, ...]:
    """Columns of :meth:`ScreenEvaluator.evaluate` for ``n_links`` links.

    ``E_in`` [J]; the interface averages ``phi12_avg, phi23_avg, ...`` [W]; the
    link energies ``E1_avg .. En_avg`` [J]; the peaks ``tau1_peak ..`` [N m]
    and ``dq1_peak ..`` [rad/s]; ``q1_min, q1_max, q2_min, ...`` [rad]. For two
    links :data:`SCREEN_OUTPUTS`.
    """
    n = v.integer("number of links", n_links, MIN_LINKS, MAX_LINKS)
    ranges = tuple(f"q{i}_{end}" for i in range(1, n + 1) for end in ("min", "max"))
    return ("E_in", *batch_outputs(n), *_link_names(n, "tau{}_peak"),
            *_link_names(n, "dq{}_peak"), *ranges)


def screen_params(n_links: int = 2, *, springs: bool = False) -> int:
    """Length of :class:`ScreenEvaluator`'s ``par`` for ``n_links`` links.

    ``(qAB (2 n), F (2), p (4 n + 2), drive (8 n + 3))``, the first entries of
    the efficiency NLP's parameter vector; with ``springs`` then ``rest_lo``
    (n), ``rest_hi`` (n) [rad] and ``k_max`` (n) [N m/rad]. For two links
    :data:`SCREEN_PARAMS` and :data:`SCREEN_SPRING_PARAMS`.
    """
    n = v.integer("number of links", n_links, MIN_LINKS, MAX_LINKS)
    base = 2 * n + 2 + 4 * n + 2 + drive_layout(n)[1]
    return base + 3 * n if springs else base
#: flags of the JIT compiler: reassociation of the node sums is allowed (about 25% faster,
#: results within 1e-13 of the virtual machine); not -ffast-math, which also assumes finite
#: math and, with some GCC versions, links start-up code that switches the whole process to
#: flush-to-zero arithmetic
DEFAULT_FLAGS: tuple[str, ...] = (
    "-O3", "-march=native", "-fno-math-errno", "-fno-trapping-math", "-fno-signed-zeros",
    "-fassociative-math", "-freciprocal-math",
)
#: columns of the mapped Function that finishes a batch smaller than a chunk
TAIL = 256
#: node quantities averaged per sample (outputs of ``ArmModel.power_flow``), in BATCH_OUTPUTS order
BATCH_NODE: tuple[str, ...] = ("phi12", "E1", "E2")


def _interface_names(n_links: int) -> tuple[str, ...]:
    """``phi12_avg, phi23_avg, ...``: the ``n - 1`` interface averages' names."""
    return tuple(f"phi{i}{i + 1}_avg" for i in range(1, n_links))


def _link_names(n_links: int, what: str) -> tuple[str, ...]:
    """``E1_avg .. En_avg`` (``what = "{}_avg"`` with ``E``), one name per link or joint."""
    return tuple(what.format(i) for i in range(1, n_links + 1))


def batch_outputs(n_links: int = 2) -> tuple[str, ...]:
    """Columns of :meth:`BatchEvaluator.evaluate_array` for ``n_links`` links.

    The ``n - 1`` interface averages ``phi12_avg, phi23_avg, ...`` [W], then
    the ``n`` link energies ``E1_avg .. En_avg`` [J]; :data:`BATCH_OUTPUTS`
    for two links.
    """
    n = v.integer("number of links", n_links, MIN_LINKS, MAX_LINKS)
    return (*_interface_names(n), *_link_names(n, "E{}_avg"))


@dataclass(frozen=True)
class BatchAverages:
    """Cycle averages of a batch of samples (one row or entry per sample).

    Attributes
    ----------
    phi_avg : ndarray (n, n_links - 1)
        Average interface powers [W], column ``i - 1`` that of
        ``phi_{i,i+1}`` (from link ``i + 1`` into link ``i``).
    E_avg : ndarray (n, n_links)
        Average link energies [J].
    phi12_avg : ndarray (n,)
        Average power from link 2 into link 1 [W] (the first column of ``phi_avg``).
    E1_avg, E2_avg : ndarray (n,)
        Average energies of links 1 and 2 [J].
    """

    phi_avg: NDArray[np.float64]
    E_avg: NDArray[np.float64]
    phi12_avg: NDArray[np.float64] = field(init=False, repr=False)
    E1_avg: NDArray[np.float64] = field(init=False, repr=False)
    E2_avg: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        phi, E = np.asarray(self.phi_avg, float), np.asarray(self.E_avg, float)
        if phi.ndim != 2 or E.ndim != 2 or E.shape[0] != phi.shape[0] \
                or E.shape[1] != phi.shape[1] + 1 or E.shape[1] < 2:
            raise InputError(f"BatchAverages: phi_avg (n, n_links - 1) and E_avg (n, n_links) "
                             f"expected, got {phi.shape} and {E.shape}")
        object.__setattr__(self, "phi_avg", phi)
        object.__setattr__(self, "E_avg", E)
        for name, col in (("phi12_avg", phi[:, 0]), ("E1_avg", E[:, 0]), ("E2_avg", E[:, 1])):
            object.__setattr__(self, name, np.ascontiguousarray(col))

    @classmethod
    def from_array(cls, out: NDArray[np.float64], n_links: int) -> BatchAverages:
        """Split the ``(n, 2 n_links - 1)`` array of :func:`batch_outputs` columns."""
        k = n_links - 1
        return cls(phi_avg=out[:, :k], E_avg=out[:, k:])

    @property
    def n_links(self) -> int:
        """Number of links."""
        return int(self.E_avg.shape[1])

    @property
    def labels(self) -> NDArray[np.int8]:
        """Class labels ``sign(phi12_avg)``: ``+1`` where ``phi12_avg > 0``, else ``-1``."""
        return np.where(self.phi12_avg > 0.0, 1, -1).astype(np.int8)

    @property
    def sign_vectors(self) -> NDArray[np.int8]:
        """``(n, n_links - 1)`` interface labels: ``+1`` where ``phi_avg > 0``, else ``-1``.

        The ECD class of a chain's motion is its row (``2^(n_links - 1)`` classes).
        """
        return np.where(self.phi_avg > 0.0, 1, -1).astype(np.int8)


def find_compiler() -> str | None:
    """Path of a C compiler (``$CC``, ``gcc``, ``cc`` or ``clang``), or ``None``."""
    candidates = [os.environ.get("CC", ""), "gcc", "cc", "clang"]
    for name in candidates:
        path = shutil.which(name) if name else None
        if path:
            return path
    return None


@dataclass(frozen=True)
class BatchEvaluator:
    """Evaluates the cycle averages (:func:`batch_outputs`) of many samples ``X = (z, T)``.

    Build it once with :meth:`from_config` and reuse it.

    Attributes
    ----------
    function : casadi.Function
        ``X (n_features) ->`` the :attr:`outputs` of one sample (for two
        links ``(phi12_avg, E1_avg, E2_avg)``).
    mapped : casadi.Function
        ``function`` mapped over ``chunk`` columns on ``threads`` threads.
    mapped_tail : casadi.Function
        The same over :data:`TAIL` columns, for the rest of a batch that
        does not fill a chunk (only its last call is padded).
    chunk, threads : int
        Columns per call and worker threads.
    compiled : bool
        Whether the batch runs as compiled C (else on the SX virtual machine).
    backend : {"simd", "jit", "vm"}
        ``simd``: a kernel generated from ``function`` with one sample per
        vector lane (:mod:`ecd_opt._simd`); ``jit``: CasADi's JIT of
        ``function``, mapped; ``vm``: CasADi's virtual machine, mapped.
    kernel : SimdKernel or None
        The SIMD kernel (``backend == "simd"``).
    feature_names : tuple of str
        Names of the features (the free coefficients, then ``T``).
    points : int
        Quadrature nodes ``N``.
    n_links : int
        Links of the arm.
    outputs : tuple of str
        The columns of :meth:`evaluate_array`, :func:`batch_outputs` of ``n_links``.
    """

    function: ca.Function
    mapped: ca.Function
    mapped_tail: ca.Function
    chunk: int
    threads: int
    compiled: bool
    feature_names: tuple[str, ...]
    points: int
    backend: str = "vm"
    kernel: SimdKernel | None = None
    n_links: int = 2
    outputs: tuple[str, ...] = BATCH_OUTPUTS

    @property
    def n_features(self) -> int:
        """Features per sample, ``n_free + 1``."""
        return len(self.feature_names)

    @classmethod
    def from_config(
        cls,
        config: Config | None = None,
        *,
        model: Model | None = None,
        chunk: int = 16384,
        threads: int | None = None,
        compile: bool = True,
        flags: Sequence[str] = DEFAULT_FLAGS,
        backend: Backend = "auto",
    ) -> BatchEvaluator:
        """Build the evaluator for the arm, task and quadrature of ``config``.

        Parameters
        ----------
        config : Config, optional
            Run configuration (default: the embedded default), of any number
            of links (a chain needs its postures at A and B, ``task.qA``,
            ``task.qB`` or ``task.phi_A``, ``task.phi_B``).
        model : ArmModel or ChainModel, optional
            A prebuilt symbolic model of the config's links (two links: built
            here when absent; its power flow is the per-node graph). A chain's
            kernel is built from the Newton-Euler recursion instead (see the
            module notes), so its model is only checked for its number of links.
        chunk : int
            Samples per mapped call (256 to 1,048,576); memory of the call
            is ``O(chunk)``.
        threads : int, optional
            Worker threads of the map (default: the number of CPUs, at most 64).
        compile : bool
            Compile to C when a compiler is found; ``False`` forces the
            virtual machine.
        flags : sequence of str
            Compiler flags of the JIT.
        backend : {"auto", "simd", "jit", "vm"}
            ``auto`` (default) tries the SIMD kernel, then CasADi's JIT, then
            the virtual machine, logging a warning at each fall-back;
            ``simd`` and ``jit`` start the chain there; ``vm`` (or
            ``compile=False``) never compiles. With ``simd`` the Function's
            ``sin``/``cos`` are the polynomial of :func:`ecd_opt._simd.poly_sincos`
            (max abs error 2.3e-16).

        Raises
        ------
        InputError
            For a chunk, thread count or backend out of range, a model of
            another number of links, or a chain's task without postures.
        """
        cfg = Config() if config is None else config
        n_links = cfg.n_links
        chunk = v.integer("classify.chunk", chunk, 256, 1 << 20)
        n_thr = min(os.cpu_count() or 1, 64) if threads is None else threads
        n_thr = v.integer("threads", n_thr, 1, 1024)
        if backend not in ("auto", "simd", "jit", "vm"):
            raise InputError(f"backend must be auto, simd, jit or vm, got {backend!r}")
        if model is not None and model.n_links != n_links:
            raise InputError(f"model: a model of {model.n_links} links for an arm of "
                             f"{n_links} (give the model of the config's arm, or none)")
        qA, qB = cfg.task.joint_endpoints(cfg.arm)
        qAB = np.concatenate([qA, qB])
        if n_links == 2:
            mdl = build_arm_model() if model is None else model
            av = build_cycle_averages(
                mdl, harmonics=cfg.fourier.harmonics, points=cfg.quadrature.points,
                tb_fraction=cfg.task.tb_fraction,
            )
            bmap, points = av.bmap, av.points
            X = ca.SX.sym("X", bmap.n_free + 1)

            def expr(sincos: SinCos | None = None) -> ca.SX:
                return _averages_expr(mdl, av, X, qAB, cfg, sincos)
        else:
            bmap = BoundaryMap(FourierBasis(cfg.fourier.harmonics, n_links),
                               cfg.task.tb_fraction)
            points = cfg.quadrature.points
            X = ca.SX.sym("X", bmap.n_free + 1)

            def expr(sincos: SinCos | None = None) -> ca.SX:
                return _chain_averages_expr(bmap, points, X, qAB, cfg, sincos)

            def loop(compiler: str) -> SimdKernel | None:
                node, table = _chain_node_loop(bmap, points, qAB, cfg)
                return SimdKernel.compile_node_loop(node, table, compiler,
                                                    tag=f"links={n_links}")

        cc = _compiler(compile and backend != "vm")
        function, used, kernel = _compiled_kernel(X, expr, cc, backend,
                                                  None if n_links == 2 else loop)
        if function is None:
            function, used = _casadi_function(X, expr(), cc, flags)
        names = (*bmap.free_names(), "T")
        return cls(function=function, mapped=function.map(chunk, "thread", n_thr),
                   mapped_tail=function.map(TAIL, "thread", n_thr), chunk=chunk,
                   threads=n_thr, compiled=used != "vm", feature_names=names,
                   points=points, backend=used, kernel=kernel, n_links=n_links,
                   outputs=batch_outputs(n_links))

    def evaluate(self, X: ArrayLike, *, progress: bool = False) -> BatchAverages:
        """Cycle averages of the rows of ``X`` (shape ``(n, n_features)``): :class:`BatchAverages`.

        Parameters
        ----------
        X : array_like, shape (n, n_features)
            Samples ``(z, T)``; finite, ``T > 0``.
        progress : bool
            Show a progress bar on a terminal (silent when stderr is not one).

        Raises
        ------
        InputError
            For a wrong shape, non-finite values or ``T <= 0``.
        """
        return BatchAverages.from_array(self.evaluate_array(X, progress=progress), self.n_links)

    def evaluate_array(self, X: ArrayLike, *, progress: bool = False) -> NDArray[np.float64]:
        """Like :meth:`evaluate`, as one ``(n, 2 n_links - 1)`` array, columns :attr:`outputs`.

        Two links: ``(n, 3)`` in the order of :data:`BATCH_OUTPUTS`.
        """
        Xa = self._check(X)
        n = Xa.shape[0]
        n_out = len(self.outputs)
        out = np.empty((n, n_out))
        k = self.chunk
        if self.kernel is not None:
            for start in _progress(range(0, n, k), n, k, progress):
                stop = min(start + k, n)
                self.kernel.run(Xa[start:stop], out[start:stop], self.threads)
            return out
        full = n - n % k
        buf, run = self.mapped.buffer()
        for start in _progress(range(0, full, k), full, k, progress):
            _bind(buf, Xa[start : start + k], out[start : start + k])
            run()
        buf, run = self.mapped_tail.buffer()
        for start in range(full, n, TAIL):
            stop = min(start + TAIL, n)
            if stop - start == TAIL:
                _bind(buf, Xa[start:stop], out[start:stop])
                run()
            else:  # the last call: pad with copies of its first row
                xin = np.empty((TAIL, Xa.shape[1]))
                xin[:] = Xa[start]
                xin[: stop - start] = Xa[start:stop]
                res = np.empty((TAIL, n_out))
                _bind(buf, xin, res)
                run()
                out[start:stop] = res[: stop - start]
        return out

    def _check(self, X: ArrayLike) -> NDArray[np.float64]:
        Xa = np.ascontiguousarray(X, dtype=np.float64)
        if Xa.ndim != 2 or Xa.shape[1] != self.n_features:
            raise InputError(f"X must have shape (n, {self.n_features}), got {Xa.shape}")
        if not np.all(np.isfinite(Xa)):
            raise InputError("X must contain only finite numbers")
        if Xa.shape[0] and not np.all(Xa[:, -1] > 0.0):
            raise InputError("X[:, -1] (the period T) must be > 0 [s]")
        return Xa


@dataclass(frozen=True)
class ScreenEvaluator:
    """Node-level figures of many candidate motions ``X = (z, T)`` for the global screen.

    Unlike :class:`BatchEvaluator` (the averages only, task and arm folded in
    as constants, compiled for millions of samples), the task, force, arm and
    drive are an input ``par = (qAB, F, p, drive)`` (the first
    :func:`screen_params` entries of the efficiency NLP's parameter vector,
    :data:`SCREEN_PARAMS` for two links), so one evaluator serves every solve
    of an :class:`~ecd_opt.efficiency.problem.EfficiencyProblem`. The screen
    needs thousands of evaluations, not millions: the Function runs on
    CasADi's virtual machine (compiling its ``fmax`` peaks took longer than
    the whole screen), mapped over ``chunk`` columns on ``threads`` threads.

    ``E_in = (T / N) sum_ik ((1 - rho) [P_ik]^+ + rho P_ik)`` with ``P`` the
    electrical power (the mechanical power for ``R = 0``) of the motor torque
    (rotor inertia, friction and the drive vector's spring included; with the
    shared bus ``[P_1k + .. + P_nk]^+``), exactly the efficiency NLP's node
    value at its optimal slacks; the torque peaks are those of the motor torque.

    A chain of ``n`` links has the same figures per interface and per joint
    (:func:`screen_outputs`), from the cycle averages' node series of its model.

    Attributes
    ----------
    function : casadi.Function
        ``(X, par) ->`` the :attr:`outputs` column of one sample.
    mapped : casadi.Function
        ``function`` over ``chunk`` columns.
    chunk, points, n_features : int
        Columns per call, nodes ``N``, ``n_free + 1``.
    n_par : int
        Entries of ``par`` used (:func:`screen_params`: :data:`SCREEN_PARAMS`,
        or :data:`SCREEN_SPRING_PARAMS` with springs, for two links).
    threads : int
        Threads of the mapped calls. A call of ``n < chunk`` rows (a DE
        generation) maps over exactly ``n`` columns (kept per ``n``) rather
        than padding to ``chunk``.
    n_links : int
        Links of the arm.
    outputs : tuple of str
        The columns of :meth:`evaluate`, :func:`screen_outputs` of ``n_links``
        (:data:`SCREEN_OUTPUTS` for two links).
    """

    function: ca.Function
    mapped: ca.Function
    chunk: int
    points: int
    n_features: int
    threads: int = 1
    n_par: int = SCREEN_PARAMS
    n_links: int = 2
    outputs: tuple[str, ...] = SCREEN_OUTPUTS
    _exact: dict[int, ca.Function] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def from_averages(cls, av: CycleAverages, *, chunk: int = 256,
                      threads: int | None = None, springs: bool = False) -> ScreenEvaluator:
        """Build from the cycle averages at the NLP's nodes (of any number of links).

        With ``springs`` (co-design), ``par`` has ``screen_params(n, springs=True)``
        entries (:data:`SCREEN_SPRING_PARAMS` for two links: the co-design
        bounds ``rest_lo`` (n), ``rest_hi`` (n) [rad] and ``k_max`` (n) [N m/rad]
        follow the base ones) and each motion is evaluated with a parallel
        spring of its own (:func:`screen_spring`).
        """
        n_thr = min(os.cpu_count() or 1, 64) if threads is None else threads
        nf, N, n = av.bmap.n_free, av.points, av.bmap.joints
        X = ca.SX.sym("X", nf + 1)
        base = screen_params(n)
        n_par = screen_params(n, springs=springs)
        par = ca.SX.sym("par", n_par)
        idx, drive_size = drive_layout(n)
        z, T = X[:nf], X[nf]
        c = av.coefficients_expr(z, par[0:2 * n])
        p0 = 2 * n + 2  # (qAB, F) come first, then p (4 n + 2) and the drive
        drive = par[p0 + 4 * n + 2:base]
        nd = dict(zip(av.nodes.name_out(), av.nodes(c, T, par[2 * n:p0],
                                                     par[p0:p0 + 4 * n + 2], drive)))
        rho = drive[idx["regen"]][0]

        def energy(P: ca.SX) -> ca.SX:
            return bus_input_energy(P, rho, drive, lambda x: ca.fmax(x, 0),
                                    lambda row: T * ca.sum2(row) / N)

        tau_m, P = nd["motor_torque"], nd["electrical_power"]
        E_in = energy(P)
        if springs:
            tau_s = screen_spring(tau_m, nd["q"], par[base + 2 * n:base + 3 * n],
                                  par[base:base + n], par[base + n:base + 2 * n])
            kt = ca.repmat(drive[idx["k"]] * drive[idx["gear"]], 1, N)
            R = ca.repmat(drive[idx["R"]], 1, N)
            E_s = energy(tau_s * nd["dq"] + R * (tau_s / kt) ** 2)
            better = E_s < E_in  # zero stiffness is a spring too: never worse than rigid
            tau_m, E_in = ca.if_else(better, tau_s, tau_m), ca.fmin(E_s, E_in)
        if n == 2:
            outs = [E_in, ca.sum2(nd["phi12"]) / N, ca.sum2(nd["E1"]) / N,
                    ca.sum2(nd["E2"]) / N]
        else:
            outs = [E_in, *(ca.sum2(nd["phi"][i, :]) / N for i in range(n - 1)),
                    *(ca.sum2(nd["E"][i, :]) / N for i in range(n))]
        outs += [ca.mmax(ca.fabs(tau_m[i, :])) for i in range(n)]
        outs += [ca.mmax(ca.fabs(nd["dq"][i, :])) for i in range(n)]
        for i in range(n):
            outs += [ca.mmin(nd["q"][i, :]), ca.mmax(nd["q"][i, :])]
        f = ca.Function("screen", [X, par], [ca.cse(ca.vertcat(*outs))], ["X", "par"],
                        ["figures"])
        return cls(function=f, mapped=f.map(chunk, "thread", n_thr), chunk=chunk, points=N,
                   n_features=nf + 1, threads=n_thr, n_par=n_par, n_links=n,
                   outputs=screen_outputs(n))

    def _mapped(self, n: int) -> ca.Function:
        """``function`` mapped over exactly ``n`` columns (built on first use, kept)."""
        if n == self.chunk:
            return self.mapped
        if n not in self._exact:
            self._exact[n] = self.function.map(n, "thread", self.threads)
        return self._exact[n]

    def evaluate(self, X: ArrayLike, par: ArrayLike) -> NDArray[np.float64]:
        """The :attr:`outputs` of the rows of ``X`` (``(n, n_features)``), ``(n, len(outputs))``.

        Two links: ``(n, 12)``, :data:`SCREEN_OUTPUTS`. Only the first
        :attr:`n_par` entries of ``par`` are read.
        """
        Xa = np.atleast_2d(np.asarray(X, dtype=np.float64))
        if Xa.shape[1] != self.n_features:
            raise InputError(f"X must have shape (n, {self.n_features}), got {Xa.shape}")
        pv = np.asarray(par, dtype=np.float64)[:self.n_par]
        if pv.size != self.n_par:
            raise InputError(f"par must have at least {self.n_par} entries (the screen's "
                             f"(qAB, F, p, drive) of {self.n_links} links), got {pv.size}")
        n = Xa.shape[0]
        out = np.empty((n, len(self.outputs)))
        k = self.chunk
        for start in range(0, n, k):  # whole chunks, then the rest mapped exactly
            stop = min(start + k, n)
            res = np.asarray(self._mapped(stop - start)(Xa[start:stop].T, pv))
            out[start:stop] = res.T
        return out


def screen_spring(a: Any, q: Any, k_max: Any, lo: Any, hi: Any) -> Any:
    """Motor torque ``a + k q - kq`` with the least-squares spring of each joint, clipped.

    For the nodes of one motion (``a`` the motor torque without spring and
    ``q`` the angles, ``n x N`` each, one row per joint), per joint the spring
    minimising ``sum_j (a_j + k q_j - kq)^2`` (the mean square motor torque, a
    cheap stand-in for the input energy the exact inner solve minimises):
    ``k = -cov(a, q) / var(q)`` clipped to ``[0, k_max]``, then ``kq = mean(a)
    + k mean(q)`` clipped to the rest range ``[k lo, k hi]`` (``k_max``,
    ``lo``, ``hi``: one entry per joint). Works on numpy arrays and on CasADi
    SX alike.
    """
    rows = []
    for i in range(a.shape[0]):
        ai, qi = a[i, :], q[i, :]
        ma, mq = _mean(ai), _mean(qi)
        var, cov = _mean((qi - mq) ** 2), _mean((ai - ma) * (qi - mq))
        k = _clip(-cov / (var + 1e-300), 0.0, k_max[i])
        kq = _clip(ma + k * mq, k * lo[i], k * hi[i])
        rows.append(ai + k * qi - kq)
    return ca.vertcat(*rows) if isinstance(a, ca.SX) else np.vstack(rows)


def _mean(x: Any) -> Any:
    return ca.sum2(x) / x.shape[1] if isinstance(x, ca.SX) else np.mean(x, axis=-1)


def _clip(x: Any, lo: Any, hi: Any) -> Any:
    if isinstance(x, ca.SX):
        return ca.fmin(ca.fmax(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


def _compiler(wanted: bool) -> str | None:
    """The C compiler to use, or ``None`` (warned when one was wanted but none is found)."""
    if not wanted:
        return None
    cc = find_compiler()
    if cc is None:
        _log.warning("no C compiler found: the batch evaluator runs on CasADi's "
                     "virtual machine (several times slower)")
    return cc


def _compiled_kernel(
    X: ca.SX, expr: Callable[[SinCos | None], ca.SX], cc: str | None, backend: str,
    loop: Callable[[str], SimdKernel | None] | None = None,
) -> tuple[ca.Function | None, str, SimdKernel | None]:
    """Step 1 of the fall-back chain: the SIMD kernel (polynomial ``sin``/``cos``), if wanted.

    Two links: the kernel of the whole graph ``expr`` (the cache key of
    earlier versions, so their cached kernels stay valid). A chain: ``loop``
    builds the node-loop kernel (:func:`_chain_node_loop`, its cache key
    tagged with the number of links); the Function kept beside it is then
    the graph of the same averages with the same polynomial trigonometry.
    """
    if cc is None or backend not in ("auto", "simd"):
        return None, "vm", None
    poly = ca.Function("phi12_batch", [X], [expr(poly_sincos)], ["X"], ["averages"])
    kernel = SimdKernel.compile(poly, cc) if loop is None else loop(cc)
    if kernel is None:
        _log.warning("falling back to CasADi's JIT for the batch evaluator")
        return None, "vm", None
    return poly, "simd", kernel


def _casadi_function(
    X: ca.SX, expr: ca.SX, cc: str | None, flags: Sequence[str],
) -> tuple[ca.Function, str]:
    """Steps 2 and 3: CasADi's JIT when a compiler is found, else its virtual machine."""
    if cc is not None:
        jitted = _jit(X, expr, cc, flags)
        if jitted is not None:
            return jitted, "jit"
    return ca.Function("phi12_batch", [X], [expr], ["X"], ["averages"]), "vm"


def _bind(buf: Any, x: NDArray[np.float64], res: NDArray[np.float64]) -> None:
    """Point the Function buffer at ``x`` and ``res`` (C-contiguous, no copy)."""
    buf.set_arg(0, x.data)  # the size comes from the memoryview
    buf.set_res(0, res.data)


def _averages_expr(
    model: Model, av: CycleAverages, X: ca.SX, qAB: NDArray[np.float64], cfg: Config,
    sincos: SinCos | None = None,
) -> ca.SX:
    """``(phi12_avg, E1_avg, E2_avg)`` of one sample ``X = (z, T)`` of two links as SX.

    From the two-link model's ``phi12``, ``E1``, ``E2`` (a chain model of two
    links: the rows of its ``phi`` and ``E``).
    """
    nf, N = av.bmap.n_free, av.points
    z, T = X[:nf], X[nf]
    q_n, dq_n, ddq_n = node_states(av.basis, N, z, T, c0=av.bmap.S @ qAB, G=av.bmap.Ns,
                                   paired=True)
    q, dq, ddq = ca.SX.sym("q", 2), ca.SX.sym("dq", 2), ca.SX.sym("ddq", 2)
    pf = model.power_flow.call({"q": q, "dq": dq, "ddq": ddq, "F": np.asarray(cfg.task.force),
                                "p": cfg.arm.to_vector()})
    rows = ([pf[k] for k in BATCH_NODE] if "phi12" in pf
            else [pf["phi"][0], pf["E"][0], pf["E"][1]])
    node = _angle_sum_trig(ca.Function("node", [q, dq, ddq], rows, ["q", "dq", "ddq"],
                                       list(BATCH_NODE)), sincos)
    out = node.map(N).call({"q": q_n, "dq": dq_n, "ddq": ddq_n})
    return ca.cse(ca.vertcat(*(ca.sum2(out[k]) / N for k in BATCH_NODE)))


def _chain_averages_expr(
    bmap: BoundaryMap, points: int, X: ca.SX, qAB: NDArray[np.float64], cfg: Config,
    sincos: SinCos | None = None,
) -> ca.SX:
    """``(phi_avg (n - 1), E_avg (n))`` of one sample ``X = (z, T)`` of a chain, as SX.

    The joint states at the nodes as for two links; at each node the absolute
    angles and their rates are running sums of the joint states, and
    :func:`ecd_opt._newton_euler.link_power_flow` gives the interface powers
    and link energies (with the arm and the force as constants).
    """
    n, nf, N = bmap.joints, bmap.n_free, points
    z, T = X[:nf], X[nf]
    q_n, dq_n, ddq_n = node_states(bmap.basis, N, z, T, c0=bmap.S @ qAB, G=bmap.Ns,
                                   paired=True)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    absolute = tuple(_running_sum(x) for x in (q, dq, ddq))
    force = [float(f) for f in cfg.task.force]
    p = [float(x) for x in cfg.arm.to_vector()]
    phi, E = link_power_flow((absolute[0], absolute[1], absolute[2]), force, p, sincos)
    node = ca.Function("node", [q, dq, ddq], [phi, E], ["q", "dq", "ddq"], ["phi", "E"])
    out = node.map(N).call({"q": q_n, "dq": dq_n, "ddq": ddq_n})
    return ca.cse(ca.vertcat(ca.sum2(out["phi"]) / N, ca.sum2(out["E"]) / N))


def _chain_node_loop(
    bmap: BoundaryMap, points: int, qAB: NDArray[np.float64], cfg: Config,
) -> tuple[ca.Function, NDArray[np.float64]]:
    """The node Function and state table of a chain's node-loop SIMD kernel.

    ``node: (s, T) -> (phi, E)`` with ``s = (q, q', q'')`` the joint angles
    and their phase derivatives at one node (``dq = w q'``, ``ddq = w^2 q''``,
    ``w = 2 pi / T``), the trigonometry by :func:`ecd_opt._simd.poly_sincos`;
    ``table[k] @ (1, z)`` gives ``s`` at node ``k`` (the Fourier basis at the
    node times ``c = S qAB + N_s z``, products below the round-off of an
    exact zero dropped as in the unrolled graph).
    """
    n, nf, N = bmap.joints, bmap.n_free, points
    nj = bmap.basis.n_joint
    _, B0, B1, B2 = bmap.basis.nodes(N)
    M = np.column_stack([bmap.S @ qAB, bmap.Ns])  # c = M (1, z)
    table = np.zeros((N, 3 * n, nf + 1))
    for o, B in enumerate((B0, B1, B2)):
        for i in range(n):
            block = B @ M[i * nj:(i + 1) * nj]  # (N, 1 + nf)
            tiny = _CHOP * max(1.0, float(np.abs(block).max()))
            table[:, o * n + i] = np.where(np.abs(block) > tiny, block, 0.0)
    s, T = ca.SX.sym("s", 3 * n), ca.SX.sym("T")
    w = 2 * np.pi / T
    absolute = (_running_sum(s[:n]), _running_sum(w * s[n:2 * n]),
                _running_sum(w**2 * s[2 * n:]))
    phi, E = link_power_flow(absolute, [float(f) for f in cfg.task.force],
                             [float(x) for x in cfg.arm.to_vector()], poly_sincos)
    node = ca.Function("node", [s, T], [ca.densify(ca.cse(ca.vertcat(phi, E)))], ["s", "T"],
                       ["o"])
    return node, table


def _running_sum(x: ca.SX) -> ca.SX:
    """``(x_1, x_1 + x_2, ..., x_1 + ... + x_n)``: absolute angles from joint angles."""
    acc, out = x[0], [x[0]]
    for i in range(1, x.numel()):
        acc = acc + x[i]
        out.append(acc)
    return ca.vertcat(*out)


def _angle_sum_trig(f: ca.Function, sincos: SinCos | None = None) -> ca.Function:
    """Rebuild the SX Function ``f`` with ``sin(a + b)``, ``cos(a + b)`` by the addition formulas.

    Applied where ``sin`` or ``cos`` of both ``a`` and ``b`` are computed in
    ``f`` anyway (as for ``q1``, ``q2`` and ``q1 + q2`` in the arm), so each
    argument needs one ``sin`` and one ``cos`` (which a compiler merges into
    one ``sincos``) and the sum needs none. Every other instruction is
    replayed unchanged. ``sincos(x) -> (sin x, cos x)`` builds the trigonometric
    pair (default CasADi's ``sin`` and ``cos``; :func:`ecd_opt._simd.poly_sincos`
    for the SIMD kernel).
    """
    trig = (ca.OP_SIN, ca.OP_COS)
    ins = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    outs = [ca.SX(f.sparsity_out(i)) for i in range(f.n_out())]
    # pass 1: give every computed value an id (work slots are reused), note sums and trig args
    slot: dict[int, int] = {}
    program: list[tuple[int, list[int], int]] = []
    sums: dict[int, tuple[int, int]] = {}
    trig_args: set[int] = set()
    for k in range(f.n_instructions()):
        op, i_in, i_out = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        args = [] if op in (ca.OP_INPUT, ca.OP_CONST) else [slot[j] for j in i_in]
        if op == ca.OP_OUTPUT:
            program.append((op, args, -1))
            continue
        if op in trig:
            trig_args.add(args[0])
        if op == ca.OP_ADD:
            sums[k] = (args[0], args[1])
        program.append((op, args, k))
        slot[i_out[0]] = k
    # pass 2: replay
    val: dict[int, ca.SX] = {}
    pairs: dict[int, tuple[ca.SX, ca.SX]] = {}

    def sc(a: int) -> tuple[ca.SX, ca.SX]:
        if a not in pairs:
            pairs[a] = _exact_sincos(val[a]) if sincos is None else sincos(val[a])
        return pairs[a]

    for k, (op, args, me) in enumerate(program):
        i_in, i_out = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            val[me] = ins[i_in[0]][i_in[1]]
        elif op == ca.OP_CONST:
            val[me] = ca.SX(f.instruction_constant(k))
        elif op == ca.OP_OUTPUT:
            outs[i_out[0]][i_out[1]] = val[args[0]]
        elif op in trig:
            pair = sums.get(args[0])
            if pair is not None and pair[0] in trig_args and pair[1] in trig_args:
                (sa, ca_), (sb, cb) = sc(pair[0]), sc(pair[1])
                val[me] = sa * cb + ca_ * sb if op == ca.OP_SIN else ca_ * cb - sa * sb
            else:
                val[me] = sc(args[0])[0 if op == ca.OP_SIN else 1]
        elif len(args) == 1:
            val[me] = ca.SX.unary(op, val[args[0]])
        else:
            val[me] = ca.SX.binary(op, val[args[0]], val[args[1]])
    return ca.Function(f.name(), ins, outs, f.name_in(), f.name_out())


def _exact_sincos(x: ca.SX) -> tuple[ca.SX, ca.SX]:
    return ca.sin(x), ca.cos(x)


def _jit(X: ca.SX, expr: ca.SX, compiler: str, flags: Sequence[str]) -> ca.Function | None:
    """Compile ``X -> expr`` to C in a private temporary folder (removed afterwards)."""
    tmp: str | None = None
    try:
        tmp = tempfile.mkdtemp(prefix="ecd_opt_jit_")
        opts: dict[str, Any] = {
            "jit": True, "compiler": "shell", "jit_name": "phi12_batch",
            "jit_temp_suffix": True, "jit_cleanup": False,
            "jit_options": {"compiler": compiler, "flags": list(flags), "directory": tmp + "/",
                            "cleanup": False, "verbose": False},
        }
        return ca.Function("phi12_batch", [X], [expr], ["X"], ["averages"], opts)
    except (RuntimeError, OSError) as exc:
        _log.warning("JIT compilation failed (%s): the batch evaluator runs on CasADi's "
                     "virtual machine", str(exc).splitlines()[0] if str(exc) else exc)
        return None
    finally:  # the loaded library stays mapped after its file is removed
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _progress(it: range, n: int, chunk: int, show: bool) -> Iterator[int]:
    if not show:
        yield from it
        return
    from tqdm import tqdm

    with tqdm(total=n, unit="samples", unit_scale=True, disable=None, leave=False) as bar:
        for start in it:
            yield start
            bar.update(min(chunk, n - start))
