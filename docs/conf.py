"""Sphinx configuration of the ecd_opt documentation (``sphinx-build -W -b html docs OUT``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))
os.environ.setdefault("MPLBACKEND", "Agg")

import ecd_opt  # noqa: E402

project = "ecd_opt"
author = "ecd_opt developers"
release = version = ecd_opt.__version__
copyright = "ecd_opt developers"  # noqa: A001

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax from _static/: the pages work offline
    "sphinx_gallery.gen_gallery",
    "numpydoc",
    "config_reference",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

autosummary_generate = False
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

#: the examples run when the docs are built (a few seconds each); the others are shown as code
GALLERY_RUN = ("evaluate_own_motion", "measured_samples", "model_and_energies")
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",  # generated (ignored by git)
    "filename_pattern": "/(" + "|".join(GALLERY_RUN) + r")\.py$",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "abort_on_example_error": True,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "capture_repr": (),
    "min_reported_time": 1.0,
    "show_signature": False,
    "show_memory": False,
    "remove_config_comments": True,
    "write_computation_times": False,  # its page loads tables from a CDN
}

html_theme = "furo"
html_title = f"ecd_opt {release}"
html_static_path = ["_static"]
