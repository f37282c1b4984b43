"""sympy expressions compiled by numba: values of sympy.lambdify, one compilation per cache."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.simulation.sympy_kernels import cached_module, sympy_function, sympy_source

ROOT = Path(__file__).resolve().parents[3]

q = sp.symbols("q1:3")
w = sp.symbols("w1:3")
k = sp.Symbol("k")
#: a small model of the kind the library compiles: trigonometric, rational, a square root and
#: a power, with shared subexpressions
EXPRS = [k * sp.cos(q[0] + q[1]) * w[0] ** 2 / (1 + sp.sin(q[0]) ** 2),
         sp.sqrt(1 + w[1] ** 2) * sp.cos(q[0] + q[1]) - sp.Rational(1, 3) * w[0] * w[1],
         sp.atan2(sp.sin(q[1]), k) + sp.exp(-w[0] ** 2) + sp.Abs(q[0] - w[1])]


@pytest.fixture(scope="module")
def compiled():
    return sympy_function([list(q), list(w), k], EXPRS, "probe")


finite = st.floats(-10.0, 10.0, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(st.lists(finite, min_size=5, max_size=5))
def test_values_equal_the_lambdified_function(compiled, v):
    ref = sp.lambdify((*q, *w, k), EXPRS, modules="math", cse=True)(*v)
    got = compiled(np.array(v[0:2]), np.array(v[2:4]), v[4])
    assert got.dtype == np.float64 and got.shape == (3,)
    np.testing.assert_allclose(got, ref, rtol=1e-14, atol=1e-14)


def test_values_equal_sympy_evaluation(compiled):
    v = {q[0]: 0.3, q[1]: -1.2, w[0]: 0.7, w[1]: 2.0, k: 1.5}
    ref = [float(e.evalf(30, subs=v)) for e in EXPRS]
    np.testing.assert_allclose(compiled(np.array([0.3, -1.2]), np.array([0.7, 2.0]), 1.5), ref,
                               rtol=1e-14)


def test_compiled_function_is_callable_from_numba(compiled):
    from numba import njit

    @njit
    def twice(a, b):
        return 2.0 * compiled(a, b, 1.0)
    a, b = np.array([0.1, 0.2]), np.array([0.3, 0.4])
    np.testing.assert_array_equal(twice(a, b), 2.0 * compiled(a, b, 1.0))


def test_the_source_is_stable_and_renames_the_symbols():
    odd = sp.Symbol("theta_hat[0]")             # not an identifier
    src = sympy_source([odd, [sp.Symbol("x0")]], [odd * sp.Symbol("x0")], "g")
    assert src == sympy_source([odd, [sp.Symbol("x0")]], [odd * sp.Symbol("x0")], "g")
    assert "theta_hat" not in src and "def g(a0, a1):" in src


def test_bad_arguments_are_refused():
    with pytest.raises(InvalidValueError, match="not arguments: \\['w1'\\]"):
        sympy_source([q[0]], [q[0] * w[0]])
    with pytest.raises(InvalidValueError, match="repeat a symbol"):
        sympy_source([q[0], [q[0]]], [q[0]])
    with pytest.raises(InvalidValueError, match="identifier, got 'a b'"):
        sympy_source([q[0]], [q[0]], "a b")
    with pytest.raises(InvalidValueError, match="must hold sympy symbols, got 2"):
        sympy_source([[q[0], 2]], [q[0]])


def test_cached_module_is_reused_in_the_same_process():
    src = "from numba import njit\n@njit(cache=True)\ndef half(x):\n    return 0.5 * x\n"
    first, second = cached_module(src), cached_module(src)
    assert first is second and first.half(3.0) == 1.5


SCRIPT = """
import json, numpy as np, sympy as sp
from adaptctl.analysis.simulation.sympy_kernels import sympy_function
x, y = sp.symbols("x y")
f = sympy_function([x, [y]], [sp.cos(x) * y + sp.sin(x) ** 2], "cache_probe")
v = f(0.5, np.array([2.0]))
print(json.dumps(dict(hits=sum(f.stats.cache_hits.values()),
                      misses=sum(f.stats.cache_misses.values()), v=v.tolist())))
"""


@pytest.mark.slow                      # two fresh processes importing numba: ~10 s
def test_a_second_process_finds_the_compiled_code(tmp_path):
    env = dict(os.environ, ADAPTCTL_NUMBA_CACHE=str(tmp_path), PYTHONPATH=str(ROOT))

    def run():
        out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, cwd=ROOT,
                             capture_output=True, text=True, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])
    first, second = run(), run()
    assert first["hits"] == 0 and first["misses"] == 1
    assert second["hits"] == 1 and second["misses"] == 0
    assert first["v"] == second["v"] == [np.cos(0.5) * 2.0 + np.sin(0.5) ** 2]
    assert len(list(tmp_path.glob("adaptctl_sympy_cache_probe_*.py"))) == 1


def test_keyed_function_skips_the_derivation_when_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("ADAPTCTL_NUMBA_CACHE", str(tmp_path))
    from adaptctl.analysis.simulation.sympy_kernels import keyed_sympy_function
    calls = []

    def build():
        calls.append(1)
        return [k], [sp.cosh(k) - 1]
    first = keyed_sympy_function(build, "keyed_probe", key="cosh v1")
    second = keyed_sympy_function(build, "keyed_probe", key="cosh v1")
    assert calls == [1] and first is second
    assert first(0.5)[0] == pytest.approx(np.cosh(0.5) - 1, rel=1e-15)
    keyed_sympy_function(build, "keyed_probe", key="cosh v2")       # another key: derived
    assert calls == [1, 1]
