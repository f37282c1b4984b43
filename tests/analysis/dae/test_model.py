"""Tests of the affine semi-explicit DAE model and its safe text constructor."""

import pytest
import sympy as sp

from adaptctl.analysis.dae import SemiExplicitDAE, parse_expression

px, py, vx, vy, lam, u, th, w = sp.symbols("px py vx vy lam u th w")


def pendulum():
    return SemiExplicitDAE(
        [px, py, vx, vy], [lam],
        [vx, vy, -lam * px - u * py - th * vx + w, -lam * py - 9.81 + u * px - th * vy],
        [px**2 + py**2 - 1], u=[u], y=[px], theta=[th], w=[w])


def test_affine_structure_reconstructs_the_equations():
    d = pendulum()
    xi = [[u], [lam], [th], [w]]
    rebuilt = d.f + d.g * sp.Matrix(xi[0]) + d.p * sp.Matrix(xi[1]) \
        + d.phi * sp.Matrix(xi[2]) + d.psi * sp.Matrix(xi[3])
    assert sp.simplify(rebuilt - d.xdot) == sp.zeros(4, 1)
    assert d.g == sp.Matrix([0, 0, -py, px])
    assert d.p == sp.Matrix([0, 0, -px, -py])
    assert d.phi == sp.Matrix([0, 0, -vx, -vy])
    assert d.psi == sp.Matrix([0, 0, 1, 0])
    assert d.F == sp.Matrix([px**2 + py**2 - 1])
    assert d.G == sp.zeros(1, 1) and d.H == sp.zeros(1, 1)
    assert d.E.shape == (1, 2)
    assert d.state_names == ("px", "py", "vx", "vy")


def test_constraint_theta_and_w_terms_are_extracted():
    x1, z = sp.symbols("x1 z")
    d = SemiExplicitDAE([x1], [z], [z], [z + x1 * u + sp.sin(x1) * th + 2 * w], u=[u],
                        theta=[th], w=[w])
    assert d.G == sp.Matrix([[x1]])
    assert d.Phi == sp.Matrix([[sp.sin(x1)]])
    assert d.Psi == sp.Matrix([[2]])


@pytest.mark.parametrize(
    ("xdot", "constraint", "term"),
    [([lam * u], [px], "lam*u"), ([sp.sin(u)], [px], "sin(u)"),
     ([u], [lam**2 + px], "lam**2"), ([th * w + px], [lam], "th*w")],
)
def test_non_affine_term_is_named(xdot, constraint, term):
    with pytest.raises(ValueError, match="not affine") as err:
        SemiExplicitDAE([px], [lam], xdot, constraint, u=[u], theta=[th], w=[w])
    assert term in str(err.value)


def test_bad_declarations():
    with pytest.raises(ValueError, match="undeclared symbol"):
        SemiExplicitDAE([px], [lam], [vx], [lam])
    with pytest.raises(ValueError, match="declared twice"):
        SemiExplicitDAE([px], [px], [px], [px])
    with pytest.raises(ValueError, match="entries but x has"):
        SemiExplicitDAE([px, py], [], [px], [])
    with pytest.raises(ValueError, match="outputs must"):
        SemiExplicitDAE([px], [lam], [lam], [lam - px], y=[lam])


def test_string_constructor_matches_symbolic():
    d = SemiExplicitDAE.from_strings(
        ["px", "py", "vx", "vy"], ["lam"],
        ["vx", "vy", "-lam*px - u*py - th*vx + w", "-lam*py - g + u*px - th*vy"],
        ["px^2 + py^2 - 1"], u=["u"], y=["px"], theta=["th"], w=["w"],
        constants={"g": 9.81})
    ref = pendulum()
    names = {str(s): s for s in ref.x + ref.z + ref.u + ref.theta + ref.w}
    back = {s: names[str(s)] for s in d.x + d.z + d.u + d.theta + d.w}
    for a, b in [(d.f, ref.f), (d.g, ref.g), (d.p, ref.p), (d.phi, ref.phi), (d.F, ref.F)]:
        assert sp.simplify(a.xreplace(back) - b) == sp.zeros(*b.shape)


@pytest.mark.parametrize(
    "text",
    ["__import__('os').system('echo owned')", "px.__class__", "().__class__.__bases__",
     "px[0]", "lambda: 1", "'px'", "px; px", "open('f')", "eval('1')", "9**9**9**9",
     "px**100000", "exec", "px if px else px", "{1: px}", "px @ px"],
)
def test_string_constructor_rejects_unsafe_text(text):
    with pytest.raises(ValueError):
        SemiExplicitDAE.from_strings(["px"], [], [text], [])


def test_symbolic_constructor_refuses_text():
    with pytest.raises(ValueError, match="from_strings"):
        SemiExplicitDAE([px], [], ["__import__('os').system('echo owned')"], [])


def test_parse_expression_whitelist():
    a = sp.Symbol("a")
    assert parse_expression("atan2(a, 1) + sqrt(a)^2", {"a": a}) == sp.atan2(a, 1) + a
    with pytest.raises(ValueError, match="not allowed"):
        parse_expression("b + a", {"a": a})
    with pytest.raises(ValueError, match="empty"):
        parse_expression("  ", {"a": a})
