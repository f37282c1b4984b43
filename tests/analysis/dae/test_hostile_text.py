"""Hostile text for the string-model parser: injection, deep nesting, huge numbers, long input.

Every case must be refused with a named :class:`~adaptctl.analysis.errors.AdaptctlError` subclass
whose message names the problem, within a generous wall-clock bound enforced by ``SIGALRM`` (a hang
fails the test instead of blocking the suite) and with a bounded peak of Python allocations
(``tracemalloc``).
"""

from __future__ import annotations

import signal
import string
import tracemalloc
from contextlib import contextmanager

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.dae import SemiExplicitDAE, parse_expression
from adaptctl.analysis.errors import AdaptctlError, DAEAssumptionError, UnsafeExpressionError

#: Wall-clock bound of one case (generous: a refusal takes milliseconds).
BOUND_SECONDS = 10
#: Peak of Python allocations allowed while refusing one case.
BOUND_BYTES = 64 * 2**20

x1, x2 = sp.symbols("x1 x2", real=True)
NAMESPACE = {"x1": x1, "x2": x2}


class _Overtime(Exception):
    pass


@contextmanager
def bounded():
    """Fail (instead of hanging) after BOUND_SECONDS; check the allocation peak afterwards."""
    def alarm(signum, frame):
        raise _Overtime(f"still running after {BOUND_SECONDS} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(BOUND_SECONDS)
    tracemalloc.start()
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert peak < BOUND_BYTES, f"peak allocation {peak / 2**20:.1f} MiB"


def refused(text: str, match: str, error=UnsafeExpressionError) -> str:
    with bounded(), pytest.raises(error, match=match) as info:
        parse_expression(text, NAMESPACE)
    return str(info.value)


INJECTION = [
    ("__import__('os').system('echo owned')", "name '__import__'"),
    ("x1.__class__.__mro__", "operator '.'"),
    ("().__class__.__bases__[0].__subclasses__()", "operator '.'"),
    ("sin.__globals__", "operator '.'"),
    ("lambda: x1", "name 'lambda'"),
    ("(lambda q: q)(x1)", "name 'lambda'"),
    ("__builtins__", "name '__builtins__'"),
    ("__x1__", "name '__x1__'"),
    ("getattr(x1, 'real')", "name 'getattr'"),
    ("globals()", "name 'globals'"),
    ("eval('1')", "name 'eval'"),
    ("exec", "name 'exec'"),
    ("Symbol('a')", "name 'Symbol'"),
    ("Integer(3)", "name 'Integer'"),
    ("x1 if x2 else x1", "name 'if'"),
    ("[q for q in x1]", "operator '\\['"),
    ("x1[0]", "operator '\\['"),
    ("{x1: 1}", "operator '{'"),
    ("x1; x2", "operator ';'"),
    ("(q := x1)", "name 'q'"),
    ("x1 @ x2", "operator '@'"),
    ("x1 % 2", "operator '%'"),
    ("x1 // 2", "operator '//'"),
    ("~x1", "operator '~'"),
    ("x1 == x2", "operator '=='"),
    ("sin(x1, evaluate=False)", "name 'evaluate'"),
    ("'x1'", "token \"'x1'\""),
    ("f'{x1}'", "token"),
    ("x1 $ x2", "token"),
    ("3j*x1", "complex literal"),
    ("x1\nimport os", "line break"),
    ("x1\n- 5*x2", "line break after line 1 .* '- 5\\*x2'"),
    ("x1\r- 5*x2", "token '\\\\r'"),
    ("x1,", "expected an operator or the end, found ','"),
    ("x1, x2", "expected an operator or the end, found ','"),
    ("pi(x1)", "pi is not a function"),
    ("sin(*(x1,))", "expected a number, a name or '\\(', found '\\*'"),
    ("sqrt(x1, x2)", "sqrt takes 1 argument"),
    ("atan2(x1)", "atan2 takes 2 argument"),
    ("sin()", "sin takes 1 argument"),
    ("ｘ1", "name 'ｘ1'"),
    ("x1\x00", "NUL"),
]


@pytest.mark.fuzz("dae-text")
@pytest.mark.parametrize("text,match", INJECTION, ids=range(len(INJECTION)))
def test_injection_refused(text, match):
    refused(text, match)


def test_line_breaks_inside_parentheses_are_whitespace():
    # the defect: 'x1\n- 5*x2' used to parse as x1; inside parentheses the text continues
    with bounded():
        assert parse_expression("(x1\n- 5*x2)", NAMESPACE) == x1 - 5 * x2
        assert parse_expression("sin(x1,\n)+x2", NAMESPACE) == sp.sin(x1) + x2


NESTING = [
    ("(" * 1000 + "x1" + ")" * 1000, "nested deeper than 50"),
    ("-" * 100_000, "longer than 20000"),
    ("-" * 5000 + "x1", "nested deeper than 50"),
    ("- " * 101 + "x1", "nested deeper than 50"),
    ("**".join(["x1"] * 2000), "nested deeper than 50"),
    ("^".join(["x2"] * 150), "nested deeper than 50"),
    ("sin(" * 200 + "x1" + ")" * 200, "nested deeper than 50"),
    ("(-(" * 60 + "x1" + "))" * 60, "nested deeper than 50"),
    ("(" * 30 + "x1", "cannot tokenize"),
    ("x1 +", "cannot parse 'x1 \\+': expected a number, a name or '\\(', found the end"),
    ("x1 x2", "expected an operator or the end, found 'x2' at column 3"),
    ("sin", "function sin needs its arguments"),
    ("x1)", "cannot tokenize"),
]


@pytest.mark.fuzz("dae-text")
@pytest.mark.parametrize("text,match", NESTING, ids=range(len(NESTING)))
def test_deep_nesting_refused(text, match):
    refused(text, match)


def test_nesting_up_to_the_limit_is_parsed():
    with bounded():
        deep = parse_expression("(" * 50 + "x1" + ")" * 50, NAMESPACE)
        tower = parse_expression("**".join(["x1"] * 50), NAMESPACE)
        signs = parse_expression("-" * 49 + "x1", NAMESPACE)
        mixed = parse_expression("(-(" * 16 + "x1" + "))" * 16, NAMESPACE)
    assert deep == x1 and signs == -x1 and mixed == x1
    assert sp.count_ops(tower) == 49


HUGE_NUMBERS = [
    ("9**9**9**9", "numeric power"),
    ("2**2**2**2**2", "numeric power 2\\*\\*\\(65536\\)"),
    ("10**10**10", "numeric power"),
    ("(10**59)**1000", "bits"),
    ("x1**100000", "exponent 100000 exceeds 1000"),
    ("x1**1e10", "exponent .* exceeds 1000"),
    ("x1 ** -5000", "exponent -5000 exceeds 1000"),
    ("10.0**1000 * x1", "non-finite"),
    ("1e999 * x1", "not finite"),
    ("1/0", "division by zero"),
    ("x1/(2 - 2)", "division by zero"),
    ("0**-1 + x1", "non-finite"),
    ("(-1)**0.5 * x1", "complex value"),
    ("sqrt(-4) + x1", "complex value"),
    ("1" * 61, "longer than 60"),
    ("0." + "1" * 80, "longer than 60"),
]


@pytest.mark.fuzz("dae-text")
@pytest.mark.parametrize("text,match", HUGE_NUMBERS, ids=range(len(HUGE_NUMBERS)))
def test_huge_numbers_refused(text, match):
    refused(text, match)


LONG = [
    ("x1" * 10_001, "longer than 20000"),
    ("x1+" * 1_000_000 + "x1", "3000002 characters is longer than 20000"),
    (" " * 30_000 + "x1", "longer than 20000"),
]


@pytest.mark.fuzz("dae-text")
@pytest.mark.parametrize("text,match", LONG, ids=range(len(LONG)))
def test_long_input_refused(text, match):
    message = refused(text, match)
    assert len(message) < 300                     # the message does not echo the input


def test_numeric_constants_and_powers_that_are_fine():
    with bounded():
        assert parse_expression("2**pi * x1", NAMESPACE) == 2**sp.pi * x1
        assert parse_expression("E^2 + (10**59)**5 * x2", NAMESPACE) == \
            sp.E**2 + sp.Integer(10)**295 * x2
        assert parse_expression("sqrt(4) * 0.5**3 * x1", NAMESPACE) == sp.Float(0.25) * x1


def test_many_terms_within_the_limit():
    # the defect: 1000 summed terms raised RecursionError; sums and products are loops
    with bounded():
        total = parse_expression("+".join(["x1"] * 1000), NAMESPACE)
        mixed = parse_expression("+".join(f"{k}*x2" for k in range(300)), NAMESPACE)
        product = parse_expression("*".join(["x1"] * 1000), NAMESPACE)
    assert total == 1000 * x1
    assert mixed == sum(range(300)) * x2
    assert product == x1**1000


@pytest.mark.fuzz("dae-text")
@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf"), sp.nan, sp.zoo,
                                   sp.oo, sp.I, "2.0", True])
