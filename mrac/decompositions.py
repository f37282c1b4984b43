"""LDU and SDU decompositions of the high-frequency gain matrix ``K_p``.

Tao & Burkholder (2011), eqs. (24)-(27).  With all leading principal minors
``Delta_1, ..., Delta_M`` of ``K_p`` nonzero,

``K_p = L D* U``,  ``D* = diag(Delta_1, Delta_2/Delta_1, ..., Delta_M/Delta_(M-1))``,

with ``L`` unit lower and ``U`` unit upper triangular (eq. (24)).  For any ``gamma_i > 0`` and
``D_s = diag(sign(d*_i) gamma_i)`` the SDU decomposition (eqs. (26)-(27)) is

``K_p = S D_s U_s``,  ``S = L D* D_s^-1 L^T = S^T > 0``,  ``U_s = D_s^-1 L^-T D_s U``.

(The paper's extracted text garbles ``U_s``; the expression above is the one for which
``S D_s U_s = L D* D_s^-1 L^T D_s D_s^-1 L^-T D_s U = L D* U``, and it is unit upper triangular
because ``L^-T`` is and conjugation by a diagonal matrix keeps a unit diagonal.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from adaptctl.analysis.errors import InvalidValueError, ShapeError, ZeroMinorError
from adaptctl.analysis.validation import checked_array, checked_signal

__all__ = ["leading_minors", "ldu", "sdu", "KpConditioning", "kp_conditioning"]

#: A leading minor with ``|Delta_k| <= MINOR_RTOL * ||K||_2^k`` is treated as zero (it is at
#: round-off level of a matrix of that size).
MINOR_RTOL = 1e-12


def _square(K: np.ndarray) -> np.ndarray:
    K = checked_signal(K, "K")
    if K.ndim != 2 or K.shape[0] != K.shape[1] or K.shape[0] == 0:
        raise ShapeError(f"K must be a non-empty square matrix, got shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise InvalidValueError(f"K must be finite (it contains NaN or inf): {K.tolist()}")
    return K


def leading_minors(K: np.ndarray) -> np.ndarray:
    """Leading principal minors ``Delta_k = det K[:k, :k]``, ``k = 1..M``.

    Examples
    --------
    >>> leading_minors([[1.0, 1.0], [6.0, 8.0]])
    array([1., 2.])
    """
    K = _square(K)
    return np.array([np.linalg.det(K[:k, :k]) for k in range(1, K.shape[0] + 1)])


def _check_minors(K: np.ndarray) -> np.ndarray:
    minors = leading_minors(K)
    norm = np.linalg.norm(K, 2)
    for k, delta in enumerate(minors, start=1):
        scale = norm**k
        if abs(delta) <= MINOR_RTOL * scale:
            raise ZeroMinorError(
                f"leading principal minor Delta_{k} of K is zero (Delta_{k} = {delta:.3e}); "
                "the LDU/SDU decomposition needs every leading minor nonzero"
            )
    return minors


def ldu(K: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LDU decomposition ``K = L D U`` (Tao & Burkholder (2011), eq. (24)).

    Gaussian elimination without pivoting; it exists and is unique exactly when every leading
    principal minor of ``K`` is nonzero.

    Parameters
    ----------
    K : array_like, shape (M, M)
        Typically the high-frequency gain ``K_p``.

    Returns
    -------
    L : ndarray
        Unit lower triangular.
    D : ndarray
        Diagonal, ``D = diag(Delta_1, Delta_2/Delta_1, ..., Delta_M/Delta_(M-1))``.
    U : ndarray
        Unit upper triangular.

    Raises
    ------
    ValueError
        If ``K`` is not square or finite, or a leading principal minor is zero (the message
        names the minor).

    Examples
    --------
    >>> L, D, U = ldu([[1.0, 1.0], [6.0, 8.0]])
    >>> L
    array([[1., 0.],
           [6., 1.]])
    >>> np.diag(D), U
    (array([1., 2.]), array([[1., 1.],
           [0., 1.]]))
    """
    K = _square(K)
    _check_minors(K)
    M = K.shape[0]
    L = np.eye(M)
    W = K.copy()
    for k in range(M - 1):
        factors = W[k + 1:, k] / W[k, k]
        L[k + 1:, k] = factors
        W[k + 1:, k:] -= np.outer(factors, W[k, k:])
    d = np.diag(W).copy()
    U = np.triu(W / d[:, None])
    np.fill_diagonal(U, 1.0)
    return L, np.diag(d), U


