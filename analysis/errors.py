"""The library's exceptions: one base for bad input, one for runs that leave their bounds.

Every error a caller can fix by changing what they pass in is an :class:`AdaptctlError`, a
subclass of :class:`ValueError`, so ``except ValueError`` keeps working; each specific condition
has its own subclass, and its message names the condition and the offending value. A simulation
whose state or output leaves the finite numbers, or whose solver gives up, raises
:class:`SimulationDivergedError`, a :class:`RuntimeError`: the input was well formed, the
computation failed.

Examples
--------
>>> from adaptctl.analysis.errors import AdaptctlError, ZeroMinorError
>>> issubclass(ZeroMinorError, AdaptctlError) and issubclass(AdaptctlError, ValueError)
True
"""

from __future__ import annotations

__all__ = [
    "AdaptctlError",
    "AlgebraicLoopError",
    "BatchError",
    "CertificateError",
    "DAEAssumptionError",
    "DesignAssumptionError",
    "EngineError",
    "GammaRangeError",
    "IndexUndefinedError",
    "InfiniteCharacteristicNumber",
    "InvalidValueError",
    "KernelError",
    "NonAffineError",
    "NonMinimumPhaseError",
    "NotStandardizableError",
    "PlantFileError",
    "RankDropError",
    "ReportError",
    "SampleEvaluationError",
    "ShapeError",
    "SimulationDivergedError",
    "SingularConfigurationError",
    "SingularDecouplingError",
    "SizeLimitError",
    "StateTrackingAssumptionError",
    "StructureVariesError",
    "UnsafeExpressionError",
    "ZeroMinorError",
]


class AdaptctlError(ValueError):
    """Bad input: a model, signal or option the library cannot work with."""


class InvalidValueError(AdaptctlError):
    """A numeric argument that is NaN/inf, complex, not a number, or outside its range."""


class ShapeError(AdaptctlError):
    """An array argument that is ragged, empty or of the wrong shape."""


class SizeLimitError(AdaptctlError):
    """A model larger than a documented limit, refused before anything large is allocated."""


class NonMinimumPhaseError(AdaptctlError):
    """A plant has transmission zeros that output-tracking MRAC would cancel."""


class ZeroMinorError(AdaptctlError):
    """A leading principal minor of ``K_p`` is zero, so its LDU/SDU decomposition does not exist."""


class SingularConfigurationError(AdaptctlError):
    """A robot pose where the loop-closure constraint or the mass matrix is singular."""


class CertificateError(AdaptctlError):
    """A certificate (Lyapunov, bounded-real lemma) cannot be computed or fails its check."""


class AlgebraicLoopError(AdaptctlError):
    """An interconnection has an algebraic loop the compiled evaluation cannot resolve."""


class UnsafeExpressionError(AdaptctlError):
    """A text expression contains a name, literal or operator outside the allowed grammar."""


class PlantFileError(AdaptctlError):
    """A plant file that cannot be read or does not describe a state-space plant."""


class DAEAssumptionError(AdaptctlError):
    """A structural assumption of a DAE fails (e.g. a hidden constraint depends on ``theta``)."""


class RankDropError(AdaptctlError):
    """A matrix that must have constant rank loses rank (generically or at a given point)."""


class SingularDecouplingError(RankDropError):
    """The decoupling matrix of the standardization (Algorithm 3, Assumption 1) is singular."""


class InfiniteCharacteristicNumber(AdaptctlError):
    """The derivatives of a function never involve the unknowns ``(u, z)`` (Algorithm 1)."""


class StructureVariesError(RankDropError):
    """A structural decision (rank, zero test, characteristic number) differs between samples."""


class IndexUndefinedError(DAEAssumptionError):
    """The algebraic variables of a DAE are not determined: its differential index is undefined."""


class NotStandardizableError(DAEAssumptionError):
    """A DAE cannot be brought to the lower-triangular form (Algorithm 3 and eq. (2-46))."""


class NonAffineError(DAEAssumptionError):
    """An expression that must be affine in the unknowns (inputs, parameters, ...) is not."""


class SampleEvaluationError(AdaptctlError):
    """An expression cannot be evaluated (non-finite value) at the points a rank test samples."""


class DesignAssumptionError(AdaptctlError):
    """A true plant violates a structural assumption of an adaptive design built from a nominal
    model (interactor degrees or structure, signs of ``d*_i``, dimensions, sampling time)."""


class StateTrackingAssumptionError(DesignAssumptionError):
    """A true plant violates a structural assumption of a state-tracking design (matching
    condition, ``L_0``, signs of ``d*_i``)."""


class BatchError(AdaptctlError):
    """A batch that cannot run on one compiled model (unknown block, wrong parameter size)."""


class EngineError(AdaptctlError):
    """Unknown engine name."""


class KernelError(AdaptctlError):
    """A block's kernel is malformed (wrong parameter vector, missing function)."""


class GammaRangeError(AdaptctlError):
    """An attenuation level ``gamma`` outside its documented range
    (:data:`adaptctl.mrac.disturbance_decoupling.robot.GAMMA_RANGE`)."""


class SimulationDivergedError(RuntimeError):
    """A simulation left the finite numbers (NaN/inf) or its solver failed."""


class ReportError(AdaptctlError):
    """A report that cannot be written where asked, or a scenario name unusable as a folder."""


class _SampleTimeout(BaseException):
    """Raised in a Monte Carlo sample by its per-sample alarm; never leaves the sample.

    A :class:`BaseException`, so that an ``except Exception`` in the user's code does not
    swallow it (see :func:`adaptctl.analysis.simulation.monte_carlo`).
    """
