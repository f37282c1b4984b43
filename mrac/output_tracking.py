"""Gradient adaptive laws of the output-tracking designs (Tao & Burkholder (2011), eqs. (66)-(94)).

The engine behind :func:`adaptctl.mrac.ldu_adaptive_controller`,
:func:`adaptctl.mrac.sdu_adaptive_controller` and
the simple-case designs.  With the row parametrisation of :mod:`adaptctl.mrac.structure` the
tracking-error identity is ``xi_m(D)[e] = K_p rho``, ``rho_i = Theta~_i^T omega_i + (U d_N)_i``.

LDU estimator (``K_p = L D* U``, eqs. (75)-(93))
    Write ``L^-1 = I + Theta_L`` (strictly lower, row ``i`` = ``theta_L,i^T``).  Row ``i`` of
    ``L^-1 xi_m[e] = D* rho`` filtered by ``h_i = 1/f_i`` gives
    ``ebar_i + theta*_L,i^T etabar_i = d*_i h_i[rho_i]`` with ``ebar_i = h_i[(xi_m[e])_i]`` and
    ``etabar_i = h_i[(xi_m[e])_(1..i-1)]``.  With ``zeta_i = h_i[omega_i]`` and the swapping signal
    ``chi_i = Theta_i^T zeta_i - h_i[Theta_i^T omega_i]``, ``h_i[Theta~_i^T omega_i] =
    Theta~_i^T zeta_i - chi_i``, so the estimation error
    ``eps_i = ebar_i + theta_L,i^T etabar_i + d_i chi_i`` satisfies

    ``eps_i = theta~_L,i^T etabar_i + d*_i Theta~_i^T zeta_i + d~_i chi_i + dbar_i``,

    ``dbar_i = d*_i h_i[(U d_N)_i]``.  Laws (continuous; discrete: the same increments)
    ``theta_L,i' = -Gamma_L eps_i etabar_i / m^2``, ``Theta_i' = -sign(d*_i) Gamma_i eps_i zeta_i /
    m^2``, ``d_i' = -gamma_i eps_i chi_i / m^2``, ``m^2 = 1 + sum zeta^T zeta + chi^2 + etabar^T
    etabar`` (or the weighted, per-row ``m_i^2`` of :mod:`adaptctl.mrac.normalisation`, which the
    discrete designs of :func:`adaptctl.mrac.design_mrac` use).  With ``d_N = 0`` the function
    ``V = 1/2 sum_i (theta~_L,i^T Gamma_L^-1 theta~_L,i + |d*_i| Theta~_i^T Gamma_i^-1 Theta~_i +
    d~_i^2 / gamma_i)`` has ``V' = -sum eps_i^2 / m^2`` (discrete: ``V(t+1) - V(t) <= -(1 - g/2)
    sum eps_i^2 / m^2`` when every gain times its bound is ``g < 2``).  Discrete time may
    replace the diagonal ``Gamma_i`` by a learned gain matrix ``G_i`` (normalised least
    squares, :mod:`adaptctl.mrac.least_squares`), which the discrete LDU design uses.

SDU estimator (``K_p = S D_s U_s``, eq. (94))
    ``S`` mixes the rows, so one common filter ``h = 1/f`` (degree = the largest row degree of
    ``xi_m``) is used.  ``S^-1 h[xi_m[e]] = D_s (Theta~^T zeta - chi)`` row-wise, and with an
    estimate ``P`` of the symmetric ``S^-1`` the estimation error ``eps = P ebar + D_s chi``
    satisfies ``eps = P~ ebar + D_s Theta~^T zeta + dbar``.  Laws
    ``Theta_i' = -s_i Gamma_i eps_i zeta_i / m^2`` (``s_i = sign(d*_i) gamma_i`` known) and
    ``P' = -Gamma_P sym(eps ebar^T) / m^2`` with ``m^2 = 1 + zeta^T zeta + chi^T chi + ebar^T
    ebar``; ``V = 1/2 (sum Theta~_i^T Gamma_i^-1 Theta~_i +
    tr(P~ P~) / Gamma_P)`` gives ``V' = -eps^T eps / m^2`` (``P`` and ``S^-1`` symmetric).  The
    symmetry of ``S`` is what the SDU form buys: ``D_s`` needs only the signs of ``d*_i``, and no
    ``d_i`` is estimated.  Freezing ``P`` at a known ``K_p^-1`` with ``D_s = I`` gives the
    known-plant
    design (c).

Everything is a pure function of ``(t, x, u, params)``: estimates and filter states are states of
the returned ``control.NonlinearIOSystem``.  NaN for NaN: a non-finite estimate or signal (a
diverging loop) makes NaN or +-inf exactly the values with a term in it; the linear maps of the
evaluation plan, dense matrix products at a finite point, are then evaluated over their nonzero
coefficients (:func:`adaptctl.mrac._output_tracking_plan.structural_dot`), as the compiled kernel
(:mod:`adaptctl.mrac.kernels`) evaluates them always.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from adaptctl.analysis import Interactor
from adaptctl.analysis.errors import InvalidValueError
from adaptctl.analysis.simulation import AdaptiveIOSystem
from adaptctl.analysis.simulation.kernels import attach_kernel, lazy_kernel
from adaptctl.analysis.validation import checked_scalar
from adaptctl.mrac._output_tracking_plan import (
    EvaluationPlan,
    all_finite,
    checked_point,
    row_gains,
    structural_dot,
)
from adaptctl.mrac.filters import default_filters, monic_stable
from adaptctl.mrac.least_squares import LeastSquares, information_update, metric_projection
from adaptctl.mrac.normalisation import Normalisation, eta_size
from adaptctl.mrac.parameters import LDUParameters, SDUParameters
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.structure import RowStructure

__all__ = ["OutputTrackingLaw", "make_controller"]


class OutputTrackingLaw:
    """Pure update/output functions of an output-tracking adaptive controller.

    Built by the design functions; see the module docstring for the mathematics.  All linear
    signal flow (filters, regressors) is precomputed as matrices (the evaluation plan
    ``plan``), so one evaluation costs a few small matrix products.

    Parameters
    ----------
    interactor_matrix : analysis.Interactor
        Modified left interactor ``xi_m``; its ``dt`` selects continuous or discrete time.
    structure : RowStructure
        Row parametrisation of controller (66).
    estimator : {"ldu", "sdu"}
        The LDU estimator (eqs. (75)-(93)) or the SDU estimator (eq. (94)).
    signs : ndarray, shape (M,)
        ``sign(d*_i)``.
    filters : list of polynomials or None
        LDU: one ``f_i`` per row; SDU: one common ``f`` (a list of one).  Default
        :func:`adaptctl.mrac.filters.default_filters`.
    gamma_theta, gamma_L, gamma_d, gamma_P : float or per-row sequences
        Adaptation gains ``Gamma_i``, ``Gamma_L``, ``gamma_i``, ``Gamma_P`` (0 freezes).
    theta_bounds, d_bounds : ParameterBox
        Projection boxes of ``Theta`` and (LDU) ``d``.
    Ds : ndarray or None
        SDU: the known ``D_s`` diagonal; None for LDU.
    P_bounds : (lower, upper), optional
        SDU: bounds on the eigenvalues of the symmetric estimate ``P`` of ``S^-1``; the ``P``
        law is projected onto ``lower <= lambda(P) <= upper`` (continuous time: the
        components of ``P'`` that push an eigenvalue at a bound outwards, in the eigenbasis of
        ``P``, are removed; discrete time: the eigenvalues of the updated ``P`` are clipped),
        the analogue for ``P`` of the box projection (91).  ``lower > 0`` keeps ``P`` away from
        the invariant set ``P = 0`` of the unprojected law.
    normalisation : Normalisation, optional
        Weights, constants and form (common or per row) of ``m^2``
        (:mod:`adaptctl.mrac.normalisation`); default the paper's eq. (88).
    least_squares : LeastSquares, optional
        Discrete-time LDU with a per-row normalisation: the rows of ``Theta`` adapt by the
        normalised least-squares law of :mod:`adaptctl.mrac.least_squares` (gain matrices ``G_i``
        with ``G_i(0) = diag(Gamma_i)``); the normalisation's ``zeta`` weights must then be 0 (the
        ``G_i`` metric takes their place).
    """

    def __init__(
        self, interactor_matrix: Interactor, structure: RowStructure, *, estimator: str,
        signs: np.ndarray, filters: Sequence[Sequence[float]] | None, gamma_theta, gamma_L,
        gamma_d, gamma_P, theta_bounds: ParameterBox, d_bounds: ParameterBox,
        Ds: np.ndarray | None, P_bounds: tuple[float, float] | None = None,
        normalisation: Normalisation | None = None,
        least_squares: LeastSquares | None = None,
    ) -> None:
        xi = interactor_matrix
        if xi.M != structure.M:
            raise ValueError(f"interactor has {xi.M} rows but the structure has "
                             f"{structure.M} channels")
        self.s = structure
        M = self.M = structure.M
        dt = self.dt = xi.dt if xi.dt else None
        self.discrete = bool(dt)
        self.estimator = estimator
        self.signs = np.asarray(signs, dtype=float)
        row_degrees = list(xi.degrees)
        diagonals = [xi.diagonal_polynomial(i) for i in range(M)]
        if estimator == "ldu":
            fl = filters if filters is not None else default_filters(row_degrees, diagonals, dt)
            if len(fl) != M:
                raise ValueError(f"filters needs one polynomial per row ({M}), got {len(fl)}")
            self.f = [monic_stable(fi, dt, f"filters[{i}]") for i, fi in enumerate(fl)]
            for i, f in enumerate(self.f):
                need = max(row_degrees[: i + 1])
                if f.size - 1 < need:
                    raise ValueError(
                        f"filters[{i}] has degree {f.size - 1}; it must be at least {need}, the "
                        f"largest row degree of xi_m in rows 1..{i + 1}"
                    )
        elif estimator == "sdu":
            need = max(row_degrees)
            if filters is None:
                f = default_filters([need], [diagonals[int(np.argmax(row_degrees))]], dt)[0]
            else:
                f = filters[0]
            f = monic_stable(f, dt, "common_filter")
            if f.size - 1 < need:
                raise ValueError(f"common_filter degree {f.size - 1} < largest row degree {need}")
            self.f = [f] * M
        else:
            raise ValueError(f"estimator must be 'ldu' or 'sdu', got {estimator!r}")
        # ---- gains and projection
        self.gT = row_gains(gamma_theta, structure.sizes, "gamma_theta")
        self.gT_cat = np.concatenate(self.gT)
        gd = row_gains(gamma_d, [1] * M, "gamma_d")
        self.gd = np.array([g[0] for g in gd])
        self.gL = checked_scalar(gamma_L, "gamma_L", nonnegative=True)
        self.gP = checked_scalar(gamma_P, "gamma_P", nonnegative=True)
        self.tbox = theta_bounds
        self.dbox = d_bounds
        self.Ds = None if Ds is None else np.asarray(Ds, dtype=float)
        self.P_bounds = None if P_bounds is None else (float(P_bounds[0]), float(P_bounds[1]))
        # ---- the evaluation plan and the sizes of the state
        n_eta = eta_size(M, estimator)
        nz = (Normalisation.paper(M, structure.total, n_eta) if normalisation is None
              else normalisation)
        self.normalisation = nz.checked(M, structure.total, n_eta, estimator)
        self.ls = None if least_squares is None else self._checked_ls(least_squares)
        p = self.plan = EvaluationPlan(xi, structure, self.f, estimator, theta_bounds, d_bounds,
                                       zeta_weights=self.normalisation.zeta,
                                       least_squares=self.ls is not None)
        self.n_theta, self.n_est, self.nL, self.nstates = p.n_theta, p.n_est, p.nL, p.nstates
        self.state_names, self.inputs, self.outputs = p.state_names, p.inputs, p.outputs
        row_gain = self.signs if estimator == "ldu" else self.Ds
        self.law_gain = row_gain[p.row_of] * self.gT_cat
        # ---- the gains as the per-call code uses them
        self._neg_law_gain = -self.law_gain
        self._neg_gd = (-self.gd).tolist()
        self._neg_gL = -self.gL
        self._neg_half_gP = -self.gP * 0.5
        self._Ds = None if self.Ds is None else self.Ds.tolist()
        nz = self.normalisation
        self._per_row = nz.per_row
        self._m2_const = nz.constant.tolist() if nz.per_row else float(nz.constant[0])
        self._m2_chi = nz.chi.tolist()
        self._m2_eta = list(zip(range(p.v_m2.start, p.v_m2.stop), p.m2_row_of.tolist(),
                                nz.eta.tolist(), strict=True))
        # least squares: (i, slice of Theta_i, G_i's slice of the estimates, shape of G_i)
        self._ls_rows = [(i, slice(o, o + q), slice(g, g + q * q), (q, q)) for i, (o, q, g) in
                         enumerate(zip(structure.offsets, structure.sizes, p.G_rows.tolist(),
                                       strict=True))] if self.ls is not None else []

    def _checked_ls(self, ls: LeastSquares) -> LeastSquares:
        if not (self.discrete and self.estimator == "ldu" and self.normalisation.per_row):
            raise InvalidValueError("least-squares adaptation needs a discrete-time LDU law "
                                    "with a per-row normalisation")
        if np.any(self.normalisation.zeta != 0):
            raise InvalidValueError("with least-squares adaptation the normalisation's zeta "
                                    "weights must be 0 (the G_i metric takes their place)")
        return ls.checked(self.M)

    def initial_gains(self) -> np.ndarray:
        """Least squares: ``[G_1(0), ..., G_M(0)]`` row-major (``diag(Gamma_i)``), then
        ``tau_i(0) = 0`` -- the initial values of the estimates after ``theta_L``."""
        return np.concatenate([np.diag(g).ravel() for g in self.gT] + [np.zeros(self.M)])


    # -- signal computation ----------------------------------------------------------------
    def regressor(self, theta: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Concatenated regressor ``[omega_1, ..., omega_M]`` and ``u_d`` (eq. (66))."""
        plan = self.plan
        ux, ur = u[plan.in_x], u[plan.in_r]
        base = plan.Wx @ ux + plan.Wr @ ur
        if self.s.inverse:
            uo, ua = u[plan.in_o], u[plan.in_a]
            w = base + plan.Wo @ uo + plan.Wa @ ua
            ud = plan.SegU @ (theta * w)
            if not all_finite(ud.tolist()):             # NaN for NaN (module docstring)
                w = (structural_dot(plan.Wx, ux) + structural_dot(plan.Wr, ur)
                     + structural_dot(plan.Wo, uo) + structural_dot(plan.Wa, ua))
                ud = structural_dot(plan.SegU, theta * w)
            return w, ud
        ud = np.zeros(self.M)
        A = plan.SegU * theta
        b = A @ base
        if not all_finite(b.tolist()):                  # NaN for NaN: x or r not finite
            base = structural_dot(plan.Wx, ux) + structural_dot(plan.Wr, ur)
            b = A @ base
        C = A @ plan.Wu  # strictly upper triangular: ud = b + C ud
        for i in range(self.M - 1, -1, -1):
            ud[i] = b[i] + C[i, i + 1:] @ ud[i + 1:]
        return base + plan.Wu @ ud, ud

    def _estimation_error(self, vals: list, est: list) -> list:
        """Estimation error ``eps`` (LDU: eq. (83); SDU: ``eps = P ebar + D_s chi``, eq. (94)).

        ``vals`` are the filter outputs (``plan.vals_layout``) and ``est`` lists all estimates
        in ``plan.est_layout``: ``[Theta, d, theta_L]`` (LDU) or ``[Theta, P]`` with ``P``
        row-major (SDU).
        """
        plan = self.plan
        chi = vals[plan.v_chi]
        eps = []
        if self.estimator == "ldu":
            for i, di, terms in plan.eta_terms:
                corr = 0.0
                for k, kl in terms:
                    corr += est[kl] * vals[k]
                eps.append(vals[i] + corr + est[di] * chi[i])
        else:
            M = self.M
            for i, p0 in enumerate(plan.P_rows):
                acc = 0.0
                for j in range(M):
                    acc += est[p0 + j] * vals[j]        # P[i, j] ebar_j
                eps.append(acc + self._Ds[i] * chi[i])
        return eps

    def _core(self, x: np.ndarray, u: np.ndarray, out: np.ndarray):
        """Shared evaluation of :meth:`updfcn` and :meth:`signals`.

        Fills ``out[n_est:]`` with the filter dynamics followed by ``vals = [ebar, etabar, chi,
        zz]`` (the filtered signals (81)-(82)) and returns ``(work, est, estl, ud, vals, chi,
        eps, m2)``: the work vector (``plan.work_layout``; ``omega`` up to the signs
        ``plan.wsign`` with an inverse), the estimates in use (``Theta`` clipped to its box;
        also as a list), ``u_d`` without an inverse (else None) and the per-row signals as
        floats, with the normalisation ``m2 = m^2`` of eq. (88), and with least squares the
        products ``G_i zeta_i`` (else an empty list).
        """
        plan = self.plan
        nt = self.n_theta
        # the estimate is the box projection of the integrator state: integration error at a
        # face (one solver step of overshoot) never lets a used estimate leave its bounds
        ext = np.minimum(np.maximum(x[plan.upd_idx], plan.upd_lo), plan.upd_hi)
        est = ext[2 * nt:]                          # ext = [zeta, Theta, Theta] + est[nt:]
        work = np.concatenate((x, u))[plan.widx]
        ud = None
        if not self.s.inverse:
            work[plan.w_omega], ud = self.regressor(est[:nt], u)
        factors = ext[:3 * nt] * work[plan.w_factors]
        np.dot(plan.Z_upd, factors, out=work[plan.sums])
        np.dot(plan.BG, work[plan.w_tail], out=out[self.n_est:])
        vals = out[self.nstates:].tolist()
        if not all_finite(vals):        # NaN for NaN: a non-finite operand of either product
            work[plan.sums] = structural_dot(plan.Z_upd, factors)
            out[self.n_est:] = structural_dot(plan.BG, work[plan.w_tail])
            vals = out[self.nstates:].tolist()
        estl = est.tolist()
        eps = self._estimation_error(vals, estl)
        chi = vals[plan.v_chi]
        m2 = self._m2(vals, chi)
        gz = []                                 # least squares: G_i zeta_i, row by row
        if self.ls is not None:
            zeta = work[plan.w_zeta]
            for (i, sl, gs, shape), w in zip(self._ls_rows, self.ls.weight.tolist(),
                                             strict=True):
                G = est[gs].reshape(shape)
                gz.append(G @ zeta[sl])
                m2[i] += w * float(zeta[sl] @ G @ zeta[sl])
        return work, est, estl, ud, vals, chi, eps, m2, gz

    def _m2(self, vals: list, chi: list) -> float | list:
        """The normalisation (eq. (88); :mod:`adaptctl.mrac.normalisation`): one float (common form)
        or one per row."""
        s = vals[self.plan.v_zz]
        for i, (c, w) in enumerate(zip(chi, self._m2_chi, strict=True)):
            s[i] += w * c * c
        for k, i, w in self._m2_eta:
            s[i] += w * vals[k] * vals[k]
        if self._per_row:
            return [c + si for c, si in zip(self._m2_const, s, strict=True)]
        total = self._m2_const
        for si in s:
            total += si
        return total

    def signals(self, x: np.ndarray, u: np.ndarray) -> dict:
        """Every internal signal of the estimator at state ``x`` and input ``u``.

        ``m2`` is a float for the common normalisation, an array of one ``m_i^2`` per row for
        the per-row one (:mod:`adaptctl.mrac.normalisation`).
        """
        plan = self.plan
        x, u = checked_point(x, u, self.nstates, plan.nin)
        nt = self.n_theta
        work, est, _, ud, vals, chi, eps, m2, _ = self._core(x, u, np.empty(plan.nbuf))
        theta = est[:nt]
        zeta, w = work[plan.w_zeta], work[plan.w_omega]
        if self.s.inverse:
            w = plan.wsign * w
        if ud is None:
            ud = plan.SegU @ (theta * w)
            if not all_finite(ud.tolist()):
                ud = structural_dot(plan.SegU, theta * w)
        sig = dict(theta=theta, omega=w, ud=ud, e=u[plan.in_e],
                   ebar=np.array(vals[plan.vals_layout["ebar"]]), zeta=zeta, chi=np.array(chi))
        if self.estimator == "ldu":
            sig.update(d=est[plan.est_layout["d"]], thetaL=est[plan.est_layout["thetaL"]],
                       etabar=np.array(vals[plan.vals_layout["etabar"]]))
        else:
            sig.update(P=est[plan.est_layout["P"]].reshape(self.M, self.M))
        sig.update(eps=np.array(eps), m2=np.array(m2) if self._per_row else m2)
        return sig

    def updfcn(self, t, x, u, params=None):
        """State derivative (continuous) or next state (discrete): the adaptive laws.

        LDU: ``theta_L,i`` (eq. (85)), ``Theta_i`` (eq. (86)), ``d_i`` (eq. (87)), normalised
        by ``m^2`` (eq. (88)), with the box projection (eq. (91)); SDU: the ``Theta_i`` and
        ``P`` laws of the module docstring (eq. (94)).  Then the filter dynamics.
        """
        plan = self.plan
        x, u = checked_point(x, u, self.nstates, plan.nin)
        nt, ne = self.n_theta, self.n_est
        # the filter outputs vals land after the state derivative; ``out`` is the derivative
        buf = np.empty(plan.nbuf)
        work, est, estl, _, vals, chi, eps, m2, gz = self._core(x, u, buf)
        zeta = work[plan.w_zeta]
        out = buf[:self.nstates]
        mr = m2 if self._per_row else [m2] * self.M       # m^2 of each row
        if self.ls is None:
            dtheta = self._neg_law_gain * np.array(eps)[plan.row_of]
            dtheta *= zeta
            np.divide(dtheta, np.array(mr)[plan.row_of] if self._per_row else m2,
                      out=out[:nt])
        else:                                   # Theta_i increment -s_i G_i zeta_i eps_i / m_i^2
            for i, sl, _, _ in self._ls_rows:
                out[sl] = (-self.signs[i] * eps[i] / mr[i]) * gz[i]
        j = nt                                  # the d, theta_L (LDU) or P (SDU) laws follow
        if self.estimator == "ldu":
            for g, e, c, mi in zip(self._neg_gd, eps, chi, mr, strict=True):
                out[j] = g * e * c / mi
                j += 1
            g = self._neg_gL
            for i, k in plan.thetaL_terms:
                out[j] = g * eps[i] * vals[k] / mr[i]
                j += 1
            out[j:ne] = 0.0                     # least squares: G, tau follow below
        else:
            g = self._neg_half_gP
            M = self.M
            for i in range(M):
                for k in range(M):
                    out[j] = g * (eps[i] * vals[k] + eps[k] * vals[i]) / m2
                    j += 1
        k = plan.nproj
        if self.discrete:
            out[:ne] += est
            k0 = 0 if self.ls is None else nt       # least squares: Theta in the G^-1 metric
            out[k0:k] = np.minimum(np.maximum(out[k0:k], plan.proj_lo[k0:]), plan.proj_hi[k0:])
            if self.ls is not None:
                self._least_squares_step(est, zeta, mr, out)
            if self.P_bounds is not None:
                out[nt:ne] = self._project_P(out[nt:ne])
            return out
        if self.P_bounds is not None:
            out[nt:ne] = self._project_P_rate(est[nt:ne], out[nt:ne])
        # box projection (mrac.projection.box_projection) of the Theta and d laws, eq. (91)
        outl = out[:k].tolist()
        for j, lo, hi in plan.faces:
            p, g = estl[j], outl[j]
            if (p <= lo and g < 0.0) or (p >= hi and g > 0.0):
                out[j] = 0.0
        return out

    def _least_squares_step(self, est: np.ndarray, zeta: np.ndarray, m2: list,
                            out: np.ndarray) -> None:
        """Least squares (:mod:`adaptctl.mrac.least_squares`): project each row of ``Theta`` in the
        ``G_i^-1`` metric, then ``G_i(t+1)`` and ``tau_i(t+1)``, into ``out``."""
        plan, ls = self.plan, self.ls
        t0 = plan.est_layout["tau"].start
        for i, sl, gs, shape in self._ls_rows:
            G = est[gs].reshape(shape)
            metric_projection(out[sl], G, plan.proj_lo[sl], plan.proj_hi[sl], out[sl])
            out[t0 + i] = information_update(G, zeta[sl], self.gT[i], float(ls.rate[i]),
                                             m2[i], float(est[t0 + i]), ls.cap,
                                             out[gs].reshape(shape))

    def _project_P(self, P: np.ndarray) -> np.ndarray:
        """Nearest (Frobenius) symmetric matrix with eigenvalues in ``P_bounds``."""
        M = self.M
        Pm = P.reshape(M, M)
        w, V = np.linalg.eigh(0.5 * (Pm + Pm.T))
        w = np.clip(w, *self.P_bounds)
        return ((V * w) @ V.T).ravel()

    def _project_P_rate(self, P: np.ndarray, dP: np.ndarray) -> np.ndarray:
        """``P'`` with the outward components at an eigenvalue bound removed."""
        M = self.M
        Pm = P.reshape(M, M)
        w, V = np.linalg.eigh(0.5 * (Pm + Pm.T))
        lo, hi = self.P_bounds
        if np.all((w > lo) & (w < hi)):
            return dP
        Dm = V.T @ dP.reshape(M, M) @ V
        changed = False
        for k in range(M):
            if (w[k] <= lo and Dm[k, k] < 0.0) or (w[k] >= hi and Dm[k, k] > 0.0):
                Dm[k, k] = 0.0
                changed = True
        return (V @ Dm @ V.T).ravel() if changed else dP

    def outfcn(self, t, x, u, params=None):
        """Outputs ``ud`` (controller (66)), ``thetaN`` (with an inverse) and ``eps``."""
        plan = self.plan
        x, u = checked_point(x, u, self.nstates, plan.nin)
        M, nt = self.M, self.n_theta
        ext = np.minimum(np.maximum(x[plan.est_idx], plan.est_lo), plan.est_hi)
        est = ext[nt:]                              # ext = [Theta, Theta] + est[nt:]
        if self.s.inverse:
            buf = np.concatenate((x, u, plan.product_room))
            np.multiply(ext[:2 * nt], buf[plan.gidx], out=buf[plan.o_products])
            res = np.dot(plan.ZG_out, buf).tolist()
            if not all_finite(res):                 # NaN for NaN (module docstring)
                res = structural_dot(plan.ZG_out, buf).tolist()
            ud, vals = res[:M], res[M:]
        else:
            xu = np.concatenate((x, u))
            ud = self.regressor(est[:nt], u)[1].tolist()
            vals = np.dot(plan.Gv, xu).tolist()    # [ebar, etabar, -x_c0]
            if not all_finite(vals):
                vals = structural_dot(plan.Gv, xu).tolist()
            tz = est[:nt] * xu[plan.zeta_idx]
            sz = (plan.Seg @ tz).tolist()
            if not all_finite(sz):
                sz = structural_dot(plan.Seg, tz).tolist()
            vals[plan.v_chi] = [c + s for c, s in zip(vals[plan.v_chi], sz, strict=True)]
        eps = self._estimation_error(vals, est.tolist())
        if self.s.inverse:
            return np.array(ud + est[plan.tn_idx].tolist() + eps)
        return np.array(ud + eps)

    def lyapunov(self, xs: np.ndarray, true: LDUParameters | SDUParameters) -> np.ndarray:
        """The Lyapunov function along controller states ``xs`` (LDU: eq. (90); SDU: its
        analogue in the module docstring).

        ``xs`` has shape ``(nstates, N)``; ``true`` holds the true parameters: ``Theta``, ``d``
        and ``thetaL`` (LDU) or ``P`` (SDU).  Parameters with zero gain (frozen) do not enter
        ``V``.  With least squares the ``Theta`` part is taken in the metric ``G_i(t)^-1`` of
        the states (:mod:`adaptctl.mrac.least_squares`).
        """
        plan = self.plan
        M = self.M
        xs = np.asarray(xs, dtype=float)
        if xs.ndim == 1:
            xs = xs[:, None]
        tt = xs[:self.n_theta] - np.concatenate(true.Theta)[:, None]
        inv = np.where(self.gT_cat > 0, 1.0 / np.where(self.gT_cat > 0, self.gT_cat, 1.0), 0.0)
        if self.estimator == "ldu":
            weight = np.abs(np.asarray(true.d, dtype=float))[plan.row_of] * inv
        else:
            weight = inv
        if self.ls is None:
            V = 0.5 * np.sum(weight[:, None] * tt**2, axis=0)
        else:                                   # Theta~_i^T G_i^-1 Theta~_i on adapting entries
            V = np.zeros(xs.shape[1])
            for i, sl, gs, shape in self._ls_rows:
                on = np.flatnonzero(self.gT[i] > 0)
                for t in range(xs.shape[1]):
                    G = xs[gs, t].reshape(shape)[np.ix_(on, on)]
                    v = tt[sl][on, t]
                    V[t] += 0.5 * abs(float(true.d[i])) * float(v @ np.linalg.solve(G, v))
        if self.estimator == "ldu":
            dd = xs[self.n_theta:self.n_theta + M] - np.asarray(true.d, float)[:, None]
            gi = np.where(self.gd > 0, 1.0 / np.where(self.gd > 0, self.gd, 1.0), 0.0)
            V += 0.5 * np.sum(gi[:, None] * dd**2, axis=0)
            if self.nL and self.gL > 0:
                tl = (xs[plan.est_layout["thetaL"]]
                      - np.concatenate(true.thetaL)[:, None])
                V += 0.5 * np.sum(tl**2, axis=0) / self.gL
        elif self.gP > 0:
            Pt = xs[self.n_theta:self.n_est] - np.asarray(true.P, float).ravel()[:, None]
            V += 0.5 * np.sum(Pt**2, axis=0) / self.gP
        return V


def make_controller(law: OutputTrackingLaw, x0: np.ndarray, name: str) -> AdaptiveIOSystem:
    """Wrap a law as an :class:`~adaptctl.analysis.simulation.AdaptiveIOSystem`, signals named."""
    sys = AdaptiveIOSystem(
        law.updfcn, law.outfcn, x0=x0, law=law, inputs=law.inputs, outputs=law.outputs,
        states=law.state_names, dt=law.dt if law.discrete else 0, name=name,
    )
    return attach_kernel(sys, lazy_kernel("adaptctl.mrac.kernels", "output_tracking_kernel", law))
