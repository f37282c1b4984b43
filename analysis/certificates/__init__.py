"""cvxpy certificates: Lyapunov matrices and H-infinity (L2-gain) bounds with their LMI witnesses.

Two certificates a design can carry:

* :func:`lyapunov_certificate` -- a matrix ``P = P' > 0`` with ``A'P + PA = -Q`` (continuous) or
  ``A'PA - P = -Q`` (discrete), found as a cvxpy feasibility problem and cross-checked against
  :func:`control.lyap` / :func:`control.dlyap`.  This is the ``P`` of the state-tracking MRAC
  Lyapunov functions, ``P A_m + A_m' P = -Q`` in Tao & Burkholder (2011), eq. (102) and the
  adaptive laws after it.
* :func:`hinf_bound` -- the bounded-real lemma LMI (see the function) in cvxpy, minimising the
  bound ``gamma`` and returning a witness ``P`` whose strict LMI is verified in floating point.

Both refuse unstable matrices and any solver status other than optimal, raising
:class:`CertificateError` (a :class:`ValueError`) whose message names the condition.
"""

from adaptctl.analysis.certificates._checks import check_stable
from adaptctl.analysis.certificates.hinf import HinfBound, brl_matrix, hinf_bound
from adaptctl.analysis.certificates.lyapunov import (
    LyapunovCertificate,
    lyapunov_certificate,
    lyapunov_residual,
)

__all__ = [
    "LyapunovCertificate",
    "lyapunov_certificate",
    "lyapunov_residual",
    "HinfBound",
    "hinf_bound",
    "brl_matrix",
    "check_stable",
]
