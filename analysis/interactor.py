"""Relative degrees, the modified left interactor matrix and the high-frequency gain.

For a square, strictly proper, full-rank plant ``G(D) = C (D I - A)^-1 B`` (``D = s`` in
continuous time, ``D = z`` in discrete time) the modified left interactor matrix ``xi_m(D)`` is
lower triangular,

``xi_m(D) = [[d_1(D), 0, ...], [h_21(D), d_2(D), 0, ...], ...]``,

with monic stable diagonal ``d_i(D)`` of degree ``l_i`` and polynomial ``h_ij(D)``, such that the
high-frequency gain ``K_p = lim_{D -> oo} xi_m(D) G(D)`` is finite and nonsingular
(Tao & Burkholder (2011), eqs. (16)-(17)).  ``W_m(D) = xi_m(D)^-1`` is the reference model of the
output-tracking MRAC designs.

Algorithm
---------
The construction is Wolovich and Falb's, carried out exactly on the Markov parameters
``G_k = C A^(k-1) B`` (``G(D) = sum_k G_k D^-k``).  For a row polynomial
``p(D) = sum_j p_j D^j`` the coefficient of ``D^t`` in ``p(D) G(D)`` is

``c_t = sum_j p_j G_(j-t)``   over ``j - t >= 1``.

For each row ``i``: start from ``p = e_i^T``; find the largest ``t*`` with ``c_t* != 0`` and
multiply ``p`` by ``(D + a_i)^(-t*)``; the new ``r = c_0`` is the candidate row of ``K_p``.  If
``r`` is linearly independent of the rows ``r_1 .. r_(i-1)`` already found, row ``i`` is done;
otherwise ``r = sum_j alpha_j r_j``, set ``p <- p - sum_j alpha_j xi_j`` (which annihilates
``c_0``) and repeat.  Only rows ``j < i`` are subtracted, so ``xi_m`` is lower triangular with
diagonal ``(D + a_i)^(l_i)``.

If ``c_t = 0`` for ``t = -1, ..., -n`` the strictly proper part of ``p G`` vanishes (its Markov
parameters are ``(sum_j p_j C A^j) A^(k-1) B`` and Cayley-Hamilton applies), hence ``p G = 0``
and ``G`` is rank deficient; this is reported as a ``ValueError``.

Tolerances
----------
Two numerical decisions are made, both relative:

* ``c_t`` is treated as zero when ``||c_t|| <= rtol * sum_j ||p_j|| ||G_(j-t)||``, i.e. when it is
  at round-off level of the terms that formed it;
* ``r`` is dependent on the earlier rows when the residual of its least-squares projection onto
  their span is ``<= rtol * ||r||``.

The default ``rtol = 1e-9`` suits well-scaled plants; badly scaled ones (very fast and very slow
modes together) should be balanced first.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np

from adaptctl.analysis.errors import InvalidValueError, RankDropError, ShapeError
from adaptctl.analysis.signals import is_discrete, vector_names
from adaptctl.analysis.validation import checked_signal, checked_statespace

__all__ = [
    "Interactor",
    "interactor",
    "relative_degrees",
    "high_frequency_gain",
    "as_square_strictly_proper",
]

DEFAULT_RTOL = 1e-9


def as_square_strictly_proper(sys: control.LTI) -> control.StateSpace:
    """Return ``sys`` as a ``StateSpace`` after checking it is square and strictly proper.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        The plant.  A transfer function is realised with ``control.ss``.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    InvalidValueError
        If the plant is not an LTI system, has non-finite or complex entries, a bad ``dt``,
        no states, or ``D != 0``.
    ShapeError
        If it is not square.
    SizeLimitError
        Above :data:`adaptctl.analysis.validation.MAX_STATES` states.

    Examples
    --------
    >>> import control
    >>> as_square_strictly_proper(control.tf([1], [1, 1])).nstates
    1
    """
    sys = checked_statespace(sys, "plant")
    if sys.ninputs != sys.noutputs:
        raise ShapeError(
            f"plant must be square: it has {sys.noutputs} outputs and {sys.ninputs} inputs"
        )
    if sys.nstates == 0:
        raise InvalidValueError("plant has no states: a static gain is not strictly proper")
    D = np.asarray(sys.D, dtype=float)
    if np.any(D != 0):
        raise InvalidValueError(f"plant must be strictly proper (D = 0), got D = {D.tolist()}")
    return sys


def _poly(coeffs: np.ndarray) -> np.poly1d:
    """``numpy.poly1d`` of a highest-first coefficient array with leading zeros removed."""
    trimmed = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    return np.poly1d(trimmed if trimmed.size else [0.0])


class _Markov:
    """Lazily computed Markov parameters ``G_k = C A^(k-1) B`` (k >= 1).

    Also keeps ``C A^(k-1)`` so that zero tests can be made relative to the size of the terms
    ``p_j C A^(k-1) B`` before cancellation inside ``B``.
    """

    def __init__(self, sys: control.StateSpace):
        self.A = np.asarray(sys.A, dtype=float)
        self.B = np.asarray(sys.B, dtype=float)
        self.normB = float(np.linalg.norm(self.B, 2))
        self._CA = [np.asarray(sys.C, dtype=float)]  # C A^(k-1) for k = 1, 2, ...
        self._row_norms: list[np.ndarray] = []  # ||(C A^(k-1))_m|| ||B|| per output row m
        self._G: list[np.ndarray] = []

    def __call__(self, k: int) -> np.ndarray:
        while len(self._G) < k:
            idx = len(self._G)
            if idx >= len(self._CA):
                self._CA.append(self._CA[-1] @ self.A)
            self._G.append(self._CA[idx] @ self.B)
            self._row_norms.append(np.linalg.norm(self._CA[idx], axis=1) * self.normB)
        return self._G[k - 1]

    def term_scale(self, row: np.ndarray, k: int) -> float:
        """``sum_m |row_m| ||(C A^(k-1))_m|| ||B||``: the size of the products summed into
        ``row G_k`` before any cancellation (across outputs or inside ``B``)."""
        self(k)
        return float(np.abs(row) @ self._row_norms[k - 1])


def _check_normal_rank(sys: control.StateSpace) -> None:
    """Raise :class:`RankDropError` if ``G(D)`` is rank deficient at two generic points.

    The normal rank is the rank at almost every point; two points on a circle of radius
    ``1 + 2 |A|_inf`` (outside the spectrum) with relative singular-value threshold ``1e-12``
    detect a rank-deficient ``B`` or ``C`` (or a structurally singular ``G``) before the
    Wolovich-Falb construction, whose round-off would otherwise let it run on.
    """
    A = np.asarray(sys.A, dtype=float)
    B = np.asarray(sys.B, dtype=float)
    C = np.asarray(sys.C, dtype=float)
    radius = 1.0 + 2.0 * float(np.linalg.norm(A, np.inf))   # bounds the spectral radius
    ranks = []
    for theta in (0.7, 1.9):
        s = radius * np.exp(1j * theta)
        G = C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B)
        sv = np.linalg.svd(G, compute_uv=False)
        ranks.append(int(np.sum(sv > 1e-12 * sv[0])) if sv[0] > 0 else 0)
    if max(ranks) < sys.noutputs:
        raise RankDropError(
            f"plant transfer matrix is rank deficient: normal rank {max(ranks)} < "
            f"{sys.noutputs} (rank B = {np.linalg.matrix_rank(B)}, rank C = "
            f"{np.linalg.matrix_rank(C)}); no interactor exists")


def _check_shift(a, M: int, discrete: bool) -> np.ndarray:
    if a is None:
        a = 0.0 if discrete else 1.0
    a_arr = checked_signal(a, "a")
    if a_arr.ndim == 0:
        a_arr = np.full(M, float(a_arr))
    if a_arr.shape != (M,):
        raise ShapeError(f"a must be a scalar or have one value per output row ({M}), got {a}")
    if not np.all(np.isfinite(a_arr)):
        raise InvalidValueError(f"a must be finite, got {a_arr.tolist()}")
    if discrete:
        bad = np.abs(a_arr) >= 1
        if np.any(bad):
            raise InvalidValueError(
                "discrete-time d_i(z) = (z + a_i)^l_i must be stable: root -a_i must satisfy "
                f"|root| < 1, got a = {a_arr[bad].tolist()}"
            )
    else:
        bad = a_arr <= 0
        if np.any(bad):
            raise InvalidValueError(
                "continuous-time d_i(s) = (s + a_i)^l_i must be stable: a_i must be positive, "
                f"got a = {a_arr[bad].tolist()}"
            )
    return a_arr


def _poly_mul_shift(p: np.ndarray, a: float, times: int) -> np.ndarray:
    """Multiply the row polynomial ``p`` (ascending powers, shape (J+1, M)) by ``(D + a)^times``."""
    for _ in range(times):
        q = np.zeros((p.shape[0] + 1, p.shape[1]))
        q[1:] += p
        q[:-1] += a * p
        p = q
    return p


def _pad(p: np.ndarray, length: int) -> np.ndarray:
    if p.shape[0] >= length:
        return p
    return np.vstack([p, np.zeros((length - p.shape[0], p.shape[1]))])


def _coefficient(p: np.ndarray, t: int, markov: _Markov) -> tuple[np.ndarray, float]:
    """Coefficient ``c_t`` of ``D^t`` in ``p(D) G(D)`` and the scale of the terms forming it."""
    c = np.zeros(p.shape[1])
    scale = 0.0
    for j in range(max(t + 1, 0), p.shape[0]):
        pj = p[j]
        if not np.any(pj):
            continue
        c = c + pj @ markov(j - t)
        scale += markov.term_scale(pj, j - t)
    return c, scale


def _leading_order(p: np.ndarray, markov: _Markov, n: int, rtol: float, row: int) -> int:
    """Largest ``t < 0`` with ``c_t != 0``, searching ``t = -1, ..., -n``.

    Called only when ``c_t = 0`` for all ``t >= 0`` by construction (``p = e_i``, or ``p`` just
    had its ``c_0`` cancelled), so round-off left in ``c_0`` is never mistaken for a new row.
    """
    for t in range(-1, -n - 1, -1):
        c, scale = _coefficient(p, t, markov)
        if np.linalg.norm(c) > rtol * scale and np.linalg.norm(c) > 0:
            return t
    raise RankDropError(
        f"plant transfer matrix is rank deficient: row {row} of the interactor construction "
        "annihilates G(D) (G is not full rank)"
    )


@dataclass
class Interactor:
    """Modified left interactor matrix ``xi_m(D)`` of a square plant and its ``K_p``.

    Attributes
    ----------
    coeffs : ndarray, shape (M, M, deg + 1)
        Polynomial coefficients of ``xi_m``, highest power first (``numpy.polyval`` order), all
        rows padded to the largest degree ``deg = max(l_i)``.
    degrees : list of int
        Degrees ``l_i`` of the diagonal entries ``d_i(D) = (D + a_i)^l_i``.
    Kp : ndarray, shape (M, M)
        High-frequency gain ``lim xi_m(D) G(D)`` (Tao & Burkholder (2011), eq. (17)).
    a : ndarray, shape (M,)
        Shifts of the diagonal ``d_i(D) = (D + a_i)^l_i``.
    dt : float or None
        Sampling period of the plant (``None`` or 0 for continuous time).
    """

    coeffs: np.ndarray
    degrees: list[int]
    Kp: np.ndarray
    a: np.ndarray
    dt: float | None = None
    _rows_ascending: list[np.ndarray] = field(default_factory=list, repr=False)

    @property
    def M(self) -> int:
        """Number of outputs (= inputs)."""
        return self.Kp.shape[0]

    @property
    def is_diagonal(self) -> bool:
        """True when every off-diagonal polynomial ``h_ij`` is zero."""
        off = self.coeffs.copy()
        for i in range(self.M):
            off[i, i] = 0.0
        return not np.any(off)

    @property
    def is_discrete(self) -> bool:
        """True for a discrete-time plant."""
        return bool(self.dt)

    def __call__(self, s: complex) -> np.ndarray:
        """Value of ``xi_m`` at the complex point ``s`` (an ``M x M`` complex array)."""
        if isinstance(s, bool) or not isinstance(s, numbers.Number) or not np.isfinite(s):
            raise InvalidValueError(f"xi_m is evaluated at a finite complex number, got {s!r}")
        out = np.zeros((self.M, self.M), dtype=complex)
        for i in range(self.M):
            for j in range(i + 1):
                out[i, j] = np.polyval(self.coeffs[i, j], s)
        return out

    def row_polynomials(self, i: int) -> list[np.poly1d]:
        """Entries of row ``i`` of ``xi_m`` as ``numpy.poly1d`` (zero beyond the diagonal)."""
        if isinstance(i, bool) or not isinstance(i, numbers.Integral) or not 0 <= i < self.M:
            raise InvalidValueError(f"row index must be an integer in [0, {self.M}), got {i!r}")
        return [_poly(self.coeffs[i, j]) for j in range(self.M)]

    def diagonal_polynomial(self, i: int) -> np.ndarray:
        """Coefficients of ``d_i(D)``, highest power first (monic, degree ``l_i``)."""
        return np.trim_zeros(self.coeffs[i, i], "f")

    def matrix_coefficients(self) -> np.ndarray:
        """``Xi_k`` with ``xi_m(D) = sum_k Xi_k D^k``, shape (deg + 1, M, M), ascending ``k``."""
        return np.moveaxis(self.coeffs[:, :, ::-1], 2, 0)

    def psi(self, sys: control.StateSpace) -> np.ndarray:
        """``Psi = sum_k Xi_k C A^k`` so that ``xi_m(D)[y] = Psi x + K_p u`` (eq. (56)).

        The derivative terms of ``u`` vanish because ``xi_m G`` is proper.

        Examples
        --------
        >>> import control
        >>> P = control.ss([[-2.0]], [[3.0]], [[1.0]], 0)  # y' = -2 y + 3 u
        >>> xi = interactor(P, a=5.0)                       # (s + 5)[y] = 3 y + 3 u
        >>> xi.psi(P), xi.Kp
        (array([[3.]]), array([[3.]]))
        """
        sys = checked_statespace(sys, "plant")
        if sys.noutputs != self.M:
            raise ShapeError(f"psi needs a plant with {self.M} outputs (the interactor's rows), "
                             f"got {sys.noutputs}")
        A = np.asarray(sys.A, dtype=float)
        C = np.asarray(sys.C, dtype=float)
        out = np.zeros((self.M, A.shape[0]))
        CAk = C.copy()
        for Xi in self.matrix_coefficients():
            out += Xi @ CAk
            CAk = CAk @ A
        return out

    def entry_strings(self, var: str | None = None, precision: int = 6) -> list[list[str]]:
        """Entries of ``xi_m`` as polynomial strings in ``var`` (default ``s`` or ``z``).

        Examples
        --------
        >>> import control
        >>> interactor(control.tf([1], [1, 2, 0.5])).entry_strings()
        [['s^2 + 2*s + 1']]
        """
        if isinstance(precision, bool) or not isinstance(precision, numbers.Integral) \
                or precision < 1:
            raise InvalidValueError(f"precision must be a positive integer, got {precision!r}")
        var = var or ("z" if self.is_discrete else "s")
        return [
            [_format_polynomial(self.coeffs[i, j], var, precision) for j in range(self.M)]
            for i in range(self.M)
        ]

    def to_dict(self) -> dict:
        """JSON-serialisable description (degrees, shifts, coefficients, ``K_p``)."""
        return {
            "degrees": list(self.degrees),
            "a": self.a.tolist(),
            "dt": self.dt,
            "is_diagonal": self.is_diagonal,
            "xi_m": self.entry_strings(),
            "coeffs": self.coeffs.tolist(),
            "Kp": self.Kp.tolist(),
        }

    def reference_model(self, name: str = "reference_model") -> control.StateSpace:
        """Reference model ``W_m(D) = xi_m(D)^-1`` as a minimal, stable, strictly proper
        ``StateSpace``.

        Inputs ``r[i]``, outputs ``y_m[i]``, states ``x_m[k]`` (``sum(l_i)`` of them: the
        degree of ``det xi_m``, which is the McMillan degree of ``xi_m^-1`` because
        ``xi_m^-1 = xi_m^-1 I`` is a left-coprime fraction), with the plant's ``dt``; its poles
        are the roots of the ``d_i``.

        ``xi_m`` need not be row reduced: an off-diagonal ``h_ij`` may have a higher degree
        than ``d_i``.  Unimodular row operations ``U(D)`` first
        make ``P = U xi_m`` row reduced (nonsingular leading-coefficient matrix ``Gamma`` of
        the row degrees ``k_i``, ``sum k_i = sum l_i``); then ``P(D) y_m = U(D) r`` with
        ``v = Gamma y_m`` is realised row by row in observer form,

            ``D x_i1 = x_i2 - w_i,k_i-1 + u_i,k_i-1 r, ..., D x_ik_i = - w_i0 + u_i0 r``,
            ``v_i = x_i1``,

        where ``w_ip`` and ``u_ip`` collect the ``D^p`` coefficients of row ``i`` of ``P``
        (applied to ``y_m = Gamma^-1 v``) and of ``U``.  No pole-zero cancellation is involved
        (a transfer-function route cancels the repeated roots of the ``d_i`` numerically and
        loses accuracy).

        Raises
        ------
        RankDropError
            If ``xi_m^-1`` is not strictly proper (a polynomial matrix that is no interactor
            of a strictly proper plant).

        Examples
        --------
        >>> import control
        >>> Wm = interactor(control.tf([1], [1, 3, 2]), a=2.0).reference_model()
        >>> Wm.nstates, complex(Wm(0.0)).real
        (2, 0.25)
        """
        A, B, C = _inverse_realisation(self.coeffs, self.degrees)
        M, dt = self.M, (self.dt if self.dt else 0)
        return control.ss(
            A, B, C, np.zeros((M, M)), dt=dt, name=name,
            inputs=vector_names("r", M),
            outputs=vector_names("y_m", M),
            states=vector_names("x_m", A.shape[0]),
        )


_ROW_RTOL = 1e-9


def _row_degrees(P: np.ndarray) -> list[int]:
    """Row degrees of an ascending polynomial matrix ``P`` (shape (M, M, K)), ``-1`` for zero."""
    out = []
    for row in P:
        nz = np.flatnonzero(np.any(row != 0, axis=0))
        out.append(int(nz[-1]) if nz.size else -1)
    return out


def _clean_rows(P: np.ndarray) -> None:
    """Zero, in place, the coefficients of each row at round-off level of its largest one."""
    for row in P:
        scale = np.abs(row).max()
        row[np.abs(row) <= _ROW_RTOL * scale] = 0.0


def _row_reduce(xi_asc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unimodular ``U`` and row-reduced ``P = U xi`` (ascending arrays, shape (M, M, K)).

    While the leading-coefficient matrix ``Gamma`` of the row degrees ``k_i`` is singular,
    take ``alpha`` with ``alpha^T Gamma = 0`` and, for the row ``i0`` of largest degree with
    ``alpha_i0 != 0``, replace row ``i0`` by ``sum_i (alpha_i / alpha_i0) D^(k_i0 - k_i)`` row
    ``i``; this lowers ``k_i0`` and keeps ``det``, so at most ``sum k_i`` steps are needed.
    """
    M = xi_asc.shape[0]
    K = xi_asc.shape[2] + int(np.sum(np.maximum(_row_degrees(xi_asc), 0))) + 1
    P = np.zeros((M, M, K))
    P[:, :, :xi_asc.shape[2]] = xi_asc
    U = np.zeros((M, M, K))
    U[np.arange(M), np.arange(M), 0] = 1.0
    _clean_rows(P)
    for _ in range(K * M + 1):
        k = _row_degrees(P)
        if min(k) < 0:
            raise RankDropError(f"polynomial matrix has a zero row (row degrees {k})")
        Gamma = np.array([P[i, :, k[i]] for i in range(M)])
        sv = np.linalg.svd(Gamma, compute_uv=False)
        if sv[-1] > _ROW_RTOL * sv[0]:
            return P, U
        alpha = np.linalg.svd(Gamma.T)[2][-1]       # alpha @ Gamma = 0
        support = np.flatnonzero(np.abs(alpha) > _ROW_RTOL * np.abs(alpha).max())
        top = max(k[i] for i in support)
        i0 = max((i for i in support if k[i] == top), key=lambda i: abs(alpha[i]))
        newP = np.zeros((M, K))
        newU = np.zeros((M, K))
        scale_p = scale_u = 0.0                       # size of the terms before cancellation
        for i in support:
            shift = k[i0] - k[i]
            c = alpha[i] / alpha[i0]
            newP[:, shift:] += c * P[i, :, :K - shift]
            newU[:, shift:] += c * U[i, :, :K - shift]
            scale_p = max(scale_p, abs(c) * np.abs(P[i]).max())
            scale_u = max(scale_u, abs(c) * np.abs(U[i]).max())
        newP[:, k[i0]] = 0.0                          # cancelled exactly by alpha^T Gamma = 0
        newP[np.abs(newP) <= _ROW_RTOL * scale_p] = 0.0
        newU[np.abs(newU) <= _ROW_RTOL * scale_u] = 0.0
        P[i0], U[i0] = newP, newU
    raise RankDropError(  # pragma: no cover - every step lowers sum k_i
        "row reduction of the interactor did not terminate")


