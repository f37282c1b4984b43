"""The typed description of a family of actuator nonlinearities (Tao & Burkholder (2011), (5)-(9)).

A family -- dead-zone, backlash, hysteresis -- is one :class:`NonlinearityFamily`: its per-channel
parameters (:class:`Parameter`, in the order of its factory), the entries of its parameter vector
``theta*`` (:class:`ThetaEntry`, in the documented order of its linear parametrization), the
initial estimate the output-tracking design starts from, the expected amplitude of each entry of
the inverse's regressor ``omega_N``, and its factories: the nonlinearity, its fixed and adaptive
inverse, the kernel parameter vector of the nonlinearity (a batch of actuators for
:func:`adaptctl.analysis.simulation.batch.simulate_batch`).  Each family module defines its
``FAMILY``; :mod:`adaptctl.blocks.registry` collects them by name.

The designs never branch on a family's name: they read the *roles* of the entries.  A parameter
is a :data:`SLOPE`, an :data:`INNER_SLOPE` (below the channel's outer slope, the first
:data:`SLOPE`) or a :data:`BREAK` (a break point or crossing, a length on the input axis).  An
entry of ``theta`` is a :data:`SLOPE`, an :data:`INNER_SLOPE`, or a product ``m b`` of a slope and
a break point on the :data:`POSITIVE` (``>= 0``) or :data:`NEGATIVE` (``<= 0``) side.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.blocks._params import DEFAULT_TAU, channel_arrays

__all__ = ["NonlinearityFamily", "Parameter", "ThetaEntry", "SLOPE", "INNER_SLOPE", "BREAK",
           "POSITIVE", "NEGATIVE", "ACTIVITY"]

#: Role of a slope (a parameter or an entry of ``theta``), positive.
SLOPE = "slope"
#: Role of an inner slope, positive and below the channel's outer slope (the first ``SLOPE``).
INNER_SLOPE = "inner_slope"
#: Role of a parameter that is a break point or crossing (a length on the input axis).
BREAK = "break"
#: Role of an entry of ``theta`` that is a product ``m b >= 0`` (right break point or crossing).
POSITIVE = "positive"
#: Role of an entry of ``theta`` that is a product ``m b <= 0`` (left break point or crossing).
NEGATIVE = "negative"
_PARAMETER_ROLES = (SLOPE, INNER_SLOPE, BREAK)
_THETA_ROLES = (SLOPE, INNER_SLOPE, POSITIVE, NEGATIVE)

#: Expected RMS of a branch indicator (on about half the time), and of an entry ``chi v`` per
#: unit of the command ``v``: the activity of most inverse regressor entries.
ACTIVITY = 0.7


@dataclass(frozen=True)
class Parameter:
    """One per-channel parameter of a family: its keyword in the factory and its role.

    Examples
    --------
    >>> Parameter("br", BREAK, "right break point")
    Parameter(name='br', role='break', description='right break point')
    """

    name: str
    role: str
    description: str = ""

    def __post_init__(self) -> None:
        if self.role not in _PARAMETER_ROLES:
            raise InvalidValueError(f"parameter {self.name}: role must be one of "
                                    f"{list(_PARAMETER_ROLES)}, got {self.role!r}")


@dataclass(frozen=True)
class ThetaEntry:
    """One entry of ``theta`` per channel, and the expected amplitude of its regressor entry.

    Attributes
    ----------
    name : str
        The entry in the paper's symbols, e.g. ``"m_r b_r"``.
    role : str
        :data:`SLOPE`, :data:`INNER_SLOPE`, :data:`POSITIVE` or :data:`NEGATIVE`.
    activity : float
        Expected RMS of the matching entry of the inverse's regressor ``omega_N``: ``activity
        u_j`` if ``proportional`` (an entry ``chi v``), else ``activity`` (an indicator).
    proportional : bool
        Whether the regressor entry is proportional to the command ``v``.
    """

    name: str
    role: str
    activity: float = ACTIVITY
    proportional: bool = False

    def __post_init__(self) -> None:
        if self.role not in _THETA_ROLES:
            raise InvalidValueError(f"theta entry {self.name}: role must be one of "
                                    f"{list(_THETA_ROLES)}, got {self.role!r}")


@dataclass(frozen=True, eq=False)
class NonlinearityFamily:
    """A family of actuator nonlinearities, as the designs, the CLI and the scenarios use it.

    Attributes
    ----------
    name : str
        Registry name, the ``nonlinearity`` argument of the designs.
    parameters : tuple of Parameter
        The per-channel parameters, in the order of ``system`` and ``model``.
    theta_entries : tuple of ThetaEntry
        The entries of ``theta*`` per channel, in the order of ``model.theta``.
    nominal_theta : tuple of float
        The identity-like initial estimate of the output-tracking design
        (:func:`adaptctl.mrac.design_mrac`), per channel.
    model : type
        The one-channel model class (``model(**channel).theta`` is ``theta*``).
    system : callable
        Factory of the nonlinearity, ``system(**params, dt=..., name=...)``.
    inverse : callable
        Factory of the fixed inverse, ``inverse(**params, dt=..., name=...)``.
    adaptive_inverse : callable
        Factory of the adaptive inverse, ``adaptive_inverse(channels, m_min=..., dt=...)``.
    kernel_params : callable
        ``kernel_params(**params[, dt=, tau=])``: the kernel parameter vector of ``system``.
    parameters_of : callable
        ``theta`` of shape (M, p) -> the per-channel parameters (arrays) it parametrizes.
    example : callable
        ``example(W)``: a representative actuator (slopes != 1, asymmetric) whose break points
        are of size ``W``, one channel (the one ``adaptctl design`` simulates).
    memory : bool
        Whether the nonlinearity has a state (its kernel parameters then depend on ``dt`` and
        ``tau``).
    description : str
        One line for help texts.
    """

    name: str
    parameters: tuple[Parameter, ...]
    theta_entries: tuple[ThetaEntry, ...]
    nominal_theta: tuple[float, ...]
    model: type
    system: Callable[..., control.InputOutputSystem]
    inverse: Callable[..., control.InputOutputSystem]
    adaptive_inverse: Callable[..., control.InputOutputSystem]
    kernel_params: Callable[..., np.ndarray]
    parameters_of: Callable[[np.ndarray], dict[str, np.ndarray]]
    example: Callable[[float], dict[str, float]]
    memory: bool = False
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.nominal_theta) != len(self.theta_entries):
            raise InvalidValueError(f"{self.name}: nominal_theta has {len(self.nominal_theta)} "
                                    f"entries, theta has {len(self.theta_entries)}")
        roles = [e.role for e in self.theta_entries]
        if (INNER_SLOPE in roles or INNER_SLOPE in self.parameter_roles) and SLOPE not in roles:
            raise InvalidValueError(f"{self.name}: an inner slope needs an outer slope")

    def __repr__(self) -> str:
        return f"NonlinearityFamily({self.name!r}, parameters={self.parameter_names})"

    # -- the layout ---------------------------------------------------------------------------

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The per-channel parameter keywords, e.g. ``("mr", "ml", "br", "bl")``."""
        return tuple(p.name for p in self.parameters)

    @property
    def parameter_roles(self) -> tuple[str, ...]:
        """The role of each parameter (:data:`SLOPE`, :data:`INNER_SLOPE`, :data:`BREAK`)."""
        return tuple(p.role for p in self.parameters)

    @property
    def theta_names(self) -> tuple[str, ...]:
        """The entries of ``theta*`` per channel, in order, e.g. ``("m_r", "m_r b_r", ...)``."""
        return tuple(e.name for e in self.theta_entries)

    @property
    def n_theta(self) -> int:
        """Number ``p`` of entries of ``theta`` per channel."""
        return len(self.theta_entries)

    @property
    def slope_indices(self) -> tuple[int, ...]:
        """Indices of the slopes (outer and inner) in ``theta``: positive, floored by ``m_min``."""
        return tuple(k for k, e in enumerate(self.theta_entries)
                     if e.role in (SLOPE, INNER_SLOPE))

    @property
    def offset_indices(self) -> tuple[int, ...]:
        """Indices of the products ``m b`` (:data:`POSITIVE`, :data:`NEGATIVE`) in ``theta``."""
        return tuple(k for k, e in enumerate(self.theta_entries)
                     if e.role in (POSITIVE, NEGATIVE))

    @property
    def outer_slope_index(self) -> int:
        """Index in ``theta`` of the outer slope an inner slope is bounded by (the first)."""
        return next(k for k, e in enumerate(self.theta_entries) if e.role == SLOPE)

    @property
    def identity_theta(self) -> tuple[float, ...]:
        """``theta`` of the identity actuator: every slope 1, every product ``m b`` 0."""
        return tuple(1.0 if k in self.slope_indices else 0.0 for k in range(self.n_theta))

    @property
    def activity_scales(self) -> tuple[tuple[float, bool], ...]:
        """``(activity, proportional)`` of each inverse regressor entry (:class:`ThetaEntry`)."""
        return tuple((e.activity, e.proportional) for e in self.theta_entries)

    # -- parameters, theta, kernel parameters -------------------------------------------------

    def channel_parameters(self, params: Mapping[str, ArrayLike] | Sequence[Any]
                           ) -> dict[str, np.ndarray]:
        """Per-channel parameters as float arrays of shape (M,), in the family's order.

        Parameters
        ----------
        params : mapping or sequence of models
            The keyword parameters of ``system`` (scalars shared by all channels), or one
            ``model`` instance per channel.

        Raises
        ------
        adaptctl.analysis.errors.InvalidValueError
            A missing or unknown parameter, or a model of another family (named).
        """
        if not isinstance(params, Mapping):
            models = list(params)
            wrong = [m for m in models if not isinstance(m, self.model)]
            if wrong or not models:
                raise InvalidValueError(f"{self.name}: expected one {self.model.__name__} per "
                                        f"channel, got {models!r}")
            params = {k: [m.params[k] for m in models] for k in self.parameter_names}
        names = self.parameter_names
        unknown = sorted(set(params) - set(names))
        missing = [k for k in names if k not in params]
        if unknown or missing:
            raise InvalidValueError(f"{self.name} parameters: unknown {unknown}, missing "
                                    f"{missing}; expected {list(names)}")
        return dict(zip(names, channel_arrays(None, **{k: params[k] for k in names}),
                        strict=True))

    def models(self, params: Mapping[str, ArrayLike] | Sequence[Any]) -> list[Any]:
        """One validated ``model`` per channel (``params`` as in :meth:`channel_parameters`)."""
        arrays = self.channel_parameters(params)
        M = next(iter(arrays.values())).size
        return [self.model(**{k: float(v[i]) for k, v in arrays.items()}) for i in range(M)]

    def theta(self, params: Mapping[str, ArrayLike] | Sequence[Any]) -> np.ndarray:
        """``theta*`` of shape (M, p): each channel's ``model(...).theta``.

        Examples
        --------
        >>> from adaptctl.blocks.registry import family
        >>> family("deadzone").theta(dict(mr=1.0, ml=2.0, br=0.5, bl=[-0.5, -0.25])).tolist()
        [[1.0, 0.5, 2.0, -1.0], [1.0, 0.5, 2.0, -0.5]]
        """
        return np.vstack([m.theta for m in self.models(params)])

    def batch_params(self, params: Mapping[str, ArrayLike] | Sequence[Any], *,
                     dt: float = 0, tau: float = DEFAULT_TAU) -> np.ndarray:
        """The kernel parameter vector of ``system(**params, dt=dt, tau=tau)``.

        One entry of a batch for :func:`adaptctl.analysis.simulation.batch.simulate_batch`
        (``dt`` and ``tau`` those of the compiled block; unused without memory).

        Examples
        --------
        >>> from adaptctl.blocks.registry import family
        >>> family("deadzone").batch_params(dict(mr=[1.0, 2.0], ml=1.0, br=0.5, bl=-0.5)).tolist()
        [1.0, 1.0, 0.5, -0.5, 2.0, 1.0, 0.5, -0.5]
        """
        arrays = self.channel_parameters(params)
        extra = {"dt": dt, "tau": tau} if self.memory else {}
        return self.kernel_params(**arrays, **extra)
