"""Algorithm 1 (generalized characteristic number) against independent derivations."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.dae import (
    SemiExplicitDAE,
    cartesian_pendulum,
    characteristic_number,
    regularize,
)
from adaptctl.analysis.errors import DAEAssumptionError, InfiniteCharacteristicNumber

x1, x2, x3, z, u, th, w = sp.symbols("x1 x2 x3 z u th w")


def test_chain_with_input_in_constraint():
    # x1' = x2 + th sin x1, x2' = x3 + z + w cos x1, constraint z - x2 + u = 0 (E = [1, 1])
    dae = SemiExplicitDAE([x1, x2, x3], [z],
                          [x2 + th * sp.sin(x1), x3 + z + w * sp.cos(x1), -x3 + u + x1 * z],
                          [z - x2 + u], u=[u], theta=[th], w=[w])
    cn = characteristic_number(dae, x1)
    assert cn.number == 2
    assert cn.functions == [x1, x2]
    assert cn.theta_coeffs[0] == sp.Matrix([[sp.sin(x1)]])
    assert cn.w_coeffs[0] == sp.Matrix([[0]])
    assert cn.last_row == sp.Matrix([[0, 1]])
    # x3' = -x3 + u + x1 z: the row [1, x1] is not a multiple of E = [1, 1]
    assert characteristic_number(dae, x3).number == 1
    # when (u, z) enter only as u + z, the constraint eliminates them: x2' = x2 on solutions,
    # so x2 never sees the unknowns (infinite number) while x1 + x3 does at once
    dae2 = SemiExplicitDAE([x1, x2, x3], [z], [x2, u + z, u], [z - x2 + u], u=[u])
    with pytest.raises(InfiniteCharacteristicNumber):
        characteristic_number(dae2, x2)
    cn2 = characteristic_number(dae2, x1 + x3)
    assert cn2.number == 1 and cn2.last_row == sp.Matrix([[1, 0]])
    cn3 = characteristic_number(dae2.with_outputs([]), x1 - x3)
    assert cn3.number == 1 and cn3.last_row == sp.Matrix([[-1, 0]])


@pytest.mark.parametrize(("which", "rho"), [("px", 2), ("mixed", 2), ("momentum", 1)])
def test_pendulum_identity_along_states(which, rho):
    """d/dt lam_k = lam_(k+1) + phi_k th + psi_k w, checked with the true rod force."""
    dae = cartesian_pendulum()
    reg = regularize(dae)
    R = reg.regular
    px, py, vx, vy = dae.x
    u, th, w = dae.u[0], dae.theta[0], dae.w[0]
    lam_fn = sp.lambdify((px, py, vx, vy, u, th, w),
                         (vx**2 + vy**2 - 9.81 * py - th * (px * vx + py * vy) + w * px)
                         / (px**2 + py**2))
    lam0 = {"px": px, "mixed": py + px * vx + py * vy, "momentum": px * vy - py * vx}[which]
    cn = characteristic_number(R, lam0)
    assert cn.number == rho
    if which == "mixed":  # the derivative of px vx + py vy is eliminated with c = 1/2
        assert cn.multipliers[0] == sp.Matrix([[sp.Rational(1, 2)]])
    rng = np.random.default_rng(1)
    for _ in range(5):
        ang, om = rng.uniform(-1, 1, 2)
        state = np.array([np.sin(ang), -np.cos(ang), om * np.cos(ang), om * np.sin(ang)])
        uu, tt, ww = rng.uniform(-1, 1, 3)
        lam_val = lam_fn(*state, uu, tt, ww)
        subs = dict(zip(dae.x, state, strict=True)) | {u: uu, th: tt, w: ww}
        xdot = np.array([float(e.subs(subs | {dae.z[0]: lam_val})) for e in dae.xdot])
        for k in range(cn.number - 1):
            grad = np.array([float(sp.diff(cn.functions[k], s).subs(subs)) for s in dae.x])
            rhs = float((cn.functions[k + 1] + (cn.theta_coeffs[k] * sp.Matrix([th]))[0]
                         + (cn.w_coeffs[k] * sp.Matrix([w]))[0]).subs(subs))
            assert grad @ xdot == pytest.approx(rhs, abs=1e-9)
        # last step: the derivative involves the unknowns through last_row
        grad = np.array([float(sp.diff(cn.functions[-1], s).subs(subs)) for s in dae.x])
        last = float(cn.last_equation(R).subs(subs | {dae.z[0]: lam_val}))
        assert grad @ xdot == pytest.approx(last, abs=1e-9)


def test_assumption_one_on_input_function():
    dae = cartesian_pendulum()
    with pytest.raises(DAEAssumptionError, match="th"):
        characteristic_number(dae, dae.x[0] + dae.theta[0])


def test_function_of_algebraic_variable_rejected():
    dae = cartesian_pendulum()
    with pytest.raises(ValueError, match="function of x only"):
        characteristic_number(dae, dae.z[0])


def test_infinite_characteristic_number():
    dae = SemiExplicitDAE([x1, x2], [], [x2, -x1], [], u=[u])
    with pytest.raises(InfiniteCharacteristicNumber, match="infinite"):
        characteristic_number(dae, x1)


ints = st.integers(min_value=-2, max_value=2)


@settings(max_examples=25, deadline=None)
@given(st.lists(ints, min_size=9, max_size=9), st.lists(ints, min_size=3, max_size=3),
       st.lists(ints, min_size=3, max_size=3))
def test_linear_ode_relative_degree(a, b, c):
    """Without constraint the number is the relative degree: first k with C A^(k-1) B != 0."""
    A = np.array(a).reshape(3, 3)
    B = np.array(b).reshape(3, 1)
    C = np.array(c).reshape(1, 3)
    xs = sp.symbols("y0:3")
    dae = SemiExplicitDAE(xs, [], list(sp.Matrix(A) * sp.Matrix(xs) + sp.Matrix(B) * u), [],
                          u=[u])
    lam = (sp.Matrix(C) * sp.Matrix(xs))[0]
    markov = [int((C @ np.linalg.matrix_power(A, k) @ B)[0, 0]) for k in range(3)]
    if lam == 0 or not any(markov):
        with pytest.raises(InfiniteCharacteristicNumber):
            characteristic_number(dae, lam)
    else:
        rho = next(k for k, m in enumerate(markov) if m != 0) + 1
        cn = characteristic_number(dae, lam)
        assert cn.number == rho
        assert cn.last_row == sp.Matrix([[markov[rho - 1]]])
