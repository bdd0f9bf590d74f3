"""Every Python code block of the documentation runs (issue 22; the README's:
``tests/test_readme.py``).

Each page's ``python`` blocks run in order in one namespace, in a scratch
folder (the files they write stay there), with figures on Agg. Pages whose
blocks solve NLPs, sample millions or start clusters are marked slow.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

ROOT = Path(__file__).resolve().parent.parent
#: the documentation's pages (the README's blocks: tests/test_readme.py)
PAGES = sorted((ROOT / "docs").glob("*.md"))
#: pages whose blocks run in a second or two
QUICK = {"measured_data.md"}
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def python_blocks(path: Path) -> list[str]:
    """The ``python`` fenced blocks of a Markdown page, in order."""
    return BLOCK.findall(path.read_text(encoding="utf-8"))


def _params() -> list[object]:
    out = []
    for page in PAGES:
        if python_blocks(page):
            marks = () if page.name in QUICK else (pytest.mark.slow,)
            out.append(pytest.param(page, id=page.name, marks=marks))
    return out


def test_the_block_finder():
    page = "text\n```python\nx = 1\n```\n\n```bash\nls\n```\n```python\ny = x\n```\n"
    assert BLOCK.findall(page) == ["x = 1\n", "y = x\n"]
    assert {"tutorial.md", "measured_data.md"} <= {
        p.values[0].name for p in _params()}  # type: ignore[attr-defined]


@pytest.mark.parametrize("page", _params())
def test_code_blocks_run(page: Path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "__main__"}
    try:
        for k, code in enumerate(python_blocks(page)):
            exec(compile(code, f"{page.name} block {k + 1}", "exec"), namespace)
    finally:
        plt.close("all")
