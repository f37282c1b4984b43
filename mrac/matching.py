"""Nominal state-feedback matching for output tracking (Tao & Burkholder (2011), (56)-(57)).

With ``xi_m(D) = sum_k Xi_k D^k`` and ``y = C x``,

``xi_m(D)[y] = Psi x + K_p u``,  ``Psi = sum_k Xi_k C A^k``                    (eq. (56))

because ``xi_m(D) G(D)`` is proper (the terms in derivatives of ``u`` vanish).  The gains

``K_2* = K_p^-1``,  ``K_1*^T = -K_p^-1 Psi``                                      (eq. (57))

give ``xi_m(D)[y] = r`` under ``u = K_1*^T x + K_2* r``, i.e.
``C (D I - A - B K_1*^T)^-1 B K_2* = W_m(D) = xi_m(D)^-1``.  The closed-loop poles are the roots
of the ``d_i`` together with the plant's transmission zeros, so the loop is internally stable
only for minimum-phase plants.
"""

from __future__ import annotations

import control
import numpy as np

from adaptctl.analysis.errors import NonMinimumPhaseError
from adaptctl.analysis.interactor import Interactor, as_square_strictly_proper, interactor
from adaptctl.analysis.signals import vector_names
from adaptctl.analysis.validation import checked_array, checked_statespace

__all__ = ["output_tracking_gains", "unstable_zeros", "matching_closed_loop"]

#: Zeros with real part (continuous) or modulus minus one (discrete) above
#: ``-ZERO_TOL * max(1, ||A||)`` count as unstable (closed right half plane / outside open disk).
ZERO_TOL = 1e-8


def unstable_zeros(plant: control.LTI) -> np.ndarray:
    """Transmission zeros of ``plant`` in the closed right half plane (or outside the open unit
    disk in discrete time).

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> unstable_zeros(aircraft_lateral(outputs=("phi", "psi")))
    array([], dtype=complex128)
    >>> unstable_zeros(aircraft_lateral(outputs=("p", "r"))).round(6)
    array([0.+0.j, 0.+0.j])
    """
    plant = as_square_strictly_proper(plant)
    zeros = np.atleast_1d(np.asarray(plant.zeros(), dtype=complex))
    tol = ZERO_TOL * max(1.0, float(np.linalg.norm(plant.A, 2)))
    if control.isdtime(plant, strict=True):
        bad = np.abs(zeros) >= 1.0 - tol
    else:
        bad = zeros.real >= -tol
    out = zeros[bad]
    out.real[np.abs(out.real) < tol] = 0.0
    out.imag[np.abs(out.imag) < tol] = 0.0
    return out


def output_tracking_gains(
    plant: control.LTI,
    interactor_matrix: Interactor | None = None,
    *,
    allow_nonminimum_phase: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Nominal gains ``(K_1*, K_2*)`` with ``u = K_1*^T x + K_2* r`` giving ``y = W_m r``.

    Tao & Burkholder (2011), eqs. (56)-(57).

    Parameters
    ----------
    plant : control.StateSpace
        Square, strictly proper, full-rank plant (continuous or discrete).
    interactor_matrix : Interactor, optional
        Interactor defining ``W_m = xi_m^-1``; default ``adaptctl.analysis.interactor(plant)``.
    allow_nonminimum_phase : bool, default False
        Return the gains even when the plant has unstable zeros (the matched loop is then
        internally unstable: the zeros become closed-loop poles).

    Returns
    -------
    K1 : ndarray, shape (n, M)
    K2 : ndarray, shape (M, M)

    Raises
    ------
    ValueError
        Non-square, improper or rank-deficient plant, or unstable transmission zeros (named in
        the message) without ``allow_nonminimum_phase``.

    Examples
    --------
    >>> import numpy as np, control
    >>> from adaptctl.plants import aircraft_lateral
    >>> from adaptctl.analysis import interactor
    >>> P = aircraft_lateral()
    >>> K1, K2 = output_tracking_gains(P)
    >>> K1.shape, K2.shape
    ((5, 2), (2, 2))
    >>> loop = matching_closed_loop(P, K1, K2)
    >>> Wm = interactor(P).reference_model()
    >>> bool(np.allclose(loop(0.3j), Wm(0.3j)))
    True
    """
    plant = as_square_strictly_proper(plant)
    xi = interactor_matrix if interactor_matrix is not None else interactor(plant)
    if xi.M != plant.noutputs:
        raise ValueError(
            f"interactor has {xi.M} rows but the plant has {plant.noutputs} outputs"
        )
    if not allow_nonminimum_phase:
        bad = unstable_zeros(plant)
        if bad.size:
            region = (
                "outside the open unit disk" if xi.is_discrete
                else "in the closed right half plane"
            )
            raise NonMinimumPhaseError(
                f"plant is not minimum phase: transmission zeros {bad.tolist()} lie {region}; "
                "output-tracking MRAC would cancel them (pass allow_nonminimum_phase=True to "
                "get the gains anyway)"
            )
    Psi = xi.psi(plant)
    Kp_inv = np.linalg.inv(xi.Kp)
    K2 = Kp_inv
    K1 = -(Kp_inv @ Psi).T
    return K1, K2


def matching_closed_loop(
    plant: control.StateSpace, K1: np.ndarray, K2: np.ndarray, name: str = "matched_loop"
) -> control.StateSpace:
    """Closed loop ``D[x] = (A + B K1^T) x + B K2 r``, ``y = C x`` with the plant's labels.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> P = aircraft_lateral()
    >>> loop = matching_closed_loop(P, *output_tracking_gains(P))
    >>> loop.input_labels
    ['r[0]', 'r[1]']
    """
    plant = checked_statespace(plant, "plant")
    n, M = plant.nstates, plant.ninputs
    K1 = checked_array(K1, "K1", shape=(n, M))
    K2 = checked_array(K2, "K2", shape=(M, None))
    A = np.asarray(plant.A) + np.asarray(plant.B) @ K1.T
    B = np.asarray(plant.B) @ K2
    return control.ss(
        A, B, plant.C, np.zeros((plant.noutputs, K2.shape[1])), dt=plant.dt, name=name,
        states=plant.state_labels, outputs=plant.output_labels,
        inputs=vector_names("r", K2.shape[1]),
    )
