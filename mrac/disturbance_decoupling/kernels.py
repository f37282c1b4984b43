"""numba kernels of the robot controllers (4-36)/(4-38) and of :func:`robot_closed_loop`.

The laws of :func:`mrac.disturbance_decoupling.robot.robot_backstepping_law` written for numba
over a robot model's compiled terms: a model joins by a method ``numba_terms()`` returning
``(fn, p)``, ``fn(qa, dqa, a, b, theta, p) -> (q, W, Y, M_r, C_r, G_r)`` a numba-compiled
function (``theta`` zeros when the true parameters are not needed; NaN where the model's
Python ``terms`` raises), for example :meth:`plants.five_bar.FiveBarModel.numba_terms`.  This
package does not import the plant library: the model's function is put in the globals of a
module generated from :data:`SOURCE` (:func:`analysis.simulation.sympy_kernels.cached_module`,
one file per model function, cached on disk).

Parameter vector of every kernel here (:func:`analysis.simulation.kernels.pack_params`):
``q_d, c1, c2, Gamma, [add, gamma], B, theta, p_model`` (``add`` 1 for (4-36), 0 for (4-38);
``theta`` the true parameters of the simulated robot, zeros for a controller alone).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from analysis.simulation.kernels import Kernel, pack_params
from analysis.simulation.numba_codegen import _kernel_fingerprint
from analysis.simulation.numba_params import matrix, scalar, vector
from analysis.simulation.sympy_kernels import cached_module, sympy_function

__all__ = ["DAE_SOURCE", "SOURCE", "SYMPY_SOURCE", "closed_loop_kernel", "controller_kernel",
           "dae_controller_kernel", "has_numba_terms", "sympy_io_kernel"]

#: The laws, over the global ``model_terms`` (the model's compiled terms).
SOURCE = '''
import math

import numpy as np
from numba import njit


@njit(cache=True)
def _solve(A, b):
    """A x = b by Gaussian elimination with partial pivoting (A small and regular)."""
    n = b.size
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[p, k]):
                p = i
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            r = M[i, k] / M[k, k]
            for j in range(k + 1, n):
                M[i, j] -= r * M[k, j]
            x[i] -= r * x[k]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= M[i, j] * x[j]
        x[i] = acc / M[i, i]
    return x


@njit(cache=True)
def law(x, qa, dqa, p, with_theta):
    """tau, Theta^' (4-36)/(4-38), z1 and the model's terms at (qa, dqa), estimate x
    (written out by loops: the vectors are short, an array per product costs more)."""
    q_d, c1, c2, gain = vector(p, 0), vector(p, 1), vector(p, 2), vector(p, 3)
    add, gamma, B = vector(p, 4)[0], vector(p, 4)[1], matrix(p, 5)
    theta = vector(p, 6) if with_theta else np.zeros(vector(p, 6).size)
    na = qa.size
    z1, alpha, alpha_dot, z2 = np.empty(na), np.empty(na), np.empty(na), np.empty(na)
    for i in range(na):
        z1[i] = qa[i] - q_d[i]
        alpha[i] = -c1[i] * z1[i]
        alpha_dot[i] = -c1[i] * dqa[i]
        z2[i] = dqa[i] - alpha[i]
    q, W, Y, Mr, Cr, Gr = model_terms(qa, dqa, alpha_dot, alpha, theta, vector(p, 7))
    npar = Y.shape[1]
    tau = np.empty(na)                       # Y_alpha Theta^ - z1 - c2 z2
    for i in range(na):
        acc = 0.0
        for j in range(npar):
            acc += Y[i, j] * x[j]
        tau[i] = acc - z1[i] - c2[i] * z2[i]
    if add != 0.0:                           # - W^T B B^T W z2 / (4 gamma^2)
        nj, m = B.shape
        Wz = np.zeros(nj)
        for i in range(nj):
            for j in range(na):
                Wz[i] += W[i, j] * z2[j]
        BtWz = np.zeros(m)
        for k in range(m):
            for i in range(nj):
                BtWz[k] += B[i, k] * Wz[i]
        BBtWz = np.zeros(nj)
        for i in range(nj):
            for k in range(m):
                BBtWz[i] += B[i, k] * BtWz[k]
        scale = 4.0 * gamma**2
        for j in range(na):
            acc = 0.0
            for i in range(nj):
                acc += W[i, j] * BBtWz[i]
            tau[j] = tau[j] - acc / scale
    rate = np.empty(npar)                    # -Gamma Y_alpha^T z2
    for j in range(npar):
        acc = 0.0
        for i in range(na):
            acc += Y[i, j] * z2[i]
        rate[j] = -gain[j] * acc
    return tau, rate, z1, q, W, Mr, Cr, Gr


@njit(cache=True)
def controller_update(t, x, u, p):
    na = u.size // 2
    return law(x, u[:na], u[na:], p, False)[1]


@njit(cache=True)
def controller_output(t, x, u, p):
    na = u.size // 2
    return law(x, u[:na], u[na:], p, False)[0]


@njit(cache=True)
def loop_update(t, x, u, p):
    na = vector(p, 0).size
    dqa = x[na:2 * na]
    tau, rate, z1, q, W, Mr, Cr, Gr = law(x[2 * na:], x[:na], dqa, p, True)
    dx = np.empty(x.size)
    B = matrix(p, 5)
    nj = W.shape[0]
    Bu = np.zeros(nj)                        # the joint torques B d
    for i in range(nj):
        for j in range(B.shape[1]):
            Bu[i] += B[i, j] * u[j]
    rhs = np.empty(na)                       # tau + W^T B d - C_r q_a' - G_r
    finite = True
    for i in range(na):
        acc = tau[i]
        for j in range(nj):
            acc += W[j, i] * Bu[j]
        for j in range(na):
            acc -= Cr[i, j] * dqa[j]
            finite = finite and math.isfinite(Mr[i, j])
        rhs[i] = acc - Gr[i]
        finite = finite and math.isfinite(rhs[i])
    if not finite:
        dx[:] = np.nan                      # a pose the model refuses (terms are NaN)
        return dx
    acc = _solve(Mr, rhs)
    dx[:na] = dqa
    dx[na:2 * na] = acc
    dx[2 * na:] = rate
    return dx


@njit(cache=True)
def loop_output(t, x, u, p):
    na = vector(p, 0).size
    dqa = x[na:2 * na]
    tau, rate, z1, q, W, Mr, Cr, Gr = law(x[2 * na:], x[:na], dqa, p, False)
    nj = q.size
    y = np.empty(nj + 3 * na)
    y[:nj] = q
    y[nj:nj + na] = dqa
    y[nj + na:nj + 2 * na] = tau
    y[nj + 2 * na:] = z1
    return y
'''


def has_numba_terms(model: Any) -> bool:
    """Whether a robot model offers compiled terms (a ``numba_terms`` method)."""
    return callable(getattr(model, "numba_terms", None))


def _module(model: Any):
    fn, p_model = model.numba_terms()
    ns = {"model_terms": fn, "vector": vector, "matrix": matrix, "scalar": scalar}
    return cached_module(SOURCE, ns, "adaptctl_robot_law", _kernel_fingerprint(fn)), p_model


def _params(gains: Any, q_d: np.ndarray, B: np.ndarray, theta: np.ndarray,
            p_model: np.ndarray) -> np.ndarray:
    add = gains.gamma is not None
    return pack_params(q_d, gains.c1, gains.c2, gains.adaptation_gain,
                       [1.0 if add else 0.0, gains.gamma if add else 1.0], B, theta, p_model)


def controller_kernel(model: Any, q_d: np.ndarray, gains: Any, B: np.ndarray) -> Kernel:
    """Kernel of :func:`robot_add_controller` / :func:`robot_plain_controller` (its
    :class:`~mrac.disturbance_decoupling.RobotGains` decide (4-36) or (4-38)).

    Examples
    --------
    >>> from plants.five_bar import QD_THESIS, FiveBarModel
    >>> from mrac.disturbance_decoupling import RobotGains, robot_add_controller
    >>> model = FiveBarModel()
    >>> k = controller_kernel(model, QD_THESIS[:2], RobotGains.build(2, 10), np.eye(4, 2))
    >>> u, x = np.array([0.1, 0.2, 0.3, 0.4]), model.theta0
    >>> ctrl = robot_add_controller(model, QD_THESIS[:2])
    >>> bool(np.allclose(k.output(0.0, x, u, k.params), ctrl.output(0.0, x, u)))
    True
    """
    module, p_model = _module(model)
    params = _params(gains, q_d, B, np.zeros(model.n_params), p_model)
    return Kernel(module.controller_output, module.controller_update, params,
                  feedthrough=True)


def closed_loop_kernel(model: Any, theta: np.ndarray, q_d: np.ndarray, gains: Any,
                       B: np.ndarray) -> Kernel:
    """Kernel of :func:`robot_closed_loop` (the robot with true parameters ``theta``).

    Examples
    --------
    >>> from plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters
    >>> from mrac.disturbance_decoupling import RobotGains, robot_closed_loop
    >>> model, theta = FiveBarModel(), FiveBarParameters().theta
    >>> k = closed_loop_kernel(model, theta, QD_THESIS[:2], RobotGains.build(2, 10),
    ...                        np.eye(4, 2))
    >>> loop = robot_closed_loop(model, theta, QD_THESIS[:2])
    >>> x, u = loop.x0 + 0.01, np.array([0.5, -0.5])
    >>> bool(np.allclose(k.update(0.0, x, u, k.params), loop.dynamics(0.0, x, u)))
    True
    """
    module, p_model = _module(model)
    return Kernel(module.loop_output, module.loop_update,
                  _params(gains, q_d, B, theta, p_model), feedthrough=False)


#: The ADD controller of :func:`mrac.disturbance_decoupling.design_add` over the globals
#: ``upd``, ``vx`` (the laws in the DAE's state) and ``fb`` (``[D(x) | -b; -F]`` row-major).
DAE_SOURCE = '''
import numpy as np
from numba import njit


@njit(cache=True)
def dae_update(t, x, u, p):
    n = int(vector(p, 0)[0])
    return upd(u[:n].copy(), x, u[n:].copy())


@njit(cache=True)
def dae_output(t, x, u, p):
    n, nu, rows = int(vector(p, 0)[0]), int(vector(p, 0)[1]), int(vector(p, 0)[2])
    v = vx(u[:n].copy(), x, u[n:].copy())
    D = fb(u[:n].copy()).reshape((rows, rows + 1))
    A = D[:, :rows].copy()
    b = D[:, rows].copy()
    b[:v.size] += v
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
        return np.full(nu, np.nan)
    return np.linalg.solve(A, b)[:nu]
'''


def dae_controller_kernel(symbolic: dict, nu: int) -> Kernel:
    """Kernel of the controller block of :func:`mrac.disturbance_decoupling.design_add`:
    ``Theta^'`` and ``u`` (the regular feedback ``D(x) xi = [v - b(x); -F(x)]``) from the
    laws in the DAE's state, compiled from their sympy forms.

    Examples
    --------
    >>> from mrac.disturbance_decoupling import design_add
    >>> from analysis.dae import cartesian_pendulum
    >>> from analysis.simulation.kernels import kernel_of
    >>> d = design_add(cartesian_pendulum(), gamma=0.2, point=[0.3, -0.95, 0.0, 0.0])
    >>> k, ctrl = kernel_of(d.controller), d.controller
    >>> xhat, inp = np.array([0.05]), np.array([0.3, -0.95, 0.1, 0.2, 0.25])
    >>> bool(np.allclose(k.output(0.0, xhat, inp, k.params), ctrl.output(0.0, xhat, inp)))
    True
    >>> bool(np.allclose(k.update(0.0, xhat, inp, k.params), ctrl.dynamics(0.0, xhat, inp)))
    True
    """
    args = symbolic["args"]
    feedback = symbolic["feedback"]
    ns = dict(upd=sympy_function(args, symbolic["update_x"], "dae_update_law"),
              vx=sympy_function(args, symbolic["v_x"], "dae_control_law"),
              fb=sympy_function([args[0]], list(feedback), "dae_feedback"),
              vector=vector)
    prints = "".join(_kernel_fingerprint(ns[k]) for k in ("upd", "vx", "fb"))
    module = cached_module(DAE_SOURCE, ns, "adaptctl_dae_law", prints)
    params = pack_params([len(args[0]), nu, feedback.shape[0]])
    return Kernel(module.dae_output, module.dae_update, params, feedthrough=True)


#: A block whose update and output are sympy expressions of its state and input, over the
#: globals ``fu`` (the update) and ``fo`` (the output), both ``f(x, u)``.
SYMPY_SOURCE = '''
from numba import njit


@njit(cache=True)
def sympy_update(t, x, u, p):
    return fu(x, u)


@njit(cache=True)
def sympy_output(t, x, u, p):
    return fo(x, u)
'''


def sympy_io_kernel(states: list, inputs: list, update: list, output: list) -> Kernel:
    """Kernel of a block with ``x' = update(x, u)`` and ``y = output(x, u)`` (sympy forms in
    the symbols ``states`` and ``inputs``), as built by
    :meth:`~mrac.disturbance_decoupling.LowerTriangularSystem.plant`,
    :func:`~mrac.disturbance_decoupling.design_add_backstepping` (controller and
    :meth:`~mrac.disturbance_decoupling.BacksteppingDesign.closed_loop`) and
    :meth:`~mrac.disturbance_decoupling.ADDDesign.standardized_closed_loop`.

    Examples
    --------
    >>> import sympy as sp
    >>> x, u = sp.symbols("x u")
    >>> k = sympy_io_kernel([x], [u], [-x + u], [2 * x])
    >>> k.update(0.0, np.array([1.0]), np.array([0.5]), k.params).tolist()
    [-0.5]
    >>> k.output(0.0, np.array([1.0]), np.array([0.5]), k.params).tolist(), k.feedthrough
    ([2.0], False)
    """
    args = [list(states), list(inputs)]
    ns = dict(fu=sympy_function(args, list(update), "io_update"),
              fo=sympy_function(args, list(output), "io_output"))
    prints = _kernel_fingerprint(ns["fu"]) + _kernel_fingerprint(ns["fo"])
    module = cached_module(SYMPY_SOURCE, ns, "adaptctl_sympy_io", prints)
    used = set().union(*(sp.sympify(e).free_symbols for e in output))
    return Kernel(module.sympy_output, module.sympy_update, np.zeros(0),
                  feedthrough=bool(used & set(inputs)))
