"""Typed results of the design functions: the controller parameters of each design.

Each holds the true parameters of a design for a given plant (or, applied to a nominal model,
the initial estimates of the adaptive controller) in the row parametrisation of the controller
structure (66) of Tao & Burkholder (2011) (:mod:`adaptctl.mrac.structure`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptctl.mrac.structure import RowStructure

__all__ = ["LDUParameters", "SDUParameters", "StateTrackingParameters"]


@dataclass(frozen=True, eq=False)
class LDUParameters:
    """Controller parameters of the LDU design (true values, or initial estimates).

    Returned by :func:`adaptctl.mrac.ldu_parameters`; :func:`adaptctl.mrac.ldu_adaptive_controller`
    takes one as its initial estimates.  Tao & Burkholder (2011), Section III.

    Attributes
    ----------
    Theta : list of ndarray
        Row parameter vectors ``Theta_i* = [theta*_Ni, phi*_i, Phi*_1i, Phi*_2i]`` of the
        controller structure (66) (sizes ``structure.sizes``).
    d : ndarray, shape (M,)
        Diagonal ``d*_i`` of ``D*`` in ``K_p = L D* U`` (eq. (24)).
    thetaL : list of ndarray
        Rows ``theta*_L,i`` (length ``i``) of the strictly lower triangular ``L^-1 - I``, the
        parameters of the estimation error (eqs. (75)-(80)).
    K1, K2 : ndarray, shapes (n, M) and (M, M)
        Nominal matching gains ``K_1*``, ``K_2*`` (eq. (57)).
    L, D, U : ndarray, shape (M, M)
        The factors of ``K_p = L D* U`` (eq. (24)): unit lower triangular, diagonal, unit upper
        triangular.
    Kp : ndarray, shape (M, M)
        High-frequency gain ``K_p`` of the interactor (eq. (17)).
    structure : RowStructure
        Sizes and slices of the row parametrisation (66).
    """

    Theta: list[np.ndarray]
    d: np.ndarray
    thetaL: list[np.ndarray]
    K1: np.ndarray
    K2: np.ndarray
    L: np.ndarray
    D: np.ndarray
    U: np.ndarray
    Kp: np.ndarray
    structure: RowStructure


@dataclass(frozen=True, eq=False)
class SDUParameters:
    """Controller parameters of the SDU design (true values, or initial estimates).

    Returned by :func:`adaptctl.mrac.sdu_parameters`; :func:`adaptctl.mrac.sdu_adaptive_controller`
    takes one as its initial estimates.  Tao & Burkholder (2011), eqs. (26)-(27) and (94).

    Attributes
    ----------
    Theta : list of ndarray
        Row parameter vectors ``Theta_i*`` of the controller structure (66), with
        ``Theta_0* = I - U_s``.
    P : ndarray, shape (M, M)
        ``P* = S^-1``, the symmetric matrix the SDU estimator estimates (eq. (94)).
    S : ndarray, shape (M, M)
        Symmetric positive definite factor of ``K_p = S D_s U_s`` (eq. (26)).
    Ds : ndarray, shape (M, M)
        ``D_s = diag(sign(d*_i) gamma_i)`` (eq. (27)).
    Us : ndarray, shape (M, M)
        Unit upper triangular factor of ``K_p = S D_s U_s``.
    K1, K2 : ndarray, shapes (n, M) and (M, M)
        Nominal matching gains ``K_1*``, ``K_2*`` (eq. (57)).
    Kp : ndarray, shape (M, M)
        High-frequency gain ``K_p`` of the interactor (eq. (17)).
    structure : RowStructure
        Sizes and slices of the row parametrisation (66).
    """

    Theta: list[np.ndarray]
    P: np.ndarray
    S: np.ndarray
    Ds: np.ndarray
    Us: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    Kp: np.ndarray
    structure: RowStructure


@dataclass(frozen=True, eq=False)
class StateTrackingParameters:
    """Controller parameters of state-tracking design (b) (true values, or initial estimates).

    Returned by :func:`adaptctl.mrac.state_tracking_parameters`;
    :func:`adaptctl.mrac.state_tracking_adaptive_controller` takes one as its initial estimates.
    Tao & Burkholder (2011), eqs. (105)-(111).

    Attributes
    ----------
    Theta : list of ndarray
        Row parameter vectors ``Theta_i*`` of controller (111) (the structure (66)).
    d : ndarray, shape (M,)
        Diagonal ``d*_i`` of ``D*`` in ``K_p = L_0 D* U``.
    L0 : ndarray, shape (M, M)
        Unit lower triangular factor ``L_0`` of ``K_p`` (known to the controller).
    U : ndarray, shape (M, M)
        Unit upper triangular factor ``U`` of ``K_p``.
    K1, K2 : ndarray, shapes (n, M) and (M, M)
        Matching gains: ``A + B K_1*^T = A_m``, ``B K_2* = B_m``.
    Kp : ndarray, shape (M, M)
        ``K_p = K_2*^-1``.
    structure : RowStructure
        Sizes and slices of the row parametrisation (66).
    """

    Theta: list[np.ndarray]
    d: np.ndarray
    L0: np.ndarray
    U: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    Kp: np.ndarray
    structure: RowStructure
