"""Sphinx configuration of the adaptctl documentation.

The API reference is generated from each documented namespace's ``__all__`` (see
``_ext/api_pages.py``), so a name added to a package's ``__all__`` gets its page without an
edit here; the CLI reference comes from :func:`adaptctl.cli.build_parser`; the gallery runs
``examples/*.py``.  Nothing is fetched from the network: MathJax is served from ``_static``.
"""

from __future__ import annotations

import importlib
import os
import sys
from importlib.metadata import version as _installed_version
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path[:0] = [str(ROOT), str(DOCS / "_ext")]
os.environ.setdefault("MPLBACKEND", "Agg")

project = "adaptctl"
author = "the adaptctl developers"
copyright = "the adaptctl developers, BSD-3-Clause"
release = version = _installed_version("adaptctl")

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
    "sphinx-mathjax-offline",  # MathJax 3 copied into _static/mathjax: no CDN
    "api_pages",  # references to re-exported names (analysis.simulate) resolve
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "gallery/*.ipynb", "gallery/*.py", "gallery/*.zip"]
html_theme = "furo"
html_title = f"adaptctl {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

autosummary_generate = True
autosummary_ignore_module_all = False
autodoc_default_options = {"members": False}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    "filename_pattern": r".*\.py$",  # execute every example
    "image_scrapers": ("gallery_hooks.outdir_scraper",),
    "reset_modules": ("gallery_hooks.fresh_outdir",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "min_reported_time": 0,
    "write_computation_times": False,  # its page loads scripts from a CDN; times go to the log
}

importlib.import_module("api_pages").write_api_pages(DOCS / "api")
