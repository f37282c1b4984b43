"""numba kernel of the index-reduced DAE model
(:meth:`adaptctl.analysis.dae.Regularization.to_iosystem`).

The fused symbolic forms of :class:`adaptctl.analysis.dae.numeric.NumericDAE` (``[H | F + G u + Phi
theta + Psi w]`` at ``z = 0``, the state derivative ``x'`` and the outputs ``h``) compiled by
:func:`adaptctl.analysis.simulation.sympy_kernels.sympy_function`; the update solves ``H z = -r_0``
by Gaussian elimination with partial pivoting. Where :meth:`NumericDAE.xdot_solved` raises
(``H`` singular) the kernel returns NaN, and the numba engine evaluates the Python function
there (which raises its named error). A non-finite value in ``[H | r_0]`` (a diverging
simulation) makes ``z`` NaN, and ``x'`` NaN where it depends on ``z`` or on that value, as in
the Python function.

Parameter vector (:func:`adaptctl.analysis.simulation.kernels.pack_params`): ``theta``, the sizes
``(nu, nz, nw)`` and the positions of the states appended to the outputs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from adaptctl.analysis.simulation.kernels import Kernel, pack_params
from adaptctl.analysis.simulation.numba_codegen import _kernel_fingerprint
from adaptctl.analysis.simulation.numba_params import index, vector
from adaptctl.analysis.simulation.sympy_kernels import cached_module, sympy_function

__all__ = ["SOURCE", "STANDARD_SOURCE", "reduced_kernel", "standard_x_kernel",
           "standard_zeta_kernel"]

#: The kernel over the globals ``hr`` (``[H | r_0]`` row-major), ``xd`` (``x'``), ``ho`` (``h``).
SOURCE = '''
import numpy as np
from numba import njit


@njit(cache=True)
def update(t, x, u, p):
    th, sizes = vector(p, 0), vector(p, 1)
    nu, nw = int(sizes[0]), int(sizes[2])
    return reduced_xdot(x, u[:nu].copy(), u[nu:nu + nw].copy(), th, int(sizes[1]))


@njit(cache=True)
def _newton_solve(J, r):
    """J d = r by elimination with partial pivoting; NaN if J is singular."""
    n = r.size
    M = J.copy()
    d = r.copy()
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[piv, k]):
                piv = i
        if M[piv, k] == 0.0:
            return np.full(n, np.nan)
        if piv != k:
            for j in range(n):
                M[k, j], M[piv, j] = M[piv, j], M[k, j]
            d[k], d[piv] = d[piv], d[k]
        for i in range(k + 1, n):
            q = M[i, k] / M[k, k]
            for j in range(k + 1, n):
                M[i, j] -= q * M[k, j]
            d[i] -= q * d[k]
    for i in range(n - 1, -1, -1):
        acc = d[i]
        for j in range(i + 1, n):
            acc -= M[i, j] * d[j]
        d[i] = acc / M[i, i]
    return d


@njit(cache=True)
def reduced_xdot(x, uu, ww, th, nz):
    """x' with z from H z = -r_0: NaN where H is singular; z NaN where [H | r_0] is not
    finite (the solve couples every entry), x' NaN where it depends on z or that value."""
    z = np.zeros(nz)
    if nz:
        Hr = hr(x, uu, z, th, ww)
        M = Hr.reshape((nz, nz + 1)).copy()
        if not np.all(np.isfinite(M)):
            z[:] = np.nan                             # a diverged state
        else:
            z = _newton_solve(M[:, :nz], -M[:, nz])   # NaN where H is singular
            if not np.all(np.isfinite(z)):
                return np.full(x.size, np.nan)
    return xd(x, uu, z, th, ww)


@njit(cache=True)
def output(t, x, u, p):
    extra = vector(p, 2)
    y0 = ho(x)
    y = np.empty(y0.size + extra.size)
    y[:y0.size] = y0
    for k in range(extra.size):
        y[y0.size + k] = x[index(p, 2, k)]
    return y
