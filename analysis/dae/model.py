"""Semi-explicit affine DAE models with unknown parameters and disturbances.

The model class of Abareghi (2015), eqs. (2-8)-(2-10):

.. math::

    \\dot x = f(x) + g(x) u + p(x) z + \\varphi(x) \\theta + \\psi(x) w, \\qquad
    0 = F(x) + G(x) u + H(x) z + \\Phi(x) \\theta + \\Psi(x) w, \\qquad y = h(x),

with differential variables ``x``, algebraic variables ``z``, manipulated inputs ``u``, unknown
constant parameters ``theta`` and disturbances ``w``.  The thesis writes the algebraic equation
(2-9) without the ``theta``/``w`` terms; they are admitted here because the algebraic equation
appended by the regularization (Abareghi (2015), eqs. (2-23), (2-37)) generally carries them (for
the five-bar robot the multipliers react to the joint disturbance).  Hidden constraints are
still required to be free of ``theta`` and ``w`` (the thesis's Assumption 1, checked by
:func:`analysis.dae.regularize`).

The affine structure is extracted by differentiation: an expression is affine in the unknowns
``(u, z, theta, w)`` exactly when every partial derivative with respect to an unknown is free of
the unknowns, so no expansion of (possibly large) expressions is needed unless a violation has to
be reported.
"""

from __future__ import annotations

import keyword
import tokenize
from collections.abc import Iterable, Mapping, Sequence
from io import StringIO

import numpy as np
import sympy as sp
from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations

from analysis.errors import NonAffineError, UnsafeExpressionError

__all__ = ["SemiExplicitDAE", "parse_expression", "ALLOWED_FUNCTIONS"]

#: Functions a string model may use (mapped to their sympy counterparts).
ALLOWED_FUNCTIONS: dict[str, object] = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "cot": sp.cot,
    "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "atan2": sp.atan2,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh,
    "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "Abs": sp.Abs, "abs": sp.Abs,
    "sign": sp.sign, "pi": sp.pi, "E": sp.E,
}

_ALLOWED_OPS = {"+", "-", "*", "/", "**", "^", "(", ")", ","}
_MAX_EXPR_CHARS = 20_000
_MAX_NUMERIC_EXPONENT = 1000
_MAX_INTEGER_DIGITS = 60


def _as_symbols(seq: Iterable, what: str) -> tuple[sp.Symbol, ...]:
    if isinstance(seq, sp.Symbol | str):
        seq = (seq,)
    out = []
    for s in seq:
        if isinstance(s, str):
            s = sp.Symbol(s, real=True)
        if not isinstance(s, sp.Symbol):
            raise ValueError(f"{what} must be sympy Symbols; got {s!r} ({type(s).__name__})")
        out.append(s)
    return tuple(out)


def _as_column(exprs, what: str) -> sp.Matrix:
    if isinstance(exprs, sp.MatrixBase):
        exprs = list(exprs)
    elif isinstance(exprs, sp.Expr | int | float | str):
        exprs = [exprs]
    out = []
    for e in exprs:
        try:
            out.append(sp.sympify(e, strict=True))
        except (sp.SympifyError, TypeError) as err:
            raise ValueError(
                f"{what}: {e!r} is not a sympy expression (use SemiExplicitDAE.from_strings "
                "for text)"
            ) from err
    return sp.Matrix(len(out), 1, out)


def _as_domain(domain: Mapping | None, declared: Mapping[sp.Symbol, str]
               ) -> dict[sp.Symbol, tuple[float, float]]:
    """Validate ``variable -> (low, high)`` over the declared symbols (not ``z``)."""
    out: dict[sp.Symbol, tuple[float, float]] = {}
    by_name = {str(s): s for s in declared}
    for key, bounds in (domain or {}).items():
        sym = key if isinstance(key, sp.Symbol) else by_name.get(str(key))
        if sym not in declared or declared[sym] == "z":
            raise ValueError(f"domain: {key!r} is not a declared x, u, theta or w variable")
        try:
            low, high = (float(b) for b in bounds)
        except (TypeError, ValueError) as err:
            raise ValueError(f"domain[{key}] must be a pair (low, high); got {bounds!r}") from err
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ValueError(f"domain[{key}] = {bounds!r} must satisfy finite low < high")
        out[sym] = (low, high)
    return out