def test_non_finite_or_non_real_constants_refused(value):
    with bounded(), pytest.raises(UnsafeExpressionError, match="constants: k = "):
        SemiExplicitDAE.from_strings(["x"], [], ["k*x"], [], constants={"k": value})


@pytest.mark.fuzz("dae-text")
@pytest.mark.parametrize("name", ["__class__", "lambda", "sin", "a.b", "", "x" * 101])
def test_unusable_names_refused(name):
    with bounded(), pytest.raises(UnsafeExpressionError, match="not a usable"):
        SemiExplicitDAE.from_strings([name], [], ["1"], [])
    with bounded(), pytest.raises(UnsafeExpressionError, match="not a usable name"):
        SemiExplicitDAE.from_strings(["x"], [], ["x"], [], constants={name: 1.0})


@pytest.mark.fuzz("dae-text")
def test_non_affine_power_refused_without_expansion():
    # the defect: the error message expanded (x1+x2+u1+z1)**100 (176 851 terms) and hung
    with bounded(), pytest.raises(DAEAssumptionError, match="offending term") as info:
        SemiExplicitDAE.from_strings(["x1", "x2"], ["z1"], ["(x1+x2+u1+z1)**100", "x1"],
                                     ["z1 - x1"], u=["u1"])
    assert "xdot[0]" in str(info.value) and "**100" in str(info.value)
    with bounded(), pytest.raises(DAEAssumptionError, match="offending term u1\\*z1"):
        SemiExplicitDAE.from_strings(["x1"], ["z1"], ["x1 + u1*z1 + z1"], ["z1 - x1"],
                                     u=["u1"])


