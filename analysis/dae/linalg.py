"""Generic-rank linear algebra on symbolic matrices.

Rank decisions on matrices of functions are made numerically at a few pseudo-random sample
points (the *generic* rank, which a constant-rank assumption makes equal to the rank at every
point of an open dense set), and, when the user names an operating point, re-checked there.
Symbolic work is limited to what the algorithms return: the combination coefficients ``c(x)``
of Algorithm 1 are solved symbolically from a pivot block chosen numerically, and verified
numerically at every sample point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from analysis.errors import RankDropError

__all__ = ["Sampler", "lambdify_matrix", "numeric_rank", "format_point"]

_RANK_RTOL = 1e-9
_TIDY_OPS = 150
_ZERO_ATOL = 1e-10


def lambdify_matrix(mat: sp.MatrixBase, groups: Sequence[Sequence[sp.Symbol]]):
    """Compile ``mat`` into ``fun(*arrays) -> ndarray`` of ``mat.shape``.

    Each argument of ``fun`` is a 1-D array holding the values of one symbol group.

    Examples
    --------
    >>> import sympy as sp
    >>> a, b = sp.symbols("a b")
    >>> fun = lambdify_matrix(sp.Matrix([[a * b, 1]]), [[a, b]])
    >>> fun([2.0, 3.0])
    array([[6., 1.]])
    """
    mat = sp.Matrix(mat)
    shape = mat.shape
    groups = [list(g) for g in groups]
    if mat.shape[0] * mat.shape[1] == 0:
        def empty(*args):
            return np.zeros(shape)
        return empty
    raw = sp.lambdify(groups, mat, modules="numpy", cse=True)

    def fun(*args):
        out = raw(*[np.asarray(a, dtype=float).ravel() for a in args])
        return np.asarray(out, dtype=float).reshape(shape)

    return fun


def numeric_rank(a: np.ndarray) -> int:
    """Rank with a tolerance relative to the largest singular value."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    if a.size == 0:
        return 0
    s = np.linalg.svd(a, compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0
    return int(np.sum(s > _RANK_RTOL * max(a.shape) * max(s[0], 1.0)))


def format_point(point: Mapping[sp.Symbol, float] | None) -> str:
    if point is None:
        return "a generic point"
    items = ", ".join(f"{k}={float(v):.6g}" for k, v in point.items())
    return "{" + items + "}"


class Sampler:
    """Pseudo-random sample points (deterministic) for generic-rank decisions.

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        Symbols that receive values (values in ``[low, high]``, deterministic seed).
    count : int
        Number of sample points.
    point : mapping, optional
        An operating point checked in addition to the samples (ranks there must equal the
        generic ranks).

    Examples
    --------
    >>> import sympy as sp
    >>> a = sp.Symbol("a")
    >>> s = Sampler([a])
    >>> s.rank(sp.Matrix([[a, a**2]]))
    1
    """

    def __init__(self, symbols: Sequence[sp.Symbol], count: int = 3, seed: int = 20150,
                 low: float = 0.15, high: float = 0.85,
                 point: Mapping[sp.Symbol, float] | None = None) -> None:
        self.symbols = list(dict.fromkeys(symbols))
        rng = np.random.default_rng(seed)
        self.values = rng.uniform(low, high, size=(count, len(self.symbols)))
        self.point = None if point is None else {k: float(v) for k, v in point.items()}
        if self.point is not None:
            missing = [s for s in self.symbols if s not in self.point]
            if missing:
                raise ValueError(
                    f"point lacks values for {', '.join(map(str, missing))}")

    def _fun(self, mat: sp.MatrixBase):
        extra = sp.Matrix(mat).free_symbols - set(self.symbols)
        if extra:
            raise ValueError(
                f"expression depends on {', '.join(sorted(map(str, extra)))}, which the "
                "sample points do not cover")
        return lambdify_matrix(mat, [self.symbols])

    def evaluate(self, mat: sp.MatrixBase) -> list[np.ndarray]:
        """Values of ``mat`` at every sample point."""
        fun = self._fun(mat)
        return [fun(v) for v in self.values]

    def at_point(self, mat: sp.MatrixBase) -> np.ndarray | None:
        if self.point is None:
            return None
        return self._fun(mat)([self.point[s] for s in self.symbols])

    def rank(self, mat: sp.MatrixBase) -> int:
        """Generic rank (maximum over the samples)."""
        mat = sp.Matrix(mat)
        if 0 in mat.shape:
            return 0
        return max(numeric_rank(a) for a in self.evaluate(mat))

    def check_rank_at_point(self, mat: sp.MatrixBase, expected: int, what: str,
                            error: type[RankDropError] = RankDropError) -> None:
        """Raise ``error`` if ``mat`` has rank below ``expected`` at the point."""
        mat = sp.Matrix(mat)
        if self.point is None or 0 in mat.shape:
            return
        val = self.at_point(mat)
        r = numeric_rank(val)
        if r < expected:
            raise error(
                f"{what} has rank {r} < {expected} at the point {format_point(self.point)}; "
                "the constant-rank assumption fails there")

    def independent_rows(self, mat: sp.MatrixBase) -> list[int]:
        """Indices of a maximal set of generically independent rows (greedy, in order)."""
        mat = sp.Matrix(mat)
        vals = self.evaluate(mat)
        chosen: list[int] = []
        for i in range(mat.shape[0]):
            trial = chosen + [i]
            if max(numeric_rank(v[trial, :]) for v in vals) == len(trial):
                chosen = trial
        return chosen

    def is_zero(self, mat: sp.MatrixBase) -> bool:
        """True if ``mat`` vanishes identically (symbolically zero, or at every sample)."""
        mat = sp.Matrix(mat)
        if all(e == 0 for e in mat):
            return True
        vals = self.evaluate(mat)
        return all(np.all(np.abs(v) <= _ZERO_ATOL) for v in vals)

    def row_combination(self, row: sp.MatrixBase, basis: sp.MatrixBase, what: str
                        ) -> sp.Matrix | None:
        """Solve ``c(x) basis(x) = row(x)`` for ``c`` if ``row`` lies in the row space.

        ``basis`` must have generically full row rank.  Returns ``None`` when ``row`` is
        generically outside the row space, the symbolic ``c`` (verified at every sample point)
        otherwise.  Raises :class:`RankDropError` when membership changes between samples (the
        constant-rank assumption fails).
        """
        row = sp.Matrix(row)
        basis = sp.Matrix(basis)
        k = basis.shape[0]
        if self.is_zero(row):
            return sp.zeros(1, k)
        if k == 0:
            return None
        rv = self.evaluate(row)
        bv = self.evaluate(basis)
        inside = []
        for r, b in zip(rv, bv, strict=True):
            c, *_ = np.linalg.lstsq(b.T, r.ravel(), rcond=None)
            res = np.linalg.norm(c @ b - r.ravel())
            inside.append(res <= 1e-8 * max(1.0, np.linalg.norm(r), np.linalg.norm(b)))
        if not any(inside):
            return None
        if not all(inside):
            raise RankDropError(
                f"{what}: the row lies in the span of the algebraic-equation rows at some "
                "sample points but not at others; the constant-rank assumption fails")
        # pivot columns from the first sample (QR with column pivoting)
        import scipy.linalg

        _, _, piv = scipy.linalg.qr(bv[0], pivoting=True, mode="economic")
        cols = sorted(int(j) for j in piv[:k])
        block = basis[:, cols]
        c = block.T.LUsolve(row[:, cols].T).T
        check = self.evaluate(c * basis - row)
        scale = max(1.0, max(np.abs(r).max() for r in rv))
        if any(np.abs(v).max() > 1e-7 * scale for v in check):
            raise RankDropError(
                f"{what}: the combination coefficients do not reproduce the row at every "
                "sample point; the constant-rank assumption fails")
        # tidy small coefficients (large ones are left alone to keep the algorithms fast)
        return sp.Matrix(c).applyfunc(
            lambda e: sp.cancel(e) if sp.count_ops(e) < _TIDY_OPS else e)
