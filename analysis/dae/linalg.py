"""Generic-rank linear algebra on symbolic matrices.

Rank decisions on matrices of functions are made numerically at a few pseudo-random sample
points (the *generic* rank, which a constant-rank assumption makes equal to the rank at every
point of an open dense set), and, when the user names an operating point, re-checked there.
Symbolic work is limited to what the algorithms return: the combination coefficients ``c(x)``
of Algorithm 1 are solved symbolically from a pivot block chosen numerically, and verified
numerically at every sample point.

Every decision is relative to the scale of what it looks at, so that rescaling an equation, an
input or time changes nothing:

* an entry counts as zero when it is small against the sum of the magnitudes of its additive
  terms at the sample (round-off of a cancellation), never against an absolute threshold;
* ranks are computed after equilibrating rows and columns (each scaled by its largest entry),
  with a tolerance relative to the largest singular value;
* membership of a row in a row space is judged by the residual relative to the row.

The samples are drawn near the operating point when one is given (within ``radius`` times
its scale), inside the DAE's ``domain`` when it has one, else in ``[low, high]``.  A decision
that differs between samples (a rank, a zero test, the row-space membership behind a
characteristic number) is not generic: :class:`~adaptctl.analysis.errors.StructureVariesError`
reports it instead of returning one of the answers.  An expression that does not evaluate to a
finite number at a sample raises :class:`~adaptctl.analysis.errors.SampleEvaluationError` naming it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from adaptctl.analysis.errors import RankDropError, SampleEvaluationError, StructureVariesError

__all__ = ["Sampler", "lambdify_matrix", "numeric_rank", "format_point", "equilibrate"]

_RANK_RTOL = 1e-9
_TIDY_OPS = 150
_ZERO_RTOL = 1e-10
_MEMBER_RTOL = 1e-8
_RADIUS = 0.1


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


def equilibrate(a: np.ndarray) -> np.ndarray:
    """Scale rows, then columns, of ``a`` by their largest absolute entries (zeros kept).

    Examples
    --------
    >>> equilibrate(np.array([[1e-9, 2e-9], [0.0, 0.0], [3.0, 1.0]])).tolist()
    [[0.5, 1.0], [0.0, 0.0], [1.0, 0.333...]]
    """
    a = np.atleast_2d(np.asarray(a, dtype=float)).copy()
    if a.size == 0:
        return a
    for axis in (1, 0):
        m = np.abs(a).max(axis=axis, keepdims=True)
        a = np.divide(a, m, out=np.zeros_like(a), where=m > 0)
    return a


def numeric_rank(a: np.ndarray) -> int:
    """Rank after equilibration, with a tolerance relative to the largest singular value.

    Scaling a row or a column by any nonzero factor leaves the answer unchanged.

    Examples
    --------
    >>> numeric_rank([[1e-12, 0.0], [0.0, 1e9]]), numeric_rank([[1.0, 2.0], [2e-11, 4e-11]])
    (2, 1)
    """
    a = equilibrate(a)
    if a.size == 0:
        return 0
    s = np.linalg.svd(a, compute_uv=False)
    if s.size == 0 or s[0] == 0.0:
        return 0
    return int(np.sum(s > _RANK_RTOL * max(a.shape) * s[0]))


def format_point(point: Mapping[sp.Symbol, float] | None) -> str:
    if point is None:
        return "a generic point"
    items = ", ".join(f"{k}={float(v):.6g}" for k, v in point.items())
    return "{" + items + "}"


def _term_scales(mat: sp.MatrixBase) -> sp.Matrix:
    """Entry-wise sum of the magnitudes of the top-level additive terms."""
    return mat.applyfunc(lambda e: sum((sp.Abs(t) for t in sp.Add.make_args(e)), sp.S.Zero)
                         if isinstance(e, sp.Add) else sp.Abs(e))


def _short(expr, limit: int = 160) -> str:
    text = str(expr)
    return text if len(text) <= limit else text[:limit] + "..."


class Sampler:
    """Pseudo-random sample points (deterministic, Latin hypercube) for rank decisions.

    Parameters
    ----------
    symbols : sequence of sympy.Symbol
        Symbols that receive values.
    count : int
        Number of sample points.
    seed : int
        Seed of the generator.
    low, high : float
        Sampling interval of symbols with neither a domain nor a centre.
    point : mapping, optional
        An operating point checked in addition to the samples (ranks there must equal the
        generic ranks); it is also the default ``center``.
    domain : mapping, optional
        ``symbol -> (low, high)``: the samples of that symbol stay inside the interval.
    center : mapping, optional
        ``symbol -> value``: samples of that symbol are drawn within ``radius * max(1, |value|)``
        of it (and inside its domain).
    radius : float
        Relative half-width of the neighbourhood of ``center``.

    Examples
    --------
    >>> import sympy as sp
    >>> a = sp.Symbol("a")
    >>> s = Sampler([a])
    >>> s.rank(sp.Matrix([[a, a**2]]))
    1
    >>> bool(abs(Sampler([a], center={a: 3.0}).values - 3.0).max() <= 0.3)
    True
    """

    def __init__(self, symbols: Sequence[sp.Symbol], count: int = 3, seed: int = 20150,
                 low: float = 0.15, high: float = 0.85,
                 point: Mapping[sp.Symbol, float] | None = None,
                 domain: Mapping[sp.Symbol, tuple[float, float]] | None = None,
                 center: Mapping[sp.Symbol, float] | None = None,
                 radius: float = _RADIUS) -> None:
        self.symbols = list(dict.fromkeys(symbols))
        self.point = None if point is None else {k: float(v) for k, v in point.items()}
        if self.point is not None:
            missing = [s for s in self.symbols if s not in self.point]
            if missing:
                raise ValueError(
                    f"point lacks values for {', '.join(map(str, missing))}")
        domain = dict(domain or {})
        center = dict((self.point or {}) if center is None else center)
        lo = np.full(len(self.symbols), float(low))
        hi = np.full(len(self.symbols), float(high))
        for k, sym in enumerate(self.symbols):
            dlo, dhi = domain.get(sym, (-np.inf, np.inf))
            if sym in center:
                c = float(center[sym])
                r = radius * max(1.0, abs(c))
                lo[k], hi[k] = max(c - r, dlo), min(c + r, dhi)
            elif sym in domain:
                lo[k], hi[k] = dlo, dhi
            if not (np.isfinite(lo[k]) and np.isfinite(hi[k]) and lo[k] < hi[k]):
                raise ValueError(
                    f"no sampling interval for {sym}: [{lo[k]}, {hi[k]}] (domain "
                    f"{domain.get(sym)}, centre {center.get(sym)})")
        # Latin hypercube: each symbol's samples fall in different equal strata of its
        # interval, so they spread over it (e.g. cover both signs of a symmetric domain)
        rng = np.random.default_rng(seed)
        unit = rng.uniform(0.0, 1.0, size=(count, len(self.symbols)))
        strata = np.argsort(rng.uniform(size=(count, len(self.symbols))), axis=0)
        self.values = lo + (hi - lo) * (strata + unit) / count

    def _fun(self, mat: sp.MatrixBase):
        extra = sp.Matrix(mat).free_symbols - set(self.symbols)
        if extra:
            raise ValueError(
                f"expression depends on {', '.join(sorted(map(str, extra)))}, which the "
                "sample points do not cover")
        return lambdify_matrix(mat, [self.symbols])

    def _values(self, mat: sp.MatrixBase, rows, what: str) -> list[np.ndarray]:
        mat = sp.Matrix(mat)
        r, c = mat.shape
        if r * c == 0:
            return [np.zeros((r, c)) for _ in rows]
        fun = self._fun(mat.row_join(_term_scales(mat)))
        out = []
        for vals in rows:
            with np.errstate(all="ignore"):
                both = fun(vals)
            val, scale = both[:, :c], both[:, c:]
            bad = ~np.isfinite(val)
            if bad.any():
                i, j = (int(k) for k in np.argwhere(bad)[0])
                pt = format_point(dict(zip(self.symbols, vals, strict=True)))
                raise SampleEvaluationError(
                    f"{what}: entry [{i}, {j}] = {_short(mat[i, j])} does not evaluate to a "
                    f"finite number ({val[i, j]}) at the sample point {pt}; give a point or a "
                    "domain (SemiExplicitDAE(domain=...)) inside its domain of definition")
            # an entry small against its own terms is a cancellation's round-off: exactly zero
            val = np.where(np.abs(val) <= _ZERO_RTOL * scale, 0.0, val)
            out.append(val)
        return out

    def evaluate(self, mat: sp.MatrixBase, what: str = "expression") -> list[np.ndarray]:
        """Values of ``mat`` at every sample point (cancellation round-off set to zero)."""
        return self._values(mat, self.values, what)

    def at_point(self, mat: sp.MatrixBase, what: str = "expression") -> np.ndarray | None:
        if self.point is None:
            return None
        return self._values(mat, [[self.point[s] for s in self.symbols]], what)[0]

    def _consistent(self, answers: list, what: str, decision: str):
        if len(set(answers)) > 1:
            pts = [format_point(dict(zip(self.symbols, v, strict=True))) for v in self.values]
            detail = "; ".join(f"{a} at {p}" for a, p in zip(answers, pts, strict=True))
            raise StructureVariesError(
                f"{what}: the {decision} differs between sample points ({detail}); the "
                "structure is not generic (constant-rank assumption fails, e.g. through Abs or "
                "sign); restrict the domain or give a point")
        return answers[0]

    def rank(self, mat: sp.MatrixBase, what: str = "matrix") -> int:
        """Generic rank (the same at every sample, else :class:`StructureVariesError`)."""
        mat = sp.Matrix(mat)
        if 0 in mat.shape:
            return 0
        return self._consistent([numeric_rank(a) for a in self.evaluate(mat, what)], what,
                                "rank")

    def check_rank_at_point(self, mat: sp.MatrixBase, expected: int, what: str,
                            error: type[RankDropError] = RankDropError) -> None:
        """Raise ``error`` if ``mat`` has rank below ``expected`` at the point."""
        mat = sp.Matrix(mat)
        if self.point is None or 0 in mat.shape:
            return
        val = self.at_point(mat, what)
        r = numeric_rank(val)
        if r < expected:
            raise error(
                f"{what} has rank {r} < {expected} at the point {format_point(self.point)}; "
                "the constant-rank assumption fails there")

    def independent_rows(self, mat: sp.MatrixBase, what: str = "matrix") -> list[int]:
        """Indices of a maximal set of generically independent rows (greedy, in order)."""
        mat = sp.Matrix(mat)
        vals = self.evaluate(mat, what)
        chosen: list[int] = []
        for i in range(mat.shape[0]):
            trial = chosen + [i]
            r = self._consistent([numeric_rank(v[trial, :]) for v in vals],
                                 f"{what}, rows {trial}", "rank")
            if r == len(trial):
                chosen = trial
        return chosen

    def is_zero(self, mat: sp.MatrixBase, what: str = "expression") -> bool:
        """True if ``mat`` vanishes identically (symbolically zero, or at every sample).

        Zero at some samples and not at others raises :class:`StructureVariesError`.
        """
        mat = sp.Matrix(mat)
        if all(e == 0 for e in mat):
            return True
        vals = self.evaluate(mat, what)
        return self._consistent([not np.any(v) for v in vals], what, "zero test")

    def row_combination(self, row: sp.MatrixBase, basis: sp.MatrixBase, what: str
                        ) -> sp.Matrix | None:
        """Solve ``c(x) basis(x) = row(x)`` for ``c`` if ``row`` lies in the row space.

        ``basis`` must have generically full row rank.  Returns ``None`` when ``row`` is
        generically outside the row space, the symbolic ``c`` (verified at every sample point)
        otherwise.  Raises :class:`StructureVariesError` when membership (and with it the
        characteristic number of Algorithm 1) changes between samples.
        """
        row = sp.Matrix(row)
        basis = sp.Matrix(basis)
        k = basis.shape[0]
        label = f"{what} (coefficient of (u, z))"
        if self.is_zero(row, label):
            return sp.zeros(1, k)
        if k == 0:
            return None
        rv = self.evaluate(row, label)
        bv = self.evaluate(basis, f"{what} (algebraic-equation rows)")
        inside = []
        for r, b in zip(rv, bv, strict=True):
            # the row space and membership are unchanged by scaling the rows of b and the
            # columns of [b; r] together
            both = np.vstack([b, r.reshape(1, -1)])
            m = np.abs(both).max(axis=0)
            both = np.divide(both, m, out=np.zeros_like(both), where=m > 0)
            bs, rs = both[:-1], both[-1]
            rn = np.abs(bs).max(axis=1, keepdims=True)
            bs = np.divide(bs, rn, out=np.zeros_like(bs), where=rn > 0)
            c, *_ = np.linalg.lstsq(bs.T, rs, rcond=None)
            res = np.linalg.norm(c @ bs - rs)
            inside.append(bool(res <= _MEMBER_RTOL * max(np.linalg.norm(rs), 1e-300)))
        if not self._consistent(inside, what, "membership of the row in the span of the "
                                "algebraic-equation rows (so the characteristic number)"):
            return None
        # pivot columns from the first sample (QR with column pivoting, equilibrated)
        import scipy.linalg

        _, _, piv = scipy.linalg.qr(equilibrate(bv[0]), pivoting=True, mode="economic")
        cols = sorted(int(j) for j in piv[:k])
        block = basis[:, cols]
        c = block.T.LUsolve(row[:, cols].T).T
        check = self.evaluate(c * basis - row, f"{what} (combination check)")
        for v, r in zip(check, rv, strict=True):
            if np.abs(v).max() > 1e-7 * np.abs(r).max():
                raise RankDropError(
                    f"{what}: the combination coefficients do not reproduce the row at every "
                    "sample point; the constant-rank assumption fails")
        # tidy small coefficients (large ones are left alone to keep the algorithms fast)
        return sp.Matrix(c).applyfunc(
            lambda e: sp.cancel(e) if sp.count_ops(e) < _TIDY_OPS else e)
