"""No scenario chooses the simulation engine: the library does.

A scenario neither reads ``$ADAPTCTL_ENGINE`` (nor any environment variable) nor imports the
engine's internals (anything under ``adaptctl.analysis.simulation`` that ``adaptctl.analysis``
does not re-export); it passes ``engine=None`` and its run to
:func:`adaptctl.analysis.compile_system` or calls :func:`adaptctl.analysis.simulate`.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import adaptctl.analysis
from adaptctl.analysis import CompiledSystem, compile_system
from adaptctl.analysis.errors import EngineError

SCENARIOS = Path(__file__).resolve().parents[2] / "adaptctl" / "scenarios"
SOURCES = sorted(p for p in SCENARIOS.rglob("*.py") if "__pycache__" not in p.parts)
ENGINE_PACKAGE = "adaptctl.analysis.simulation"
#: text no scenario source may hold
FORBIDDEN_TEXT = ("ADAPTCTL_ENGINE", "os.environ", "getenv")


def engine_internals(path: Path) -> list[str]:
    """The imports and by-name module references of engine internals in ``path``."""
    public = set(adaptctl.analysis.__all__)
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names
                      if a.name == ENGINE_PACKAGE or a.name.startswith(ENGINE_PACKAGE + ".")]
            found += [a.name for a in node.names if a.name == "numba"]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if module == "os":
                found += [f"os.{a.name}" for a in node.names if a.name in ("environ", "getenv")]
            elif module.startswith(ENGINE_PACKAGE + ".") or module == "numba":
                found += [f"{module}.{a.name}" for a in node.names]
            elif module == ENGINE_PACKAGE:
                found += [f"{module}.{a.name}" for a in node.names if a.name not in public]
            elif module == "adaptctl.analysis":
                found += [f"{module}.{a.name}" for a in node.names if a.name == "simulation"]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and node.value.startswith(ENGINE_PACKAGE + "."):
            found.append(node.value)                # a module loaded by name
    return found


def test_the_scan_sees_every_scenario_module():
    names = {p.stem for p in SOURCES}
    assert {"robot_add", "robot_add_problem", "dae_add", "aircraft_mrac"} <= names


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_scenario_does_not_read_the_engine_from_the_environment(path):
    text = path.read_text()
    assert [t for t in FORBIDDEN_TEXT if t in text] == [], path.name


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_scenario_imports_no_engine_internals(path):
    assert engine_internals(path) == [], path.name


@pytest.mark.parametrize("source, found", [
    ("from adaptctl.analysis.simulation.numba_response import expected_evaluations",
     ["adaptctl.analysis.simulation.numba_response.expected_evaluations"]),
    ("import adaptctl.analysis.simulation.kernels", ["adaptctl.analysis.simulation.kernels"]),
    ("from adaptctl.analysis.simulation import budgeted_solver",
     ["adaptctl.analysis.simulation.budgeted_solver"]),
    ("from adaptctl.analysis import simulation", ["adaptctl.analysis.simulation"]),
    ("from os import environ", ["os.environ"]),
    ("importlib.import_module('adaptctl.analysis.simulation.engine')",
     ["adaptctl.analysis.simulation.engine"]),
    ("from adaptctl.analysis.simulation import simulate", []),
    ("from adaptctl.analysis import compile_system, simulate", []),
])
def test_the_scan_catches_engine_internals(tmp_path, source, found):
    path = tmp_path / "scenario.py"
    path.write_text(source + "\n")
    assert engine_internals(path) == found


def _loop():
    import control

    return control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y")


def test_compile_system_engine_none_is_the_simulate_default(monkeypatch):
    monkeypatch.delenv("ADAPTCTL_ENGINE", raising=False)
    assert type(compile_system(_loop(), engine=None)) is CompiledSystem
    monkeypatch.setenv("ADAPTCTL_ENGINE", "python")
    assert type(compile_system(_loop(), engine=None)) is CompiledSystem
    monkeypatch.setenv("ADAPTCTL_ENGINE", "warp-drive")
    with pytest.raises(EngineError, match="warp-drive"):
        compile_system(_loop(), engine=None)
    # an explicit engine wins over the environment; the old default stays "python"
    assert type(compile_system(_loop(), engine="compiled")) is CompiledSystem
    assert type(compile_system(_loop())) is CompiledSystem


def test_auto_weighs_the_run_it_is_given(monkeypatch):
    """``auto`` estimates the run's evaluations from ``timepts``/``solve_ivp_kwargs``, as
    :func:`adaptctl.analysis.simulate` does; without them the system counts as reused (long)."""
    from adaptctl.analysis.simulation import engine
    from adaptctl.analysis.simulation.numba_response import expected_evaluations

    seen = []

    def spy(sys, params, name, evaluations=None):
        seen.append((name, evaluations))
        return CompiledSystem(sys, params)

    monkeypatch.setattr(engine, "compile_with", spy)
    T = np.linspace(0.0, 10.0, 1001)
    rk4 = {"method": adaptctl.analysis.FixedStepRK4, "step": 0.001}
    monkeypatch.setenv("ADAPTCTL_ENGINE", "auto")
    compile_system(_loop(), engine=None, timepts=T, solve_ivp_kwargs={"rtol": 1e-6})
    compile_system(_loop(), engine=None, timepts=T, solve_ivp_kwargs=rk4)
    compile_system(_loop(), engine=None)
    compile_system(_loop(), engine="auto", evaluations=7.0, timepts=T)
    assert seen == [("auto", expected_evaluations(T, {"rtol": 1e-6}, False)),
                    ("auto", 40000.0), ("auto", None), ("auto", 7.0)]


def test_robot_add_leaves_the_engine_to_the_library(monkeypatch):
    from adaptctl.scenarios import robot_add_problem

    monkeypatch.setenv("ADAPTCTL_ENGINE", "warp-drive")
    prob = robot_add_problem.simulation_problem(t_final=0.1, design="plain")
    with pytest.raises(EngineError, match="warp-drive"):
        robot_add_problem.compiled_loop(prob)
    monkeypatch.setenv("ADAPTCTL_ENGINE", "python")
    assert type(robot_add_problem.compiled_loop(prob)) is CompiledSystem
