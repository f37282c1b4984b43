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
``q_d, c1, c2, Gamma, [add, gamma], B, theta, p_model, [nwork]`` (``add`` 1 for (4-36), 0 for
(4-38); ``theta`` the true parameters of the simulated robot, zeros for a controller alone;
``nwork`` the scratch of the model's in-place terms). A model may also offer
``numba_terms_into()`` returning ``(fn, p, nwork)``, ``fn(qa, dqa, a, b, theta, p, w)`` the
same terms, the matrices flat (row-major), with ``w`` scratch of ``nwork`` entries (no array
allocated or reshaped per call; for example
:meth:`plants.five_bar.FiveBarModel.numba_terms_into`). The kernels have in-place forms
(``output_into``/``update_into`` over the scratch of :func:`work_size` entries); their
allocating forms are wrappers over them.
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

#: A model without the in-place form: ``model_terms_into`` over its ``model_terms``.
ADAPTER_SOURCE = '''
from numba import njit


@njit(cache=True)
def model_terms_into(qa, dqa, a, b, theta, p, w):
    q, W, Y, Mr, Cr, Gr = model_terms(qa, dqa, a, b, theta, p)
    return q, W.ravel(), Y.ravel(), Mr.ravel(), Cr.ravel(), Gr
'''

#: The laws, over the global ``model_terms_into`` (the model's compiled terms, writing into
#: scratch of ``nwork`` entries, the last slot of the parameter vector).
SOURCE = '''
import math

import numpy as np
from numba import njit


@njit(cache=True)
def _solve_into(A, b, M, x):
    """A x = b by Gaussian elimination with partial pivoting (A small and regular, n * n
    entries row-major): ``x`` (length n) receives the solution, ``M`` (n * n) the eliminated
    A."""
    n = b.size
    for i in range(n):
        x[i] = b[i]
        for j in range(n):
            M[i * n + j] = A[i * n + j]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i * n + k]) > abs(M[p * n + k]):
                p = i
        if p != k:
            for j in range(n):
                M[k * n + j], M[p * n + j] = M[p * n + j], M[k * n + j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            r = M[i * n + k] / M[k * n + k]
            for j in range(k + 1, n):
                M[i * n + j] -= r * M[k * n + j]
            x[i] -= r * x[k]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= M[i * n + j] * x[j]
        x[i] = acc / M[i * n + i]
    return x


@njit(cache=True, inline="always")
def sizes(p):
    """``na, nj, m, npar, ntheta`` of the parameter vector (read from its header: a 2-D view
    of ``B`` costs a reshape per call)."""
    return (int(p[2]) * int(p[3]), int(p[2 + 3 * 5]), int(p[3 + 3 * 5]),
            int(p[2 + 3 * 3]) * int(p[3 + 3 * 3]), int(p[2 + 3 * 6]) * int(p[3 + 3 * 6]))


@njit(cache=True)
def work_size(p):
    """Scratch entries of :func:`law_into` and the in-place kernels."""
    na, nj, m, npar, ntheta = sizes(p)
    return 6 * na + npar + 3 * nj + m + ntheta + na * na + int(vector(p, 8)[0])


@njit(cache=True, inline="always")
def law_into(x, qa, dqa, p, with_theta, w):
    """tau, Theta^' (4-36)/(4-38), z1 and the model's terms at (qa, dqa), estimate x, into
    the scratch ``w`` (:func:`work_size` entries, contents on entry arbitrary): ``z1`` at
    ``w[:na]``, ``z2`` at ``w[3 na:4 na]``, ``tau`` at ``w[4 na:5 na]``, ``Theta^'`` at
    ``w[5 na:5 na + npar]``; returns the model's ``(q, W, M_r, C_r, G_r)`` (matrices flat,
    row-major; written out by loops: the vectors are short, an array per product costs
    more)."""
    q_d, c1, c2, gain = vector(p, 0), vector(p, 1), vector(p, 2), vector(p, 3)
    add, gamma, B = vector(p, 4)[0], vector(p, 4)[1], vector(p, 5)    # B row-major
    na, nj, m, npar, ntheta = sizes(p)
    z1, alpha = w[0:na], w[na:2 * na]
    z2, tau = w[3 * na:4 * na], w[4 * na:5 * na]
    alpha_dot = w[2 * na:3 * na]
    r0 = 5 * na
    rate = w[r0:r0 + npar]
    s0 = r0 + npar                           # Wz, BtWz, BBtWz
    t0 = s0 + 2 * nj + m                     # theta (zeros without the true parameters)
    if with_theta:
        theta = vector(p, 6)
    else:
        theta = w[t0:t0 + ntheta]
        for j in range(ntheta):
            theta[j] = 0.0
    for i in range(na):
        z1[i] = qa[i] - q_d[i]
        alpha[i] = -c1[i] * z1[i]
        alpha_dot[i] = -c1[i] * dqa[i]
        z2[i] = dqa[i] - alpha[i]
    m0 = 6 * na + npar + 3 * nj + m + ntheta + na * na    # the model's scratch
    q, W, Y, Mr, Cr, Gr = model_terms_into(qa, dqa, alpha_dot, alpha, theta, vector(p, 7),
                                           w[m0:])
    for i in range(na):                      # Y_alpha Theta^ - z1 - c2 z2
        acc = 0.0
        for j in range(npar):
            acc += Y[i * npar + j] * x[j]
        tau[i] = acc - z1[i] - c2[i] * z2[i]
    if add != 0.0:                           # - W^T B B^T W z2 / (4 gamma^2)
        for i in range(nj):
            acc = 0.0
            for j in range(na):
                acc += W[i * na + j] * z2[j]
            w[s0 + i] = acc                  # Wz
        for k in range(m):
            acc = 0.0
            for i in range(nj):
                acc += B[i * m + k] * w[s0 + i]
            w[s0 + nj + k] = acc             # B^T W z2
        for i in range(nj):
            acc = 0.0
            for k in range(m):
                acc += B[i * m + k] * w[s0 + nj + k]
            w[s0 + nj + m + i] = acc         # B B^T W z2
        scale = 4.0 * gamma**2
        for j in range(na):
            acc = 0.0
            for i in range(nj):
                acc += W[i * na + j] * w[s0 + nj + m + i]
            tau[j] = tau[j] - acc / scale
    for j in range(npar):                    # -Gamma Y_alpha^T z2
        acc = 0.0
        for i in range(na):
            acc += Y[i * npar + j] * z2[i]
        rate[j] = -gain[j] * acc
    return q, W, Mr, Cr, Gr


@njit(cache=True)
def law(x, qa, dqa, p, with_theta):
    """``(tau, Theta^', z1, q, W, M_r, C_r, G_r)`` of :func:`law_into` as new arrays."""
    na, npar = vector(p, 0).size, vector(p, 3).size
    w = np.empty(work_size(p))
    nj = sizes(p)[1]
    q, W, Mr, Cr, Gr = law_into(x, qa, dqa, p, with_theta, w)
    return (w[4 * na:5 * na].copy(), w[5 * na:5 * na + npar].copy(), w[:na].copy(),
            q.copy(), W.copy().reshape((nj, na)), Mr.copy().reshape((na, na)),
            Cr.copy().reshape((na, na)), Gr.copy())


@njit(cache=True)
def controller_update_into(t, x, u, p, out, w):
    na = u.size // 2
    law_into(x, u[:na], u[na:], p, False, w)
    for j in range(out.size):
        out[j] = w[5 * na + j]
    return out


@njit(cache=True)
def controller_output_into(t, x, u, p, out, w):
    na = u.size // 2
    law_into(x, u[:na], u[na:], p, False, w)
    for j in range(na):
        out[j] = w[4 * na + j]
    return out


@njit(cache=True)
def controller_update(t, x, u, p):
    return controller_update_into(t, x, u, p, np.empty(vector(p, 3).size),
                                  np.empty(work_size(p)))


@njit(cache=True)
def controller_output(t, x, u, p):
    return controller_output_into(t, x, u, p, np.empty(u.size // 2), np.empty(work_size(p)))


@njit(cache=True)
def loop_update_into(t, x, u, p, out, w):
    na, nj, m, npar, ntheta = sizes(p)
    dqa = x[na:2 * na]
    q, W, Mr, Cr, Gr = law_into(x[2 * na:], x[:na], dqa, p, True, w)
    B = vector(p, 5)                         # row-major
    b0 = 5 * na + npar + 2 * nj + m + ntheta  # Bu (nj), rhs (na), solve's copy (na * na)
    h0 = b0 + nj
    for i in range(nj):                      # the joint torques B d
        acc = 0.0
        for j in range(m):
            acc += B[i * m + j] * u[j]
        w[b0 + i] = acc
    finite = True
    for i in range(na):                      # tau + W^T B d - C_r q_a' - G_r
        acc = w[4 * na + i]
        for j in range(nj):
            acc += W[j * na + i] * w[b0 + j]
        for j in range(na):
            acc -= Cr[i * na + j] * dqa[j]
            finite = finite and math.isfinite(Mr[i * na + j])
        w[h0 + i] = acc - Gr[i]
        finite = finite and math.isfinite(w[h0 + i])
    if not finite:
        out[:] = np.nan                      # a pose the model refuses (terms are NaN)
        return out
    for i in range(na):
        out[i] = dqa[i]
    _solve_into(Mr, w[h0:h0 + na], w[h0 + na:h0 + na + na * na], out[na:2 * na])
    for j in range(npar):
        out[2 * na + j] = w[5 * na + j]
    return out


@njit(cache=True)
def loop_output_into(t, x, u, p, out, w):
    na, npar = vector(p, 0).size, vector(p, 3).size
    dqa = x[na:2 * na]
    q, W, Mr, Cr, Gr = law_into(x[2 * na:], x[:na], dqa, p, False, w)
    nj = q.size
    for i in range(nj):
        out[i] = q[i]
    for i in range(na):
        out[nj + i] = dqa[i]
        out[nj + na + i] = w[4 * na + i]
        out[nj + 2 * na + i] = w[i]
    return out


@njit(cache=True)
def loop_update(t, x, u, p):
    return loop_update_into(t, x, u, p, np.empty(x.size), np.empty(work_size(p)))


@njit(cache=True)
def loop_output(t, x, u, p):
    na = vector(p, 0).size
    return loop_output_into(t, x, u, p, np.empty(sizes(p)[1] + 3 * na),
                            np.empty(work_size(p)))
'''


def has_numba_terms(model: Any) -> bool:
    """Whether a robot model offers compiled terms (a ``numba_terms`` method)."""
    return callable(getattr(model, "numba_terms", None))


def _module(model: Any):
    """The generated module over the model's terms, their parameters and scratch size."""
    ns = {"vector": vector, "matrix": matrix, "scalar": scalar}
    if callable(getattr(model, "numba_terms_into", None)):
        fn, p_model, nwork = model.numba_terms_into()
        ns["model_terms_into"], source = fn, SOURCE
    else:
        fn, p_model = model.numba_terms()
        nwork = 0
        ns["model_terms"], source = fn, ADAPTER_SOURCE + SOURCE
    module = cached_module(source, ns, "adaptctl_robot_law", _kernel_fingerprint(fn))
    return module, p_model, int(nwork)


def _params(gains: Any, q_d: np.ndarray, B: np.ndarray, theta: np.ndarray,
            p_model: np.ndarray, nwork: int) -> np.ndarray:
    add = gains.gamma is not None
    return pack_params(q_d, gains.c1, gains.c2, gains.adaptation_gain,
                       [1.0 if add else 0.0, gains.gamma if add else 1.0], B, theta, p_model,
                       [float(nwork)])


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
    module, p_model, nwork = _module(model)
    params = _params(gains, q_d, B, np.zeros(model.n_params), p_model, nwork)
    return Kernel(module.controller_output, module.controller_update, params,
                  feedthrough=True, output_into=module.controller_output_into,
                  update_into=module.controller_update_into,
                  work_size=int(module.work_size(params)))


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
    module, p_model, nwork = _module(model)
    params = _params(gains, q_d, B, theta, p_model, nwork)
    return Kernel(module.loop_output, module.loop_update, params, feedthrough=False,
                  output_into=module.loop_output_into, update_into=module.loop_update_into,
                  work_size=int(module.work_size(params)))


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
