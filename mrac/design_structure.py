"""Step 1 of :func:`adaptctl.mrac.design_mrac`: what the nominal model fixes before any gain.

The output order, the modified left interactor ``xi_m`` (its degrees, hence ``W_m =
xi_m^-1``; Tao & Burkholder (2011), eqs. (16)-(17)), the high-frequency gain ``K_p = L D* U``
(eq. (24)) with the signs of ``d*_i``, and the nominal matching parameters (eq. (57)) that are
the initial estimates.  :func:`choose_output_order` picks the order whose LDU factor leaves no
row blind.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np

from adaptctl.analysis import Interactor, interactor
from adaptctl.analysis.errors import AdaptctlError, NonMinimumPhaseError, ZeroMinorError
from adaptctl.analysis.interactor import as_square_strictly_proper
from adaptctl.analysis.validation import checked_scalar
from adaptctl.mrac.decompositions import ldu
from adaptctl.mrac.ldu_design import ldu_parameters
from adaptctl.mrac.matching import unstable_zeros
from adaptctl.mrac.parameters import LDUParameters, SDUParameters
from adaptctl.mrac.sdu_design import sdu_parameters

__all__ = ["DesignStructure", "design_structure", "choose_output_order", "nominal_estimates",
           "permuted", "A_FRACTION"]

A_FRACTION = 0.4     # a = A_FRACTION * spectral radius of A_0


@dataclass(frozen=True, eq=False)
class DesignStructure:
    """The nominal model in the design's output order and what it fixes (module docstring).

    Attributes
    ----------
    plant : control.StateSpace
        The nominal model with its outputs in the design's order.
    order : tuple of int
        ``y[i]`` of the loop is nominal output ``order[i]``.
    scores : dict
        With ``output_order="auto"``: the score of each permutation (:func:`choose_output_order`).
    a : float
        Reference-model shift (continuous-time equivalent).
    dt : float
        Sampling time (0 for continuous time).
    interactor : analysis.Interactor
        ``xi_m`` of :attr:`plant` with the shift ``a`` (discrete: ``d_i(z) = (z - p)^l_i``,
        ``p = exp(-a dt)``).
    matching : LDUParameters
        The nominal matching parameters of the design without inverse; ``K_p = L D* U``.
    d : ndarray
        The nominal ``d_0,i`` (diagonal of ``D*``).
    signs : ndarray
        ``sign(d*_i)``, assumed for the true plant.
    """

    plant: control.StateSpace
    order: tuple[int, ...]
    a: float
    dt: float
    interactor: Interactor
    matching: LDUParameters
    d: np.ndarray
    signs: np.ndarray
    scores: dict = field(default_factory=dict)

    @property
    def M(self) -> int:
        """Number of channels."""
        return self.interactor.M


def design_structure(nominal: control.StateSpace, a: float | None,
                     output_order: str | Sequence[int] | None) -> DesignStructure:
    """Order the outputs, check minimum phase, compute ``xi_m`` and ``K_p = L D* U``.

    Raises
    ------
    adaptctl.analysis.errors.AdaptctlError
        ``nominal`` not a square, strictly proper ``control.StateSpace``, a bad ``a`` or
        ``output_order``.
    adaptctl.analysis.errors.NonMinimumPhaseError
        Unstable transmission zeros.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> s = design_structure(aircraft_lateral(outputs=("phi", "psi")), None, "auto")
    >>> s.order, list(s.interactor.degrees), s.signs.tolist()
    ((1, 0), [2, 2], [-1.0, 1.0])
    """
    if not isinstance(nominal, control.StateSpace):
        raise AdaptctlError(f"nominal must be a control.StateSpace, got {type(nominal).__name__}")
    nominal = as_square_strictly_proper(nominal)
    a = default_a(nominal) if a is None else checked_scalar(a, "a", positive=True)
    M = nominal.noutputs
    scores: dict = {}
    if output_order is None:
        order = tuple(range(M))
    elif isinstance(output_order, str):
        if output_order != "auto":
            raise AdaptctlError(f"output_order must be None, 'auto' or a permutation, got "
                                f"{output_order!r}")
        order, scores = choose_output_order(nominal, a)
    else:
        order = tuple(int(i) for i in output_order)
        if sorted(order) != list(range(M)):
            raise AdaptctlError(f"output_order must be a permutation of 0..{M - 1}, got "
                                f"{list(output_order)}")
    P = permuted(nominal, order)
    bad = unstable_zeros(P)
    if bad.size:
        raise NonMinimumPhaseError(f"the nominal model is not minimum phase: transmission "
                                   f"zeros {bad.tolist()}")
    xi = _interactor_for(P, a)
    matching = ldu_parameters(P, xi)
    d = np.asarray(matching.d, dtype=float)
    return DesignStructure(plant=P, order=order, a=a,
                           dt=P.dt if control.isdtime(P, strict=True) else 0,
                           interactor=xi, matching=matching, d=d, signs=np.sign(d),
                           scores=scores)


def nominal_estimates(structure: DesignStructure, method: str,
                      theta0: np.ndarray | None) -> LDUParameters | SDUParameters:
    """The initial estimates: nominal matching parameters (eq. (57)) with the nominal inverse
    parameters ``theta0`` in ``Theta``; the SDU design takes ``gamma_i = |d_0,i|``."""
    P, xi = structure.plant, structure.interactor
    if method == "ldu":
        return ldu_parameters(P, xi, theta_n=theta0)
    return sdu_parameters(P, xi, theta_n=theta0, gammas=np.abs(structure.d))


def permuted(plant: control.StateSpace, order: Sequence[int]) -> control.StateSpace:
    """``plant`` with its outputs (rows of ``C`` and ``D``) in ``order``."""
    names = list(plant.output_labels)
    rows = list(order)
    return control.ss(plant.A, plant.B, np.asarray(plant.C)[rows], np.asarray(plant.D)[rows],
                      dt=plant.dt, name=plant.name, states=list(plant.state_labels),
                      inputs=list(plant.input_labels), outputs=[names[i] for i in rows])


def default_a(plant: control.StateSpace) -> float:
    """``0.4 rho(A_0)`` (discrete: of ``log(eig(A_0))/dt``); 1 when ``rho = 0``."""
    eig = np.linalg.eigvals(np.asarray(plant.A, dtype=float))
    if plant.dt:
        eig = np.log(eig[np.abs(eig) > 0].astype(complex)) / plant.dt
    rho = float(np.max(np.abs(eig))) if eig.size else 0.0
    return A_FRACTION * rho if rho > 1e-9 else 1.0


def _interactor_for(plant: control.StateSpace, a: float) -> Interactor:
    if plant.dt:
        return interactor(plant, a=-float(np.exp(-a * plant.dt)))
    return interactor(plant, a=a)


def choose_output_order(nominal: control.StateSpace, a: float | None = None
                        ) -> tuple[tuple[int, ...], dict[tuple[str, ...], float]]:
    """Output permutation whose LDU factor ``D*`` has the largest ``min_i |d*_i| / ||K_p||``.

    Row ``i`` of the LDU error model (eqs. (75)-(83)) excites the parameters of the channels
    ``j >= i`` only through ``d*_i``; a tiny ``|d*_i|`` makes row ``i``'s estimator blind, so
    the nonlinearity of the channel it pairs with is not learned.  With the 747, ``[phi, psi]``
    gives ``d*_1 = 0.041`` (the rudder barely rolls the aircraft) and leaves the rudder
    dead-zone unlearned; ``[psi, phi]`` gives ``|d*| = (0.151, 0.238)``.

    Returns
    -------
    order : tuple of int
    scores : dict
        Score of every admissible permutation (keyed by output names); permutations with a
        zero leading minor are left out.

    Examples
    --------
    >>> from adaptctl.plants import aircraft_lateral
    >>> order, scores = choose_output_order(aircraft_lateral(outputs=("phi", "psi")), a=0.5)
    >>> order, {k: round(v, 3) for k, v in scores.items()}
    ((1, 0), {('phi', 'psi'): 0.175, ('psi', 'phi'): 0.644})
    """
    nominal = as_square_strictly_proper(nominal)
    a = default_a(nominal) if a is None else float(a)
    names = list(nominal.output_labels)
    best, best_score, scores = None, -np.inf, {}
    for perm in itertools.permutations(range(nominal.noutputs)):
        try:
            xi = _interactor_for(permuted(nominal, perm), a)
            d = np.diag(ldu(xi.Kp)[1])
        except (ValueError, np.linalg.LinAlgError):
            continue
        score = float(np.min(np.abs(d)) / np.linalg.norm(xi.Kp, 2))
        scores[tuple(names[i] for i in perm)] = score
        if score > best_score * (1 + 1e-12):
            best, best_score = perm, score
    if best is None:
        raise ZeroMinorError("no output order gives K_p an LDU decomposition (a leading "
                             "principal minor is zero for every permutation)")
    return tuple(best), scores
