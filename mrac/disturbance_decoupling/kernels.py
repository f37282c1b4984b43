"""numba kernels of the robot controllers (4-36)/(4-38) and of :func:`robot_closed_loop`.

The laws of :func:`adaptctl.mrac.disturbance_decoupling.robot.robot_backstepping_law` written for
numba over a robot model's compiled terms: a model joins by a method ``numba_terms()`` returning
``(fn, p)``, ``fn(qa, dqa, a, b, theta, p) -> (q, W, Y, M_r, C_r, G_r)`` a numba-compiled
function (``theta`` zeros when the true parameters are not needed; every term NaN where the
model's Python ``terms`` raises, NaN where a term depends on a non-finite argument otherwise),
for example :meth:`adaptctl.plants.five_bar.FiveBarModel.numba_terms`. The kernels give NaN
where the Python laws do: at a pose the model refuses (its terms NaN at finite angles and
rates) every entry, at a non-finite state or input the entries that depend on it (the rates
of the closed loop stay copies of its state; the mass-matrix solve couples both
accelerations). This package does not import the plant library: the model's function is put
in the globals of a module generated from :data:`SOURCE`
(:func:`adaptctl.analysis.simulation.sympy_kernels.cached_module`, one file per model
function and sizes, cached on disk); the sizes (joints, disturbances,
estimates) are constants of that module, so that the compiler unrolls the short loops.

Parameter vector of every kernel here (:func:`adaptctl.analysis.simulation.kernels.pack_params`):
``q_d, c1, c2, Gamma, [add, gamma], B, theta, p_model`` (``add`` 1 for (4-36), 0 for
(4-38); ``theta`` the true parameters of the simulated robot, zeros for a controller alone).
A model may also offer
``numba_terms_into()`` returning ``(fn, p, nwork)``, ``fn(qa, dqa, a, b, theta, p, w)`` the
same terms, the matrices flat (row-major), with ``w`` scratch of ``nwork`` entries (no array
allocated or reshaped per call; for example
:meth:`adaptctl.plants.five_bar.FiveBarModel.numba_terms_into`). The kernels have in-place forms
(``output_into``/``update_into`` over the scratch of ``WORK`` entries); their
allocating forms are wrappers over them.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from adaptctl.analysis.simulation.kernels import Kernel, pack_params
from adaptctl.analysis.simulation.numba_codegen import _kernel_fingerprint
from adaptctl.analysis.simulation.numba_params import matrix, offset, scalar, vector
from adaptctl.analysis.simulation.sympy_kernels import cached_module, sympy_function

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
#: scratch of ``NWORK`` entries) and the sizes ``NA, NJ, M, NPAR, NTHETA, NWORK`` (active
#: joints, joints, disturbances, estimates, true parameters, the model's scratch), constants
#: of each generated module (:data:`SIZES_SOURCE`): loops of known length are unrolled by
#: the compiler, which halves the cost of a right-hand side against sizes read from ``p``.
SOURCE = '''
import math

import numpy as np
from numba import njit

#: scratch layout (offsets into w): z1, alpha, alpha', z2, tau (NA each), Theta^' (NPAR),
#: W z2 (NJ), B^T W z2 (M), B B^T W z2 (NJ), zero theta (NTHETA), B d (NJ), the torque
#: balance (NA), the eliminated M_r (NA * NA), the model's scratch (NWORK)
_RATE = 5 * NA
_S = _RATE + NPAR
_THETA = _S + 2 * NJ + M
_BD = _THETA + NTHETA
_H = _BD + NJ
_MR = _H + NA
_MODEL = _MR + NA * NA
WORK = _MODEL + NWORK


@njit(cache=True, inline="always")
def _solve_in_place(w, m0, x, x0):
    """M y = x[x0:x0 + NA] by Gaussian elimination with partial pivoting, M row-major at
    w[m0:] (overwritten), y written over the right-hand side."""
    for k in range(NA):
        piv = k
        for i in range(k + 1, NA):
            if abs(w[m0 + i * NA + k]) > abs(w[m0 + piv * NA + k]):
                piv = i
        if piv != k:
            for j in range(NA):
                w[m0 + k * NA + j], w[m0 + piv * NA + j] = (w[m0 + piv * NA + j],
                                                            w[m0 + k * NA + j])
            x[x0 + k], x[x0 + piv] = x[x0 + piv], x[x0 + k]
        for i in range(k + 1, NA):
            r = w[m0 + i * NA + k] / w[m0 + k * NA + k]
            for j in range(k + 1, NA):
                w[m0 + i * NA + j] -= r * w[m0 + k * NA + j]
            x[x0 + i] -= r * x[x0 + k]
    for i in range(NA - 1, -1, -1):
        acc = x[x0 + i]
        for j in range(i + 1, NA):
            acc -= w[m0 + i * NA + j] * x[x0 + j]
        x[x0 + i] = acc / w[m0 + i * NA + i]


@njit(cache=True, inline="always")
def _all_finite(v, n):
    """Whether v[:n] is finite."""
    for i in range(n):
        if not math.isfinite(v[i]):
            return False
    return True


@njit(cache=True, inline="always")
def law_into(x, qa, dqa, p, with_theta, w):
    """tau, Theta^' (4-36)/(4-38), z1 and the model's terms at (qa, dqa), estimate x, into
    the scratch ``w`` (``WORK`` entries, contents on entry arbitrary): ``z1`` at
    ``w[:NA]``, ``z2`` at ``w[3 NA:4 NA]``, ``tau`` at ``w[4 NA:5 NA]``, ``Theta^'`` at
    ``w[5 NA:5 NA + NPAR]``; returns the model's ``(q, W, M_r, C_r, G_r)`` (matrices flat,
    row-major). Written out by loops over the scratch: the vectors are short, an array per
    product or a view per vector costs more."""
    oq, o1, o2, og, o4, oB = (offset(p, 0), offset(p, 1), offset(p, 2), offset(p, 3),
                              offset(p, 4), offset(p, 5))
    if with_theta:
        theta = vector(p, 6)
    else:
        theta = w[_THETA:_THETA + NTHETA]
        theta[:] = 0.0
    for i in range(NA):
        z = qa[i] - p[oq + i]
        w[i] = z                                 # z1
        w[NA + i] = -p[o1 + i] * z               # alpha
        w[2 * NA + i] = -p[o1 + i] * dqa[i]      # alpha'
        w[3 * NA + i] = dqa[i] + p[o1 + i] * z   # z2
    q, W, Y, Mr, Cr, Gr = model_terms_into(qa, dqa, w[2 * NA:3 * NA], w[NA:2 * NA], theta,
                                           vector(p, 7), w[_MODEL:])
    for i in range(NA):                          # Y_alpha Theta^ - z1 - c2 z2
        acc = 0.0
        for j in range(NPAR):
            acc += Y[i * NPAR + j] * x[j]
        w[4 * NA + i] = acc - w[i] - p[o2 + i] * w[3 * NA + i]
    if p[o4] != 0.0:                             # - W^T B B^T W z2 / (4 gamma^2)
        for i in range(NJ):
            acc = 0.0
            for j in range(NA):
                acc += W[i * NA + j] * w[3 * NA + j]
            w[_S + i] = acc
        for k in range(M):
            acc = 0.0
            for i in range(NJ):
                acc += p[oB + i * M + k] * w[_S + i]
            w[_S + NJ + k] = acc
        for i in range(NJ):
            acc = 0.0
            for k in range(M):
                acc += p[oB + i * M + k] * w[_S + NJ + k]
            w[_S + NJ + M + i] = acc
        scale = 4.0 * p[o4 + 1] ** 2
        for j in range(NA):
            acc = 0.0
            for i in range(NJ):
                acc += W[i * NA + j] * w[_S + NJ + M + i]
            w[4 * NA + j] -= acc / scale
    for j in range(NPAR):                        # -Gamma Y_alpha^T z2
        acc = 0.0
        for i in range(NA):
            acc += Y[i * NPAR + j] * w[3 * NA + i]
        w[_RATE + j] = -p[og + j] * acc
    return q, W, Mr, Cr, Gr


@njit(cache=True)
def controller_update_into(t, x, u, p, out, w):
    law_into(x, u[:NA], u[NA:], p, False, w)
    for j in range(NPAR):
        out[j] = w[_RATE + j]
    return out


@njit(cache=True)
def controller_output_into(t, x, u, p, out, w):
    law_into(x, u[:NA], u[NA:], p, False, w)
    for j in range(NA):
        out[j] = w[4 * NA + j]
    return out


@njit(cache=True)
def controller_update(t, x, u, p):
    return controller_update_into(t, x, u, p, np.empty(NPAR), np.empty(WORK))


@njit(cache=True)
def controller_output(t, x, u, p):
    return controller_output_into(t, x, u, p, np.empty(NA), np.empty(WORK))


@njit(cache=True)
def loop_update_into(t, x, u, p, out, w):
    q, W, Mr, Cr, Gr = law_into(x[2 * NA:], x[:NA], x[NA:2 * NA], p, True, w)
    oB = offset(p, 5)
    for i in range(NJ):                          # the joint torques B d
        acc = 0.0
        for j in range(M):
            acc += p[oB + i * M + j] * u[j]
        w[_BD + i] = acc
    for i in range(NA):                          # tau + W^T B d - C_r q_a' - G_r
        acc = w[4 * NA + i]
        for j in range(NJ):
            acc += W[j * NA + i] * w[_BD + j]
        for j in range(NA):
            acc -= Cr[i * NA + j] * x[NA + j]
        acc -= Gr[i]
        out[NA + i] = acc
    regular = True
    for i in range(NA * NA):
        w[_MR + i] = Mr[i]
        regular = regular and math.isfinite(Mr[i])
    if not regular and _all_finite(x, 2 * NA):
        out[:] = np.nan           # NaN terms at finite angles and rates: a pose the model refuses
        return out
    for i in range(NA):
        out[i] = x[NA + i]
    if regular:
        _solve_in_place(w, _MR, out, NA)
    else:                         # a diverged state: the solve couples every acceleration
        for i in range(NA):
            out[NA + i] = np.nan
    for j in range(NPAR):
        out[2 * NA + j] = w[_RATE + j]
    return out


@njit(cache=True)
def loop_output_into(t, x, u, p, out, w):
    q, W, Mr, Cr, Gr = law_into(x[2 * NA:], x[:NA], x[NA:2 * NA], p, False, w)
    for i in range(NJ):
        out[i] = q[i]
    for i in range(NA):
        out[NJ + i] = x[NA + i]
        out[NJ + NA + i] = w[4 * NA + i]
        out[NJ + 2 * NA + i] = w[i]
    return out


@njit(cache=True)
def loop_update(t, x, u, p):
    return loop_update_into(t, x, u, p, np.empty(x.size), np.empty(WORK))


@njit(cache=True)
def loop_output(t, x, u, p):
    return loop_output_into(t, x, u, p, np.empty(NJ + 3 * NA), np.empty(WORK))
'''

#: The sizes of one generated module (the head of :data:`SOURCE`).
SIZES_SOURCE = "NA, NJ, M, NPAR, NTHETA, NWORK = {}, {}, {}, {}, {}, {}\n"


def has_numba_terms(model: Any) -> bool:
    """Whether a robot model offers compiled terms (a ``numba_terms`` method)."""
    return callable(getattr(model, "numba_terms", None))


def _kernel(model: Any, q_d: np.ndarray, gains: Any, B: np.ndarray, theta: np.ndarray,
            loop: bool) -> Kernel:
    """The kernel of a controller (``loop`` False) or closed loop over the generated module of
    the model's terms and these sizes (one file per model function and sizes, cached)."""
    ns = {"vector": vector, "matrix": matrix, "scalar": scalar, "offset": offset}
    if callable(getattr(model, "numba_terms_into", None)):
        fn, p_model, nwork = model.numba_terms_into()
        ns["model_terms_into"], source = fn, SOURCE
    else:
        fn, p_model = model.numba_terms()
        nwork = 0
        ns["model_terms"], source = fn, ADAPTER_SOURCE + SOURCE
    q_d, B = np.asarray(q_d, dtype=float).reshape(-1), np.atleast_2d(np.asarray(B, dtype=float))
    theta = np.asarray(theta, dtype=float).reshape(-1)
    sizes = (q_d.size, B.shape[0], B.shape[1], np.size(gains.adaptation_gain), theta.size,
             int(nwork))
    module = cached_module(SIZES_SOURCE.format(*sizes) + source, ns, "adaptctl_robot_law",
                           _kernel_fingerprint(fn))
    add = gains.gamma is not None
    params = pack_params(q_d, gains.c1, gains.c2, gains.adaptation_gain,
                         [1.0 if add else 0.0, gains.gamma if add else 1.0], B, theta, p_model)
    if loop:
        return Kernel(module.loop_output, module.loop_update, params, feedthrough=False,
                      output_into=module.loop_output_into,
                      update_into=module.loop_update_into, work_size=module.WORK)
    return Kernel(module.controller_output, module.controller_update, params,
                  feedthrough=True, output_into=module.controller_output_into,
                  update_into=module.controller_update_into, work_size=module.WORK)