def _inverse_realisation(coeffs: np.ndarray, degrees: list[int]):
    """``(A, B, C)`` of ``xi(D)^-1`` for a nonsingular polynomial matrix ``xi``.

    ``coeffs`` as in :class:`Interactor` (highest power first).  The realisation has
    ``deg det xi`` states (:meth:`Interactor.reference_model` explains the construction);
    ``degrees`` (the ``l_i``) only checks that ``deg det xi = sum l_i``.  Raises
    :class:`RankDropError` if ``xi^-1`` is not strictly proper.
    """
    M = len(degrees)
    P, U = _row_reduce(np.asarray(coeffs, dtype=float)[:, :, ::-1])
    k = _row_degrees(P)
    ku = _row_degrees(U)
    bad = [i for i in range(M) if ku[i] >= k[i]]
    if bad or sum(k) != sum(degrees):
        raise RankDropError(
            f"xi^-1 is not strictly proper: the row-reduced form has row degrees {k}, the "
            f"unimodular factor row degrees {ku} (each must be below its row's, and "
            f"sum {sum(k)} must equal sum(l_i) = {sum(degrees)})")
    offsets = np.concatenate([[0], np.cumsum(k)]).astype(int)
    N = int(offsets[-1])
    Gamma = np.array([P[i, :, k[i]] for i in range(M)])
    V = np.zeros((M, N))
    V[np.arange(M), offsets[:-1]] = 1.0
    C = np.linalg.solve(Gamma, V)                     # y = Gamma^-1 v, v_i = x_i1
    A = np.zeros((N, N))
    B = np.zeros((N, M))
    for i, k_i in enumerate(k):
        o = offsets[i]
        for m in range(k_i):                          # row o + m: D x_i,m+1
            if m + 1 < k_i:
                A[o + m, o + m + 1] = 1.0
            A[o + m] -= P[i, :, k_i - 1 - m] @ C      # - w_i,k_i-1-m
            B[o + m] += U[i, :, k_i - 1 - m]          # + u_i,k_i-1-m r
    return A, B, C


