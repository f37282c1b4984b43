"""Fixtures of the application tests: headless Chromium for the browser tests."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest


def _dump_dom(harness: Path, profile: Path, virtual_time_ms: int) -> str:
    """Open ``harness`` (a file in the site) in headless Chromium and return ``--dump-dom``.

    The flags keep Chromium off the network (no background requests, no component updates)
    and let the page read sibling files; ``virtual_time_ms`` bounds the page's own time.  The
    harness file is removed afterwards.
    """
    cmd = [
        shutil.which("chromium"), "--headless", "--no-sandbox", "--disable-gpu",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run", f"--user-data-dir={profile}",
        "--allow-file-access-from-files", f"--virtual-time-budget={virtual_time_ms}",
        "--dump-dom", harness.as_uri(),
    ]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    finally:
        harness.unlink()
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


@pytest.fixture
def dump_dom():
    """The function :func:`_dump_dom`: run a harness page in headless Chromium."""
    return _dump_dom