def controller_kernel(model: Any, q_d: np.ndarray, gains: Any, B: np.ndarray) -> Kernel:
    """Kernel of :func:`robot_add_controller` / :func:`robot_plain_controller` (its
    :class:`~adaptctl.mrac.disturbance_decoupling.RobotGains` decide (4-36) or (4-38)).

    Examples
    --------
    >>> from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel
    >>> from adaptctl.mrac.disturbance_decoupling import RobotGains, robot_add_controller
    >>> model = FiveBarModel()
    >>> k = controller_kernel(model, QD_THESIS[:2], RobotGains.build(2, 10), np.eye(4, 2))
    >>> u, x = np.array([0.1, 0.2, 0.3, 0.4]), model.theta0
    >>> ctrl = robot_add_controller(model, QD_THESIS[:2])
    >>> bool(np.allclose(k.output(0.0, x, u, k.params), ctrl.output(0.0, x, u)))
    True
    """
    return _kernel(model, q_d, gains, B, np.zeros(model.n_params), loop=False)


def closed_loop_kernel(model: Any, theta: np.ndarray, q_d: np.ndarray, gains: Any,
                       B: np.ndarray) -> Kernel:
    """Kernel of :func:`robot_closed_loop` (the robot with true parameters ``theta``).

    Examples
    --------
    >>> from adaptctl.plants.five_bar import QD_THESIS, FiveBarModel, FiveBarParameters
    >>> from adaptctl.mrac.disturbance_decoupling import RobotGains, robot_closed_loop
    >>> model, theta = FiveBarModel(), FiveBarParameters().theta
    >>> k = closed_loop_kernel(model, theta, QD_THESIS[:2], RobotGains.build(2, 10),
    ...                        np.eye(4, 2))
    >>> loop = robot_closed_loop(model, theta, QD_THESIS[:2])
    >>> x, u = loop.x0 + 0.01, np.array([0.5, -0.5])
    >>> bool(np.allclose(k.update(0.0, x, u, k.params), loop.dynamics(0.0, x, u)))
    True
    """
    return _kernel(model, q_d, gains, B, theta, loop=True)


#: The ADD controller of :func:`adaptctl.mrac.disturbance_decoupling.design_add` over the globals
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
    """Kernel of the controller block of :func:`adaptctl.mrac.disturbance_decoupling.design_add`:
    ``Theta^'`` and ``u`` (the regular feedback ``D(x) xi = [v - b(x); -F(x)]``) from the
    laws in the DAE's state, compiled from their sympy forms.

    Examples
    --------
    >>> from adaptctl.mrac.disturbance_decoupling import design_add
    >>> from adaptctl.analysis.dae import cartesian_pendulum
    >>> from adaptctl.analysis.simulation.kernels import kernel_of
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
    :meth:`~adaptctl.mrac.disturbance_decoupling.LowerTriangularSystem.plant`,
    :func:`~adaptctl.mrac.disturbance_decoupling.design_add_backstepping` (controller and
    :meth:`~adaptctl.mrac.disturbance_decoupling.BacksteppingDesign.closed_loop`) and
    :meth:`~adaptctl.mrac.disturbance_decoupling.ADDDesign.standardized_closed_loop`.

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
