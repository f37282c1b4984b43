"""Structured model error: a "true" plant drawn around a nominal one.

An adaptive design is built from a nominal model and must work on a plant it never sees.  This
module draws that plant.  The perturbation keeps the structure a designer relies on: structural
zeros of ``A`` stay zero, exact kinematic rows (e.g. ``phi' = p + tan(theta0) r``) can be held
fixed, and every actuator keeps the sign of its effectiveness.

The perturbation (documented, reproducible from ``seed``)::

    A_true[i, j] = A[i, j] * (1 + E * a_ij)     for rows i not in ``fixed_states``
    B_true[:, k] = B[:, k] * (1 + E * b_k)      (a column = one actuator's effectiveness)

with ``a_ij, b_k`` independent and uniform on ``[-1, 1]`` (drawn in that order from
``numpy.random.default_rng(seed)``) and ``0 <= E < 1``.  ``C`` and ``D`` are unchanged (the
measured outputs are known).  For a sampled-data study, perturb the continuous model and then
discretise it, so that ``E`` keeps its meaning of a relative error of physical coefficients.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis.errors import AdaptctlError, InvalidValueError
from adaptctl.analysis.validation import checked_statespace

__all__ = ["perturbed_plant"]


def perturbed_plant(
    plant: control.StateSpace,
    model_error: float,
    *,
    seed: int | np.random.SeedSequence | None = 0,
    fixed_states: Sequence[str] = (),
    name: str | None = None,
) -> control.StateSpace:
    """A "true" plant: ``plant`` with a seeded relative error of size ``model_error``.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous-time nominal model.
    model_error : float
        Relative size ``E`` of the perturbation, ``0 <= E < 1`` (see the module docstring).
    seed : int or numpy.random.SeedSequence, default 0
        Seed of the draws; the same seed gives the same plant.
    fixed_states : sequence of str, default ()
        Names of states whose rows of ``A`` are exact (kinematics) and are not perturbed.
    name : str, optional
        Name of the result (default: the plant's name with ``_true`` appended).

    Returns
    -------
    control.StateSpace
        Same signal names and shape as ``plant``.

    Raises
    ------
    adaptctl.analysis.errors.AdaptctlError
        ``model_error`` outside ``[0, 1)`` or not finite, a discrete-time plant, or an unknown
        state name in ``fixed_states``.

    Examples
    --------
    >>> import numpy as np
    >>> from adaptctl.plants import aircraft_lateral, perturbed_plant
    >>> G = aircraft_lateral(outputs=("psi", "phi"))
    >>> T = perturbed_plant(G, 0.2, seed=1, fixed_states=("phi", "psi"))
    >>> T.output_labels, bool(np.allclose(T.A[3:], G.A[3:]))
    (['psi', 'phi'], True)
    >>> bool(np.all(np.abs(T.B - G.B) <= 0.2 * np.abs(G.B) + 1e-15))
    True
    """
    plant = checked_statespace(plant)
    if isinstance(model_error, bool) or not isinstance(model_error, numbers.Real) or not (
            np.isfinite(model_error) and 0.0 <= model_error < 1.0):
        raise InvalidValueError(
            f"model_error must be finite and in [0, 1), got {model_error!r}")
    E = float(model_error)
    if not (seed is None or isinstance(seed, np.random.SeedSequence) or (
            isinstance(seed, numbers.Integral) and not isinstance(seed, bool) and seed >= 0)):
        raise InvalidValueError(
            f"seed must be None, a non-negative integer or a SeedSequence, got {seed!r}")
    if not control.isctime(plant, strict=True):
        raise AdaptctlError(
            f"perturbed_plant needs a continuous-time model (dt = 0), got dt = {plant.dt!r}; "
            "perturb the continuous model, then discretise it"
        )
    labels = list(plant.state_labels)
    unknown = [s for s in fixed_states if s not in labels]
    if unknown:
        raise AdaptctlError(f"unknown state(s) {unknown} in fixed_states; states are {labels}")
    A = np.array(plant.A, dtype=float)
    B = np.array(plant.B, dtype=float)
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.0, 1.0, size=A.shape)
    b = rng.uniform(-1.0, 1.0, size=B.shape[1])
    free = np.array([s not in fixed_states for s in labels])
    A[free] = A[free] * (1.0 + E * a[free])
    B = B * (1.0 + E * b)
    return control.ss(
        A, B, plant.C, plant.D, name=name or f"{plant.name}_true", states=labels,
        inputs=list(plant.input_labels), outputs=list(plant.output_labels),
    )
