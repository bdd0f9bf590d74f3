"""Every public name has a numpydoc docstring with Parameters / Returns sections.

Public names are those in ``ecd_opt.__all__`` and in the ``__all__`` of
each subpackage. A function (or a class's constructor, for a class that is
not a dataclass) with parameters needs ``Parameters``; a function that
returns something needs ``Returns`` (or ``Yields``); a class needs
``Attributes`` or ``Parameters`` describing its fields.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import pkgutil
import re

import pytest

import ecd_opt

SECTION = re.compile(r"^\s*(Parameters|Returns|Yields|Attributes|Raises)\s*\n\s*-{3,}\s*$",
                     re.MULTILINE)


def public_objects():
    seen = {}
    mods = [ecd_opt] + [importlib.import_module(f"ecd_opt.{m.name}")
                        for m in pkgutil.iter_modules(ecd_opt.__path__) if m.ispkg]
    for mod in mods:
        for name in getattr(mod, "__all__", ()):
            if name.startswith("__"):
                continue
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                seen.setdefault(f"{obj.__module__}.{obj.__qualname__}", obj)
    return sorted(seen.items())


def sections(obj) -> set[str]:
    return set(SECTION.findall(inspect.getdoc(obj) or ""))


def problems(obj) -> list[str]:
    doc = inspect.getdoc(obj)
    if not doc:
        return ["no docstring"]
    have = sections(obj)
    out = []
    if inspect.isclass(obj):
        if issubclass(obj, (enum.Enum, Warning, Exception)):
            return []
        if dataclasses.is_dataclass(obj):
            if [f for f in dataclasses.fields(obj) if f.init] and not have & {"Attributes",
                                                                               "Parameters"}:
                out.append("no Attributes section")
        return out
    sig = inspect.signature(obj)
    params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
    if params and "Parameters" not in have:
        out.append("no Parameters section")
    ret = sig.return_annotation
    if ret not in (None, "None", inspect.Signature.empty) and not have & {"Returns", "Yields"}:
        out.append("no Returns section")
    return out


def test_public_names_found():
    names = [n for n, _ in public_objects()]
    assert "ecd_opt.job.run_job" in names and len(names) > 20


@pytest.mark.parametrize("name, obj", public_objects(), ids=lambda x: x if isinstance(x, str)
                         else "")
def test_numpydoc_sections(name, obj):
    assert not problems(obj), f"{name}: {', '.join(problems(obj))}"
