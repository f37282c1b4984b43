"""Writing a report all at once: a staging directory next to OUTDIR, renamed into place at the end.

:func:`staged_directory` creates the staging directory first (so an unwritable location fails
before any scenario runs), yields it, and on success moves the previous OUTDIR aside, renames
the staging directory to OUTDIR and deletes the previous one, with ``SIGINT`` held back during
the two renames.  On any exception (a ``KeyboardInterrupt`` included) the staging directory is
deleted and OUTDIR is left as it was.  Hence OUTDIR always holds one whole report: the previous
one or the new one, never figures of one run beside the page of another.

Only an OUTDIR that is new, empty or a previous report (``index.html``, ``metrics.json`` and
folders of PNG figures) is replaced; anything else in it is refused before anything runs.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from adaptctl.analysis.errors import ReportError
from adaptctl.report.records import INDEX_FILE, METRICS_FILE

__all__ = ["check_scenario_name", "staged_directory"]

_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


def check_scenario_name(name: object) -> str:
    """Refuse a scenario name that is not one safe path component (it names a folder).

    Examples
    --------
    >>> check_scenario_name("aircraft-mrac")
    'aircraft-mrac'
    >>> check_scenario_name("../x")
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.ReportError: scenario name '../x' is not usable as a folder name ...
    """
    if not isinstance(name, str) or not _SAFE_NAME.fullmatch(name) or ".." in name:
        raise ReportError(
            f"scenario name {str(name)[:60]!r} is not usable as a folder name of the report "
            "(letters, digits, '.', '_' and '-', starting with a letter or digit, no '..', at "
            "most 100 characters)")
    return name


def _foreign_entries(outdir: Path) -> list[str]:
    """What in ``outdir`` is not part of a report (relative paths, at most a few)."""
    foreign = []
    for entry in sorted(outdir.iterdir()):
        if entry.is_file() and not entry.is_symlink() and entry.name in (INDEX_FILE,
                                                                         METRICS_FILE):
            continue
        if entry.is_dir() and not entry.is_symlink():
            inner = [p for p in entry.iterdir()
                     if not (p.is_file() and not p.is_symlink() and p.suffix == ".png")]
            foreign += [f"{entry.name}/{p.name}" for p in inner]
        else:
            foreign.append(entry.name)
        if len(foreign) >= 5:
            break
    return foreign


def _mode_for(outdir: Path) -> int:
    if outdir.is_dir():
        return outdir.stat().st_mode & 0o7777
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


@contextmanager
def _sigint_held() -> Iterator[None]:
    """Hold ``SIGINT`` back (main thread only) so that a rename pair is not cut in half."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextmanager
def staged_directory(outdir: Path) -> Iterator[Path]:
    """Yield a fresh directory next to ``outdir``; on success it becomes ``outdir``.

    Parameters
    ----------
    outdir : Path
        The report directory (absolute or relative).

    Raises
    ------
    adaptctl.analysis.errors.ReportError
        If ``outdir`` exists and is not a directory, holds files that are not part of a
        report, or its parent directory is not writable (checked by creating the staging
        directory, before anything else happens).

    Examples
    --------
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = Path(tmp) / "report"
    ...     with staged_directory(out) as stage:
    ...         _ = (stage / "index.html").write_text("new")
    ...         exists_meanwhile = out.exists()
    ...     (exists_meanwhile, (out / "index.html").read_text(), sorted(os.listdir(tmp)))
    (False, 'new', ['report'])
    """
    outdir = Path(outdir).absolute()
    if outdir.exists() and not outdir.is_dir():
        raise ReportError(f"OUTDIR {outdir} exists and is not a directory")
    if outdir.is_dir():
        foreign = _foreign_entries(outdir)
        if foreign:
            raise ReportError(
                f"OUTDIR {outdir} holds files that are not part of a report "
                f"({', '.join(foreign)}); the report replaces OUTDIR as a whole, so choose a "
                "new or empty directory, or a previous report")
    parent = outdir.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.partial-", dir=parent))
    except OSError as err:
        raise ReportError(
            f"cannot write the report {outdir}: the directory {parent} is not writable "
            f"({err.strerror or err})") from None
    try:
        os.chmod(stage, _mode_for(outdir))
        yield stage
        with _sigint_held():
            previous = None
            if outdir.exists():
                previous = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.previous-",
                                                 dir=parent))
                os.replace(outdir, previous)      # an empty directory is replaced
            os.replace(stage, outdir)
            if previous is not None:          # still held: no stray copy if interrupted
                shutil.rmtree(previous, ignore_errors=True)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
