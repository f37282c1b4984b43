"""Differential index of semi-explicit DAEs: textbook systems and linear property tests."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.dae import SemiExplicitDAE, cartesian_pendulum, differential_index

x1, x2, x3, z, u = sp.symbols("x1 x2 x3 z u")


def test_ode_has_index_zero():
    assert differential_index(SemiExplicitDAE([x1], [], [-x1 + u], [], u=[u])) == 0


def test_index_one():
    dae = SemiExplicitDAE([x1, x2], [z], [-x1 + x2 * z, -x2 + u], [z - sp.sin(x1) - 2], u=[u])
    assert differential_index(dae) == 1


def test_index_two():
    # 0 = x1 - sin(x2): one differentiation gives -x1 + x2 + z - cos(x2)(-x2 + u) = 0, which
    # determines z; one more gives z'.
    dae = SemiExplicitDAE([x1, x2], [z], [-x1 + x2 + z, -x2 + u], [x1 - sp.sin(x2)], u=[u])
    assert differential_index(dae) == 2


def test_index_three_with_input_in_constraint():
    # x1'' = z with x1 = u(t): z = u'' after two differentiations (u treated as given).
    dae = SemiExplicitDAE([x1, x2], [z], [x2, z], [x1 - u], u=[u])
    assert differential_index(dae) == 3


def test_cartesian_pendulum_index_three():
    assert differential_index(cartesian_pendulum()) == 3
    assert differential_index(cartesian_pendulum(actuated=False, damping=False,
                                                 disturbance=False)) == 3


def test_two_constraint_rows_mixed_index():
    # row 0 index 1 in z1, row 1 a position constraint on a double integrator in z2
    z1, z2 = sp.symbols("z1 z2")
    dae = SemiExplicitDAE([x1, x2, x3], [z1, z2], [x2, z2 + z1, -x3 + z1],
                          [z1 - x3, x1 - 1], u=[])
    assert differential_index(dae) == 3


def test_undetermined_algebraic_variable_is_rejected():
    z1, z2 = sp.symbols("z1 z2")
    dae = SemiExplicitDAE([x1], [z1, z2], [z1 + z2], [z1 + z2 - x1])
    with pytest.raises(ValueError, match="not determined"):
        differential_index(dae)


def test_algebraic_variables_without_equations_rejected():
    with pytest.raises(ValueError, match="no algebraic equations"):
        differential_index(SemiExplicitDAE([x1], [z], [z], []))


def test_rank_drop_at_point_is_reported():
    # the z-Jacobian -2(px^2 + py^2) of the pendulum vanishes at the origin
    dae = cartesian_pendulum()
    with pytest.raises(ValueError, match=r"px=0.*py=0"):
        differential_index(dae, point=[0.0, 0.0, 0.0, 0.0])


def _linear_dae(A, P, C, H):
    n, nz = P.shape
    xs = sp.symbols(f"x0:{n}")
    zs = sp.symbols(f"z0:{nz}")
    X, Z = sp.Matrix(xs), sp.Matrix(zs)
    xdot = sp.Matrix(A) * X + sp.Matrix(P) * Z
    con = sp.Matrix(C) * X + sp.Matrix(H) * Z
    return SemiExplicitDAE(xs, zs, list(xdot), list(con))


ints = st.integers(min_value=-3, max_value=3)


@settings(max_examples=25, deadline=None)
@given(st.lists(ints, min_size=16, max_size=16), st.lists(ints, min_size=4, max_size=4),
       st.lists(ints, min_size=4, max_size=4), st.integers(min_value=0, max_value=3))
def test_linear_index_matches_markov_structure(a, p, c, h):
    """ẋ = A x + p z, 0 = c x + h z: index 1 if h != 0, else k + 2 with k the first power
    where c A^k p != 0 (a scalar ''relative degree'' of the algebraic equation)."""
    A = np.array(a, dtype=float).reshape(4, 4)
    P = np.array(p, dtype=float).reshape(4, 1)
    C = np.array(c, dtype=float).reshape(1, 4)
    H = np.array([[float(h)]])
    markov = [float((C @ np.linalg.matrix_power(A, k) @ P)[0, 0]) for k in range(4)]
    dae = _linear_dae(A.astype(int), P.astype(int), C.astype(int), H.astype(int))
    if h != 0:
        assert differential_index(dae) == 1
    elif any(markov):
        k = next(i for i, mk in enumerate(markov) if mk != 0)
        assert differential_index(dae) == k + 2
    else:
        with pytest.raises(ValueError):
            differential_index(dae)
