"""Sphinx-gallery hooks: each example writes its figures into a fresh directory of its own.

The examples save their figures (PNG files) into ``ADAPTCTL_EXAMPLE_OUTDIR``, whether they draw
with :mod:`matplotlib.pyplot` or with a bare :class:`matplotlib.figure.Figure`.  Before each
example :func:`fresh_outdir` points that variable at a new temporary directory; after each code
block :func:`outdir_scraper` moves the PNG files that appeared there into the gallery's image
paths, so the gallery shows exactly the figures a user running the script gets, and no example
writes outside a temporary directory or the gallery's output.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from sphinx_gallery.scrapers import _reset_matplotlib, figure_rst

_ROOT = Path(tempfile.gettempdir())
_state: dict[str, object] = {"outdir": None, "seen": set()}


def fresh_outdir(gallery_conf, fname):
    """``reset_modules`` hook: a new, empty figure directory and fresh matplotlib state."""
    _reset_matplotlib(gallery_conf, fname)
    previous = _state["outdir"]
    if previous is not None:
        shutil.rmtree(previous, ignore_errors=True)
    outdir = Path(tempfile.mkdtemp(prefix="adaptctl-gallery-", dir=_ROOT))
    os.environ["ADAPTCTL_EXAMPLE_OUTDIR"] = str(outdir)
    os.environ.pop("ADAPTCTL_EXAMPLE_SHORT", None)
    _state["outdir"], _state["seen"] = outdir, set()


def outdir_scraper(block, block_vars, gallery_conf):
    """Image scraper: the PNG files the code block wrote into ``ADAPTCTL_EXAMPLE_OUTDIR``."""
    outdir = _state["outdir"]
    if outdir is None:
        return ""
    seen = _state["seen"]
    new = sorted(p for p in Path(outdir).glob("*.png") if p.name not in seen)
    images = []
    for source, target in zip(new, block_vars["image_path_iterator"], strict=False):
        seen.add(source.name)
        shutil.copyfile(source, target)
        images.append(target)
    return figure_rst(images, gallery_conf["src_dir"])
