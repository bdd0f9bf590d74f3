"""SIMD C kernels generated from an SX Function (private).

Notation
--------
An SX Function ``f: x (n_in) -> y (n_out)`` of one sample is turned into a C
routine ``block(X, Y, n)`` that evaluates ``n`` samples (``X`` C-ordered
``(n, n_in)``, ``Y`` ``(n, n_out)``, ``n`` a multiple of ``lanes``): every
instruction of ``f``'s SX algorithm becomes one operation on a GCC vector of
``lanes`` doubles, one sample per lane, so the compiler emits SIMD arithmetic
(AVX-512 or AVX2 where present) across samples. CasADi's own code
generation evaluates one sample per call, with scalar arithmetic and scalar
``sin``/``cos`` calls, which is what this removes. :func:`generate_node_loop_c`
writes the mean over ``N`` nodes of a node Function as a loop over the
nodes instead (the node's inputs affine in the sample, from a table): the
source of one node, whatever ``N``.

Compiled kernels are cached in ``$ECD_OPT_CACHE_DIR`` (default: the user
cache folder), each ``simd-<hash>.so`` beside its SHA-256 in
``simd-<hash>.so.sha256``; a kernel is loaded from there only when the
folder and both files are the user's own and writable by no one else and the
digest matches, so a library planted in a shared folder never runs.

``sin`` and ``cos`` have no vector form in C, so the graph is first built with
:func:`poly_sincos`: three-term Cody-Waite reduction by ``pi/2`` and Taylor polynomials
of degree 15/16 on ``[-pi/4, pi/4]`` (max abs error 2.3e-16 for
``|x| <= 1e4``), made of ``+ - *`` and ``floor`` only. The arithmetic is
IEEE (no fast-math); only the fusing of multiply-adds may differ from
CasADi's virtual machine, by rounding.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import logging
import math
import os
import platform
import shutil
import stat
import subprocess
import tempfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

_log = logging.getLogger(__name__)

#: environment variable naming the folder of compiled kernels (default: the user cache)
CACHE_ENV = "ECD_OPT_CACHE_DIR"
#: samples per SIMD vector (16 doubles: two AVX-512 registers; fastest measured here)
LANES = 16
# pi/2 = _PI2_HI + _PI2_MID + _PI2_LO (33 + 33 + 53 bits, from a 58-digit value): the first
# two products with k are exact for |k| < 2^20, so the reduction error is ~ |k| 1e-37
_PI2_HI = 1.5707963267341256
_PI2_MID = 6.077100506303966e-11
_PI2_LO = 2.0222662487959506e-21
_SIN = tuple((-1) ** n / math.factorial(2 * n + 1) for n in range(8))
_COS = tuple((-1) ** n / math.factorial(2 * n) for n in range(9))
_BINARY = {ca.OP_ADD: "+", ca.OP_SUB: "-", ca.OP_MUL: "*", ca.OP_DIV: "/"}


def _horner(coefs: tuple[float, ...], x: ca.SX) -> ca.SX:
    acc = ca.SX(coefs[-1])
    for c in reversed(coefs[:-1]):
        acc = acc * x + c
    return acc


def poly_sincos(x: ca.SX) -> tuple[ca.SX, ca.SX]:
    """``(sin x, cos x)`` from ``+ - * floor`` only (vectorisable); see the module docstring."""
    k = ca.floor(x * (2 / math.pi) + 0.5)
    r = ((x - k * _PI2_HI) - k * _PI2_MID) - k * _PI2_LO
    r2 = r * r
    s = r * _horner(_SIN, r2)
    c = _horner(_COS, r2)
    quad = k - 4 * ca.floor(k * 0.25)  # k mod 4
    half = ca.floor(quad * 0.5)  # 0 for quadrants 0, 1; 1 for 2, 3
    odd = quad - 2 * half
    sign = 1 - 2 * half
    return sign * ((1 - odd) * s + odd * c), sign * ((1 - odd) * c - odd * s)


def _header(lanes: int) -> list[str]:
    return [
        "#include <math.h>",
        f"typedef double v __attribute__((vector_size({8 * lanes})));",
        f"static inline v vfloor(v a) {{ v r; for (int l = 0; l < {lanes}; l++) r[l] = floor(a[l]);"
        " return r; }",
    ]


def _translate(f: ca.Function, load: Callable[[int, int], str],
               store: Callable[[int, int, str], list[str]], indent: str) -> list[str]:
    """One vector statement per instruction of ``f`` (``load(i, j)``: input ``i``'s entry ``j``;
    ``store(i, j, w)``: the statements that put ``w`` in output ``i``'s entry ``j``)."""
    out = []
    for k in range(f.n_instructions()):
        op, a, o = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            out.append(f"{indent}w{o[0]} = {load(a[0], a[1])};")
        elif op == ca.OP_OUTPUT:
            out.extend(store(o[0], o[1], f"w{a[0]}"))
        elif op == ca.OP_CONST:
            out.append(f"{indent}w{o[0]} = (v){{0}} + {float(f.instruction_constant(k))!r};")
        elif op in _BINARY:
            out.append(f"{indent}w{o[0]} = w{a[0]} {_BINARY[op]} w{a[1]};")
        elif op == ca.OP_NEG:
            out.append(f"{indent}w{o[0]} = -w{a[0]};")
        elif op == ca.OP_SQ:
            out.append(f"{indent}w{o[0]} = w{a[0]} * w{a[0]};")
        elif op == ca.OP_TWICE:
            out.append(f"{indent}w{o[0]} = w{a[0]} + w{a[0]};")
        elif op == ca.OP_FLOOR:
            out.append(f"{indent}w{o[0]} = vfloor(w{a[0]});")
        elif op == ca.OP_ASSIGN:
            out.append(f"{indent}w{o[0]} = w{a[0]};")
        else:
            raise ValueError(f"instruction {k} (CasADi op {op}) has no vector form")
    return out


def generate_c(f: ca.Function, lanes: int = LANES) -> str:
    """C source of ``void block(const double *X, double *Y, long n)`` for the SX Function ``f``.

    Raises
    ------
    ValueError
        If ``f`` has an instruction with no vector form (the caller falls back).
    """
    if f.n_in() != 1 or f.n_out() != 1 or not f.is_a("SXFunction"):
        raise ValueError("generate_c needs an SX Function with one input and one output")
    n_in, n_out = f.nnz_in(0), f.nnz_out(0)
    L = lanes
    out = [
        *_header(L),
        "void block(const double *restrict X, double *restrict Y, long n) {",
        f"  for (long b = 0; b < n; b += {L}) {{",
        f"    const double *x = X + b * {n_in}; double *y = Y + b * {n_out};",
        "    v " + ", ".join(f"w{i}" for i in range(f.sz_w())) + ";",
    ]
    out += _translate(
        f, lambda i, j: "(v){" + ", ".join(f"x[{r * n_in + j}]" for r in range(L)) + "}",
        lambda i, j, w: [f"    y[{r * n_out + j}] = {w}[{r}];" for r in range(L)], "    ")
    out += ["  }", "}", ""]
    return "\n".join(out)


def generate_node_loop_c(node: ca.Function, table: NDArray[np.float64],
                         lanes: int = LANES) -> str:
    """C source of ``block(X, Y, n)``: the mean over ``N`` nodes of ``node``, one sample per lane.

    A sample is ``x = (z, T)`` (``n_z + 1`` entries); at node ``k`` the
    Function ``node: (s (S), T) -> o (n_out)`` is evaluated at the states
    ``s = table[k] @ (1, z)`` (``table`` of shape ``(N, S, n_z + 1)``) and
    ``y = (1/N) sum_k o_k``, the sum in node order. The loop over the nodes
    keeps the source (and the compile time) of the size of one node instead
    of ``N`` of them; only the entries of ``table`` that are nonzero at some
    node are multiplied.

    Raises
    ------
    ValueError
        If ``node`` is not of that form or has an instruction with no vector form.
    """
    if node.n_in() != 2 or node.n_out() != 1 or not node.is_a("SXFunction") \
            or node.nnz_in(1) != 1:
        raise ValueError("generate_node_loop_c needs an SX Function (s, T) -> o")
    tab = np.asarray(table, dtype=float)
    N, S, cols = tab.shape
    if S != node.nnz_in(0):
        raise ValueError(f"table has {S} states per node, the node Function {node.nnz_in(0)}")
    n_in, n_out, L = cols, node.nnz_out(0), lanes
    used = [[int(j) for j in np.flatnonzero(np.any(tab[:, r, :] != 0.0, axis=0))]
            for r in range(S)]
    flat = [float(tab[k, r, j]) for k in range(N) for r in range(S) for j in used[r]]
    per_node = sum(len(u) for u in used)
    lane = ", ".join
    out = [*_header(L), f"static const double TAB[{max(len(flat), 1)}] = {{"]
    out += ["  " + ", ".join(repr(x) for x in flat[i:i + 8]) + ","
            for i in range(0, len(flat), 8)]
    out += [
        "};",
        "void block(const double *restrict X, double *restrict Y, long n) {",
        f"  for (long b = 0; b < n; b += {L}) {{",
        f"    const double *x = X + b * {n_in}; double *y = Y + b * {n_out};",
    ]
    out += [f"    v x{j} = (v){{{lane(f'x[{r * n_in + j}]' for r in range(L))}}};"
            for j in range(n_in)]
    out += [f"    v a{i} = (v){{0}};" for i in range(n_out)]
    out += [f"    for (int k = 0; k < {N}; k++) {{",
            f"      const double *t = TAB + k * {per_node};",
            "      v " + ", ".join(f"w{i}" for i in range(node.sz_w())) + ";"]
    pos = 0
    for r in range(S):
        terms = []
        for j in used[r]:
            terms.append(f"t[{pos}]" if j == 0 else f"t[{pos}] * x{j - 1}")
            pos += 1
        out.append(f"      v s{r} = (v){{0}} + " + (" + ".join(terms) or "0.0") + ";")
    out += _translate(node, lambda i, j: f"s{j}" if i == 0 else f"x{n_in - 1}",
                      lambda i, j, w: [f"      a{j} = a{j} + {w};"], "      ")
    out += ["    }"]
    out += [f"    a{i} = a{i} / {float(N)!r};" for i in range(n_out)]
    out += [f"    y[{r * n_out + i}] = a{i}[{r}];" for i in range(n_out) for r in range(L)]
    out += ["  }", "}", ""]
    return "\n".join(out)


def compiler_flags() -> list[str]:
    """Flags for the kernel: optimise for this CPU, prefer 512-bit vectors on x86-64.

    ``-O1`` compiles the large straight-line body about 3x faster than ``-O2``
    and ran as fast (the vector arithmetic is explicit).
    """
    flags = ["-O1", "-march=native", "-fPIC", "-shared"]
    if platform.machine() in ("x86_64", "AMD64"):
        flags.append("-mprefer-vector-width=512")
    return flags


@dataclass(frozen=True)
class SimdKernel:
    """A compiled ``block`` routine and what is needed to call it on numpy arrays."""

    library: Any
    n_in: int
    n_out: int
    lanes: int

    @classmethod
    def compile(cls, f: ca.Function, compiler: str, lanes: int = LANES, *,
                tag: str = "") -> SimdKernel | None:
        """Generate, compile and load the kernel of ``f``; ``None`` (with a warning) on failure.

        The cache key is the SHA-256 of the C source, the compiler, its flags,
        the CPU and ``tag`` (the batch evaluator's ``"links=<n>"``, so kernels
        of different arms never share an entry even if their sources agreed).
        A cached kernel is loaded only when the cache folder and the file are
        this user's and writable by no one else, and the file's SHA-256 matches
        the digest stored beside it; a cached library without the ``block``
        routine is rebuilt (see :func:`_cache_dir`).
        """
        try:
            source = generate_c(f, lanes)
        except ValueError as exc:
            _log.warning("no SIMD kernel: %s", exc)
            return None
        return cls._from_source(source, (f.nnz_in(0), f.nnz_out(0)), compiler, lanes, tag)

    @classmethod
    def compile_node_loop(cls, node: ca.Function, table: NDArray[np.float64], compiler: str,
                          lanes: int = LANES, *, tag: str = "") -> SimdKernel | None:
        """Like :meth:`compile`, for the node-loop kernel of :func:`generate_node_loop_c`.

        ``X`` rows are ``(z, T)`` (``table.shape[2]`` entries), ``Y`` rows the
        mean of ``node``'s output over the nodes.
        """
        try:
            source = generate_node_loop_c(node, table, lanes)
        except ValueError as exc:
            _log.warning("no SIMD kernel: %s", exc)
            return None
        return cls._from_source(source, (int(np.shape(table)[2]), node.nnz_out(0)), compiler,
                                lanes, tag)

    @classmethod
    def _from_source(cls, source: str, sizes: tuple[int, int], compiler: str, lanes: int,
                     tag: str) -> SimdKernel | None:
        """Load the kernel of ``source`` from the cache or build it; ``sizes = (n_in, n_out)``."""
        flags = compiler_flags()
        text = "\0".join([*([tag] if tag else []), source, compiler, *flags, _cpu_id()])
        key = hashlib.sha256(text.encode()).hexdigest()[:32]
        folder = _cache_dir()
        cached = None if folder is None else folder / f"simd-{key}.so"
        lib = None if cached is None else _load_cached(cached)
        if lib is None:
            lib = _build(source, compiler, flags, cached)
        if lib is None:
            return None
        lib.block.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long]
        lib.block.restype = None
        return cls(library=lib, n_in=sizes[0], n_out=sizes[1], lanes=lanes)

    def run(self, X: NDArray[np.float64], Y: NDArray[np.float64], threads: int = 1) -> None:
        """Evaluate the rows of ``X`` (C-ordered ``(n, n_in)``) into ``Y`` (``(n, n_out)``).

        The rows are split between ``threads`` threads (the call releases
        the GIL); a last partial vector is padded with copies of its first row.
        """
        n, L = X.shape[0], self.lanes
        full = n - n % L
        block = self.library.block
        if full:
            per = -(-full // max(threads, 1) // L) * L
            parts = [(s, min(s + per, full)) for s in range(0, full, per)]

            def call(part: tuple[int, int]) -> None:
                s, e = part
                block(X[s:].ctypes.data, Y[s:].ctypes.data, e - s)

            if len(parts) == 1:
                call(parts[0])
            else:
                with ThreadPoolExecutor(len(parts)) as pool:
                    list(pool.map(call, parts))
        if full < n:
            xin = np.empty((L, X.shape[1]))
            xin[:] = X[full]
            xin[: n - full] = X[full:]
            res = np.empty((L, Y.shape[1]))
            block(xin.ctypes.data, res.ctypes.data, L)
            Y[full:] = res[: n - full]


def _cache_dir() -> Path | None:
    """Folder of compiled kernels, ``$ECD_OPT_CACHE_DIR`` or the user cache; ``None``: none.

    The folder is created private (``0700``) when missing. A folder that is
    not this user's, or that others may write to (or whose parent others may
    write to without the sticky bit, so that they could swap the folder), is
    not used: a warning is logged and kernels are compiled afresh.
    """
    env = os.environ.get(CACHE_ENV)
    if env:
        folder = Path(env)
    else:
        import platformdirs

        folder = Path(platformdirs.user_cache_dir("ecd-opt", appauthor=False)) / "kernels"
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.stat(folder)
        parent = os.stat(folder.parent)
    except OSError as exc:
        _log.info("kernel cache %s not usable (%s): kernels are not cached", folder, exc)
        return None
    problem = _unsafe(st, "folder")
    if problem is None and parent.st_mode & 0o022 and not parent.st_mode & stat.S_ISVTX \
            and parent.st_uid != os.geteuid():
        problem = f"its parent {folder.parent} can be written by others"
    if problem is not None:
        _log.warning("kernel cache %s is not used: %s; kernels are compiled afresh (point %s "
                     "at a folder only you can write)", folder, problem, CACHE_ENV)
        return None
    return folder


def _unsafe(st: os.stat_result, what: str) -> str | None:
    """Why a cache folder or file with this ``stat`` must not be trusted (``None``: it may)."""
    if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
        return f"the {what} belongs to another user (uid {st.st_uid})"
    if st.st_mode & 0o022:
        return f"the {what} can be written by others (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def _digest_path(cached: Path) -> Path:
    return cached.with_name(cached.name + ".sha256")


def _load_cached(cached: Path) -> Any:
    """The cached kernel ``cached`` if it may be trusted and works, else ``None``.

    Trusted: a regular file (not a link) and its digest file, both this
    user's and writable by no one else, the file's SHA-256 equal to the
    digest. Works: it loads and has the ``block`` routine.
    """
    digest_file = _digest_path(cached)
    try:
        st = os.lstat(cached)
    except FileNotFoundError:
        return None
    except OSError as exc:
        _log.info("cached SIMD kernel %s not readable (%s): rebuilding", cached, exc)
        return None
    try:
        dst = os.lstat(digest_file)
        want = digest_file.read_text(encoding="ascii").strip()
        data = cached.read_bytes()
    except (OSError, UnicodeDecodeError) as exc:
        _log.info("cached SIMD kernel %s has no readable digest (%s): rebuilding", cached, exc)
        return None
    problem = None
    for s, what in ((st, "file"), (dst, "digest file")):
        if not stat.S_ISREG(s.st_mode):
            problem = f"the {what} is not a regular file"
        problem = problem or _unsafe(s, what)
    if problem is None and hashlib.sha256(data).hexdigest() != want:
        problem = "its SHA-256 differs from the digest stored beside it"
    if problem is not None:
        _log.warning("cached SIMD kernel %s is not loaded: %s; rebuilding", cached, problem)
        return None
    try:
        lib = ctypes.CDLL(str(cached))
        lib.block  # noqa: B018 - the routine must be there
    except (OSError, AttributeError) as exc:  # a damaged entry: rebuild it
        _log.info("cached SIMD kernel %s not usable (%s): rebuilding", cached, exc)
        return None
    return lib


def _cpu_id() -> str:
    """Machine and CPU feature flags (``-march=native`` code is only valid on such a CPU)."""
    flags = ""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features")):
                flags = line
                break
    return f"{platform.machine()} {flags}"


def _build(source: str, compiler: str, flags: list[str], cached: Path | None) -> Any:
    """Compile ``source`` and load it; keep the library in the cache when there is one.

    The library is loaded from the private build folder (a fresh path, never
    one the process has loaded before); the cached copy and its digest are
    written atomically, the digest last. Any failure (no writable temporary
    folder, compiler error, load error, no ``block`` routine) logs a warning
    and returns ``None``: the caller falls back to CasADi.
    """
    tmp: Path | None = None
    try:
        tmp = Path(tempfile.mkdtemp(prefix="ecd_opt_simd_"))
        (tmp / "kernel.c").write_text(source)
        proc = subprocess.run([compiler, *flags, "-o", str(tmp / "kernel.so"),
                               str(tmp / "kernel.c"), "-lm"],
                              capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            _log.warning("SIMD kernel did not compile: %s",
                         (proc.stderr.strip().splitlines() or ["(no message)"])[-1])
            return None
        lib = ctypes.CDLL(str(tmp / "kernel.so"))
        lib.block  # noqa: B018 - the routine must be there
        if cached is not None:
            _store(tmp / "kernel.so", cached)
        return lib
    except (OSError, AttributeError) as exc:
        _log.warning("SIMD kernel could not be built or loaded: %s", exc)
        return None
    finally:  # the loaded library stays mapped after its file is removed
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _store(built: Path, cached: Path) -> None:
    """Copy ``built`` to ``cached`` with its digest (each atomically, private, digest last)."""
    data = built.read_bytes()
    try:  # atomic: a concurrent process sees the old entry or the whole new one
        for path, payload in ((cached, data),
                              (_digest_path(cached), hashlib.sha256(data).hexdigest().encode())):
            part = path.with_name(f".{path.name}.{os.getpid()}.part")
            fd = os.open(part, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
            with os.fdopen(fd, "wb") as fh:
                fh.write(payload)
            os.chmod(part, 0o700 if path == cached else 0o600)
            os.replace(part, path)
    except OSError as exc:
        _log.info("SIMD kernel not cached (%s)", exc)