def _format_polynomial(coeffs: np.ndarray, var: str, precision: int) -> str:
    """``[1, 2, 0.5] -> 's^2 + 2*s + 0.5'`` (highest power first)."""
    coeffs = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    if coeffs.size == 0:
        return "0"
    deg = coeffs.size - 1
    parts: list[str] = []
    for k, c in enumerate(coeffs):
        power = deg - k
        if c == 0:
            continue
        mag = f"{abs(c):.{precision}g}"
        monomial = "" if power == 0 else (var if power == 1 else f"{var}^{power}")
        if monomial:
            term = monomial if mag == "1" else f"{mag}*{monomial}"
        else:
            term = mag
        sign = "-" if c < 0 else "+"
        parts.append(f"{sign} {term}" if parts else (f"-{term}" if c < 0 else term))
    return " ".join(parts)


def relative_degrees(sys: control.LTI, rtol: float = DEFAULT_RTOL) -> list[int]:
    """Row relative degrees ``sigma_i`` of a square strictly proper plant.

    ``sigma_i`` is the smallest ``k`` with row ``i`` of the Markov parameter ``C A^(k-1) B``
    nonzero (relative to ``rtol * ||c_i A^(k-1)|| ||B||``).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Square, strictly proper plant.
    rtol : float, default 1e-9
        Relative tolerance of the zero test.

    Returns
    -------
    list of int

    Raises
    ------
    ValueError
        Non-square or not strictly proper plant, or an output row with ``G_i(D) = 0``.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> relative_degrees(aircraft_lateral())
    [2, 2]
    """
    sys = as_square_strictly_proper(sys)
    markov = _Markov(sys)
    out = []
    for i in range(sys.noutputs):
        e_i = np.eye(sys.noutputs)[i]
        for k in range(1, sys.nstates + 1):
            g = float(np.linalg.norm(markov(k)[i]))
            if g > 0 and g > rtol * markov.term_scale(e_i, k):
                out.append(k)
                break
        else:
            raise RankDropError(
                f"output row {i} has G_i(D) = 0: it is not reachable from the inputs")
    return out


