"""The documentation builds with ``-W`` (the gallery included) and works offline (issue 22).

Built from copies of ``docs/`` and ``examples/`` (the gallery writes its pages
into the source tree), with the ``docs`` extra; skipped without it. No page
may fetch a script, a stylesheet or a font from the network (MathJax is served
from ``_static/``, the player of ``cycle.html`` has its icons inline).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_own_motion import remote_references

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def html(tmp_path_factory) -> Path:
    pytest.importorskip("sphinx_gallery")
    pytest.importorskip("myst_parser")
    src = tmp_path_factory.mktemp("docs-src")
    shutil.copytree(ROOT / "docs", src / "docs",
                    ignore=shutil.ignore_patterns("_build", "auto_examples",
                                                  "sg_execution_times.rst"))
    shutil.copytree(ROOT / "examples", src / "examples",
                    ignore=shutil.ignore_patterns("ecd-examples", "__pycache__"))
    out = src / "html"
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "-m", "sphinx", "-q", "-W", "-b", "html",
                        str(src / "docs"), str(out)], capture_output=True, text=True,
                       env=env, timeout=900, check=False)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    return out


@pytest.mark.slow
def test_gallery_builds_with_its_figures(html):
    gallery = html / "auto_examples"
    pages = {p.stem for p in gallery.glob("*.html")}
    examples = {p.stem for p in (ROOT / "examples").glob("*.py")}
    assert examples <= pages, examples - pages
    images = list((html / "_images").glob("sphx_glr_*.png"))
    for shown in ("evaluate_own_motion", "measured_samples"):  # run at build: with figures
        assert any(p.name.startswith(f"sphx_glr_{shown}_") for p in images), shown
    for page in ("tutorial", "measured_data"):
        assert (html / f"{page}.html").exists()


@pytest.mark.slow
def test_pages_fetch_nothing_from_the_network(html):
    bad = {}
    for p in html.rglob("*"):
        if p.suffix in (".html", ".css") and p.is_file():
            found = remote_references(p.read_text(encoding="utf-8", errors="replace"))
            if found:
                bad[str(p.relative_to(html))] = found[:2]
    assert not bad, bad
    math_pages = [p for p in html.glob("*.html") if "mathjax" in p.read_text()]
    assert math_pages  # theory.html renders its math with the bundled MathJax
    assert (html / "_static" / "mathjax" / "tex-chtml.js").exists()
