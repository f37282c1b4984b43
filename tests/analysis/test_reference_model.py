"""``Interactor.reference_model()`` for interactors that are not row reduced.

An interactor row may have an off-diagonal entry of higher degree than its diagonal entry
(a row of low relative degree whose leading Markov row depends on an earlier row of higher
relative degree); ``W_m = xi_m^-1`` is still strictly proper and stable. Checked against
independent evidence: ``W_m(D) xi_m(D) = I`` at many points, and the order against
``control.minreal`` of a transfer-function realisation of the adjugate formula.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from adaptctl.analysis import interactor
from adaptctl.analysis.errors import RankDropError
from adaptctl.analysis.interactor import _inverse_realisation
from adaptctl.mrac import (
    ldu_parameters,
    matching_closed_loop,
    output_tracking_gains,
    sdu_parameters,
)

# the adjugate's transfer functions have tiny leading numerator coefficients (cancellations)
pytestmark = pytest.mark.filterwarnings("ignore:Badly conditioned filter coefficients")


def value(sys: control.StateSpace, s: complex) -> np.ndarray:
    n = sys.nstates
    return np.asarray(sys.C) @ np.linalg.solve(s * np.eye(n) - np.asarray(sys.A), sys.B)


def is_row_reduced(xi) -> bool:
    """Every entry of row i has degree <= l_i."""
    asc = xi.coeffs[:, :, ::-1]
    return all(not np.any(np.abs(asc[i, :, l + 1:]) > 1e-9 * np.abs(asc[i]).max())
               for i, l in enumerate(xi.degrees))


def adjugate_realisation(xi) -> control.StateSpace:
    """``xi^-1 = adj(xi) / det(xi)`` entry by entry as transfer functions, then ``ss``.

    ``xi`` is lower triangular, so ``det = prod d_i`` and the cofactors are products of
    polynomial entries; this realisation is not minimal (one denominator per entry).
    """
    M = xi.M
    P = [[np.poly1d(np.trim_zeros(xi.coeffs[i, j], "f") if np.any(xi.coeffs[i, j]) else [0.0])
          for j in range(M)] for i in range(M)]

    def det(rows, cols):
        if len(rows) == 1:
            return P[rows[0]][cols[0]]
        total = np.poly1d([0.0])
        for k, c in enumerate(cols):
            minor = det(rows[1:], cols[:k] + cols[k + 1:])
            total = total + (-1) ** k * P[rows[0]][c] * minor
        return total

    full = det(list(range(M)), list(range(M)))
    num = [[None] * M for _ in range(M)]
    for i in range(M):
        for j in range(M):                            # (xi^-1)_ij = (-1)^(i+j) M_ji / det
            rows = [r for r in range(M) if r != j]
            cols = [c for c in range(M) if c != i]
            cof = det(rows, cols) if M > 1 else np.poly1d([1.0])
            num[i][j] = list(((-1) ** (i + j) * cof).coeffs)
    den = [[list(full.coeffs)] * M for _ in range(M)]
    return control.ss(control.tf(num, den, dt=xi.dt or 0))


@st.composite
def dependent_plants(draw, discrete: bool = False):
    """Random square plants whose leading Markov rows are dependent, in several patterns.

    ``low_after_high``: row i has relative degree 1, row 0 relative degree 2 and
    ``c_i B`` is a multiple of ``c_0 A B`` (the pattern that breaks row reducedness);
    ``equal``: ``c_i B`` is a multiple of ``c_0 B``; ``chain`` (M = 3): both.
    """
    pattern = draw(st.sampled_from(["low_after_high", "low_after_high", "equal", "chain"]))
    M = 3 if pattern == "chain" else draw(st.integers(2, 3))
    n = draw(st.integers(M + 2, 6))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if discrete:
        A = rng.standard_normal((n, n))
        A *= 0.9 / max(1e-9, np.abs(np.linalg.eigvals(A)).max())
    else:
        A = rng.standard_normal((n, n)) / np.sqrt(n) - 0.5 * np.eye(n)
    B = rng.standard_normal((n, M))
    null = np.linalg.svd(B.T)[2][M:]                 # rows c with c B = 0
    C = rng.standard_normal((M, n))
    k = rng.uniform(0.5, 2.0)
    if pattern in ("low_after_high", "chain"):
        C[0] = rng.standard_normal(null.shape[0]) @ null                       # sigma_0 = 2
        C[1] = k * C[0] @ A + rng.standard_normal(null.shape[0]) @ null
    if pattern == "equal":
        C[-1] = k * C[0] + rng.standard_normal(null.shape[0]) @ null
    if pattern == "chain":
        C[2] = rng.uniform(0.5, 2.0) * C[1] + rng.standard_normal(null.shape[0]) @ null
    P = control.ss(A, B, C, np.zeros((M, M)), dt=0.1 if discrete else 0)
    G1 = value(P, 1.7 + 0.3j if discrete else 0.7 + 0.3j)
    assume(np.linalg.cond(G1) < 1e6)
    return P


def check_reference_model(P: control.StateSpace, a: float) -> None:
    try:
        xi = interactor(P, a=a)
    except RankDropError:                             # numerically rank deficient draw
        assume(False)
    W = xi.reference_model()
    M = P.noutputs
    assert W.dt == P.dt and W.nstates == sum(xi.degrees)
    assert np.all(np.asarray(W.D) == 0)
    # stable: the poles are the roots of prod d_i = (D + a)^(sum l_i)
    charpoly = np.poly(np.full(W.nstates, -a))
    np.testing.assert_allclose(np.poly(W.A), charpoly, rtol=1e-7,
                               atol=1e-7 * np.abs(charpoly).max())
    # W_m(D) xi_m(D) = I at many points
    rng = np.random.default_rng(0)
    for s in rng.uniform(-3, 3, 12) + 1j * rng.uniform(-3, 3, 12):
        X = xi(s)
        err = np.abs(value(W, s) @ X - np.eye(M)).max()
        assert err < 1e-8 * (1 + np.abs(X).max())
    # strictly proper: D W_m(D) stays bounded as D grows
    big = [np.abs(r * value(W, r)).max() for r in (1e4, 1e6)]
    assert big[1] < 2 * big[0] + 1e-9
    # the order is the McMillan degree: an independent realisation, minimised, has as many
    # states (and the same transfer matrix)
    ref = control.minreal(adjugate_realisation(xi), tol=1e-6, verbose=False)
    assert ref.nstates == W.nstates
    for s in (0.4 + 1.3j, 2.5):
        np.testing.assert_allclose(value(ref, s), value(W, s), rtol=1e-5, atol=1e-7)
    # controllable and observable (minimal)
    assert np.linalg.matrix_rank(control.ctrb(W.A, W.B)) == W.nstates
    assert np.linalg.matrix_rank(control.obsv(W.A, W.C)) == W.nstates


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(P=dependent_plants(), a=st.floats(0.5, 3.0))
def test_reference_model_of_dependent_plants_continuous(P, a):
    check_reference_model(P, a)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(P=dependent_plants(discrete=True), a=st.floats(-0.7, 0.7))
def test_reference_model_of_dependent_plants_discrete(P, a):
    check_reference_model(P, a)


def minimum_phase_non_row_reduced() -> control.StateSpace:
    """``G = [[1/(s+1)^2, 1/(s+2)^2], [1/(s+3), 1/(s+4)]]``: row 0 has relative degree 2,
    row 1 relative degree 1 with ``G_1`` row 1 = ``G_2`` row 0 = ``[1, 1]``; the zeros are the
    roots of ``s^2 + 7 s + 8`` (both negative)."""
    return control.ss(control.tf([[[1], [1]], [[1], [1]]],
                                 [[[1, 2, 1], [1, 4, 4]], [[1, 3], [1, 4]]]))


def test_regression_not_row_reduced_interactor_has_a_reference_model():
    P = minimum_phase_non_row_reduced()
    xi = interactor(P)
    # hand derivation: h_21 = -(s + 1)^3 has degree 3 > l_2 = 2
    assert xi.degrees == [2, 2] and not is_row_reduced(xi)
    np.testing.assert_allclose(xi.coeffs[1, 0], [-1, -3, -3, -1], atol=1e-9)
    W = xi.reference_model()                          # raised "not row reduced" before
    assert W.nstates == 4
    for s in (0.5j, 1 + 2j, 3.0):
        np.testing.assert_allclose(value(W, s), np.linalg.inv(xi(s)), atol=1e-9)


def test_design_functions_work_on_a_non_row_reduced_plant():
    P = minimum_phase_non_row_reduced()
    Wm = interactor(P).reference_model()
    K1, K2 = output_tracking_gains(P)
    loop = matching_closed_loop(P, K1, K2)
    for s in (0.3j, 1.0 + 0.5j):
        np.testing.assert_allclose(value(loop, s), value(Wm, s), atol=1e-8)
    for params in (ldu_parameters(P), sdu_parameters(P)):
        np.testing.assert_allclose(params.K1, K1, atol=1e-8)
        np.testing.assert_allclose(params.K2, K2, atol=1e-8)


def test_inverse_realisation_refuses_an_improper_inverse():
    # xi = [[s + 1, 0], [s^2, s + 1]]: xi^-1 has the entry -s^2/(s+1)^2, which is not strictly
    # proper (no strictly proper plant has this interactor)
    coeffs = np.array([[[0.0, 1.0, 1.0], [0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]])
    with pytest.raises(RankDropError, match="not strictly proper"):
        _inverse_realisation(coeffs, [1, 1])
