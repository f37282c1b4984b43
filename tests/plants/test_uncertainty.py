"""The structured model error of ``adaptctl.plants.perturbed_plant``."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptctl.analysis.errors import AdaptctlError
from adaptctl.plants import aircraft_lateral, perturbed_plant

KINEMATIC = ("phi", "psi")


@settings(max_examples=25, deadline=None)
@given(E=st.floats(0.0, 0.99), seed=st.integers(0, 2**32 - 1))
def test_perturbation_is_relative_structured_and_sign_preserving(E, seed):
    G = aircraft_lateral(outputs=("psi", "phi"))
    T = perturbed_plant(G, E, seed=seed, fixed_states=KINEMATIC)
    A, At, B, Bt = (np.asarray(m) for m in (G.A, T.A, G.B, T.B))
    assert np.array_equal(At[A == 0], A[A == 0])           # structural zeros stay zero
    assert np.array_equal(At[3:], A[3:])                    # kinematic rows exact
    assert np.all(np.abs(At - A) <= E * np.abs(A) + 1e-15)
    # each actuator column is scaled by one factor in [1 - E, 1 + E]
    for k in range(B.shape[1]):
        nz = B[:, k] != 0
        ratio = Bt[nz, k] / B[nz, k]
        assert np.allclose(ratio, ratio[0]) and 1 - E - 1e-12 <= ratio[0] <= 1 + E + 1e-12
    assert np.array_equal(T.C, G.C) and T.output_labels == G.output_labels


def test_same_seed_same_plant_other_seed_other_plant():
    G = aircraft_lateral()
    T1, T2 = perturbed_plant(G, 0.2, seed=3), perturbed_plant(G, 0.2, seed=3)
    T3 = perturbed_plant(G, 0.2, seed=4)
    assert np.array_equal(T1.A, T2.A) and np.array_equal(T1.B, T2.B)
    assert not np.allclose(T1.A, T3.A)
    assert np.array_equal(perturbed_plant(G, 0.0, seed=5).A, G.A)


@pytest.mark.parametrize("E", [-0.1, 1.0, float("nan"), float("inf")])
def test_bad_model_error_is_named(E):
    with pytest.raises(AdaptctlError, match="model_error"):
        perturbed_plant(aircraft_lateral(), E)


def test_discrete_plant_and_unknown_state_refused():
    with pytest.raises(AdaptctlError, match="continuous-time"):
        perturbed_plant(aircraft_lateral(dt=0.1), 0.1)
    with pytest.raises(AdaptctlError, match="theta"):
        perturbed_plant(aircraft_lateral(), 0.1, fixed_states=("theta",))
