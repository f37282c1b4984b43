"""LDU and SDU decompositions of K_p (Tao & Burkholder (2011), eqs. (24)-(27))."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from adaptctl.mrac import kp_conditioning, ldu, leading_minors, sdu


@st.composite
def matrices_with_nonzero_minors(draw):
    M = draw(st.integers(1, 6))
    K = draw(arrays(float, (M, M), elements=st.floats(-5, 5, allow_subnormal=False)))
    minors = leading_minors(K)
    scales = [np.linalg.norm(K, 2) ** k for k in range(1, M + 1)]
    assume(all(abs(d) > 1e-3 * max(s, 1e-12) for d, s in zip(minors, scales, strict=True)))
    assume(np.linalg.cond(K) < 1e8)
    return K


@settings(max_examples=150, deadline=None)
@given(K=matrices_with_nonzero_minors())
def test_ldu_reconstructs_and_has_triangular_factors(K):
    L, D, U = ldu(K)
    M = K.shape[0]
    np.testing.assert_allclose(L @ D @ U, K, atol=1e-9 * (1 + np.abs(K).max()) * np.linalg.cond(K))
    np.testing.assert_array_equal(np.triu(L, 1), 0)
    np.testing.assert_array_equal(np.tril(U, -1), 0)
    np.testing.assert_array_equal(np.diag(L), np.ones(M))
    np.testing.assert_array_equal(np.diag(U), np.ones(M))
    np.testing.assert_array_equal(D, np.diag(np.diag(D)))
    minors = leading_minors(K)
    expected_d = minors / np.concatenate([[1.0], minors[:-1]])
    np.testing.assert_allclose(np.diag(D), expected_d, rtol=1e-6)


@settings(max_examples=150, deadline=None)
@given(K=matrices_with_nonzero_minors(), data=st.data())
def test_sdu_reconstructs_with_spd_s(K, data):
    M = K.shape[0]
    gammas = np.array(data.draw(st.lists(st.floats(0.1, 10), min_size=M, max_size=M)))
    S, Ds, Us = sdu(K, gammas)
    tol = 1e-8 * (1 + np.abs(K).max()) * np.linalg.cond(K)
    np.testing.assert_allclose(S @ Ds @ Us, K, atol=tol)
    np.testing.assert_array_equal(S, S.T)
    assert np.all(np.linalg.eigvalsh(S) > 0)
    np.testing.assert_array_equal(np.tril(Us, -1), 0)
    np.testing.assert_array_equal(np.diag(Us), np.ones(M))
    _, D, _ = ldu(K)
    np.testing.assert_allclose(np.diag(Ds), np.sign(np.diag(D)) * gammas)


def test_sdu_example_and_default_gammas():
    K = np.array([[1.0, 1.0], [6.0, 8.0]])
    S, Ds, Us = sdu(K)
    np.testing.assert_allclose(Ds, np.eye(2))
    # S = L D* L^T with L = [[1,0],[6,1]], D* = diag(1, 2)
    np.testing.assert_allclose(S, [[1, 6], [6, 38]])
    np.testing.assert_allclose(S @ Ds @ Us, K)


def test_negative_minor_signs_in_ds():
    K = np.array([[-2.0, 1.0], [1.0, 3.0]])
    _, D, _ = ldu(K)
    assert np.diag(D)[0] < 0 and np.diag(D)[1] > 0
    S, Ds, Us = sdu(K, gammas=[2.0, 0.5])
    np.testing.assert_allclose(np.diag(Ds), [-2.0, 0.5])
    assert np.all(np.linalg.eigvalsh(S) > 0)
    np.testing.assert_allclose(S @ Ds @ Us, K)


def test_zero_leading_minor_is_named():
    with pytest.raises(ValueError, match="Delta_1"):
        ldu([[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match="Delta_1"):
        ldu([[1e-14, 1.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="Delta_2"):
        sdu([[1.0, 2.0, 0.0], [2.0, 4.0, 1.0], [0.0, 1.0, 1.0]])


def test_bad_shapes_and_gammas():
    with pytest.raises(ValueError, match="square"):
        ldu(np.ones((2, 3)))
    with pytest.raises(ValueError, match="NaN or inf"):
        ldu([[np.nan, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="gammas must be positive"):
        sdu(np.eye(2), gammas=[1.0, 0.0])
    with pytest.raises(ValueError, match="2 entries"):
        sdu(np.eye(2), gammas=[1.0, 1.0, 1.0])


def test_conditioning_report_flags_near_zero_minor():
    good = kp_conditioning([[1.0, 0.2], [0.3, 1.0]])
    bad = kp_conditioning([[1e-4, 1.0], [1.0, 1.0]])
    assert bad.cond_S > 1e3 * good.cond_S
    np.testing.assert_allclose(bad.minors, [1e-4, 1e-4 - 1.0])
