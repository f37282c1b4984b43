"""design_add: from a semi-explicit DAE to the ADD controller, checked against hand derivations.

The Cartesian pendulum of unit mass and length (index 3), output ``px``, damping ``th`` and a
horizontal force ``w``: on the manifold ``px^2 + py^2 = 1``, ``p . v = 0`` the rod force is
``lam = |v|^2 - g py + px w`` (no ``th`` part since ``p . v = 0``), so
``vx' = -u py - th vx + (1 - px^2) w + (known)``: in ``zeta = (px, vx)`` the lower-triangular
entries are ``phi = (0, -zeta2)`` and ``psi = (0, 1 - zeta1^2)``.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import cumulative_trapezoid

from adaptctl.analysis.dae import SemiExplicitDAE, cartesian_pendulum
from adaptctl.analysis.errors import (
    DAEAssumptionError,
    IndexUndefinedError,
    NonAffineError,
    NotStandardizableError,
)
from adaptctl.analysis.simulation import simulate
from adaptctl.mrac import ADDDesign, design_add

POINT = [0.3, -0.95, 0.0, 0.0]
THETA = [0.5]
TOL = {"rtol": 1e-7, "atol": 1e-9}


@pytest.fixture(scope="module")
def design() -> ADDDesign:
    return design_add(cartesian_pendulum(), gamma=0.2, c=[[1.0, 2.0]], point=POINT)


def start(design, px0):
    return design.regularization.consistent_state([px0, -1.0, 0.0, 0.0], fixed=["px", "vx"])


def test_entries_in_zeta_match_the_hand_derivation(design):
    z1, z2 = design.standardized.state_symbols
    assert design.index == 3
    assert design.standardized.relative_degrees == [2]
    phi, psi = design.standardized.phi[0], design.standardized.psi[0]
    assert phi[0][0] == 0 and psi[0][0] == 0
    assert sp.simplify(phi[1][0] + z2) == 0
    assert sp.simplify(psi[1][0] - (1 - z1**2)) == 0


def test_controller_is_the_backstepping_law_through_the_regular_feedback(design):
    # u = (v - b)/a with a = -py the coefficient of u in vx'' and b the known part
    x = design.regularization.consistent_state([0.4, -1.0, 0.3, 0.0], fixed=["px", "vx"])
    th_hat, r = [0.2], 0.1
    u = design.controller.output(0.0, th_hat, np.concatenate([x, [r]]))
    e, z2 = x[0] - r, x[2]
    c1, c2, g2 = 1.0, 2.0, 0.2 / np.sqrt(2)
    zz2 = z2 + c1 * e                       # z_2 = zeta2 - alpha_1, alpha_1 = -c1 e
    psib = 1 - x[0] ** 2
    # v = -c2 z2 - e - th_hat * w2 + d alpha1/d e * zeta2 - psib^2 z2 / (4 g2^2), w2 = -zeta2
    v = -c2 * zz2 - e + th_hat[0] * z2 - c1 * z2 - psib**2 * zz2 / (4 * g2**2)
    assert np.allclose(u, design.standardization.feedback(x, [v]), rtol=1e-12)
    # the update law theta_hat' = Gamma tau_2 = w2 z2
    assert np.allclose(design.controller.dynamics(0.0, th_hat, np.concatenate([x, [r]])),
                       [-z2 * zz2], rtol=1e-12)


def test_dae_loop_and_standardized_loop_give_the_same_output(design):
    x0 = start(design, 0.0)
    T = np.linspace(0.0, 1.5, 151)
    U = np.vstack([0.3 * np.ones_like(T), 0.5 * np.sin(3.0 * T)])
    dae_resp = simulate(design.closed_loop(THETA), T, U, X0=np.concatenate([x0, [0.0]]),
                        solve_ivp_kwargs=TOL)
    ode_resp = simulate(design.standardized_closed_loop(THETA), T, U,
                        X0=np.concatenate([design.coordinates(x0), [0.0]]), solve_ivp_kwargs=TOL)
    assert np.abs(dae_resp.outputs[0] - ode_resp.outputs[0]).max() < 1e-5
    drift = [np.abs(design.regularization.hidden_residual(x)).max()
             for x in dae_resp.states[:4].T]
    assert max(drift) < 1e-6


def test_dissipation_inequality_along_the_dae_loop(design):
    # V(t) + int |y - r|^2 - gamma^2 int |w|^2 <= V(0), from a nonzero initial state
    x0 = start(design, -0.2)
    T = np.linspace(0.0, 1.5, 301)
    r = 0.25
    w = 0.8 * np.sin(4.0 * T) + 0.3
    resp = simulate(design.closed_loop(THETA, theta_hat0=[0.1]), T,
                    np.vstack([r * np.ones_like(T), w]), X0=np.concatenate([x0, [0.1]]),
                    solve_ivp_kwargs=TOL)
    V = np.array([design.storage(s[:4], s[4:], THETA, r) for s in resp.states.T])
    lhs = V + cumulative_trapezoid((resp.outputs[0] - r) ** 2, T, initial=0.0) \
        - design.gamma**2 * cumulative_trapezoid(w**2, T, initial=0.0)
    assert V[0] > 0.01
    assert np.all(lhs <= V[0] + 1e-6)


def test_l2_gain_from_zero_storage_is_below_gamma(design):
    r = 0.3
    x0 = design.regularization.consistent_state([r, -1.0, 0.0, 0.0], fixed=["px", "vx"])
    assert design.storage(x0, THETA, THETA, r) == pytest.approx(0.0, abs=1e-20)
    T = np.linspace(0.0, 2.0, 401)
    w = np.sin(2.0 * T)
    resp = simulate(design.closed_loop(THETA, theta_hat0=THETA), T,
                    np.vstack([r * np.ones_like(T), w]), X0=np.concatenate([x0, THETA]),
                    solve_ivp_kwargs=TOL)
    gain = np.sqrt(np.trapezoid((resp.outputs[0] - r) ** 2, T) / np.trapezoid(w**2, T))
    assert 0.0 < gain <= design.gamma


def test_parameters_not_affine_are_named():
    x, z, u, th, w = sp.symbols("x z u th w")
    with pytest.raises(NonAffineError, match=r"th\*\*2.*parameters th must enter affinely"):
        SemiExplicitDAE([x], [z], [z + th**2 * x + w], [z - u], u=[u], theta=[th], w=[w],
                        y=[x])


def test_undefined_index_names_the_step():
    x, z1, z2, u, th, w = sp.symbols("x z1 z2 u th w")
    dae = SemiExplicitDAE([x], [z1, z2], [z1 + z2 + th * x + w], [z1 + z2 - u], u=[u],
                          theta=[th], w=[w], y=[x])
    with pytest.raises(IndexUndefinedError, match="step index failed.*not determined"):
        design_add(dae, gamma=0.1)


def test_hidden_constraint_with_a_parameter_names_the_step():
    x1, x2, z, u, th, w = sp.symbols("x1 x2 z u th w")
    dae = SemiExplicitDAE([x1, x2], [z], [x2, u + w], [z - x1, z - th], u=[u], theta=[th],
                          w=[w], y=[x1])
    with pytest.raises(DAEAssumptionError, match="step regularization.*Assumption 1"):
        design_add(dae, gamma=0.1)


def test_not_lower_triangular_is_not_standardizable():
    x1, x2, u, th, w = sp.symbols("x1 x2 u th w")
    dae = SemiExplicitDAE([x1, x2], [], [x2 + th * x2**2, u + w], [], u=[u], theta=[th],
                          w=[w], y=[x1])
    with pytest.raises(NotStandardizableError,
                       match="step standardization.*d/dt zeta1_1 depends on zeta1_2"):
        design_add(dae, gamma=0.1, point=[0.1, 0.2])


def test_singular_decoupling_is_not_standardizable():
    x1, x2, u, th, w = sp.symbols("x1 x2 u th w")
    dae = SemiExplicitDAE([x1, x2], [], [x2 + th * x1, u + w], [], u=[u], theta=[th],
                          w=[w], y=[x1, x2])
    with pytest.raises(NotStandardizableError,
                       match="step standardization.*decoupling matrix.*must be square"):
        design_add(dae, gamma=0.1, point=[0.0, 0.2])
    dae = SemiExplicitDAE([x1, x2], [], [x2 + th * x1, x1 * u + w], [], u=[u], theta=[th],
                          w=[w], y=[x1])
    with pytest.raises(NotStandardizableError, match="step standardization.*rank 0 < 1"):
        design_add(dae, gamma=0.1, point=[0.0, 0.2])


def test_needs_parameters_and_disturbances():
    with pytest.raises(ValueError, match="unknown parameters"):
        design_add(cartesian_pendulum(damping=False), gamma=0.1, point=POINT)
    with pytest.raises(ValueError, match="disturbances"):
        design_add(cartesian_pendulum(disturbance=False), gamma=0.1, point=POINT)
