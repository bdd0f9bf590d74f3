"""The package's imports form a DAG that flows down the layers, lazy imports included.

Every ``import`` and ``from ... import`` statement of every ``ecd_opt`` module counts,
wherever it stands (module level, inside a function, under ``TYPE_CHECKING``), read from
the source with :mod:`ast`; an import of a package counts as an import of its
``__init__``. Reference: Tarjan's strongly connected components of that graph (a
circle is a component of more than one module).
"""

from __future__ import annotations

import ast
import sys
from collections import defaultdict
from pathlib import Path

import ecd_opt

ROOT = Path(ecd_opt.__file__).parent

#: the plotting package draws arrays and rows: it may import only these foundation modules
PLOTTING_MAY_IMPORT = {"ecd_opt._io", "ecd_opt.errors", "ecd_opt._validate"}
#: the settings dataclasses import nothing computational (CasADi, the model, the analyses);
#: `_repr` only formats their reprs
CONFIG_MAY_IMPORT = {"ecd_opt.errors", "ecd_opt._validate", "ecd_opt.params", "ecd_opt.task",
                     "ecd_opt._io", "ecd_opt._repr", "ecd_opt.urdf"}
#: the URDF reader (which config may import) imports only these foundation modules
URDF_MAY_IMPORT = {"ecd_opt.errors", "ecd_opt._validate", "ecd_opt.params"}


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = list(p.relative_to(ROOT.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)
    return out


def import_graph() -> dict[str, set[str]]:
    """``module -> modules of the package it imports`` (every import statement)."""
    mods = _modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for name, (path, is_pkg) in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".") if is_pkg else name.split(".")[:-1]
                    base = base[:len(base) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod
                           for a in node.names]
            for t in targets:
                while t not in mods and "." in t:
                    t = t.rsplit(".", 1)[0]
                if t in mods and t != name:
                    graph[name].add(t)
        graph.setdefault(name, set())
    return dict(graph)


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layers(graph: dict[str, set[str]]) -> dict[str, int]:
    """Each module's layer: 0 for one that imports no module of the package, else one
    more than the highest layer it imports (defined because the graph has no circle)."""
    memo: dict[str, int] = {}

    def layer(v: str) -> int:
        if v not in memo:
            memo[v] = 1 + max((layer(w) for w in graph[v]), default=-1)
        return memo[v]

    return {v: layer(v) for v in graph}


def test_the_finder_sees_lazy_and_type_checking_imports():
    """The reference itself: a circle through a lazy import is one."""
    g = import_graph()
    assert "ecd_opt.efficiency.problem" in g["ecd_opt.efficiency.pair"]
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circles():
    assert circles(import_graph()) == []


def test_plotting_imports_no_analysis():
    g = import_graph()
    for mod, deps in g.items():
        if mod.startswith("ecd_opt.plotting"):
            bad = {d for d in deps if not d.startswith("ecd_opt.plotting")} - PLOTTING_MAY_IMPORT
            assert not bad, f"{mod} imports {sorted(bad)}"


def test_config_imports_nothing_computational():
    g = import_graph()
    for mod, deps in g.items():
        if mod.startswith("ecd_opt.config"):
            bad = {d for d in deps if not d.startswith("ecd_opt.config")} - CONFIG_MAY_IMPORT
            assert not bad, f"{mod} imports {sorted(bad)}"


def test_urdf_reader_imports_nothing_computational():
    assert import_graph()["ecd_opt.urdf"] <= URDF_MAY_IMPORT


def test_imports_flow_down_the_layers():
    """Foundation -> analyses -> job -> reports -> CLI: each layer above the one it uses."""
    lay = layers(import_graph())
    order = ["ecd_opt.model", "ecd_opt.efficiency.problem", "ecd_opt.efficiency.pair",
             "ecd_opt.job", "ecd_opt.reports", "ecd_opt.cli.main"]
    assert [lay[m] for m in order] == sorted(lay[m] for m in order)
    assert len(set(lay[m] for m in order)) == len(order)
    for analysis in ("ecd_opt.gamma", "ecd_opt.witness", "ecd_opt.variation.jacobi",
                     "ecd_opt.classify.pipeline", "ecd_opt.efficiency.problem"):
        assert lay[analysis] < lay["ecd_opt.job"]