def interactor(
    sys: control.LTI,
    a: float | Sequence[float] | None = None,
    rtol: float = DEFAULT_RTOL,
) -> Interactor:
    """Modified left interactor matrix ``xi_m(D)`` and high-frequency gain ``K_p``.

    Tao & Burkholder (2011), eqs. (16)-(17); Wolovich-Falb construction on Markov parameters
    (see the module docstring for the algorithm and its tolerances).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Square, strictly proper, full-rank plant, continuous (``dt = 0``) or discrete.
    a : float or sequence of float, optional
        Shifts of the diagonal ``d_i(D) = (D + a_i)^l_i``, a scalar or one per row.  Default:
        ``1.0`` in continuous time (``d_i(s) = (s + 1)^l_i``), ``0.0`` in discrete time
        (``d_i(z) = z^l_i``).  Must give stable ``d_i``: ``a_i > 0`` (continuous),
        ``|a_i| < 1`` (discrete).
    rtol : float, default 1e-9
        Relative tolerance of the rank decisions.

    Returns
    -------
    Interactor

    Raises
    ------
    ValueError
        Non-square or not strictly proper plant, rank-deficient ``G``, or ``a`` giving
        unstable ``d_i``.

    Examples
    --------
    The non-diagonal example ``G = [[1/(s+1), 1/(s+2)], [1/(s+3), 1/(s+4)]]``:

    >>> import control
    >>> G = control.tf([[[1], [1]], [[1], [1]]], [[[1, 1], [1, 2]], [[1, 3], [1, 4]]])
    >>> xi = interactor(G, a=2.0)
    >>> xi.degrees, xi.is_diagonal
    ([1, 3], False)
    >>> xi.Kp.round(8)
    array([[1., 1.],
           [2., 4.]])

    The 747 with roll and yaw angle outputs has a diagonal interactor and ``K_p = C A B``:

    >>> from adaptctl.plants import aircraft_lateral
    >>> P = aircraft_lateral()
    >>> xi = interactor(P)
    >>> xi.degrees, xi.is_diagonal
    ([2, 2], True)
    >>> bool(np.allclose(xi.Kp, P.C @ P.A @ P.B))
    True
    """
    sys = as_square_strictly_proper(sys)
    discrete = is_discrete(sys)
    M = sys.noutputs
    n = sys.nstates
    a_arr = _check_shift(a, M, discrete)
    _check_normal_rank(sys)
    markov = _Markov(sys)

    rows: list[np.ndarray] = []  # xi_i, ascending coefficient arrays (J+1, M)
    kp_rows: list[np.ndarray] = []
    degrees: list[int] = []
    for i in range(M):
        p = np.zeros((1, M))
        p[0, i] = 1.0
        l_i = 0
        # each pass raises the degree of the diagonal; it is bounded by n + deg of earlier rows
        max_passes = n + sum(degrees) + M + 1
        for _ in range(max_passes):
            t_star = _leading_order(p, markov, n, rtol, i)
            p = _poly_mul_shift(p, a_arr[i], -t_star)
            l_i += -t_star
            r, _ = _coefficient(p, 0, markov)
            if not kp_rows:
                break
            R = np.array(kp_rows)
            alpha, *_ = np.linalg.lstsq(R.T, r, rcond=None)
            residual = r - alpha @ R
            if np.linalg.norm(residual) > rtol * max(np.linalg.norm(r), np.finfo(float).tiny):
                break
            length = max(p.shape[0], *(q.shape[0] for q in rows))
            p = _pad(p, length)
            for j, alpha_j in enumerate(alpha):
                p = p - alpha_j * _pad(rows[j], length)
            # remove exact trailing zeros in the highest powers
            while p.shape[0] > 1 and not np.any(p[-1]):
                p = p[:-1]
        else:  # pragma: no cover - guarded by the rank test in _leading_order
            raise RankDropError(f"interactor construction did not terminate on row {i}")
        rows.append(p)
        kp_rows.append(r)
        degrees.append(l_i)

    deg = max(q.shape[0] for q in rows) - 1
    coeffs = np.zeros((M, M, deg + 1))
    for i, q in enumerate(rows):
        q = _pad(q, deg + 1)
        coeffs[i] = q[::-1].T  # (M, deg+1), highest first
    # enforce exact structure: zeros above the diagonal, monic diagonal (D + a_i)^l_i
    for i in range(M):
        coeffs[i, i + 1:] = 0.0
        diag = np.poly1d([1.0])
        for _ in range(degrees[i]):
            diag = diag * np.poly1d([1.0, a_arr[i]])
        coeffs[i, i] = _pad(diag.coeffs[::-1].reshape(-1, 1), deg + 1)[::-1, 0]
    return Interactor(
        coeffs=coeffs,
        degrees=degrees,
        Kp=np.array(kp_rows),
        a=a_arr,
        dt=sys.dt if discrete else None,
        _rows_ascending=rows,
    )


def high_frequency_gain(
    sys: control.LTI, a: float | Sequence[float] | None = None, rtol: float = DEFAULT_RTOL
) -> np.ndarray:
    """High-frequency gain ``K_p = lim_{D -> oo} xi_m(D) G(D)`` (Tao & Burkholder (2011), (17)).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Square, strictly proper, full-rank plant.
    a : float or sequence of float, optional
        Shifts of the interactor's diagonal, see :func:`interactor`.
    rtol : float, default 1e-9
        Relative tolerance of the rank decisions.

    Returns
    -------
    ndarray, shape (M, M)

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> high_frequency_gain(aircraft_lateral()).round(4)
    array([[ 0.041 ,  0.231 ],
           [-0.151 ,  0.0264]])
    """
    return interactor(sys, a=a, rtol=rtol).Kp