def _gammas(gammas: float | Sequence[float] | None, M: int) -> np.ndarray:
    if gammas is None:
        return np.ones(M)
    g = checked_array(gammas, "gammas")
    if g.ndim == 0:
        g = np.full(M, float(g))
    if g.shape != (M,):
        raise ShapeError(f"gammas must be a scalar or have {M} entries, got shape {g.shape}")
    if np.any(g <= 0):
        raise InvalidValueError(f"gammas must be positive and finite, got {g.tolist()}")
    return g


def sdu(
    K: np.ndarray, gammas: float | Sequence[float] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SDU decomposition ``K = S D_s U_s`` (Tao & Burkholder (2011), eqs. (26)-(27)).

    Parameters
    ----------
    K : array_like, shape (M, M)
        Matrix with nonzero leading principal minors.
    gammas : float or sequence of float, optional
        Positive magnitudes ``gamma_i`` of ``D_s = diag(sign(d*_i) gamma_i)``; default all ones.

    Returns
    -------
    S : ndarray
        Symmetric positive definite, ``S = L D* D_s^-1 L^T``.
    Ds : ndarray
        Diagonal ``diag(sign(d*_i) gamma_i)``.
    Us : ndarray
        Unit upper triangular, ``U_s = D_s^-1 L^-T D_s U``.

    Raises
    ------
    ValueError
        As :func:`ldu`, or non-positive ``gammas``.

    Examples
    --------
    >>> S, Ds, Us = sdu([[1.0, 1.0], [6.0, 8.0]])
    >>> bool(np.allclose(S @ Ds @ Us, [[1.0, 1.0], [6.0, 8.0]]))
    True
    >>> bool(np.allclose(S, S.T)), bool(np.all(np.linalg.eigvalsh(S) > 0))
    (True, True)
    """
    L, D, U = ldu(K)
    g = _gammas(gammas, L.shape[0])
    d = np.diag(D)
    Ds = np.diag(np.sign(d) * g)
    Ds_inv = np.diag(1.0 / np.diag(Ds))
    S = L @ D @ Ds_inv @ L.T
    S = 0.5 * (S + S.T)
    Linv_T = np.linalg.solve(L, np.eye(L.shape[0])).T
    Us = Ds_inv @ Linv_T @ Ds @ U
    Us = np.triu(Us)
    np.fill_diagonal(Us, 1.0)
    return S, Ds, Us


@dataclass(frozen=True)
class KpConditioning:
    """Conditioning of the LDU/SDU factors of ``K_p``.

    Attributes
    ----------
    minors : ndarray
        Leading principal minors ``Delta_k``.
    d : ndarray
        Diagonal of ``D*``.
    cond_K, cond_L, cond_U, cond_S : float
        2-norm condition numbers of ``K_p`` and the factors; near-zero minors make ``S`` (and
        ``L``, ``U``) badly conditioned and the adaptive designs slow and sensitive.
    """

    minors: np.ndarray
    d: np.ndarray
    cond_K: float
    cond_L: float
    cond_U: float
    cond_S: float


def kp_conditioning(
    K: np.ndarray, gammas: float | Sequence[float] | None = None
) -> KpConditioning:
    """Leading minors, ``D*`` and condition numbers of the LDU/SDU factors of ``K``.

    Examples
    --------
    >>> c = kp_conditioning([[1.0, 1.0], [6.0, 8.0]])
    >>> c.minors, c.d
    (array([1., 2.]), array([1., 2.]))
    """
    K = _square(K)
    L, D, U = ldu(K)
    S, _, _ = sdu(K, gammas)
    return KpConditioning(
        minors=leading_minors(K),
        d=np.diag(D).copy(),
        cond_K=float(np.linalg.cond(K)),
        cond_L=float(np.linalg.cond(L)),
        cond_U=float(np.linalg.cond(U)),
        cond_S=float(np.linalg.cond(S)),
    )