'''


def reduced_kernel(num, extra_states: Sequence[int], theta: np.ndarray) -> Kernel:
    """Kernel of ``to_iosystem`` (without ``include_algebraic``) of a :class:`NumericDAE`.

    Examples
    --------
    >>> import control
    >>> from adaptctl.analysis.dae import cartesian_pendulum, regularize
    >>> reg = regularize(cartesian_pendulum())
    >>> sys = reg.to_iosystem(theta=[0.0], stabilization="baumgarte", alpha=5.0)
    >>> from adaptctl.analysis.simulation.kernels import kernel_of
    >>> k = kernel_of(sys)
    >>> x, u = np.array([0.6, -0.8, 0.1, 0.2]), np.array([0.3, -0.1])
    >>> bool(np.allclose(k.update(0.0, x, u, k.params), sys.dynamics(0.0, x, u)))
    True
    """
    dae = num.dae
    groups = num.groups
    fns = dict(hr=sympy_function(groups, list(num.H_r0), "dae_hr"),
               xd=sympy_function(groups, list(dae.xdot), "dae_xdot"),
               ho=sympy_function([list(dae.x)], list(dae.h), "dae_h"),
               vector=vector, index=index)
    prints = "".join(_kernel_fingerprint(fns[k]) for k in ("hr", "xd", "ho"))
    module = cached_module(SOURCE, fns, "adaptctl_dae_kernel", prints)
    params = pack_params(np.asarray(theta, dtype=float).reshape(-1),
                         [num.nu, num.nz, num.nw], np.asarray(extra_states, dtype=float))
    return Kernel(module.output, module.update, params, feedthrough=False)


#: :data:`SOURCE` and the regular feedback ``D(x) xi = [v - b(x); -F(x)]`` (global ``fb``,
#: ``[D | -b; -F]`` row-major) of :meth:`adaptctl.analysis.dae.Standardization.to_iosystem` in
# ``x``.
STANDARD_SOURCE = SOURCE + '''

@njit(cache=True)
def standard_update(t, x, u, p):
    th, sizes = vector(p, 0), vector(p, 1)
    nu, nz, nw, m = int(sizes[0]), int(sizes[1]), int(sizes[2]), int(sizes[3])
    rows = nu + nz
    D = fb(x).reshape((rows, rows + 1))
    A = D[:, :rows].copy()
    b = D[:, rows].copy()
    for i in range(m):
        b[i] += u[i]
    if np.all(np.isfinite(A)) and np.all(np.isfinite(b)):
        uu = np.linalg.solve(A, b)[:nu].copy()
    else:
        uu = np.full(nu, np.nan)          # a diverged state: the solve couples every entry
    return reduced_xdot(x, uu, u[m:m + nw].copy(), th, nz)



@njit(cache=True)
def inverse_transform(s, p):
    """x on the manifold with coordinates s (Standardization.inverse_transform: Newton with
    continuation from the operating point); NaN where it does not converge."""
    x0 = vector(p, 2)
    n = x0.size
    if not np.all(np.isfinite(s)):
        return np.full(n, np.nan)         # a diverged state: x depends on every coordinate
    target = np.zeros(n)
    target[:s.size] = s
    start = tt(x0)
    steps = max(1, int(np.ceil(np.linalg.norm(target - start) / CONTINUATION)))
    x = x0.copy()
    for k in range(1, steps + 1):
        goal = start + (target - start) * (k / steps)
        tol = 1e-13 if k == steps else 1e-8
        done = False
        for _ in range(50):
            r = tt(x) - goal
            if np.max(np.abs(r)) <= tol:
                done = True
                break
            x -= _newton_solve(jj(x).reshape((n, n)), r)
        if not done and not np.max(np.abs(tt(x) - goal)) <= 1e3 * tol:
            return np.full(n, np.nan)
    return x


@njit(cache=True)
def zeta_update(t, s, u, p):
    """The lower-triangular form (2-46) at x = inverse_transform(s); the eta rows are the
    regular DAE's x' under the regular feedback."""
    th, sizes = vector(p, 0), vector(p, 1)
    nw, m, neta = int(sizes[2]), int(sizes[3]), vector(p, 3).size
    x = inverse_transform(s, p)
    nc = s.size - neta
    out = np.empty(s.size)
    out[:nc] = tri(x, s[:nc].copy(), u[:m].copy(), th, u[m:m + nw].copy())
    if neta:
        rate = standard_update(t, x, u, p)
        for k in range(neta):
            out[nc + k] = rate[index(p, 3, k)]
    return out


@njit(cache=True)
def zeta_output(t, s, u, p):
    return ho(inverse_transform(s, p))
