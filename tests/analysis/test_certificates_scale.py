"""Stability and definiteness tests of the certificates are scale-aware (issue: a margin
``100 eps |A|`` called the stable mode ``-1e-3`` of ``diag(-1e12, -1e-3)`` unstable)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from adaptctl.analysis import hinf_bound, lyapunov_certificate
from adaptctl.analysis.certificates import check_stable
from adaptctl.analysis.errors import CertificateError

STIFF = np.diag([-1e12, -1e-3])


def test_stiff_diagonal_is_hurwitz_and_nearly_zero_modes_are_not():
    check_stable(STIFF, discrete=False)
    # the same in a rotated basis (not isolated by balancing): the core margin is relative to
    # the core, so a rotated diag(-1, -1e-3) is stable and a Jordan block at 0 is not
    R = np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    check_stable(R @ np.diag([-1.0, -1e-3]) @ R.T, discrete=False)
    with pytest.raises(CertificateError, match="not Hurwitz"):
        check_stable(R @ np.array([[0.0, 1.0], [0.0, 0.0]]) @ R.T, discrete=False)
    with pytest.raises(CertificateError, match="not Hurwitz"):
        check_stable(np.diag([-1e12, 0.0]), discrete=False)
    check_stable(np.diag([0.5, 1 - 1e-9]), discrete=True)
    with pytest.raises(CertificateError, match="not Schur"):
        check_stable(np.diag([0.5, 1.0]), discrete=True)


def test_hinf_bound_of_a_stiff_diagonal_is_not_refused_as_unstable():
    # ||diag(1/(s + 1e9), 1/(s + 1e-3))||_inf = 1000 (at w = 0)
    res = hinf_bound(control.ss(np.diag([-1e9, -1e-3]), np.eye(2), np.eye(2), 0))
    assert 1000.0 <= res.gamma <= 1000.0 * (1 + 1e-3)


def test_hinf_bound_of_diag_minus_1e12_minus_1e3_is_not_refused_as_unstable():
    # at 15 decades of stiffness the LMI witness may not verify in floating point, but the
    # refusal must then say so, never that the plant is unstable
    try:
        res = hinf_bound(control.ss(STIFF, np.eye(2), np.eye(2), 0))
    except CertificateError as exc:
        assert "Hurwitz" not in str(exc) and "no witness P verified" in str(exc)
    else:
        assert 1000.0 <= res.gamma <= 1000.0 * (1 + 1e-3)


def test_lyapunov_certificate_of_a_stiff_diagonal_with_q_identity():
    cert = lyapunov_certificate(STIFF, np.eye(2))
    np.testing.assert_allclose(np.diag(cert.P), [0.5e-12, 500.0], rtol=1e-6)
    assert cert.min_eig > 0


def test_lyapunov_refusal_blames_q_only_when_q_is_singular():
    with pytest.raises(CertificateError, match="not positive definite") as info:
        lyapunov_certificate(np.diag([-1.0, -2.0]), np.diag([1.0, 0.0]))
    assert "singular Q" in str(info.value)
