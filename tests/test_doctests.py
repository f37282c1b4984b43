"""Every docstring example of the library runs, each module imported once, by its installed name.

The library's folders (``blocks/``, ``mrac/``, ``plants/``, ``analysis/``) install as
``adaptctl.blocks`` and so on. Collecting their doctests by path would import each file a
second time under its folder's name (``blocks.deadzone`` beside ``adaptctl.blocks.deadzone``:
two class objects for every class). So the doctests are found here, by walking the installed
packages with :func:`pkgutil.walk_packages` and running :mod:`doctest` on each module, with
the option flags of ``[tool.pytest.ini_options] doctest_optionflags`` (``NUMBER`` is pytest's).
"""

from __future__ import annotations

import doctest
import importlib
import os
import pkgutil
import sys
import tomllib
from pathlib import Path

import pytest
from _pytest.doctest import _get_checker, _get_flag_lookup

import adaptctl

ROOT = Path(__file__).resolve().parents[1]
#: The installed packages; ``adaptctl.__path__`` alone does not reach the mapped folders.
PACKAGES = ("adaptctl", "adaptctl.blocks", "adaptctl.mrac", "adaptctl.plants",
            "adaptctl.analysis")
LIBRARY_FOLDERS = ("blocks", "mrac", "plants", "analysis")
LIBRARY_ROOTS = tuple(str(ROOT / top) + os.sep for top in ("adaptctl", *LIBRARY_FOLDERS))


def library_modules() -> list[str]:
    """The dotted name of every module of the installed packages."""
    names: set[str] = set()
    for package in PACKAGES:
        module = importlib.import_module(package)
        names.add(package)
        for info in pkgutil.walk_packages(module.__path__, package + "."):
            names.add(info.name)
    return sorted(names)


MODULES = library_modules()


def optionflags() -> int:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    lookup = _get_flag_lookup()
    flags = config["tool"]["pytest"]["ini_options"]["doctest_optionflags"]
    return sum(lookup[flag] for flag in flags)


def test_every_folder_is_walked():
    files = {str(Path(importlib.import_module(name).__file__).resolve()) for name in MODULES}
    on_disk = {str(p.resolve()) for top in ("adaptctl", *LIBRARY_FOLDERS)
               for p in (ROOT / top).rglob("*.py") if "__pycache__" not in p.parts}
    assert on_disk - files == set()


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name, tmp_path, monkeypatch):
    module = importlib.import_module(name)
    monkeypatch.chdir(tmp_path)          # an example that writes a file writes it here
    runner = doctest.DocTestRunner(checker=_get_checker(), optionflags=optionflags())
    finder = doctest.DocTestFinder(exclude_empty=True)
    out: list[str] = []
    for test in finder.find(module, name):
        runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)
    # an example importing a library folder by its path (``import blocks``) loads a second copy
    assert not set(LIBRARY_FOLDERS) & set(sys.modules), f"{name}: a folder imported by its path"



def test_no_module_is_loaded_twice():
    for name in MODULES:
        importlib.import_module(name)
    by_file: dict[str, list[str]] = {}
    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if path and os.path.realpath(path).startswith(LIBRARY_ROOTS):
            by_file.setdefault(os.path.realpath(path), []).append(name)
    twice = {path: names for path, names in by_file.items() if len(names) > 1}
    assert twice == {}
    assert not set(LIBRARY_FOLDERS) & set(sys.modules), "a library folder imported by its path"
    assert adaptctl.__file__ is not None
