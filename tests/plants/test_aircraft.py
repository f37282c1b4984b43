"""747 lateral plant (Tao & Burkholder (2011), eq. (1); Bryson's landing-approach model)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from adaptctl.plants import aircraft_lateral
from adaptctl.plants.aircraft import A_SOURCE, B_SOURCE

EIGS = np.array([0.0, -1.2234, -0.0066 + 0.6836j, -0.0066 - 0.6836j, -0.0445])


def sorted_eigs(A):
    return np.sort_complex(np.round(np.linalg.eigvals(A), 4))


@pytest.mark.parametrize("units", ["si", "source"])
def test_eigenvalues_and_labels(units):
    P = aircraft_lateral(units=units)
    np.testing.assert_allclose(sorted_eigs(P.A), np.sort_complex(EIGS), atol=1e-4)
    assert P.state_labels == ["v", "p", "r", "phi", "psi"]
    assert P.input_labels == ["delta_r", "delta_a"]
    assert P.output_labels == ["phi", "psi"]


def test_source_units_are_the_published_matrices():
    P = aircraft_lateral(units="source")
    np.testing.assert_array_equal(P.A, A_SOURCE)
    np.testing.assert_array_equal(P.B, B_SOURCE)


def test_si_is_similarity_transform_of_source():
    si, src = aircraft_lateral(units="si"), aircraft_lateral(units="source")
    T = np.diag([0.3048, 0.01, 0.01, 0.01, 0.01])
    np.testing.assert_allclose(si.A @ T, T @ src.A, atol=1e-15)
    np.testing.assert_allclose(si.B * 0.01, T @ src.B, atol=1e-15)
    # lateral velocity response: 1 crad rudder -> v in ft/s vs 0.01 rad -> v in m/s
    t = np.linspace(0, 5, 51)
    y_si = control.forced_response(aircraft_lateral(("v", "r")), t, [0.01 * np.ones_like(t), 0 * t])
    y_src = control.forced_response(aircraft_lateral(("v", "r"), units="source"), t,
                                    [np.ones_like(t), 0 * t])
    np.testing.assert_allclose(y_si.outputs[0], 0.3048 * y_src.outputs[0], atol=1e-12)
    np.testing.assert_allclose(y_si.outputs[1], 0.01 * y_src.outputs[1], atol=1e-14)


def test_minimum_phase_zero_and_kp():
    P = aircraft_lateral()
    np.testing.assert_allclose(np.real(P.zeros()), [-0.0589], atol=1e-4)
    Kp = P.C @ P.A @ P.B
    assert Kp[0, 0] > 0 and np.linalg.det(Kp) > 0


def test_discrete_is_zero_order_hold():
    P = aircraft_lateral(dt=0.05)
    assert P.dt == 0.05 and P.state_labels == ["v", "p", "r", "phi", "psi"]
    Pc = aircraft_lateral()
    np.testing.assert_allclose(P.A, __import__("scipy").linalg.expm(Pc.A * 0.05), atol=1e-12)
    np.testing.assert_allclose(
        np.sort_complex(np.log(np.linalg.eigvals(P.A)[np.abs(np.linalg.eigvals(P.A)) < 0.9999])
                        / 0.05).round(4),
        np.sort_complex(EIGS[EIGS != 0]).round(4), atol=1e-3,
    )


def test_other_outputs_and_errors():
    assert aircraft_lateral(outputs=("v", "r", "p")).noutputs == 3
    with pytest.raises(ValueError, match="unknown aircraft output"):
        aircraft_lateral(outputs=("theta",))
    with pytest.raises(ValueError, match="units"):
        aircraft_lateral(units="imperial")
    with pytest.raises(ValueError, match="dt must be positive"):
        aircraft_lateral(dt=-0.1)
    with pytest.raises(ValueError, match="at least one"):
        aircraft_lateral(outputs=())
