"""Sphinx extension: the config reference, generated from the code.

``.. ecd-optional-toctree::`` is a ``toctree`` that skips entries whose
page does not exist (yet). ``.. ecd-config-reference::`` renders one table per TOML table of
:class:`ecd_opt.config.core.Config`: every key with its type, its default
(read from the dataclass) and its description (read from the settings
class's numpydoc ``Attributes`` or ``Parameters`` section). Nothing is
retyped, so the page cannot drift from the code.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive
from docutils.statemachine import StringList
from numpydoc.docscrape import NumpyDocString
from sphinx.directives.other import TocTree


def _descriptions(cls: type) -> dict[str, str]:
    doc = NumpyDocString(inspect.getdoc(cls) or "")
    out: dict[str, str] = {}
    for section in ("Attributes", "Parameters"):
        for p in doc[section]:
            text = " ".join(p.desc).strip()
            for name in p.name.split(","):
                out.setdefault(name.strip(), text)
    return out


def _default(f: dataclasses.Field[Any]) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "(required)"
    if value is None:
        return "absent"
    if isinstance(value, tuple):
        value = list(value)
    if isinstance(value, float):
        return f"``{value:.6g}``"
    return f"``{value!r}``"


def _summary(cls: type) -> str:
    doc = inspect.getdoc(cls) or ""
    return doc.split("\n\n")[0].replace("\n", " ")


def reference_lines() -> list[str]:
    """The reST of the whole reference."""
    from ecd_opt.config.core import Config

    lines: list[str] = []
    for table in dataclasses.fields(Config):
        cls = type(table.default_factory())  # type: ignore[misc]
        desc = _descriptions(cls)
        title = f"``[{table.name}]``"
        lines += [title, "-" * len(title), "",
                  f"{_summary(cls)} (class :class:`{cls.__module__}.{cls.__qualname__}`)", "",
                  ".. list-table::", "   :header-rows: 1", "   :widths: 18 18 22 42", "",
                  "   * - key", "     - type", "     - default", "     - meaning"]
        for f in dataclasses.fields(cls):
            if not f.init or f.name.startswith("_"):
                continue
            typ = str(f.type).replace("|", "or")
            text = desc.get(f.name, "").replace("\n", " ") or "(see the class docstring)"
            lines += [f"   * - ``{f.name}``", f"     - ``{typ}``", f"     - {_default(f)}",
                      f"     - {text}"]
        lines.append("")
    return lines


class ConfigReference(Directive):
    """``.. ecd-config-reference::`` (no arguments)."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        container = nodes.section()
        container.document = self.state.document
        self.state.nested_parse(StringList(reference_lines(), source="config-reference"),
                                self.content_offset, container, match_titles=True)
        return list(container.children)


class OptionalTocTree(TocTree):
    """``toctree`` that lists only the entries that exist (a page still being written)."""

    def run(self) -> list[nodes.Node]:
        found = self.state.document.settings.env.found_docs
        self.content = StringList([e for e in self.content if e.strip() in found])
        return super().run()


def setup(app: Any) -> dict[str, Any]:
    """Register the directives."""
    app.add_directive("ecd-config-reference", ConfigReference)
    app.add_directive("ecd-optional-toctree", OptionalTocTree)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
