"""Controller structure (66) of Tao & Burkholder (2011) and its row parametrisation.

With ``K_p = L D* U`` (or ``S D_s U_s``) and the nominal gains ``K_1*, K_2*`` of eq. (57), the
tracking-error identity (62) reads ``xi_m(D)[e] = K_p [u - K_1*^T x - K_2* r]`` and

``U (u - K_1*^T x - K_2* r) = u - Theta_0* u - Phi_1*^T x - Phi_2* r``

with ``Theta_0* = I - U`` (strictly upper triangular), ``Phi_1*^T = U K_1*^T``, ``Phi_2* = U K_2*``
(eq. (64)).  The actuator input is ``u_j = theta*_Nj^T omega_Nj + a_j + d_Nj`` and the adaptive
inverse makes ``u_dj = theta_Nj^T omega_Nj + a_j``, so ``u_j = u_dj - (theta_Nj - theta*_Nj)^T
omega_Nj + d_Nj``.  Row ``i`` of ``Theta_0* u`` is
``sum_(j>i) theta0*_ij (theta*_Nj^T omega_Nj + a_j
+ d_Nj)``: bilinear in the unknowns, so it is over-parametrised with the products
``phi*_i = [theta0*_ij theta*_Nj, theta0*_ij]_(j>i)`` on the known signals
``eta_i = [omega_Nj, a_j]_(j>i)``.  The controller (66) is

``u_di = phi_i^T eta_i + Phi_1i^T x + Phi_2i^T r``  (``phi_M`` empty),

and, with the row parameter vector and regressor

``Theta_i = [theta_Ni, phi_i, Phi_1i, Phi_2i]``,  ``omega_i = [-omega_Ni, eta_i, x, r]``,

row ``i`` of the bracket is exactly ``rho_i = (Theta_i - Theta_i*)^T omega_i + (U d_N)_i``
(derived by substituting the two expressions of ``u``; verified numerically by the tests).
Without an inverse (``v = u_d``, design "no inverse" and basic design (b)) the parameters
``theta_Ni`` are absent and ``eta_i = [u_dj]_(j>i)`` (the controller's own later rows).

This module holds the bookkeeping shared by the output-tracking (LDU, SDU, simple case) and the
state-tracking designs: sizes, index maps, the regressors, and the true parameters ``Theta_i*``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptctl.analysis.signals import vector_names

__all__ = ["RowStructure", "structured_parameters"]


@dataclass(frozen=True)
class RowStructure:
    """Sizes and slices of the row parametrisation of controller (66).

    Parameters
    ----------
    M : int
        Number of channels (inputs = outputs).
    n : int
        Number of plant states fed back (0 for the simple case ``G = W_m K_p``).
    p : int
        Parameters per channel of the adaptive inverse (0: no inverse).
    triangular : bool
        Whether the ``Theta_0 u`` terms are present (``U`` unknown).  False when ``U = I`` is
        known (simple case).

    Examples
    --------
    >>> s = RowStructure(M=2, n=5, p=4)
    >>> s.sizes
    [16, 11]
    """

    M: int
    n: int
    p: int
    triangular: bool = True

    def __post_init__(self) -> None:
        if self.M < 1:
            raise ValueError(f"number of channels M must be >= 1, got {self.M}")
        if self.n < 0 or self.p < 0:
            raise ValueError(f"n and p must be >= 0, got n={self.n}, p={self.p}")
        sizes = [self.p + self.eta_size(i) + self.n + self.M for i in range(self.M)]
        offsets = [int(v) for v in np.concatenate([[0], np.cumsum(sizes)[:-1]])]
        object.__setattr__(self, "_sizes", sizes)
        object.__setattr__(self, "_offsets", offsets)
        object.__setattr__(self, "_row_of", np.repeat(np.arange(self.M), sizes))

    @property
    def inverse(self) -> bool:
        """True when an adaptive inverse is part of the design."""
        return self.p > 0

    def eta_size(self, i: int) -> int:
        """Length of ``eta_i``."""
        if not self.triangular:
            return 0
        later = self.M - 1 - i
        return later * (self.p + 1) if self.inverse else later

    @property
    def sizes(self) -> list[int]:
        """Lengths ``q_i`` of ``Theta_i``."""
        return list(self._sizes)

    @property
    def offsets(self) -> list[int]:
        """Start of ``Theta_i`` in the concatenated parameter vector."""
        return list(self._offsets)

    @property
    def row_of(self) -> np.ndarray:
        """Row index ``i`` of every entry of the concatenated parameter vector."""
        return self._row_of

    def segment_matrix(self, skip_theta_n: bool = False) -> np.ndarray:
        """``(M, total)`` matrix summing each row's entries (optionally without ``theta_Ni``)."""
        S = np.zeros((self.M, self.total))
        for i, (o, q) in enumerate(zip(self._offsets, self._sizes, strict=True)):
            S[i, o + (self.p if skip_theta_n else 0):o + q] = 1.0
        return S

    def regressor_maps(self) -> tuple[np.ndarray, ...]:
        """Maps ``(Wo, Wa, Wx, Wr, Wu)`` of the concatenated regressor.

        ``omega = Wo om + Wa a + Wx x + Wr r + Wu ud`` with ``om = omega_N`` flattened
        channel-major ``(M p,)`` and ``a = a_N``; ``ud`` enters only without an inverse (the
        ``eta_i`` of later rows).  Every matrix has ``total`` rows.
        """
        M, n, p = self.M, self.n, self.p
        Wo = np.zeros((self.total, M * p))
        Wa = np.zeros((self.total, M))
        Wx = np.zeros((self.total, n))
        Wr = np.zeros((self.total, M))
        Wu = np.zeros((self.total, M))
        for i in range(M):
            k = self._offsets[i]
            for j in range(p):
                Wo[k, i * p + j] = -1.0
                k += 1
            if self.triangular:
                for jj in range(i + 1, M):
                    if self.inverse:
                        for j in range(p):
                            Wo[k, jj * p + j] = 1.0
                            k += 1
                        Wa[k, jj] = 1.0
                        k += 1
                    else:
                        Wu[k, jj] = 1.0
                        k += 1
            for j in range(n):
                Wx[k, j] = 1.0
                k += 1
            for j in range(M):
                Wr[k, j] = 1.0
                k += 1
        return Wo, Wa, Wx, Wr, Wu

    def regressor_gather(self, n_error: int) -> tuple[np.ndarray, np.ndarray]:
        """Columns and signs of the regressor in a controller's input vector (with an inverse).

        With an adaptive inverse every entry of the concatenated regressor ``omega`` of
        :meth:`regressor_maps` is one controller input times ``+1`` or ``-1``, so
        ``omega = signs * u[columns]`` for the input vector ``u`` of
        :meth:`controller_signals` with ``n_error`` error inputs (``e`` or ``e_x``) first.

        Raises
        ------
        ValueError
            Without an inverse: ``omega`` then holds the controller's own later ``u_d`` rows and
            is no gather of the inputs.

        Examples
        --------
        >>> columns, signs = RowStructure(M=1, n=1, p=2).regressor_gather(n_error=1)
        >>> columns.tolist(), signs.tolist()  # inputs [e, x, r, omegaN[0], omegaN[1], aN]
        ([3, 4, 1, 2], [-1.0, -1.0, 1.0, 1.0])
        """
        if not self.inverse:
            raise ValueError("the regressor is a gather of the controller inputs only with an "
                             f"adaptive inverse (p > 0), got p={self.p}")
        n, M, p = self.n, self.M, self.p
        Wo, Wa, Wx, Wr, _ = self.regressor_maps()
        W = np.zeros((self.total, n_error + n + M + M * p + M))
        start = n_error
        for Wk in (Wx, Wr, Wo, Wa):                # the order of controller_signals
            W[:, start:start + Wk.shape[1]] = Wk
            start += Wk.shape[1]
        columns = np.argmax(W != 0, axis=1)
        signs = W[np.arange(self.total), columns]
        if np.any(np.count_nonzero(W, axis=1) != 1) or np.any(np.abs(signs) != 1):
            raise RuntimeError("regressor maps must select one input per entry")
        return columns, signs

    @property
    def total(self) -> int:
        """Total number of controller parameters."""
        return int(sum(self._sizes))

    def theta_n_index(self) -> np.ndarray:
        """Indices of the ``theta_Ni`` blocks in the parameter vector (channel-major)."""
        idx = [off + np.arange(self.p) for off in self.offsets]
        return np.concatenate(idx).astype(int) if idx else np.zeros(0, int)

    def split(self, theta: np.ndarray) -> list[np.ndarray]:
        """Split the concatenated parameter vector into ``Theta_i``."""
        return [theta[o:o + q] for o, q in zip(self.offsets, self.sizes, strict=True)]

    def controller_signals(
        self, error: str, n_error: int, estimation_error: str
    ) -> tuple[list[str], list[str]]:
        """Input and output names of a controller of this structure.

        Inputs: ``error[0..n_error-1]``, ``x[j]``, ``r[i]`` and, with an inverse,
        ``omegaN[k]``, ``aN[i]``.  Outputs: ``ud[i]``, with an inverse ``thetaN[k]``, then
        ``estimation_error[i]``.
        """
        n, M, p = self.n, self.M, self.p
        inputs = vector_names(error, n_error) + vector_names("x", n) + vector_names("r", M)
        outputs = vector_names("ud", M)
        if self.inverse:
            inputs += vector_names("omegaN", M * p) + vector_names("aN", M)
            outputs += vector_names("thetaN", M * p)
        outputs += [f"{estimation_error}[{i}]" for i in range(M)]
        return inputs, outputs

    def labels(self) -> list[str]:
        """Human-readable labels of every parameter (``Theta1[thetaN0]`` ...)."""
        out = []
        for i in range(self.M):
            out += [f"Theta{i + 1}[thetaN{k}]" for k in range(self.p)]
            out += [f"Theta{i + 1}[phi{k}]" for k in range(self.eta_size(i))]
            out += [f"Theta{i + 1}[Phi1_{k}]" for k in range(self.n)]
            out += [f"Theta{i + 1}[Phi2_{k}]" for k in range(self.M)]
        return out


