"""Structure decisions survive rescaling, odd expressions and non-generic points.

Scaling an algebraic equation, an input gain or time by a constant factor does not change the
index or the characteristic numbers (they count differentiations and rank conditions, both
invariant under nonzero scaling); the decisions must not depend on absolute thresholds.
"""

from __future__ import annotations

import pytest
import sympy as sp

from adaptctl.analysis.dae import (
    SemiExplicitDAE,
    characteristic_number,
    differential_index,
    regularize,
    standardize,
)
from adaptctl.analysis.errors import SampleEvaluationError, StructureVariesError

px, py, vx, vy, lam, u, th, w = sp.symbols("px py vx vy lam u th w", real=True)
x1, x2 = sp.symbols("x1 x2", real=True)
POINT = [0.3, -0.95, 0.0, 0.0]


def pendulum(constraint_scale=1, input_scale=1, time_scale=1):
    """Cartesian pendulum; ``time_scale`` multiplies every right-hand side (t -> t / scale)."""
    k = sp.Float(time_scale) if time_scale != 1 else 1
    b = sp.Float(input_scale) if input_scale != 1 else 1
    xdot = [k * vx, k * vy, k * (-lam * px - b * u * py - th * vx + w),
            k * (-lam * py - 9.81 + b * u * px - th * vy)]
    c = sp.Float(constraint_scale) if constraint_scale != 1 else 1
    return SemiExplicitDAE([px, py, vx, vy], [lam], xdot, [c * (px**2 + py**2 - 1)], u=[u],
                           y=[px], theta=[th], w=[w], output_names=["px"])


def structure(dae):
    reg = regularize(dae, point=POINT)
    std = standardize(reg, point=POINT)
    return (differential_index(dae), reg.index, len(reg.hidden_labels),
            [c.chain.number for c in reg.chains], std.characteristic_numbers)


@pytest.fixture(scope="module")
def reference():
    return structure(pendulum())


@pytest.mark.parametrize("scales", [{"constraint_scale": 1e-9}, {"input_scale": 1e-11},
                                    {"time_scale": 1e-12}])
def test_scaling_leaves_index_and_characteristic_numbers_unchanged(reference, scales):
    assert reference == (3, 3, 2, [2], [2])
    assert structure(pendulum(**scales)) == reference


def test_scaled_input_gain_in_an_ode():
    for gain in (1.0, 1e-11, 1e11):
        dae = SemiExplicitDAE([x1, x2], [], [x2, -x1 + gain * u], [], u=[u], y=[x1])
        assert characteristic_number(dae, x1).number == 2


def test_sqrt_with_a_point_inside_its_domain():
    dae = SemiExplicitDAE([x1, x2], [], [x2, sp.sqrt(x1 - 2) * u - x1], [], u=[u], y=[x1])
    assert characteristic_number(dae, x1, point={"x1": 3.0, "x2": 0.0}).number == 2
    std = standardize(dae, point=[3.0, 0.0])
    assert std.characteristic_numbers == [2]
    assert std.feedback([3.0, 0.0], [1.0]) == pytest.approx([(1.0 + 3.0) / 1.0])


def test_sqrt_with_a_domain_on_the_model():
    dae = SemiExplicitDAE([x1, x2], [], [x2, sp.sqrt(x1 - 2) * u - x1], [], u=[u], y=[x1],
                          domain={"x1": (2.5, 6.0)})
    assert characteristic_number(dae, x1).number == 2
    assert standardize(dae).characteristic_numbers == [2]
    with pytest.raises(ValueError, match="outside the domain"):
        characteristic_number(dae, x1, point=[1.0, 0.0])


def test_expression_not_evaluable_at_the_samples_is_named():
    dae = SemiExplicitDAE([x1, x2], [], [x2, sp.sqrt(x1 - 2) * u - x1], [], u=[u], y=[x1])
    with pytest.raises(SampleEvaluationError, match=r"sqrt\(x1 - 2\).*sample point"):
        characteristic_number(dae, x1)


def test_characteristic_number_changing_between_samples_is_reported():
    # the input gain x1 + |x1| vanishes for x1 < 0: rho = 2 there, infinite elsewhere
    dae = SemiExplicitDAE([x1, x2], [], [x2, (x1 + sp.Abs(x1)) * u - x1], [], u=[u], y=[x1],
                          domain={"x1": (-1.0, 1.0)})
    with pytest.raises(StructureVariesError, match="differs between sample points"):
        characteristic_number(dae, x1)
    # restricted to x1 > 0 the number is generic again
    assert characteristic_number(dae, x1, point=[0.5, 0.0]).number == 2


def test_rank_changing_between_samples_is_reported():
    z1 = sp.Symbol("z1", real=True)
    dae = SemiExplicitDAE([x1, x2], [z1], [x2, z1 + u], [(x1 - sp.Abs(x1)) * z1 + x2 - u],
                          u=[u], y=[x1], domain={"x1": (-1.0, 1.0)})
    with pytest.raises(StructureVariesError, match="differs between sample points"):
        differential_index(dae)