def _offending_term(expr: sp.Expr, unknowns: Sequence[sp.Symbol]) -> sp.Expr:
    """Return the additive term of ``expr`` that is not affine in ``unknowns``."""
    uset = set(unknowns)
    terms = sp.Add.make_args(sp.expand(expr))
    for term in terms:
        present = term.free_symbols & uset
        if not present:
            continue
        poly_ok = True
        degree = 0
        for factor in sp.Mul.make_args(term):
            fs = factor.free_symbols & uset
            if not fs:
                continue
            if factor in uset:
                degree += 1
            elif factor.is_Pow and factor.base in uset and factor.exp.is_Integer:
                degree += int(factor.exp)
            else:
                poly_ok = False
        if not poly_ok or degree != 1:
            return term
    return expr


class SemiExplicitDAE:
    """Semi-explicit DAE affine in inputs, algebraic variables, parameters and disturbances.

    Abareghi (2015), eqs. (2-8)-(2-10), with the algebraic equation allowed to carry
    ``theta``/``w`` terms (see the module docstring).

    Parameters
    ----------
    x, z : sequence of sympy.Symbol
        Differential and algebraic variables.
    xdot : sequence of sympy expressions
        Right-hand sides of ``dx/dt`` (one per ``x``), in ``x, z, u, theta, w``.
    constraint : sequence of sympy expressions
        Algebraic equations ``0 = constraint``, in ``x, z, u, theta, w``.
    u, theta, w : sequence of sympy.Symbol, optional
        Manipulated inputs, unknown constant parameters, disturbances.
    y : sequence of sympy expressions, optional
        Outputs ``y = h(x)`` (functions of ``x`` only).
    name : str
        System name used by the python-control wrappers.
    output_names : sequence of str, optional
        Signal names of the outputs (default ``y[0]``, ``y[1]``, ...).
    domain : mapping, optional
        ``variable -> (low, high)`` (symbol or name of an ``x``, ``u``, ``theta`` or ``w``):
        where the model is defined.  Every structure algorithm samples inside it (e.g.
        ``{x1: (2, 5)}`` for a model with ``sqrt(x1 - 2)``).

    Attributes
    ----------
    f, g, p, phi, psi : sympy.Matrix
        Drift and input, algebraic-variable, parameter and disturbance coefficients of ``xdot``.
    F, G, H, Phi, Psi : sympy.Matrix
        The same for the algebraic equation.
    h : sympy.Matrix
        Output map.

    Raises
    ------
    NonAffineError
        If an expression is not affine in ``(u, z, theta, w)`` (the message names the
        equation and the offending term, and the parameters when they are the cause).
    ValueError
        If an expression uses an undeclared symbol or has the wrong length.

    Examples
    --------
    Cartesian pendulum with the rod force as algebraic variable:

    >>> import sympy as sp
    >>> px, py, vx, vy, lam = sp.symbols("px py vx vy lam")
    >>> dae = SemiExplicitDAE([px, py, vx, vy], [lam], [vx, vy, -lam*px, -lam*py - 9.81],
    ...                       [px**2 + py**2 - 1], y=[px])
    >>> dae.p.T
    Matrix([[0, 0, -px, -py]])
    >>> dae.H
    Matrix([[0]])
    >>> SemiExplicitDAE([px], [lam], [lam**2], [px])
    Traceback (most recent call last):
    ...
    analysis.errors.NonAffineError: xdot[0] = lam**2 is not affine in (u, z, theta, w): ...
    """

    def __init__(
        self,
        x: Sequence[sp.Symbol],
        z: Sequence[sp.Symbol],
        xdot: Sequence,
        constraint: Sequence,
        u: Sequence[sp.Symbol] = (),
        y: Sequence = (),
        theta: Sequence[sp.Symbol] = (),
        w: Sequence[sp.Symbol] = (),
        *,
        name: str = "dae",
        output_names: Sequence[str] | None = None,
        domain: Mapping | None = None,
    ) -> None:
        self.x = _as_symbols(x, "x")
        self.z = _as_symbols(z, "z")
        self.u = _as_symbols(u, "u")
        self.theta = _as_symbols(theta, "theta")
        self.w = _as_symbols(w, "w")
        self.name = str(name)
        groups = {"x": self.x, "z": self.z, "u": self.u, "theta": self.theta, "w": self.w}
        seen: dict[sp.Symbol, str] = {}
        for gname, syms in groups.items():
            for s in syms:
                if s in seen:
                    raise ValueError(f"symbol {s} is declared twice (in {seen[s]} and {gname})")
                seen[s] = gname
        if not self.x:
            raise ValueError("x: a DAE needs at least one differential variable; got none")
        self.xdot = _as_column(xdot, "xdot")
        self.constraint = _as_column(constraint, "constraint") if len(constraint) else sp.zeros(
            0, 1)
        self.h = _as_column(y, "y") if len(y) else sp.zeros(0, 1)
        if self.xdot.shape[0] != len(self.x):
            raise ValueError(
                f"xdot has {self.xdot.shape[0]} entries but x has {len(self.x)} variables")
        known = set(seen)
        for label, mat in (("xdot", self.xdot), ("constraint", self.constraint), ("y", self.h)):
            for i, e in enumerate(mat):
                extra = e.free_symbols - known
                if extra:
                    names = ", ".join(sorted(map(str, extra)))
                    raise ValueError(
                        f"{label}[{i}] = {e} uses undeclared symbol(s) {names}; declare them in "
                        "x, z, u, theta or w, or substitute their numeric values")
        xset = set(self.x)
        for i, e in enumerate(self.h):
            bad = e.free_symbols - xset
            if bad:
                raise ValueError(
                    f"y[{i}] = {e} depends on {', '.join(sorted(map(str, bad)))}; outputs must "
                    "be functions y = h(x) of the differential variables only")
        if output_names is None:
            output_names = [f"y[{i}]" for i in range(self.h.shape[0])]
        output_names = [str(s) for s in output_names]
        if len(output_names) != self.h.shape[0]:
            raise ValueError(
                f"output_names has {len(output_names)} entries for {self.h.shape[0]} outputs")
        self.output_names = tuple(output_names)

        self.domain = _as_domain(domain, seen)
        unknowns = self.u + self.z + self.theta + self.w
        self.f, (self.g, self.p, self.phi, self.psi) = self._affine(self.xdot, "xdot", unknowns)
        self.F, (self.G, self.H, self.Phi, self.Psi) = self._affine(
            self.constraint, "constraint", unknowns)

    # ------------------------------------------------------------------ structure
    def _affine(self, mat: sp.Matrix, label: str, unknowns):
        rows = mat.shape[0]
        uset = set(unknowns)
        zero = dict.fromkeys(unknowns, 0)
        blocks = []
        for group in (self.u, self.z, self.theta, self.w):
            blk = sp.zeros(rows, len(group))
            for i in range(rows):
                for j, v in enumerate(group):
                    blk[i, j] = sp.diff(mat[i], v)
            blocks.append(blk)
        for i in range(rows):
            for blk in blocks:
                for j in range(blk.shape[1]):
                    if blk[i, j].free_symbols & uset:
                        term = _offending_term(mat[i], unknowns)
                        which = sorted(map(str, sp.sympify(term).free_symbols & set(self.theta)))
                        note = (f" (the unknown parameters {', '.join(which)} must enter "
                                "affinely)") if which else ""
                        raise NonAffineError(
                            f"{label}[{i}] = {mat[i]} is not affine in (u, z, theta, w): "
                            f"offending term {term}{note}")
        drift = mat.xreplace(zero) if rows else sp.zeros(0, 1)
        return drift, blocks

    @property
    def n(self) -> int:
        """Number of differential variables."""
        return len(self.x)

    @property
    def m(self) -> int:
        """Number of algebraic equations."""
        return self.constraint.shape[0]

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.x)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.u)

    @property
    def disturbance_names(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.w)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(str(s) for s in self.theta)

    @property
    def unknowns(self) -> tuple[sp.Symbol, ...]:
        """The manipulated inputs followed by the algebraic variables, ``(u, z)``."""
        return self.u + self.z

    @property
    def E(self) -> sp.Matrix:
        """Coefficient ``[G, H]`` of the unknowns ``(u, z)`` in the algebraic equation."""
        return self.G.row_join(self.H)

    def lie_derivative(self, lam, field: sp.Matrix) -> sp.Matrix:
        """Lie derivative ``L_field lam = (d lam / dx) field`` (row-wise for vector ``lam``).

        Examples
        --------
        >>> import sympy as sp
        >>> a, b = sp.symbols("a b")
        >>> d = SemiExplicitDAE([a, b], [], [b, -a], [])
        >>> d.lie_derivative(a**2, d.f)
        Matrix([[2*a*b]])
        """
        lam = _as_column(lam, "lam")
        return lam.jacobian(sp.Matrix(self.x)) * field

    def with_outputs(self, y: Sequence, output_names: Sequence[str] | None = None
                     ) -> SemiExplicitDAE:
        """Return the same DAE with other outputs ``y = h(x)``."""
        return SemiExplicitDAE(self.x, self.z, self.xdot, self.constraint, u=self.u, y=y,
                               theta=self.theta, w=self.w, name=self.name,
                               output_names=output_names, domain=self.domain)

    def __repr__(self) -> str:
        return (f"SemiExplicitDAE(name={self.name!r}, n={self.n}, nz={len(self.z)}, "
                f"m={self.m}, nu={len(self.u)}, ntheta={len(self.theta)}, nw={len(self.w)}, "
                f"ny={self.h.shape[0]})")

    # ------------------------------------------------------------------ text input
    @classmethod
    def from_strings(
        cls,
        x: Sequence[str],
        z: Sequence[str],
        xdot: Sequence[str],
        constraint: Sequence[str],
        u: Sequence[str] = (),
        y: Sequence[str] = (),
        theta: Sequence[str] = (),
        w: Sequence[str] = (),
        *,
        constants: Mapping[str, float] | None = None,
        name: str = "dae",
        output_names: Sequence[str] | None = None,
    ) -> SemiExplicitDAE:
        """Build a DAE from text, parsing every expression safely.

        Only the declared variable names, the names in ``constants`` (substituted by their
        values) and :data:`ALLOWED_FUNCTIONS` may occur; attribute access, indexing, string
        literals and keywords are rejected before sympy sees the text, and the text is parsed by
        ``sympy.parsing.sympy_parser.parse_expr`` without Python builtins.

        Raises
        ------
        ValueError
            If an expression contains a name or construct outside the whitelist.

        Examples
        --------
        >>> d = SemiExplicitDAE.from_strings(["x1", "x2"], ["z"], ["x2", "-x1 + z + u"],
        ...                                  ["z - k*x1"], u=["u"], y=["x1"],
        ...                                  constants={"k": 2.0})
        >>> d.F.T
        Matrix([[-2.0*x1]])
        >>> SemiExplicitDAE.from_strings(["x"], [], ["__import__('os').system('ls')"], [])
        Traceback (most recent call last):
        ...
        analysis.errors.UnsafeExpressionError: xdot[0]: name '__import__' is not allowed ...
        """
        groups = {"x": x, "z": z, "u": u, "theta": theta, "w": w}
        syms: dict[str, sp.Symbol] = {}
        decl: dict[str, tuple[sp.Symbol, ...]] = {}
        for gname, names in groups.items():
            if isinstance(names, str):
                names = [names]
            out = []
            for nm in names:
                if not isinstance(nm, str) or not nm.isidentifier() or keyword.iskeyword(nm) \
                        or nm.startswith("_") or nm in ALLOWED_FUNCTIONS:
                    raise ValueError(f"{gname}: {nm!r} is not a usable variable name")
                if nm in syms:
                    raise ValueError(f"variable name {nm!r} is declared twice")
                syms[nm] = sp.Symbol(nm, real=True)
                out.append(syms[nm])
            decl[gname] = tuple(out)
        consts = {}
        for cname, val in (constants or {}).items():
            if not isinstance(cname, str) or not cname.isidentifier() or cname.startswith("_"):
                raise ValueError(f"constants: {cname!r} is not a usable name")
            if cname in syms:
                raise ValueError(f"constants: {cname!r} is also declared as a variable")
            consts[cname] = sp.Float(float(val)) if not isinstance(val, sp.Basic) else val
        namespace = {**syms, **consts}

        def parse_all(texts, label):
            if isinstance(texts, str):
                texts = [texts]
            return [parse_expression(t, namespace, label=f"{label}[{i}]")
                    for i, t in enumerate(texts)]

        return cls(decl["x"], decl["z"], parse_all(xdot, "xdot"),
                   parse_all(constraint, "constraint"), u=decl["u"], y=parse_all(y, "y"),
                   theta=decl["theta"], w=decl["w"], name=name, output_names=output_names)


