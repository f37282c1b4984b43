"""Interactor matrix, relative degrees and high-frequency gain, checked against independent
evidence: the limit of xi_m(D) G(D) at large |D|, determinants, hand-derived examples."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from adaptctl.analysis import high_frequency_gain, interactor, relative_degrees
from adaptctl.mrac import leading_minors
from adaptctl.plants import aircraft_lateral


def example_plant() -> control.TransferFunction:
    """G = [[1/(s+1), 1/(s+2)], [1/(s+3), 1/(s+4)]] (Wolovich-Falb's non-diagonal example)."""
    return control.tf([[[1], [1]], [[1], [1]]], [[[1, 1], [1, 2]], [[1, 3], [1, 4]]])


def transfer_value(sys: control.StateSpace, s: complex) -> np.ndarray:
    n = sys.nstates
    return np.asarray(sys.C) @ np.linalg.solve(s * np.eye(n) - np.asarray(sys.A), sys.B)


def richardson_limit(f, radius: float, direction: complex) -> np.ndarray:
    """Limit of f(D) as |D| -> oo along ``direction`` assuming f = K + c/D + O(1/D^2)."""
    return 2 * f(2 * radius * direction) - f(radius * direction)


# --------------------------------------------------------------------------------------------
# worked examples


def test_nondiagonal_example_degrees_and_kp():
    for a in (1.0, 2.0, 0.5):
        xi = interactor(example_plant(), a=a)
        assert xi.degrees == [1, 3]
        assert not xi.is_diagonal
        np.testing.assert_allclose(xi.Kp, [[1, 1], [6 - 2 * a, 8 - 2 * a]], atol=1e-9)


def test_nondiagonal_example_xi_itself():
    # hand derivation with (s + a): h_21 = -(s + a)^3 + 2 (s + a)^2, d_2 = (s + a)^3
    xi = interactor(example_plant(), a=1.0)
    expected = np.zeros((2, 2, 4))
    expected[0, 0] = [0, 0, 1, 1]  # s + 1
    expected[1, 0] = np.polyadd(-np.poly([-1, -1, -1]), 2 * np.poly([-1, -1]))
    expected[1, 1] = np.poly([-1, -1, -1])
    np.testing.assert_allclose(xi.coeffs, expected, atol=1e-9)
    np.testing.assert_allclose(xi.coeffs[1, 0], [-1, -1, 1, 1], atol=1e-9)
    # xi(s) G(s) -> K_p
    G = control.ss(example_plant())
    for s in (1e3, 1e3j, -1e3 + 1e3j):
        err = np.abs(xi(s) @ transfer_value(G, s) - xi.Kp).max()
        assert err < 50 / abs(s)


def test_nondiagonal_example_reference_model_is_inverse():
    xi = interactor(example_plant(), a=2.0)
    W = xi.reference_model()
    assert W.nstates == sum(xi.degrees)
    assert np.all(np.asarray(W.D) == 0)
    assert np.all(np.real(W.poles()) < 0)
    for s in (0.5j, 1 + 2j, 3.0):
        np.testing.assert_allclose(transfer_value(W, s), np.linalg.inv(xi(s)), atol=1e-9)
    assert W.input_labels == ["r[0]", "r[1]"]
    assert W.output_labels == ["y_m[0]", "y_m[1]"]


def test_reference_model_is_exact_where_entries_share_repeated_roots():
    # xi_m = [[s+1, 0], [-c (s+1)^2, (s+1)^2]]: W_21 = c/(s+1) after cancelling (s+1)^2, which
    # a transfer-function realisation does only to about eps^(1/3)
    c = 1.15480448
    G = control.ss(control.tf([[[1], [0]], [[c, 2 * c, c], [1]]],
                              [[[1, 1], [1]], [[1, 3, 3, 1], [1, 2, 1]]]))
    xi = interactor(G)
    assert xi.degrees == [1, 2] and not xi.is_diagonal
    W = xi.reference_model()
    assert W.nstates == 3
    np.testing.assert_allclose(W.dcgain(), [[1.0, 0.0], [c, 1.0]], rtol=1e-13, atol=1e-14)
    for s in (0.0, 1j, 2 + 3j):
        np.testing.assert_allclose(transfer_value(W, s) @ xi(s), np.eye(2), atol=1e-13)


def test_aircraft_interactor_is_diagonal_with_kp_cab():
    P = aircraft_lateral()
    xi = interactor(P)
    assert relative_degrees(P) == [2, 2]
    assert xi.degrees == [2, 2] and xi.is_diagonal
    np.testing.assert_allclose(xi.Kp, P.C @ P.A @ P.B, rtol=1e-12)
    np.testing.assert_allclose(high_frequency_gain(P), P.C @ P.A @ P.B, rtol=1e-12)
    assert np.all(leading_minors(xi.Kp) > 0)
    W = xi.reference_model()
    for s in (0.1j, 2j):
        np.testing.assert_allclose(
            transfer_value(W, s), np.diag([1 / (s + 1) ** 2] * 2), atol=1e-12
        )


def test_aircraft_source_units_same_kp():
    np.testing.assert_allclose(
        high_frequency_gain(aircraft_lateral(units="source")),
        high_frequency_gain(aircraft_lateral()), rtol=1e-12,
    )


def test_aircraft_discrete_interactor():
    P = aircraft_lateral(dt=0.1)
    xi = interactor(P)
    assert xi.degrees == [1, 1] and xi.is_diagonal
    np.testing.assert_allclose(xi.Kp, P.C @ P.B, rtol=1e-12)
    np.testing.assert_allclose(xi.coeffs[0, 0], [1, 0])  # d_1(z) = z
    W = xi.reference_model()
    assert W.dt == 0.1
    z = np.exp(0.3j)
    np.testing.assert_allclose(transfer_value(W, z), np.eye(2) / z, atol=1e-12)


def test_diagonal_interactor_has_row_relative_degrees():
    # [c_i A^(sigma_i - 1) B] nonsingular -> diagonal interactor with degrees sigma_i
    A = np.diag([-1.0, -2.0, -3.0, -4.0])
    A[0, 1] = 1.0
    B = np.array([[0, 0], [1, 0], [0, 0], [0, 1.0]])
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 1.0]])
    P = control.ss(A, B, C, 0)
    assert relative_degrees(P) == [2, 1]
    xi = interactor(P, a=[3.0, 0.5])
    assert xi.is_diagonal and xi.degrees == [2, 1]
    np.testing.assert_allclose(xi.coeffs[0, 0], np.poly([-3, -3]))
    np.testing.assert_allclose(xi.coeffs[1, 1], [0, 1, 0.5])