def structured_parameters(
    structure: RowStructure,
    U: np.ndarray,
    K1: np.ndarray | None,
    K2: np.ndarray,
    theta_n: np.ndarray | None = None,
) -> list[np.ndarray]:
    """True (or nominal) row parameters ``Theta_i*`` of controller (66), eq. (64).

    Parameters
    ----------
    structure : RowStructure
    U : ndarray (M, M)
        Unit upper-triangular factor (``U`` of the LDU, ``U_s`` of the SDU decomposition, or the
        identity when ``structure.triangular`` is False).
    K1 : ndarray (n, M) or None
        Nominal state-feedback gain (``u = K1^T x + K2 r``); None when ``n = 0``.
    K2 : ndarray (M, M)
    theta_n : ndarray (M, p), optional
        Actuator-nonlinearity parameters (required when the structure has an inverse).

    Returns
    -------
    list of ndarray
        ``Theta_i*`` for ``i = 1..M``.

    Raises
    ------
    ValueError
        If ``U`` is not unit upper triangular, or shapes disagree.

    Examples
    --------
    >>> s = RowStructure(M=2, n=0, p=0)
    >>> [t.tolist() for t in structured_parameters(s, np.eye(2), None, np.eye(2))]
    [[0.0, 1.0, 0.0], [0.0, 1.0]]
    """
    M, n, p = structure.M, structure.n, structure.p
    U = np.asarray(U, dtype=float)
    K2 = np.asarray(K2, dtype=float)
    if U.shape != (M, M) or not np.allclose(np.diag(U), 1.0) or np.any(np.tril(U, -1) != 0):
        raise ValueError(f"U must be a {M}x{M} unit upper-triangular matrix, got {U.tolist()}")
    if not structure.triangular and not np.allclose(U, np.eye(M)):
        raise ValueError("a structure without Theta_0 terms needs U = I")
    if K2.shape != (M, M):
        raise ValueError(f"K2 must be {M}x{M}, got shape {K2.shape}")
    K1 = np.zeros((0, M)) if K1 is None else np.asarray(K1, dtype=float)
    if K1.shape != (n, M):
        raise ValueError(f"K1 must have shape ({n}, {M}), got {K1.shape}")
    if structure.inverse:
        theta_n = np.asarray(theta_n, dtype=float)
        if theta_n.shape != (M, p):
            raise ValueError(f"theta_n must have shape ({M}, {p}), got {theta_n.shape}")
    Phi1T = U @ K1.T  # (M, n)
    Phi2 = U @ K2
    theta0 = np.eye(M) - U
    out = []
    for i in range(M):
        parts = []
        if structure.inverse:
            parts.append(theta_n[i])
        if structure.triangular:
            for j in range(i + 1, M):
                if structure.inverse:
                    parts.append(theta0[i, j] * theta_n[j])
                    parts.append([theta0[i, j]])
                else:
                    parts.append([theta0[i, j]])
        parts += [Phi1T[i], Phi2[i]]
        out.append(np.concatenate([np.asarray(q, dtype=float).ravel() for q in parts]))
    return out