def _check_tokens(text: str, allowed_names: set[str], label: str) -> None:
    try:
        tokens = list(tokenize.generate_tokens(StringIO(text).readline))
    except (tokenize.TokenError, IndentationError, SyntaxError) as err:
        raise ValueError(f"{label}: cannot tokenize {text!r}: {err}") from err
    ignorable = {tokenize.NEWLINE, tokenize.NL, tokenize.ENDMARKER, tokenize.INDENT,
                 tokenize.DEDENT}
    for tok in tokens:
        if tok.type in ignorable:
            continue
        if tok.type == tokenize.NAME:
            if tok.string not in allowed_names:
                raise UnsafeExpressionError(
                    f"{label}: name {tok.string!r} is not allowed (declared variables, "
                    f"constants and {sorted(ALLOWED_FUNCTIONS)} only)")
        elif tok.type == tokenize.NUMBER:
            digits = tok.string.rstrip("jJ")
            if tok.string != digits:
                raise UnsafeExpressionError(
                    f"{label}: complex literal {tok.string!r} is not allowed")
            if len(digits) > _MAX_INTEGER_DIGITS:
                raise UnsafeExpressionError(
                    f"{label}: numeric literal {tok.string[:20]}... is too long")
        elif tok.type == tokenize.OP:
            if tok.string not in _ALLOWED_OPS:
                raise UnsafeExpressionError(f"{label}: operator {tok.string!r} is not allowed")
        else:
            raise UnsafeExpressionError(f"{label}: token {tok.string!r} is not allowed")


