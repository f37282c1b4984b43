"""One error hierarchy: every library exception is defined in adaptctl.analysis.errors, and each
condition raises its own class."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from adaptctl.analysis import errors
from adaptctl.analysis.errors import (
    AdaptctlError,
    CertificateError,
    NonMinimumPhaseError,
    SimulationDivergedError,
    UnsafeExpressionError,
    ZeroMinorError,
)

ROOT = Path(__file__).resolve().parents[2]


def test_every_bad_input_error_is_an_adaptctl_error():
    classes = [getattr(errors, name) for name in errors.__all__]
    assert all(inspect.isclass(c) and issubclass(c, Exception) for c in classes)
    for cls in classes:
        if cls is SimulationDivergedError:
            assert issubclass(cls, RuntimeError) and not issubclass(cls, ValueError)
        else:
            assert issubclass(cls, AdaptctlError), cls
    assert issubclass(AdaptctlError, ValueError)


def exception_classes_outside_errors() -> list[str]:
    """Exception classes (a ``*Error`` or ``*Exception`` base) defined outside analysis/errors."""
    found = []
    for top in ("analysis", "blocks", "plants", "mrac", "adaptctl"):
        for path in sorted((ROOT / top).rglob("*.py")):
            if path == ROOT / "analysis" / "errors.py":
                continue
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ClassDef):
                    bases = [ast.unparse(b).rsplit(".", 1)[-1] for b in node.bases]
                    if any(b.endswith(("Error", "Exception")) for b in bases):
                        found.append(f"{path.relative_to(ROOT)}:{node.name}")
    return found


def test_exceptions_are_defined_in_one_module():
    # the command line's usage error is the application's own, and derives from AdaptctlError
    assert exception_classes_outside_errors() == ["adaptctl/cli.py:CLIError"]


def test_zero_leading_minor():
    from adaptctl.mrac import ldu

    with pytest.raises(ZeroMinorError, match="Delta_1"):
        ldu(np.array([[0.0, 1.0], [1.0, 0.0]]))


def test_non_minimum_phase_plant():
    from adaptctl.mrac import output_tracking_gains
    from adaptctl.plants import aircraft_lateral

    with pytest.raises(NonMinimumPhaseError, match="not minimum phase"):
        output_tracking_gains(aircraft_lateral(outputs=("p", "r")))


def test_unsafe_expression():
    from adaptctl.analysis.dae import parse_expression

    with pytest.raises(UnsafeExpressionError, match="operator '.'"):
        parse_expression("a.__class__", {"a": sp.Symbol("a")})


def test_uncertifiable_matrix():
    from adaptctl.analysis import lyapunov_certificate

    with pytest.raises(CertificateError, match="not Hurwitz"):
        lyapunov_certificate(np.array([[1.0, 0.0], [0.0, -1.0]]))
