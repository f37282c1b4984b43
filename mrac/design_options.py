"""The options of :func:`adaptctl.mrac.design_mrac`: adaptation gains and projection bounds.

Two frozen dataclasses, one field per option: :class:`MRACGains` (the adaptation gains, filters
and discrete-time step of the LDU/SDU laws, Tao & Burkholder (2011), eqs. (75)-(94)) and
:class:`ProjectionBounds` (the boxes of the projection, eqs. (85)-(91)).  A field left at
``None`` takes the design's default, computed from the nominal model (the module docstring of
:mod:`adaptctl.mrac.design` gives every formula); a field with a number for default has that
fixed default.  Each field is checked once, when the object is built, by the one function of
:mod:`adaptctl.mrac.design_checks` that holds its range (the field's ``metadata["check"]``); the
message names the field and the value.  A mapping of field names (the dict form
``gains={"theta_rate": 0.2}``) is accepted through :meth:`MRACGains.from_mapping`, which refuses
unknown keys.

Examples
--------
>>> g = MRACGains(theta_rate=0.2, d=(0.5, 0.7))
>>> g.theta_rate, g.d, g.step
(0.2, (0.5, 0.7), 1.5)
>>> MRACGains.from_mapping({"theta_rate": 0.2, "d": [0.5, 0.7]}) == g
True
>>> MRACGains(step=2.0)
Traceback (most recent call last):
...
adaptctl.analysis.errors.InvalidValueError: MRACGains.step must be in (0, 2), got 2.0
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from functools import partial
from typing import Any, Self

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.mrac.design_checks import (
    Rows,
    box,
    check_choice,
    check_known_keys,
    eigenvalue_bounds,
    in_open_interval,
    nonnegative,
    nonnegative_rows,
    positive,
    positive_rows,
    row_gain_vectors,
)

__all__ = ["MRACGains", "ProjectionBounds", "ADAPTATION_LAWS"]

#: The discrete LDU adaptation laws: normalised least squares or the gradient law (86).
ADAPTATION_LAWS = ("least_squares", "gradient")


def _option(default: Any, check: Callable[[str, Any], Any]) -> Any:
    """A dataclass field whose value, unless None, ``check(name, value)`` validates."""
    return field(default=default, metadata={"check": check})


def _choice(allowed: tuple[str, ...]) -> Callable[[str, Any], str]:
    def check(name: str, value: Any) -> str:
        check_choice(name, value, allowed)
        return value
    return check


class _Options:
    """Field-by-field validation and the mapping form shared by the two option classes."""

    #: Name of the design_mrac argument, for the message about unknown keys.
    _argument = ""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None:
                object.__setattr__(self, f.name, f.metadata["check"](
                    f"{type(self).__name__}.{f.name}", value))

    @classmethod
    def from_mapping(cls, options: Mapping[str, Any]) -> Self:
        """The options from a mapping of field names; an unknown key is refused.

        Raises
        ------
        adaptctl.analysis.errors.InvalidValueError
            A key that is not a field (the message lists the valid ones), or a value outside
            its field's range.
        """
        check_known_keys(cls._argument, options, [f.name for f in fields(cls)])
        return cls(**options)

    @classmethod
    def coerce(cls, options: Any) -> Self:
        """``options`` as this class: itself, :meth:`from_mapping` of a mapping, or the
        defaults for None."""
        if options is None:
            return cls()
        if isinstance(options, cls):
            return options
        if isinstance(options, Mapping):
            return cls.from_mapping(options)
        raise InvalidValueError(f"{cls._argument} must be {cls.__name__} or a mapping of its "
                                f"field names, got {type(options).__name__}")


@dataclass(frozen=True)
class MRACGains(_Options):
    """Adaptation gains, filters and discrete-time step of :func:`adaptctl.mrac.design_mrac`.

    Every field is optional; ``None`` is the design's default (the formulas are in the module
    docstring of :mod:`adaptctl.mrac.design`; ``a`` is the reference-model shift).  The
    values in use are reported by :attr:`adaptctl.mrac.MRACDesign.gains`.

    Attributes
    ----------
    inverse_rate : float or None, default None
        ``kappa_N`` (1/s): the rate at which each inverse-parameter entry of ``Theta_i``
        converges; the diagonal gain ``Gamma_ik`` of eq. (86) is set from it and the entry's
        expected amplitude.  Default ``6 a``.  Range: finite, ``>= 0`` (0 freezes).
    theta_rate : float or None, default None
        ``kappa_theta`` (1/s), the same for the other entries of ``Theta_i``.  Default ``a``
        (``a/3`` for the discrete LDU design).  Range: finite, ``>= 0``.
    Gamma : tuple or None, default None
        Explicit diagonal gains ``Gamma_i`` of eq. (86) (discrete LDU with least squares: the
        initial gain matrices ``G_i(0) = diag(Gamma_i)``), one per row: a number or a vector
        of the row's size; they replace the gains set by the two rates.  Range: every entry
        finite, ``> 0``.
    d : float, tuple of float or None, default None
        ``gamma_i`` of the ``d_i`` laws of the LDU estimator (eqs. (75)-(93)), one number or
        one per row.  Default 1 (continuous), 0.6 (discrete).  Range: finite, ``>= 0``.
    L : float or None, default None
        ``Gamma_L`` of the ``theta_L`` law of the LDU estimator.  Default 1 (continuous), 0.6
        (discrete).  Range: finite, ``>= 0``.
    P : float or None, default None
        ``Gamma_P`` of the ``P`` law of the SDU estimator (eq. (94)).  Default 1
        (continuous), 0.5 (discrete).  Range: finite, ``>= 0``.
    filter_pole : float or None, default None
        Pole of the continuous estimator filters ``h_i = 1/(s + filter_pole)^n_i``.  Default
        ``10 a``.  Range: finite, ``> 0``.  Discrete time uses ``f_i = z^n_i``.
    inverse_cap : float, default 0.5
        Discrete SDU: the inverse-parameter gains are at most this fraction of the admissible
        ``2/gamma_i^2``.  Range: ``(0, 1)``.
    theta_cap : float, default 0.5
        Discrete SDU: the same for the other entries of ``Theta_i``.  Range: ``(0, 1)``.
    step : float, default 1.5
        Discrete LDU: the normalised step ``g`` every increment takes (the weights of the
        per-row ``m_i^2`` are set from it).  Range: ``(0, 2)``, the admissible steps.
    m2_floor : float or None, default None
        Discrete LDU: the constant ``c_i`` of ``m_i^2`` as a fraction of the row's weighted sum
        at the expected signal amplitudes.  Default 0.002 (least squares), 0.02 (gradient).
        Range: finite, ``> 0``.
    adaptation : {"least_squares", "gradient"} or None, default None
        Discrete LDU: normalised least squares (:mod:`adaptctl.mrac.least_squares`), the
        default there, or the gradient law (86), the only law of the other designs.
    information_rate : float, default 1/3
        Discrete LDU least squares: the information rate ``lambda_i = information_rate
        w^G_i``.  Range: finite, ``>= 0`` (0 keeps ``G_i = G_i(0)``).
    information_cap : float, default 3e4
        Discrete LDU least squares: the bound of the accumulated information ``tau_i``.
        Range: finite, ``> 0``.

    Raises
    ------
    adaptctl.analysis.errors.InvalidValueError
        A field outside its range (the message names the field and the value).
    adaptctl.analysis.errors.ShapeError
        ``Gamma`` not one number or vector per row, ``d`` not a number or a vector.

    Examples
    --------
    >>> MRACGains().step, MRACGains().information_cap
    (1.5, 30000.0)
    >>> MRACGains(Gamma=[1e-3, [2e-3, 1e-3]]).Gamma
    (0.001, (0.002, 0.001))
    >>> MRACGains.from_mapping({"speed": 1.0})
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: unknown gains keys ['speed']; known:
    ['inverse_rate', 'theta_rate', 'Gamma', 'd', 'L', 'P', 'filter_pole', 'inverse_cap',
    'theta_cap', 'step', 'm2_floor', 'adaptation', 'information_rate', 'information_cap']
    """

    _argument = "gains"

    inverse_rate: float | None = _option(None, nonnegative)
    theta_rate: float | None = _option(None, nonnegative)
    Gamma: tuple[Rows, ...] | None = _option(None, row_gain_vectors)
    d: Rows | None = _option(None, nonnegative_rows)
    L: float | None = _option(None, nonnegative)
    P: float | None = _option(None, nonnegative)
    filter_pole: float | None = _option(None, positive)
    inverse_cap: float = _option(0.5, partial(in_open_interval, upper=1.0))
    theta_cap: float = _option(0.5, partial(in_open_interval, upper=1.0))
    step: float = _option(1.5, partial(in_open_interval, upper=2.0))
    m2_floor: float | None = _option(None, positive)
    adaptation: str | None = _option(None, _choice(ADAPTATION_LAWS))
    information_rate: float = _option(1.0 / 3.0, nonnegative)
    information_cap: float = _option(3e4, positive)


@dataclass(frozen=True)
class ProjectionBounds(_Options):
    """Projection bounds of :func:`adaptctl.mrac.design_mrac` (eqs. (85)-(91), SDU (94)).

    Every field is optional; ``None`` is the design's default (module docstring of
    :mod:`adaptctl.mrac.design`).  A box is a pair ``(lower, upper)`` of numbers or arrays;
    ``-inf``/``inf`` leave a side open.  The bounds in use are reported by
    :attr:`adaptctl.mrac.MRACDesign.bounds`.

    Attributes
    ----------
    inverse : (lower, upper) or None, default None
        Box of each channel's inverse parameters ``theta_Ni``, each side ``(p,)`` (all
        channels) or ``(M, p)``.  Default: slopes in ``[m_0/2, 2 m_0]``, break-point products
        on their sign side and at most ``max(4 |m_0 b_0|, u_s/2)``.  Range: real, no NaN,
        ``lower <= upper``.
    theta : (lower, upper) or None, default None
        Box of the whole concatenated ``Theta`` (inverse entries included; overrides
        ``inverse`` there).  Default: ``Theta_0,k +- (2 |Theta_0,k| + 0.2 max_j
        |Theta_0,ij|)``.  Range: as ``inverse``.
    d : (lower, upper) or None, default None
        Box of the LDU estimates ``d_i`` (each side a number or ``(M,)``).  Default: the
        nominal sign with ``|d_i|`` in ``[|d_0,i|/3, 3 |d_0,i|]`` (discrete: at most
        ``d0_i``).  Range: as ``inverse``.
    thetaL : float or None, default None
        Half-width of a box around the nominal ``theta_L``.  Accepted and checked, but the LDU
        laws do not project ``theta_L``: it has no effect.  Range: finite, ``> 0``.
    P : (lower, upper) or None, default None
        Eigenvalue bounds of the SDU estimate ``P``.  Default ``[1/(3 lambda_max(S_0)),
        3/lambda_min(S_0)]``.  Range: ``0 < lower <= upper`` (``upper`` may be ``inf``).
    d0 : float, tuple of float or None, default None
        Discrete LDU: the known bounds ``|d*_i| <= d0_i`` (one number or one per row).  Default
        ``2 |d_0,i|``.  Range: finite, ``> 0``.

    Raises
    ------
    adaptctl.analysis.errors.InvalidValueError
        A field outside its range (the message names the field and the value).
    adaptctl.analysis.errors.ShapeError
        A box that is not a pair, or whose sides do not broadcast.

    Examples
    --------
    >>> ProjectionBounds(d=([0.05, -1.0], [1.0, -0.05]), P=(0.1, 10.0)).P
    (0.1, 10.0)
    >>> ProjectionBounds(P=(2.0, 1.0))
    Traceback (most recent call last):
    ...
    adaptctl.analysis.errors.InvalidValueError: ProjectionBounds.P must satisfy 0 < lower <=
    upper, got [2.0, 1.0]
    """

    _argument = "bounds"

    inverse: tuple[Any, Any] | None = _option(None, box)
    theta: tuple[Any, Any] | None = _option(None, box)
    d: tuple[Any, Any] | None = _option(None, box)
    thetaL: float | None = _option(None, positive)
    P: tuple[float, float] | None = _option(None, eigenvalue_bounds)
    d0: Rows | None = _option(None, positive_rows)
