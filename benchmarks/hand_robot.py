"""Hand-written numba model of the robot-add closed loop: the ``vs_hand robot-add`` baseline.

The loop of ``adaptctl.scenarios.robot_add`` (five-bar robot, ADD controller (4-36) with the
disturbance on the actuated joints) written as one njit right-hand side by hand: scalars
throughout, the ADD term ``W^T B B^T W z_2 / (4 gamma^2)`` reduced to ``z_2 / (4 gamma^2)``
(``W^T B = I`` for ``B = [I; 0]``), ``M_r`` inverted by Cramer's rule, the regressor product
and the update law written out. The model's arithmetic is the library's: the closed-form terms
(``adaptctl.plants.five_bar.kernels.terms``, compiled from the sympy model) and the passive angles
(``adaptctl.plants.five_bar.kernels.passive``). The integrators are the engine's own templates
(``RK45`` of :mod:`adaptctl.analysis.simulation.numba_integrators`, ``Radau`` of
:mod:`adaptctl.analysis.simulation.numba_radau`) over this right-hand side, so ``vs_hand`` measures
what the engine's generated wiring and generic kernels cost on top of a hand-fused model.
"""

from __future__ import annotations

import numpy as np

from adaptctl.analysis.simulation import numba_integrators, numba_radau
from adaptctl.analysis.simulation.sympy_kernels import cached_module

HAND_SOURCE = '''
import math
import numpy as np
from numba import njit


@njit(cache=True)
def _law(x, P):
    """tau (2), Theta^' (10), z1 (2) and the terms at the state x (P = (constants,))."""
    c = P[0]
    # c: theta (10), q_d (2), c1 (2), c2 (2), Gamma (10), gamma, l (4), d, branch
    q1, q2, w1, w2 = x[0], x[1], x[2], x[3]
    q3, q4 = passive(q1, q2, c[27:31], c[31], c[32])
    z11, z12 = q1 - c[10], q2 - c[11]
    a1, a2 = -c[12] * z11, -c[13] * z12            # alpha
    ad1, ad2 = -c[12] * w1, -c[13] * w2            # alpha'
    z21, z22 = w1 - a1, w2 - a2
    q = np.empty(4)
    q[0], q[1], q[2], q[3] = q1, q2, q3, q4
    f = terms(q, x[2:4], np.array([ad1, ad2]), np.array([a1, a2]), c[0:10], c[27:31])
    k = 1.0 / (4.0 * c[26] ** 2)
    tau1 = -z11 - c[14] * z21 - k * z21
    tau2 = -z12 - c[15] * z22 - k * z22
    for j in range(10):
        tau1 += f[8 + j] * x[4 + j]
        tau2 += f[18 + j] * x[4 + j]
    return tau1, tau2, z11, z12, z21, z22, q3, q4, f


@njit(cache=True)
def rhs_into(t, x, u, P, WS, dx):
    c = P[0]
    tau1, tau2, z11, z12, z21, z22, q3, q4, f = _law(x, P)
    w1, w2 = x[2], x[3]
    r1 = tau1 + u[0] - f[32] * w1 - f[33] * w2 - f[36]
    r2 = tau2 + u[1] - f[34] * w1 - f[35] * w2 - f[37]
    det = f[28] * f[31] - f[29] * f[30]
    dx[0], dx[1] = w1, w2
    dx[2] = (f[31] * r1 - f[29] * r2) / det
    dx[3] = (f[28] * r2 - f[30] * r1) / det
    for j in range(10):
        dx[4 + j] = -c[16 + j] * (f[8 + j] * z21 + f[18 + j] * z22)
    return dx


@njit(cache=True)
def rhs(t, x, u, P):
    return rhs_into(t, x, u, P, np.empty(0), np.empty(14))


@njit(cache=True)
def output_into(t, x, u, P, WS, y):
    tau1, tau2, z11, z12, z21, z22, q3, q4, f = _law(x, P)
    y[0], y[1], y[2], y[3], y[4], y[5] = x[0], x[1], q3, q4, x[2], x[3]
    y[6], y[7], y[8], y[9] = tau1, tau2, z11, z12
    return y


@njit(cache=True)
def output(t, x, u, P):
    return output_into(t, x, u, P, np.empty(0), np.empty(10))


NOUT = 10
NWS = 1
'''


def _module():
    from adaptctl.plants.five_bar.kernels import passive, terms
    source = "\n".join([HAND_SOURCE, numba_integrators.INTEGRATOR_SOURCE,
                        numba_radau.RADAU_SOURCE])
    ns = dict(passive=passive, terms=terms, interp=numba_integrators.interp,
              interp_into=numba_integrators.interp_into,
              rms=numba_integrators.rms, **numba_integrators.TABLEAU,
              **numba_radau.RADAU_CONSTANTS)
    return cached_module(source, ns, "adaptctl_hand_robot")


def robot_add_hand(problem, gamma):
    """``run()`` of the hand model of ``problem`` (a ``simulation_problem`` of robot-add with
    the ADD design on the actuated joints, attenuation ``gamma``): ``(states, outputs)`` at its
    time points, with the problem's solver (RK45 or Radau) and tolerances."""
    from adaptctl.mrac.disturbance_decoupling import THESIS_ROBOT_GAINS
    from adaptctl.plants.five_bar import QD_THESIS, FiveBarParameters

    p = FiveBarParameters()
    g = THESIS_ROBOT_GAINS
    consts = np.concatenate([p.theta, QD_THESIS[:2], g["c1"], g["c2"], g["adaptation_gain"],
                             [gamma], p.l, [p.d, 1.0]]).astype(float)
    m = _module()
    T = np.ascontiguousarray(problem["timepts"], dtype=float)
    UT = np.ascontiguousarray(np.asarray(problem["inputs"], dtype=float).T)
    x0 = np.ascontiguousarray(problem["X0"], dtype=float)
    opts = problem["solve_ivp_kwargs"]
    atol = np.full(x0.size, float(opts["atol"]))
    run_ = m.run_radau if opts["method"] == "Radau" else m.run_rk45
    P = (consts,)
    sys = problem["sys"]
    x_test = x0 + 0.01
    assert np.allclose(m.rhs(0.1, x_test, UT[3], P), sys.dynamics(0.1, x_test, UT[3]),
                       rtol=1e-9, atol=1e-9)

    def run():
        X, status, t_stop, k = run_(T, UT, x0, T, float(opts["rtol"]), atol,
                                    float(opts["max_step"]), 0.0, P)
        return X, m.run_outputs(T, UT, T, X, P)
    return run
