"""Exceptions raised when a DAE violates an assumption of Abareghi (2015), Chapter 2."""

from __future__ import annotations

__all__ = ["DAEAssumptionError", "RankDropError", "SingularDecouplingError"]


class DAEAssumptionError(ValueError):
    """A structural assumption fails (e.g. a hidden constraint depends on ``theta`` or ``w``)."""


class RankDropError(ValueError):
    """A matrix that must have constant rank loses rank (generically or at a given point)."""


class SingularDecouplingError(RankDropError):
    """The decoupling matrix of the standardization (Algorithm 3, Assumption 1) is singular."""
