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
:func:`adaptctl.analysis.dae.regularize`).

The affine structure is extracted by differentiation: an expression is affine in the unknowns
``(u, z, theta, w)`` exactly when every partial derivative with respect to an unknown is free of
the unknowns, so no expansion of (possibly large) expressions is needed unless a violation has to
be reported.
"""

from __future__ import annotations

import ast
import keyword
import math
import tokenize
from collections.abc import Iterable, Mapping, Sequence
from io import StringIO

import numpy as np
import sympy as sp

from adaptctl.analysis.errors import InvalidValueError, NonAffineError, UnsafeExpressionError

__all__ = ["SemiExplicitDAE", "parse_expression", "ALLOWED_FUNCTIONS"]

#: Functions a string model may use (mapped to their sympy counterparts).
ALLOWED_FUNCTIONS: dict[str, object] = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "cot": sp.cot,
    "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "atan2": sp.atan2,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh,
    "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "Abs": sp.Abs, "abs": sp.Abs,
    "sign": sp.sign, "pi": sp.pi, "E": sp.E,
}

#: Numbers of arguments of the functions that do not take exactly one.
_ARITY = {"atan2": (2,), "log": (1, 2)}
_ALLOWED_OPS = {"+", "-", "*", "/", "**", "^", "(", ")", ","}
#: Limits of :func:`parse_expression`: characters of one expression, characters of a numeric
#: literal, levels of parentheses, unary signs and powers in a row, size of a numeric exponent,
#: bits of an exact numeric power.
_MAX_EXPR_CHARS = 20_000
_MAX_INTEGER_DIGITS = 60
_MAX_NESTING = 50
_MAX_NUMERIC_EXPONENT = 1000
_MAX_RESULT_BITS = 100_000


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
    """Return the additive term of ``expr`` that is not affine in ``unknowns``.

    The terms are those of ``expr`` as written (no expansion, which could take forever for
    ``(x + u)**100``): the first whose derivatives still depend on an unknown, else ``expr``.
    """
    uset = set(unknowns)
    for term in sp.Add.make_args(expr):
        present = term.free_symbols & uset
        if any(sp.diff(term, v).free_symbols & uset for v in present):
            return term
    return expr


def _brief(expr: sp.Basic, limit: int = 200) -> str:
    """``str(expr)``, shortened to ``limit`` characters for a message."""
    text = str(expr)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} chars)"


def check_dae(dae, what: str = "a SemiExplicitDAE") -> None:
    """Raise :class:`~adaptctl.analysis.errors.InvalidValueError` unless ``dae`` is a
    :class:`SemiExplicitDAE`.

    Examples
    --------
    >>> check_dae(42)
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: dae must be a SemiExplicitDAE, got int 42
    """
    if not isinstance(dae, SemiExplicitDAE):
        raise InvalidValueError(f"dae must be {what}, got {type(dae).__name__} "
                                f"{_short_repr(dae)}")


def _short_repr(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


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
        If an expression is not affine in ``(u, z, theta, w)`` (a
        :class:`adaptctl.analysis.errors.DAEAssumptionError`; the message names the equation and the
        offending term, found without expanding the expression, and the parameters when they
        are the cause).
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
    adaptctl.analysis.errors.NonAffineError: xdot[0] = lam**2 is not affine in (u, z, theta, w): ...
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
                            f"{label}[{i}] = {_brief(mat[i])} is not affine in (u, z, theta, "
                            f"w): offending term {_brief(term)}{note}")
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
        literals and keywords are rejected before the text is parsed, and nothing is evaluated as
        Python (see :func:`parse_expression` for the grammar and its size limits).

        Raises
        ------
        adaptctl.analysis.errors.UnsafeExpressionError
            If an expression contains a name or construct outside the whitelist or beyond the
            limits of :func:`parse_expression`, a variable name is unusable, or a constant is
            not a finite real number.
        adaptctl.analysis.errors.DAEAssumptionError
            If an equation is not affine in the unknowns.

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
        adaptctl.analysis.errors.UnsafeExpressionError: xdot[0]: name '__import__' is not allowed
        ...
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
                        or nm.startswith("_") or nm in ALLOWED_FUNCTIONS or len(nm) > 100:
                    raise UnsafeExpressionError(
                        f"{gname}: {str(nm)[:100]!r} is not a usable variable name")
                if nm in syms:
                    raise ValueError(f"variable name {nm!r} is declared twice")
                syms[nm] = sp.Symbol(nm, real=True)
                out.append(syms[nm])
            decl[gname] = tuple(out)
        consts = {}
        for cname, val in (constants or {}).items():
            if not isinstance(cname, str) or not cname.isidentifier() or cname.startswith("_") \
                    or keyword.iskeyword(cname) or cname in ALLOWED_FUNCTIONS or len(cname) > 100:
                raise UnsafeExpressionError(f"constants: {str(cname)[:100]!r} is not a usable name")
            if cname in syms:
                raise ValueError(f"constants: {cname!r} is also declared as a variable")
            consts[cname] = _constant_value(cname, val)
        namespace = {**syms, **consts}

        def parse_all(texts, label):
            if isinstance(texts, str):
                texts = [texts]
            return [parse_expression(t, namespace, label=f"{label}[{i}]")
                    for i, t in enumerate(texts)]

        return cls(decl["x"], decl["z"], parse_all(xdot, "xdot"),
                   parse_all(constraint, "constraint"), u=decl["u"], y=parse_all(y, "y"),
                   theta=decl["theta"], w=decl["w"], name=name, output_names=output_names)


def _constant_value(name: str, value) -> sp.Expr:
    """A constant of :meth:`SemiExplicitDAE.from_strings` as a sympy number, finite and real."""
    if isinstance(value, sp.Basic):
        if not (value.is_number and value.is_finite and value.is_real):
            raise UnsafeExpressionError(
                f"constants: {name} = {_brief(value, 60)} is not a finite real number")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise UnsafeExpressionError(
            f"constants: {name} = {str(value)[:60]!r} ({type(value).__name__}) is not a real "
            "number")
    if not math.isfinite(float(value)):
        raise UnsafeExpressionError(f"constants: {name} = {value} is not finite")
    return sp.Float(float(value))


def _refuse(label: str, what: str) -> UnsafeExpressionError:
    return UnsafeExpressionError(f"{label}: {what}")


def _check_tokens(text: str, allowed_names: set[str], label: str) -> list:
    """Refuse, from the tokens alone, everything outside the grammar or the size limits.

    Names must be in ``allowed_names``; only the operators of :data:`_ALLOWED_OPS`; integer
    literals of at most :data:`_MAX_INTEGER_DIGITS` characters; no line break outside
    parentheses (it would end the expression); at most :data:`_MAX_NESTING` levels of
    parentheses, unary signs and powers in a row (``(-(x))``, ``- - x``, ``a**b**c``), so
    that the parse tree stays shallow whatever the text.

    Returns the tokens that carry meaning (no line breaks, comments or indentation), with
    ``^`` turned into ``**``.
    """
    try:
        tokens = list(tokenize.generate_tokens(StringIO(text).readline))
    except (tokenize.TokenError, IndentationError, SyntaxError) as err:
        raise _refuse(label, f"cannot tokenize {_shown(text)}: {err}") from err
    ignorable = {tokenize.NL, tokenize.ENDMARKER, tokenize.INDENT, tokenize.DEDENT,
                 tokenize.COMMENT}
    depth, chains, previous, ended, kept = 0, [0], None, None, []
    for tok in tokens:
        if tok.type == tokenize.NEWLINE:
            ended = ended or tok
            continue
        if tok.type in ignorable:
            continue
        if ended is not None:
            raise _refuse(
                label, f"line break after line {ended.start[0]} ends the expression before "
                f"{tok.line.strip()[:40]!r}; write it on one line or inside parentheses")
        if tok.type == tokenize.NAME:
            if tok.string not in allowed_names:
                raise _refuse(
                    label, f"name {tok.string[:40]!r} is not allowed (declared variables, "
                    f"constants and {sorted(ALLOWED_FUNCTIONS)} only)")
        elif tok.type == tokenize.NUMBER:
            digits = tok.string.rstrip("jJ")
            if tok.string != digits:
                raise _refuse(label, f"complex literal {tok.string[:40]!r} is not allowed")
            if len(digits) > _MAX_INTEGER_DIGITS:
                raise _refuse(label, f"numeric literal {tok.string[:20]}... is longer than "
                              f"{_MAX_INTEGER_DIGITS} characters")
        elif tok.type == tokenize.OP:
            if tok.string not in _ALLOWED_OPS:
                raise _refuse(label, f"operator {tok.string!r} is not allowed")
            if tok.string == "(":
                depth += 1
                chains.append(0)
            elif tok.string == ")":
                if depth == 0:
                    raise _refuse(label, f"unbalanced ')' at column {tok.start[1]}")
                depth -= 1
                chains.pop()
            elif tok.string in ("**", "^") or (
                    tok.string in "+-" and (previous is None or previous.string in _ALLOWED_OPS
                                            and previous.string != ")")):
                chains[-1] += 1                 # a unary sign or a power: one level deeper
            elif tok.string in ("+", "-", "*", "/", ","):
                chains[-1] = 0
            if depth + sum(chains) > _MAX_NESTING:
                raise _refuse(label, f"expression nested deeper than {_MAX_NESTING} levels "
                              "(parentheses, unary signs and powers in a row)")
        else:
            raise _refuse(label, f"token {tok.string[:40]!r} is not allowed")
        previous = tok
        kept.append(tok._replace(string="**") if tok.string == "^" else tok)
    return kept


def _shown(text: str, limit: int = 60) -> str:
    """``repr`` of ``text`` shortened to about ``limit`` characters for a message."""
    return repr(text) if len(text) <= limit else repr(text[:limit]) + f"... ({len(text)} chars)"


def _numeric_power(base: sp.Expr, exp: sp.Expr, label: str) -> sp.Expr:
    """``base**exp`` of two numbers, refused when the result would be huge or not finite."""
    try:
        size = abs(float(exp))
    except TypeError:                            # a complex exponent
        raise _refuse(label, f"numeric power {base}**({exp}) is not real") from None
    if size > _MAX_NUMERIC_EXPONENT:
        raise _refuse(label, f"numeric power {base}**({exp}) is too large to evaluate "
                      f"(exponents up to {_MAX_NUMERIC_EXPONENT})")
    if base.is_Rational and exp.is_Integer:
        bits = max(int(base.p).bit_length(), int(base.q).bit_length()) * abs(int(exp))
        if bits > _MAX_RESULT_BITS:
            raise _refuse(label, f"numeric power {base}**{exp} has about {bits} bits "
                          f"(at most {_MAX_RESULT_BITS})")
    return base**exp


class _Parser:
    """Recursive descent over the checked tokens, building sympy directly.

    The grammar is Python's for these operators (``**`` binds tighter than a unary sign on
    its left and takes a signed factor on its right)::

        sum     := product (("+" | "-") product)*
        product := factor (("*" | "/") factor)*
        factor  := ("+" | "-") factor | power
        power   := atom ["**" factor]
        atom    := NUMBER | NAME | NAME "(" sum ("," sum)* ")" | "(" sum ")"

    Sums and products are loops (any number of terms), so the recursion depth is that of the
    nesting, which :func:`_check_tokens` bounds.
    """

    def __init__(self, tokens: list, namespace: Mapping[str, sp.Basic], text: str,
                 label: str) -> None:
        self.tokens, self.namespace, self.text, self.label = tokens, namespace, text, label
        self.pos = 0

    def peek(self) -> str | None:
        return self.tokens[self.pos].string if self.pos < len(self.tokens) else None

    def fail(self, what: str) -> UnsafeExpressionError:
        where = (f"{self.tokens[self.pos].string!r} at column {self.tokens[self.pos].start[1]}"
                 if self.pos < len(self.tokens) else "the end")
        return _refuse(self.label, f"cannot parse {_shown(self.text)}: {what}, found {where}")

    def expect(self, string: str) -> None:
        if self.peek() != string:
            raise self.fail(f"expected {string!r}")
        self.pos += 1

    def parse(self) -> sp.Expr:
        expr = self.sum()
        if self.pos != len(self.tokens):
            raise self.fail("expected an operator or the end")
        return expr

    def sum(self) -> sp.Expr:
        terms = [self.product()]
        while self.peek() in ("+", "-"):
            sign = self.tokens[self.pos].string
            self.pos += 1
            term = self.product()
            terms.append(-term if sign == "-" else term)
        return sp.Add(*terms)

    def product(self) -> sp.Expr:
        factors = [self.factor()]
        while self.peek() in ("*", "/"):
            op = self.tokens[self.pos].string
            self.pos += 1
            factor = self.factor()
            if op == "/":
                if factor.is_zero:
                    raise _refuse(self.label, "division by zero")
                factor = sp.Pow(factor, -1)
            factors.append(factor)
        return sp.Mul(*factors)

    def factor(self) -> sp.Expr:
        if self.peek() in ("+", "-"):
            sign = self.tokens[self.pos].string
            self.pos += 1
            operand = self.factor()
            return -operand if sign == "-" else operand
        return self.power()

    def power(self) -> sp.Expr:
        base = self.atom()
        if self.peek() != "**":
            return base
        self.pos += 1
        exp = self.factor()
        if not exp.free_symbols:
            if not base.free_symbols:
                return _numeric_power(base, exp, self.label)
            if exp.is_Number and abs(float(exp)) > _MAX_NUMERIC_EXPONENT:
                raise _refuse(self.label, f"exponent {exp} exceeds {_MAX_NUMERIC_EXPONENT}")
        return sp.Pow(base, exp)

    def atom(self) -> sp.Expr:
        if self.pos >= len(self.tokens):
            raise self.fail("expected a number, a name or '('")
        tok = self.tokens[self.pos]
        if tok.string == "(":
            self.pos += 1
            inner = self.sum()
            self.expect(")")
            return inner
        if tok.type == tokenize.NUMBER:
            self.pos += 1
            value = ast.literal_eval(tok.string)      # one numeric literal, nothing else
            if not math.isfinite(value):
                raise _refuse(self.label, f"numeric literal {tok.string!r} is not finite")
            return sp.Integer(value) if isinstance(value, int) else sp.Float(value)
        if tok.type != tokenize.NAME:
            raise self.fail("expected a number, a name or '('")
        self.pos += 1
        name = tok.string
        target = self.namespace[name]
        if self.peek() != "(":
            if name in ALLOWED_FUNCTIONS and callable(target):
                raise _refuse(self.label, f"function {name} needs its arguments, {name}(...)")
            return target
        if not (name in ALLOWED_FUNCTIONS and callable(target)):
            raise _refuse(self.label, f"{name} is not a function and cannot be called")
        self.pos += 1
        args = [] if self.peek() == ")" else [self.sum()]
        while self.peek() == ",":
            self.pos += 1
            if self.peek() == ")":                  # a trailing comma, as Python allows
                break
            args.append(self.sum())
        self.expect(")")
        arity = _ARITY.get(name, (1,))
        if len(args) not in arity:
            raise _refuse(self.label, f"{name} takes {' or '.join(map(str, arity))} "
                          f"argument(s), got {len(args)}")
        try:
            return target(*args)
        except (TypeError, ValueError) as err:
            raise _refuse(self.label, f"{name} of {_brief(args, 60)}: {err}") from err


def parse_expression(text: str, namespace: Mapping[str, sp.Basic], label: str = "expression"
                     ) -> sp.Expr:
    """Parse ``text`` into a sympy expression using only the names in ``namespace``.

    Nothing is evaluated as Python: the text is checked token by token (:mod:`tokenize`) and
    parsed by a small recursive-descent parser that builds sympy directly from numbers,
    declared names, ``+ - * / **``, unary signs and calls of :data:`ALLOWED_FUNCTIONS` (with
    their numbers of arguments), the only constructs of the grammar.  Limits
    keep time and memory bounded whatever the text: at most :data:`_MAX_EXPR_CHARS` characters,
    numeric literals of :data:`_MAX_INTEGER_DIGITS` characters, :data:`_MAX_NESTING` levels of
    parentheses, unary signs and powers in a row (``(-(a))`` is three levels), numeric
    exponents up to :data:`_MAX_NUMERIC_EXPONENT` and exact numeric powers of at most
    :data:`_MAX_RESULT_BITS` bits.  Any number of terms may be summed.

    Parameters
    ----------
    text : str
        Expression in Python/sympy syntax (``^`` is accepted for powers, with the precedence
        of ``**``).  Line breaks are allowed inside parentheses only.
    namespace : mapping
        Allowed names (symbols or constants); :data:`ALLOWED_FUNCTIONS` are always available.
    label : str
        Used in error messages.

    Raises
    ------
    adaptctl.analysis.errors.UnsafeExpressionError
        For any name, token or construct outside the whitelist, a text beyond the limits, a
        malformed expression, or a non-finite number (``1e999``, ``1/0``).

    Examples
    --------
    >>> import sympy as sp
    >>> a = sp.Symbol("a")
    >>> parse_expression("2*sin(a)^2", {"a": a})
    2*sin(a)**2
    >>> parse_expression("(a\\n - 5)", {"a": a})
    a - 5
    >>> parse_expression("a.__class__", {"a": a})
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.UnsafeExpressionError: expression: operator '.' is not allowed
    """
    if not isinstance(text, str):
        raise _refuse(label, f"expected a string, got {type(text).__name__}")
    if len(text) > _MAX_EXPR_CHARS:
        raise _refuse(label, f"expression of {len(text)} characters is longer than "
                      f"{_MAX_EXPR_CHARS}")
    if not text.strip():
        raise _refuse(label, "empty expression")
    if "\x00" in text:
        raise _refuse(label, "NUL character in the expression")
    local = {**ALLOWED_FUNCTIONS, **namespace}
    tokens = _check_tokens(text, set(local), label)
    expr = _Parser(tokens, local, text, label).parse()
    if not isinstance(expr, sp.Expr) or isinstance(expr, sp.MatrixBase):
        raise _refuse(label, f"{_shown(text)} is not a scalar expression")
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo) or any(
            not math.isfinite(float(n)) for n in expr.atoms(sp.Number)):
        raise _refuse(label, f"{_shown(text)} has a non-finite value ({_shown(str(expr))})")
    if expr.has(sp.I):
        raise _refuse(label, f"{_shown(text)} has a complex value ({_shown(str(expr))})")
    return expr
