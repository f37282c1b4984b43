"""One distribution, one top-level package: ``adaptctl``, its library folders mapped beneath it.

The repository keeps the folders ``blocks/``, ``mrac/``, ``plants/`` and ``analysis/`` at the top
level; ``pyproject.toml`` installs them as ``adaptctl.blocks`` and so on.  These tests hold the
package list to the folders, build the wheel and look inside it, and check that ``import
adaptctl`` is light and offers the main entry points.
"""

from __future__ import annotations

import importlib.metadata
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import adaptctl

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _folder_packages() -> set[str]:
    """Every package of the repository by installed name, from the folders' ``__init__.py``."""
    found = set()
    for package, folder in CONFIG["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            parts = init.parent.relative_to(ROOT / folder).parts
            if package == "adaptctl" and parts and f"adaptctl.{parts[0]}" in CONFIG["package-dir"]:
                continue
            found.add(".".join([package, *parts]))
    return found


def test_package_list_matches_the_folders():
    assert set(CONFIG["packages"]) == _folder_packages()
    assert set(CONFIG["package-dir"]) == {"adaptctl", "adaptctl.blocks", "adaptctl.mrac",
                                          "adaptctl.plants", "adaptctl.analysis"}


def test_the_wheel_holds_one_top_level_package(tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    for top in ("pyproject.toml", "README.md", *CONFIG["package-dir"].values()):
        copy = shutil.copytree if (ROOT / top).is_dir() else shutil.copy
        copy(ROOT / top, source / top, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                          if (ROOT / top).is_dir() else {}))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                    str(tmp_path / "dist"), str(source)], check=True, capture_output=True)
    [wheel] = (tmp_path / "dist").glob("adaptctl-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {name.split("/")[0] for name in names}
    assert tops == {"adaptctl", f"adaptctl-{adaptctl.__version__}.dist-info"}
    for path in ("adaptctl/blocks/__init__.py", "adaptctl/mrac/design.py",
                 "adaptctl/plants/five_bar/__init__.py", "adaptctl/analysis/interactor.py",
                 "adaptctl/cli.py"):
        assert path in names
    top_level = zipfile.ZipFile(wheel).read(
        f"adaptctl-{adaptctl.__version__}.dist-info/top_level.txt").decode().split()
    assert top_level == ["adaptctl"]


def test_version_is_the_installed_one():
    assert adaptctl.__version__ == importlib.metadata.version("adaptctl")


def test_import_adaptctl_is_light_and_lazy():
    code = ("import sys, adaptctl; heavy = sorted(m for m in ('sympy', 'cvxpy', 'control', "
            "'numba') if m in sys.modules); print(heavy);"
            "f = adaptctl.design_mrac; print(f.__module__, 'sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout.split("\n")
    assert out[0] == "[]"
    assert out[1].startswith("adaptctl.mrac.design")


def test_entry_points_are_the_library_objects():
    from adaptctl import analysis, mrac, plants

    assert adaptctl.design_mrac is mrac.design_mrac
    assert adaptctl.design_add is mrac.design_add
    assert adaptctl.simulate is analysis.simulate
    assert adaptctl.interactor is analysis.interactor
    assert adaptctl.aircraft_lateral is plants.aircraft_lateral
    assert set(adaptctl.__all__) <= set(dir(adaptctl))
    for name in adaptctl.__all__:
        assert getattr(adaptctl, name) is not None


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_entry_point"):
        adaptctl.no_such_entry_point  # noqa: B018
