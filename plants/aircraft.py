"""Boeing 747 lateral dynamics in landing approach (Tao & Burkholder 2011, eq. (1)).

The numbers are the 747 power-approach model published with Bryson, *Control of Spacecraft and
Aircraft* (1994): flight speed ``U0 = 219 ft/s``, pitch ``theta0 ~ 8.5 deg``.  The state is
``x = [v, p, r, phi, psi]`` (lateral velocity, roll rate, yaw rate, roll angle, yaw angle) and the
input ``u = [delta_r, delta_a]`` (rudder, aileron).

Units
-----
The source model has ``v`` in ft/s and every angle, rate and surface deflection in centiradians
(crad, 0.01 rad).  The default ``units="si"`` gives ``v`` in m/s and angles, rates and
deflections in rad.  The conversion is the similarity transform

``x_si = T x_src``, ``T = diag(0.3048, 0.01, 0.01, 0.01, 0.01)``, ``u_si = 0.01 u_src``,

so ``A_si = T A T^-1``, ``B_si = T B / 0.01`` and ``C_si = C_sel T^-1 * (output scale)``, where the
outputs are the selected states in the same unit system.  Eigenvalues, transmission zeros and the
high-frequency gain of angle outputs (``K_p = C A B`` for ``y = [phi, psi]``, entries in 1/s^2) do
not change.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from adaptctl.analysis.errors import InvalidValueError

__all__ = ["aircraft_lateral", "AIRCRAFT_STATES", "AIRCRAFT_INPUTS"]

AIRCRAFT_STATES = ("v", "p", "r", "phi", "psi")
AIRCRAFT_INPUTS = ("delta_r", "delta_a")

#: Source-unit model (v in ft/s, angles/rates/deflections in crad).
A_SOURCE = np.array(
    [
        [-0.089, 0.0, -2.19, 0.319, 0.0],
        [-0.602, -0.975, 0.327, 0.0, 0.0],
        [0.076, -0.166, -0.217, 0.0, 0.0],
        [0.0, 1.0, 0.15, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0],
    ]
)
B_SOURCE = np.array(
    [
        [0.0327, 0.0],
        [0.0636, 0.227],
        [-0.151, 0.0264],
        [0.0, 0.0],
        [0.0, 0.0],
    ]
)
FT_TO_M = 0.3048
CRAD_TO_RAD = 0.01
_STATE_SCALE_SI = np.array([FT_TO_M, CRAD_TO_RAD, CRAD_TO_RAD, CRAD_TO_RAD, CRAD_TO_RAD])


def aircraft_lateral(
    outputs: Sequence[str] = ("phi", "psi"),
    units: str = "si",
    dt: float | None = None,
    name: str = "aircraft",
) -> control.StateSpace:
    """Boeing 747 lateral dynamics as a labelled ``control.StateSpace``.

    Parameters
    ----------
    outputs : sequence of str, default ("phi", "psi")
        State names measured as outputs, any of ``v, p, r, phi, psi``.  The default gives the
        square plant with relative degree 2 in each row used by the MRAC designs.
    units : {"si", "source"}, default "si"
        ``"si"``: m/s and rad; ``"source"``: ft/s and crad (see module docstring).
    dt : float, optional
        If given and positive, the zero-order-hold discretisation with sampling period ``dt``.
    name : str, default "aircraft"
        System name used by ``control.interconnect``.

    Returns
    -------
    control.StateSpace
        States ``v, p, r, phi, psi``, inputs ``delta_r, delta_a``, outputs as chosen.

    Raises
    ------
    ValueError
        Unknown output name, empty outputs, unknown units, or non-positive ``dt``.

    Examples
    --------
    >>> import numpy as np
    >>> from adaptctl.plants import aircraft_lateral
    >>> G = aircraft_lateral()
    >>> G.output_labels, G.input_labels
    (['phi', 'psi'], ['delta_r', 'delta_a'])
    >>> np.round(np.sort_complex(np.linalg.eigvals(G.A)), 4)
    array([-1.2234+0.j    , -0.0445+0.j    , -0.0066-0.6836j, -0.0066+0.6836j,
            0.    +0.j    ])
    """
    outputs = tuple(outputs)
    if not outputs:
        raise InvalidValueError("outputs must name at least one state of " f"{AIRCRAFT_STATES}")
    unknown = [o for o in outputs if o not in AIRCRAFT_STATES]
    if unknown:
        raise InvalidValueError(
            f"unknown aircraft output(s) {unknown}; choose from {AIRCRAFT_STATES}")
    if units == "source":
        A, B = A_SOURCE.copy(), B_SOURCE.copy()
    elif units == "si":
        T = np.diag(_STATE_SCALE_SI)
        A = T @ A_SOURCE @ np.linalg.inv(T)
        B = T @ B_SOURCE / CRAD_TO_RAD
    else:
        raise InvalidValueError(f"units must be 'si' or 'source', got {units!r}")
    C = np.zeros((len(outputs), len(AIRCRAFT_STATES)))
    for row, label in enumerate(outputs):
        C[row, AIRCRAFT_STATES.index(label)] = 1.0
    D = np.zeros((len(outputs), B.shape[1]))
    sys = control.ss(
        A, B, C, D, name=name, states=list(AIRCRAFT_STATES), inputs=list(AIRCRAFT_INPUTS),
        outputs=list(outputs),
    )
    if dt is None:
        return sys
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not np.isfinite(dt) or dt < 0:
        raise InvalidValueError(f"sampling period dt must be positive (and finite), got {dt!r}")
    if dt == 0:
        return sys
    return control.c2d(sys, dt, method="zoh", name=name)