_ALPHABET = st.sampled_from(
    ["x1", "x2", "u", "(", ")", "+", "-", "*", "/", "**", "^", ",", ".", "[", "]", "sin",
     "atan2", "__import__", "lambda", ":", "'", "1", "0", "9" * 30, "1e308", "e", "\n", " ",
     "pi", "E", "=", "@", "__class__", "#", "\\", "%", "j"])


@pytest.mark.fuzz("dae-text")
@settings(max_examples=150, deadline=None)
@given(st.lists(_ALPHABET, max_size=40).map("".join))
def test_random_token_soup(text):
    """Whatever the text: a finite expression in the declared symbols, or a named refusal."""
    with bounded():
        try:
            expr = parse_expression(text, NAMESPACE)
        except AdaptctlError as err:
            assert str(err).startswith("expression: ")
            return
    assert isinstance(expr, sp.Expr)
    assert expr.free_symbols <= {x1, x2}
    assert not expr.has(sp.nan, sp.zoo, sp.oo, -sp.oo)


@pytest.mark.fuzz("dae-text")
@settings(max_examples=60, deadline=None)
@given(st.text(alphabet=string.printable, max_size=60))
def test_random_printable_text(text):
    with bounded():
        try:
            expr = parse_expression(text, NAMESPACE)
        except AdaptctlError:
            return
    assert expr.free_symbols <= {x1, x2}
