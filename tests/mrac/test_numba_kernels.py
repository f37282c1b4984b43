"""Numba kernels of the output-tracking controllers against the laws' Python functions.

Slow: compiling the controller kernels takes tens of seconds (once per machine with numba's
cache). Every variant of the law is covered: LDU and SDU estimators, with and without an
adaptive inverse, continuous and (LDU) discrete time with the paper's and the weighted per-row
normalisation and with least-squares adaptation, states near and beyond the projection box.
"""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis import interactor
from adaptctl.analysis.simulation.kernels import kernel_of
from adaptctl.mrac import (
    LeastSquares,
    Normalisation,
    ldu_adaptive_controller,
    sdu_adaptive_controller,
)
from adaptctl.plants import aircraft_lateral

pytestmark = pytest.mark.slow


def controllers():
    out = {}
    for dt in (None, 0.05):
        P = aircraft_lateral(outputs=("psi", "phi"), dt=dt)
        xi = interactor(P, a=-float(np.exp(-0.5 * dt))) if dt else interactor(P, a=0.5)
        for inverse in (True, False):
            box = ([0.5, 0.0, 0.5, -0.3], [2.0, 0.3, 2.0, 0.0]) if inverse else None
            out[("ldu", dt, inverse)] = ldu_adaptive_controller(
                xi, P.nstates, [-1.0, 1.0], inverse=inverse, theta_n_bounds=box,
                **(dict(d0=(0.04, 0.05)) if dt else {}))
            if dt:                                # the weighted per-row m_i^2 of design_mrac
                nt = out[("ldu", dt, inverse)].law.n_theta
                rng = np.random.default_rng(7)
                nz = Normalisation(constant=rng.uniform(1e-3, 1e-1, 2),
                                   zeta=rng.uniform(0.1, 10.0, nt), chi=rng.uniform(0.6, 2, 2),
                                   eta=rng.uniform(0.6, 2, 1), per_row=True)
                out[("ldu-per-row", dt, inverse)] = ldu_adaptive_controller(
                    xi, P.nstates, [-1.0, 1.0], inverse=inverse, theta_n_bounds=box,
                    d0=(0.04, 0.05), normalisation=nz)
                out[("ldu-least-squares", dt, inverse)] = ldu_adaptive_controller(
                    xi, P.nstates, [-1.0, 1.0], inverse=inverse, theta_n_bounds=box,
                    d0=(0.04, 0.05), normalisation=replace(nz, zeta=np.zeros(nt)),
                    least_squares=LeastSquares(weight=[0.03, 0.04], rate=[0.02, 0.05],
                                               cap=1e3))
            if not dt:                            # the SDU design is continuous-time only
                out[("sdu", dt, inverse)] = sdu_adaptive_controller(
                    xi, P.nstates, [-1.0, 1.0], inverse=inverse, theta_n_bounds=box)
    return out


CONTROLLERS = controllers()
KEYS = sorted(CONTROLLERS, key=str)


@settings(max_examples=15, deadline=None)
@given(key=st.sampled_from(KEYS), seed=st.integers(0, 2**32 - 1),
       scale=st.sampled_from([1e-3, 0.1, 1.0]))
def test_kernel_equals_python_law(key, seed, scale):
    ctrl = CONTROLLERS[key]
    kernel = kernel_of(ctrl)
    rng = np.random.default_rng(seed)
    x = ctrl.x0 + scale * rng.normal(size=ctrl.nstates)
    law = ctrl.law
    if law.ls is not None:                # a learned metric: symmetric positive definite G_i
        for i, q in enumerate(law.s.sizes):
            A = rng.normal(size=(q, q))
            x[law.plan.G_rows[i]:law.plan.G_rows[i] + q * q] = (A @ A.T + 0.1 * np.eye(q)).ravel()
    u = scale * rng.normal(size=ctrl.ninputs)
    for got, want, into in (
            (kernel.update(0.0, x, u, kernel.params), ctrl.updfcn(0.0, x, u, {}),
             kernel.update_into),
            (kernel.output(0.0, x, u, kernel.params), ctrl.outfcn(0.0, x, u, {}),
             kernel.output_into)):
        np.testing.assert_allclose(got, want, rtol=1e-12,
                                   atol=1e-13 * max(1.0, float(np.max(np.abs(want)))))
        # the in-place form writes the same values, whatever its output and scratch held
        out = rng.normal(size=got.size)
        into(0.0, x, u, kernel.params, out, rng.normal(size=kernel.work_size) * 1e300)
        np.testing.assert_array_equal(out, got)