# --------------------------------------------------------------------------------------------
# property tests on random plants


@st.composite
def square_plants(draw, discrete: bool = False):
    """Random square strictly proper plants, some with higher or dependent leading rows."""
    M = draw(st.integers(1, 3))
    n = draw(st.integers(M + 1, 6))
    structure = draw(st.sampled_from(["generic", "higher_degree", "dependent"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if discrete:
        A = rng.standard_normal((n, n))
        A *= 0.9 / max(1e-9, np.abs(np.linalg.eigvals(A)).max())
    else:
        A = rng.standard_normal((n, n)) / np.sqrt(n) - 0.5 * np.eye(n)
    B = rng.standard_normal((n, M))
    C = rng.standard_normal((M, n))
    # left null space of B: rows c with c B = 0
    null = np.linalg.svd(B.T)[2][M:]
    if structure == "higher_degree" and null.shape[0] > 0:
        C[-1] = rng.standard_normal(null.shape[0]) @ null
    elif structure == "dependent" and M >= 2 and null.shape[0] > 0:
        C[-1] = rng.uniform(0.5, 2.0) * C[0] + rng.standard_normal(null.shape[0]) @ null
    dt = 0.1 if discrete else 0
    P = control.ss(A, B, C, np.zeros((M, M)), dt=dt)
    # keep the generic full-rank, reasonably conditioned plants
    G1 = transfer_value(P, 0.7 + 0.3j if not discrete else 1.7 + 0.3j)
    assume(np.linalg.cond(G1) < 1e6)
    return P


def _check_properties(P: control.StateSpace, a_values, discrete: bool) -> None:
    results = [interactor(P, a=a) for a in a_values]
    xi = results[0]
    M = P.noutputs
    # structure: lower triangular, monic diagonal (D + a_i)^l_i
    for res, a in zip(results, a_values, strict=True):
        for i in range(M):
            assert not np.any(res.coeffs[i, i + 1:])
            expected = np.poly(np.full(res.degrees[i], -a)) if res.degrees[i] else [1.0]
            np.testing.assert_allclose(
                np.trim_zeros(res.coeffs[i, i], "f"), expected, rtol=1e-9, atol=1e-9
            )
        assert abs(np.linalg.det(res.Kp)) > 0
        assert np.linalg.matrix_rank(res.Kp) == M
    # degrees and leading minors independent of a; only L of the LDU changes
    for res in results[1:]:
        assert res.degrees == xi.degrees
        np.testing.assert_allclose(
            leading_minors(res.Kp), leading_minors(xi.Kp), rtol=1e-5,
            atol=1e-8 * np.abs(leading_minors(xi.Kp)).max(),
        )
    # limits at large |D|
    rho = 1.0 + max(float(np.abs(np.linalg.eigvals(P.A)).max()), float(np.max(np.abs(a_values))))
    radius = 200.0 * rho
    direction = np.exp(0.37j)
    for res in results:
        kp_est = richardson_limit(
            lambda s, res=res: res(s) @ transfer_value(P, s), radius, direction
        )
        np.testing.assert_allclose(kp_est, res.Kp, atol=1e-3 * (1 + np.abs(res.Kp).max()))
        # xi_m(D) G(D) - K_p = O(1/D): the error at 400 radius is below a fifth of the larger
        # error at radius or 20 radius (the larger one, since the 1/D and 1/D^2 terms may
        # nearly cancel at one radius)
        err = [np.abs(res(k * radius) @ transfer_value(P, k * radius) - res.Kp).max()
               for k in (1, 20, 400)]
        assert err[2] <= 0.2 * max(err[:2]) + 1e-9 * (1 + np.abs(res.Kp).max())
    # det K_p = lim D^(sum l_i) det G(D)
    total = sum(xi.degrees)
    det_est = richardson_limit(
        lambda s: s**total * np.linalg.det(transfer_value(P, s)), radius, direction
    )
    np.testing.assert_allclose(det_est, np.linalg.det(xi.Kp), rtol=2e-3,
                               atol=1e-9 * abs(np.linalg.det(xi.Kp)))
    assert xi.is_discrete == discrete
    # W_m = xi_m^-1 exactly, minimal (sum l_i states), poles at the roots of the d_i
    for res, a in zip(results, a_values, strict=True):
        W = res.reference_model()
        assert W.nstates == sum(res.degrees) and W.dt == P.dt
        charpoly = np.poly(np.full(W.nstates, -a))            # prod_i d_i
        np.testing.assert_allclose(np.poly(W.A), charpoly, rtol=1e-8,
                                   atol=1e-8 * np.abs(charpoly).max())
        for s in (0.3 + 1.1j, 2.0, -0.5j if not discrete else 1.5j):
            err = np.abs(transfer_value(W, s) @ res(s) - np.eye(M)).max()
            assert err < 1e-10 * (1 + np.abs(res(s)).max())


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(P=square_plants(), a2=st.floats(0.3, 3.0))
def test_interactor_properties_continuous(P, a2):
    _check_properties(P, [1.0, a2], discrete=False)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(P=square_plants(discrete=True), a2=st.floats(-0.8, 0.8))
def test_interactor_properties_discrete(P, a2):
    _check_properties(P, [0.0, a2], discrete=True)


def test_dependent_rows_give_nondiagonal_interactor():
    rng = np.random.default_rng(3)
    n, M = 5, 2
    A = rng.standard_normal((n, n)) / 2 - np.eye(n)
    B = rng.standard_normal((n, M))
    null = np.linalg.svd(B.T)[2][M:]
    C = rng.standard_normal((M, n))
    C[1] = 1.5 * C[0] + rng.standard_normal(n - M) @ null
    P = control.ss(A, B, C, 0)
    xi = interactor(P)
    assert relative_degrees(P) == [1, 1]
    assert not xi.is_diagonal and xi.degrees[1] >= 2
    _check_properties(P, [1.0, 2.5], discrete=False)


# --------------------------------------------------------------------------------------------
# bad input


def test_bad_input_errors():
    P = aircraft_lateral()
    with pytest.raises(ValueError, match="square"):
        interactor(aircraft_lateral(outputs=("phi",)))
    with pytest.raises(ValueError, match="strictly proper"):
        interactor(control.ss(P.A, P.B, P.C, np.eye(2)))
    with pytest.raises(ValueError, match="rank deficient"):
        interactor(control.ss(P.A, P.B, np.vstack([P.C[0], 2 * P.C[0]]), 0))
    with pytest.raises(ValueError, match="a_i must be positive"):
        interactor(P, a=0.0)
    with pytest.raises(ValueError, match="a_i must be positive"):
        interactor(P, a=[1.0, -2.0])
    with pytest.raises(ValueError, match="one value per output row"):
        interactor(P, a=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"\|root\| < 1"):
        interactor(aircraft_lateral(dt=0.1), a=1.0)
    with pytest.raises(ValueError, match="static gain"):
        interactor(control.ss([], [], [], np.zeros((2, 2))))
    with pytest.raises(ValueError, match="not reachable"):
        relative_degrees(control.ss(np.diag([-1.0, -2]), [[1.0], [0]], [[0, 1.0]], 0))