'''


def standard_x_kernel(std, theta: np.ndarray) -> Kernel:
    """Kernel of :meth:`~adaptctl.analysis.dae.Standardization.to_iosystem` with ``coordinates='x'``
    (the regular DAE under the regular feedback, parameters ``theta``).

    Examples
    --------
    >>> from adaptctl.analysis.dae import cartesian_pendulum, standardize
    >>> std = standardize(cartesian_pendulum(), point=[0.0, -1.0, 0.0, 0.0])
    >>> sys = std.to_iosystem(theta=[0.0], coordinates="x")
    >>> from adaptctl.analysis.simulation.kernels import kernel_of
    >>> k = kernel_of(sys)
    >>> x, u = np.array([0.6, -0.8, 0.1, 0.2]), np.array([0.3, -0.1])
    >>> bool(np.allclose(k.update(0.0, x, u, k.params), sys.dynamics(0.0, x, u)))
    True
    """
    num = std.regularization.numeric
    dae = num.dae
    X = list(dae.x)
    feedback = std.decoupling_matrix.row_join((-std.b).col_join(-dae.F))
    fns = dict(hr=sympy_function(num.groups, list(num.H_r0), "dae_hr"),
               xd=sympy_function(num.groups, list(dae.xdot), "dae_xdot"),
               ho=sympy_function([X], list(dae.h), "dae_h"),
               fb=sympy_function([X], list(feedback), "dae_feedback"),
               vector=vector, index=index)
    prints = "".join(_kernel_fingerprint(fns[k]) for k in ("hr", "xd", "ho", "fb"))
    module = cached_module(STANDARD_SOURCE, fns, "adaptctl_dae_standard", prints)
    params = pack_params(np.asarray(theta, dtype=float).reshape(-1),
                         [num.nu, num.nz, num.nw, len(std.chains)], np.zeros(0))
    return Kernel(module.output, module.standard_update, params, feedthrough=False)


def standard_zeta_kernel(std, theta: np.ndarray) -> Kernel:
    """Kernel of :meth:`~adaptctl.analysis.dae.Standardization.to_iosystem` in ``(zeta, eta)``.

    ``x`` from the coordinates by the Newton continuation of
    :meth:`~adaptctl.analysis.dae.Standardization.inverse_transform`; the right-hand side is,
    as in the Python system, the lower-triangular form (2-46) term by term
    (:attr:`~adaptctl.analysis.dae.Standardization.lower_triangular`: ``zeta_i^j' =
    zeta_i^(j+1) + phi_i^j theta + psi_i^j w`` with ``phi, psi`` at ``x``) and, for ``eta``,
    the regular DAE's ``x'`` under the regular feedback. A non-finite coordinate makes ``x``
    NaN; a value is NaN where it depends on a non-finite value (``zeta1_1' = zeta1_2`` stays
    finite under a NaN ``v``).

    Examples
    --------
    >>> from adaptctl.analysis.dae import cartesian_pendulum, standardize
    >>> std = standardize(cartesian_pendulum(), point=[0.0, -1.0, 0.0, 0.0])
    >>> sys = std.to_iosystem(theta=[0.0])
    >>> from adaptctl.analysis.simulation.kernels import kernel_of
    >>> k = kernel_of(sys)
    >>> s, u = np.array([0.3, 0.1]), np.array([0.3, -0.1])
    >>> bool(np.allclose(k.update(0.0, s, u, k.params), sys.dynamics(0.0, s, u)))
    True
    """
    from adaptctl.analysis.dae.numeric import CONTINUATION_STEP

    num = std.regularization.numeric
    dae = num.dae
    X = list(dae.x)
    coords = std.zeta.col_join(std.eta).col_join(std.hidden)
    feedback = std.decoupling_matrix.row_join((-std.b).col_join(-dae.F))
    zeta = [sp.Symbol(name) for name in std.zeta_names]        # lower_triangular's symbols
    v = [sp.Symbol(f"v{i + 1}") for i in range(len(std.chains))]
    fns = dict(hr=sympy_function(num.groups, list(num.H_r0), "dae_hr"),
               xd=sympy_function(num.groups, list(dae.xdot), "dae_xdot"),
               ho=sympy_function([X], list(dae.h), "dae_h"),
               fb=sympy_function([X], list(feedback), "dae_feedback"),
               tt=sympy_function([X], list(coords), "dae_coordinates"),
               jj=sympy_function([X], list(coords.jacobian(sp.Matrix(X))), "dae_coordinates_jac"),
               tri=sympy_function([X, zeta, v, list(dae.theta), list(dae.w)],
                                  list(std.lower_triangular), "dae_lower_triangular"),
               vector=vector, index=index, CONTINUATION=float(CONTINUATION_STEP))
    prints = "".join(_kernel_fingerprint(fns[k])
                     for k in ("hr", "xd", "ho", "fb", "tt", "jj", "tri"))
    module = cached_module(STANDARD_SOURCE, fns, "adaptctl_dae_standard", prints)
    params = pack_params(np.asarray(theta, dtype=float).reshape(-1),
                         [num.nu, num.nz, num.nw, len(std.chains)],
                         np.array([std.point[x] for x in X], dtype=float),
                         np.asarray(std.eta_index, dtype=float))
    return Kernel(module.zeta_output, module.zeta_update, params, feedthrough=False)
