"""The packed parameters of the output-tracking kernel follow one declaration: every slot and
header constant the compiled code reads is the position its name has in the layout."""

import importlib

import numpy as np
import pytest

from adaptctl.analysis import interactor
from adaptctl.analysis.errors import KernelError
from adaptctl.analysis.simulation.kernels import ParamLayout
from adaptctl.analysis.simulation.numba_params import offset
from adaptctl.mrac import ldu_adaptive_controller
from adaptctl.plants import aircraft_lateral

KERNELS = importlib.import_module("adaptctl.mrac.kernels")


def test_slot_and_header_constants_are_the_declared_positions():
    layout = KERNELS._LAYOUT
    for name in layout.names:
        assert getattr(KERNELS, "_" + name.upper()) == layout.slot(name), name
    for i, name in enumerate(KERNELS._HEADER):
        assert getattr(KERNELS, "_" + name) == i, name


def test_packed_slots_hold_the_named_arrays():
    P = aircraft_lateral(outputs=("psi", "phi"))
    ctrl = ldu_adaptive_controller(interactor(P, a=0.5), P.nstates, [-1.0, 1.0])
    p = KERNELS.output_tracking_kernel(ctrl.law).params
    signs = np.asarray(ctrl.law.signs, dtype=float)
    start = offset(p, KERNELS._SIGNS)
    np.testing.assert_array_equal(p[start:start + signs.size], signs)
    assert int(p[0]) == len(KERNELS._LAYOUT.names) + 2 * len(KERNELS._LAYOUT.sparse)


def test_a_layout_refuses_missing_unknown_and_duplicate_names():
    layout = ParamLayout(("a", "b"))
    with pytest.raises(KernelError, match=r"missing \['b'\], unknown \['c'\]"):
        layout.pack(a=1.0, c=2.0)
    with pytest.raises(KernelError, match="distinct names"):
        ParamLayout(("a", "a"))