def _rebuild(expr: sp.Basic, label: str) -> sp.Basic:
    """Evaluate an unevaluated parse tree bottom-up, refusing huge numeric powers."""
    if not expr.args:
        return expr
    args = [_rebuild(a, label) for a in expr.args]
    if isinstance(expr, sp.Pow):
        base, exp = args
        if not exp.free_symbols and not base.free_symbols:
            if not (exp.is_Number and abs(float(exp)) <= _MAX_NUMERIC_EXPONENT):
                raise ValueError(f"{label}: numeric power {expr} is too large to evaluate")
        elif not exp.free_symbols and exp.is_Number and abs(float(exp)) > _MAX_NUMERIC_EXPONENT:
            raise ValueError(f"{label}: exponent {exp} exceeds {_MAX_NUMERIC_EXPONENT}")
    return expr.func(*args)


def parse_expression(text: str, namespace: Mapping[str, sp.Basic], label: str = "expression"
                     ) -> sp.Expr:
    """Parse ``text`` into a sympy expression using only the names in ``namespace``.

    Parameters
    ----------
    text : str
        Expression in Python/sympy syntax (``^`` is accepted for powers).
    namespace : mapping
        Allowed names (symbols or constants); :data:`ALLOWED_FUNCTIONS` are always available.
    label : str
        Used in error messages.

    Raises
    ------
    ValueError
        For any name, token or construct outside the whitelist, or a malformed expression.

    Examples
    --------
    >>> import sympy as sp
    >>> a = sp.Symbol("a")
    >>> parse_expression("2*sin(a)^2", {"a": a})
    2*sin(a)**2
    >>> parse_expression("a.__class__", {"a": a})
    Traceback (most recent call last):
    ...
    analysis.errors.UnsafeExpressionError: expression: operator '.' is not allowed
    """
    if not isinstance(text, str):
        raise ValueError(f"{label}: expected a string, got {type(text).__name__}")
    if len(text) > _MAX_EXPR_CHARS:
        raise ValueError(f"{label}: expression longer than {_MAX_EXPR_CHARS} characters")
    if not text.strip():
        raise ValueError(f"{label}: empty expression")
    local = {**ALLOWED_FUNCTIONS, **namespace}
    _check_tokens(text, set(local), label)
    global_dict = {"__builtins__": {}, "Integer": sp.Integer, "Float": sp.Float,
                   "Rational": sp.Rational, "Symbol": sp.Symbol, "Add": sp.Add, "Mul": sp.Mul,
                   "Pow": sp.Pow}
    try:
        expr = parse_expr(text, local_dict=local, global_dict=global_dict,
                          transformations=standard_transformations + (convert_xor,),
                          evaluate=False)
    except (SyntaxError, TypeError, NameError, AttributeError, ValueError) as err:
        raise ValueError(f"{label}: cannot parse {text!r}: {err}") from err
    if not isinstance(expr, sp.Expr):
        raise ValueError(f"{label}: {text!r} is not a scalar expression")
    return _rebuild(expr, label)
