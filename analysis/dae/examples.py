"""Textbook DAEs used in the documentation and tests."""

from __future__ import annotations

import sympy as sp

from adaptctl.analysis.dae.model import SemiExplicitDAE

__all__ = ["cartesian_pendulum"]


def cartesian_pendulum(length: float = 1.0, gravity: float = 9.81, *, actuated: bool = True,
                       damping: bool = True, disturbance: bool = True) -> SemiExplicitDAE:
    """Planar pendulum of unit mass in Cartesian coordinates (index 3).

    ``px' = vx, py' = vy, vx' = -lam px - u py - th vx + w, vy' = -lam py - g + u px - th vy``,
    ``0 = px^2 + py^2 - length^2``, output ``y = px``: ``lam`` is the rod force per unit length
    (algebraic variable), ``u`` a force perpendicular to the rod per unit length, ``th`` an
    unknown viscous damping coefficient and ``w`` a horizontal disturbance force.

    Parameters
    ----------
    length, gravity : float
        Rod length and gravitational acceleration.
    actuated, damping, disturbance : bool
        Include the input ``u``, the parameter ``th`` and the disturbance ``w``.

    Examples
    --------
    >>> from adaptctl.analysis.dae import differential_index
    >>> dae = cartesian_pendulum()
    >>> dae
    SemiExplicitDAE(name='pendulum', n=4, nz=1, m=1, nu=1, ntheta=1, nw=1, ny=1)
    >>> differential_index(dae)
    3
    """
    if not length > 0:
        raise ValueError(f"length must be positive; got {length}")
    px, py, vx, vy, lam = sp.symbols("px py vx vy lam", real=True)
    u, th, w = sp.symbols("u th w", real=True)
    uu = u if actuated else 0
    tt = th if damping else 0
    ww = w if disturbance else 0
    xdot = [vx, vy, -lam * px - uu * py - tt * vx + ww,
            -lam * py - float(gravity) + uu * px - tt * vy]
    return SemiExplicitDAE(
        [px, py, vx, vy], [lam], xdot, [px**2 + py**2 - float(length) ** 2],
        u=[u] if actuated else [], y=[px], theta=[th] if damping else [],
        w=[w] if disturbance else [], name="pendulum", output_names=["px"])
