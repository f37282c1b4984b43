"""Gradient adaptive laws of the output-tracking designs (Tao & Burkholder (2011), eqs. (66)-(94)).

The engine behind :func:`mrac.ldu_adaptive_controller`, :func:`mrac.sdu_adaptive_controller` and
the simple-case designs.  With the row parametrisation of :mod:`mrac.structure` the tracking-error
identity is ``xi_m(D)[e] = K_p rho``, ``rho_i = Theta~_i^T omega_i + (U d_N)_i``.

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
    etabar``.  With ``d_N = 0`` the function
    ``V = 1/2 sum_i (theta~_L,i^T Gamma_L^-1 theta~_L,i + |d*_i| Theta~_i^T Gamma_i^-1 Theta~_i +
    d~_i^2 / gamma_i)`` has ``V' = -sum eps_i^2 / m^2`` (discrete: ``V(t+1) - V(t) <= -(2 - g)
    sum eps_i^2 / m^2`` when every gain times its bound is ``g < 2``).

SDU estimator (``K_p = S D_s U_s``, eq. (94))
    ``S`` mixes the rows, so one common filter ``h = 1/f`` (degree = the largest row degree of
    ``xi_m``) is used.  ``S^-1 h[xi_m[e]] = D_s (Theta~^T zeta - chi)`` row-wise, and with an
    estimate ``P`` of the symmetric ``S^-1`` the estimation error ``eps = P ebar + D_s chi``
    satisfies ``eps = P~ ebar + D_s Theta~^T zeta + dbar``.  Laws
    ``Theta_i' = -s_i Gamma_i eps_i zeta_i / m^2`` (``s_i = sign(d*_i) gamma_i`` known) and
    ``P' = -Gamma_P sym(eps ebar^T) / m^2``; ``V = 1/2 (sum Theta~_i^T Gamma_i^-1 Theta~_i +
    tr(P~ P~) / Gamma_P)`` gives ``V' = -eps^T eps / m^2`` (``P`` and ``S^-1`` symmetric).  The
    symmetry of ``S`` is what the SDU form buys: ``D_s`` needs only the signs of ``d*_i``, and no
    ``d_i`` is estimated.  Freezing ``P`` at a known ``K_p^-1`` with ``D_s = I`` gives the
    known-plant
    design (c).

Everything is a pure function of ``(t, x, u, params)``: estimates and filter states are states of
the returned ``control.NonlinearIOSystem``.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from mrac.filters import default_filters, monic_stable, proper_filter_output
from mrac.projection import ParameterBox
from mrac.structure import RowStructure

__all__ = ["OutputTrackingLaw", "make_controller"]


def _gains(value, sizes: list[int], name: str, allow_zero: bool = True) -> list[np.ndarray]:
    """Per-row diagonal gains from a float, M floats or M arrays; >= 0 (0 freezes)."""
    M = len(sizes)
    if isinstance(value, int | float | np.floating | np.integer):
        vals = [np.full(q, float(value)) for q in sizes]
    else:
        value = list(value)
        if len(value) != M:
            raise ValueError(f"{name} needs one entry per row ({M}), got {len(value)}")
        vals = []
        for q, v in zip(sizes, value, strict=True):
            v = np.asarray(v, dtype=float)
            vals.append(np.full(q, float(v)) if v.ndim == 0 else v.reshape(-1))
            if vals[-1].size != q:
                raise ValueError(f"{name}: row gain must have {q} entries, got {vals[-1].size}")
    for g in vals:
        if not np.all(np.isfinite(g)) or np.any(g < 0) or (not allow_zero and np.any(g == 0)):
            raise ValueError(f"{name} must be finite and >= 0 (0 freezes), got {g.tolist()}")
    return vals


class OutputTrackingLaw:
    """Pure update/output functions of an output-tracking adaptive controller.

    Built by the design functions; see the module docstring for the mathematics.  All linear
    signal flow (filters, regressors) is precomputed as matrices, so one evaluation costs a few
    small matrix products.
    """

    def __init__(
        self, structure: RowStructure, xi: np.ndarray, row_degrees: list[int],
        diagonals: list[np.ndarray], *, estimator: str, signs: np.ndarray, dt,
        filters: Sequence[Sequence[float]] | None, gamma_theta, gamma_L, gamma_d, gamma_P,
        theta_bounds: ParameterBox, d_bounds: ParameterBox, Ds: np.ndarray | None,
    ) -> None:
        self.s = structure
        M = self.M = structure.M
        self.dt = dt
        self.discrete = bool(dt)
        self.estimator = estimator
        self.signs = np.asarray(signs, dtype=float)
        sizes = structure.sizes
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
            e_rows = [i + 1 for i in range(M)]
        elif estimator == "sdu":
            need = max(row_degrees)
            if filters is None:
                f = default_filters([need], [diagonals[int(np.argmax(row_degrees))]], dt)[0]
            else:
                f = filters[0]
            f = monic_stable(f, dt, "filter")
            if f.size - 1 < need:
                raise ValueError(f"filter degree {f.size - 1} < largest row degree {need}")
            self.f = [f] * M
            e_rows = [M] * M
        else:
            raise ValueError(f"estimator must be 'ldu' or 'sdu', got {estimator!r}")
        self.nf = [f.size - 1 for f in self.f]
        # ---- state layout
        self.n_theta = structure.total
        names: list[str] = [f"Theta[{k}]" for k in range(self.n_theta)]
        if estimator == "ldu":
            names += [f"d[{i}]" for i in range(M)]
            self.nL = M * (M - 1) // 2
            names += [f"thetaL[{k}]" for k in range(self.nL)]
        else:
            self.nL = 0
            names += [f"P[{i},{j}]" for i in range(M) for j in range(M)]
        self.n_est = len(names)
        pos = self.n_est
        chains = []  # (start, n_i, f, kind, row, signal index)
        for i in range(M):
            n_i = self.nf[i]
            for m in range(e_rows[i]):
                chains.append((pos, n_i, self.f[i], "e", i, m))
                names += [f"fe{i}_{m}[{k}]" for k in range(n_i)]
                pos += n_i
            for k in range(sizes[i]):
                chains.append((pos, n_i, self.f[i], "z", i, structure.offsets[i] + k))
                names += [f"fz{i}_{k}[{j}]" for j in range(n_i)]
                pos += n_i
            chains.append((pos, n_i, self.f[i], "c", i, i))
            names += [f"fc{i}[{k}]" for k in range(n_i)]
            pos += n_i
        self.state_names = names
        self.nstates = pos
        nfil = pos - self.n_est
        self.fil = slice(self.n_est, pos)
        # ---- filter dynamics D[W] = Af W + Be e + Bz omega + Bc (Theta^T omega)_rows
        Af = np.zeros((nfil, nfil))
        Be = np.zeros((nfil, M))
        Bz = np.zeros((nfil, self.n_theta))
        Bc = np.zeros((nfil, M))
        self.zeta_idx = np.zeros(self.n_theta, dtype=int)
        self.c0_idx = np.zeros(M, dtype=int)
        e_chain_start = {}
        for start, n_i, f, kind, i, k in chains:
            a = start - self.n_est
            for j in range(n_i - 1):
                Af[a + j, a + j + 1] = 1.0
            Af[a + n_i - 1, a:a + n_i] = -f[:0:-1]
            target = {"e": Be, "z": Bz, "c": Bc}[kind]
            target[a + n_i - 1, k] = 1.0
            if kind == "z":
                self.zeta_idx[k] = start
            elif kind == "c":
                self.c0_idx[i] = start
            else:
                e_chain_start[(i, k)] = a
        self.Af, self.Be, self.Bz, self.Bc = Af, Be, Bz, Bc
        # ---- error-filter outputs: vals = Ge W + Te e, listing (row i, xi row k)
        pairs = [(i, k) for i in range(M) for k in (range(i + 1) if estimator == "ldu"
                                                       else [i])]
        Ge = np.zeros((len(pairs), nfil))
        Te = np.zeros((len(pairs), M))
        for q, (i, k) in enumerate(pairs):
            n_i, f = self.nf[i], self.f[i]
            for m in range(k + 1):
                pcoef = np.trim_zeros(np.asarray(xi[k, m], dtype=float), "f")
                if pcoef.size == 0:
                    continue
                a = e_chain_start[(i, m)]
                eye = np.eye(n_i)
                Ge[q, a:a + n_i] = [proper_filter_output(eye[j:j + 1], np.zeros(1), pcoef, f)[0]
                                    for j in range(n_i)]
                Te[q, m] = proper_filter_output(np.zeros((1, n_i)), np.ones(1), pcoef, f)[0]
        self.Ge, self.Te = Ge, Te
        self.ebar_rows = np.array([q for q, (i, k) in enumerate(pairs) if i == k])
        self.etabar_rows = np.array([q for q, (i, k) in enumerate(pairs) if k < i], dtype=int)
        self.etabar_row_of = np.array([i for (i, k) in pairs if k < i], dtype=int)
        # ---- regressor maps and segment sums
        self.Wo, self.Wa, self.Wx, self.Wr, self.Wu = structure.regressor_maps()
        self.Seg = structure.segment_matrix()
        self.SegU = structure.segment_matrix(skip_theta_n=True)
        self.row_of = structure.row_of
        self.tn_idx = structure.theta_n_index()
        # ---- gains and projection
        self.gT = _gains(gamma_theta, sizes, "gamma_theta")
        self.gT_cat = np.concatenate(self.gT)
        gd = _gains(gamma_d, [1] * M, "gamma_d")
        self.gd = np.array([g[0] for g in gd])
        self.gL = float(gamma_L)
        self.gP = float(gamma_P)
        if self.gL < 0 or self.gP < 0:
            raise ValueError(f"gamma_L and gamma_P must be >= 0, got {self.gL}, {self.gP}")
        self.tbox = theta_bounds
        self.dbox = d_bounds
        self.Ds = None if Ds is None else np.asarray(Ds, dtype=float)
        row_gain = self.signs if estimator == "ldu" else self.Ds
        self.law_gain = row_gain[self.row_of] * self.gT_cat
        # ---- input layout
        n, p = structure.n, structure.p
        self.inputs, self.outputs = structure.controller_signals("e", M, "eps")
        self._in_e = slice(0, M)
        self._in_x = slice(M, M + n)
        self._in_r = slice(M + n, 2 * M + n)
        self._in_o = slice(2 * M + n, 2 * M + n + M * p)
        self._in_a = slice(2 * M + n + M * p, 3 * M + n + M * p)
        self._setup_evaluation()

    def _setup_evaluation(self) -> None:
        """Index arrays and stacked matrices of the per-call evaluation.

        Everything linear in ``(x, u)`` costs one gather or one product per call:

        * the regressor ``omega`` (with an inverse every entry is one input times +-1: a gather,
          the signs carried by the matrices that use ``omega``), the filtered regressor ``zeta``,
          the filter states ``W`` and ``e`` are gathered from ``xu = [x, u]`` into the work
          vector ``[zeta, zeta, omega, zeta^T zeta, Seg (Theta zeta), Seg (Theta omega), W, e]``;
        * one product with ``[zeta, Theta, Theta] * [zeta, zeta, omega]`` gives ``zeta^T zeta``
          and the row sums;
        * one product with the work vector gives the filter dynamics ``Af W + Be e + Bz omega +
          Bc Seg (Theta omega)``, the filter outputs ``ebar``, ``etabar`` and the swapping signal
          ``chi = Seg (Theta zeta) - x_c0``;
        * :meth:`outfcn` appends ``[Theta, Theta] * [zeta, omega]`` to ``xu`` and takes
          ``u_d``, ``ebar``, ``etabar`` and ``chi`` from one product.

        The few per-row quantities (``eps``, ``m^2``, the ``d``, ``theta_L`` and ``P`` laws, the
        projection at the faces of the box) are evaluated on floats, with the arithmetic of the
        vectorised laws.
        """
        M, nt, nx = self.M, self.n_theta, self.nstates
        nin = len(self.inputs)
        ldu = self.estimator == "ldu"
        nfil = nx - self.n_est
        # the estimates in use, [Theta, Theta, d, theta_L] or [Theta, Theta, P]: Theta clipped to
        # its box (twice, for the products with [zeta, omega]), the others as they are
        free = np.full(self.n_est - nt, np.inf)
        self._est_idx = np.concatenate([np.arange(nt), np.arange(self.n_est)])
        self._est_lo = np.concatenate([self.tbox.lower, self.tbox.lower, -free])
        self._est_hi = np.concatenate([self.tbox.upper, self.tbox.upper, free])
        # the update's left factors [zeta, Theta, Theta] (zeta unclipped) then d, theta_L / P
        self._upd_idx = np.concatenate([self.zeta_idx, self._est_idx])
        self._upd_lo = np.concatenate([np.full(nt, -np.inf), self._est_lo])
        self._upd_hi = np.concatenate([np.full(nt, np.inf), self._est_hi])
        # projected estimates: Theta and (LDU) d, which come first
        self._nproj = nt + (M if ldu else 0)
        self._proj_lo = np.concatenate([self.tbox.lower] + ([self.dbox.lower] if ldu else []))
        self._proj_hi = np.concatenate([self.tbox.upper] + ([self.dbox.upper] if ldu else []))
        # projection: only entries with a finite bound can be at a face (of finite estimates)
        bounded = np.flatnonzero(np.isfinite(self._proj_lo) | np.isfinite(self._proj_hi))
        self._faces = list(zip(bounded.tolist(), self._proj_lo[bounded].tolist(),
                               self._proj_hi[bounded].tolist(), strict=True))
        # gather of [zeta, omega] from xu
        self._gidx = np.zeros(2 * nt, dtype=np.intp)
        self._gidx[:nt] = self.zeta_idx
        self._wsign = np.ones(nt)                  # omega = sign * gathered inputs
        if self.s.inverse:
            col, self._wsign = self.s.regressor_gather(n_error=M)
            self._gidx[nt:] = nx + col
        # [zeta zeta, Seg (Theta zeta), Seg (Theta omega)] from [zeta^2, Theta zeta, Theta omega]
        Z = np.zeros((1 + 2 * M, 3 * nt))
        Z[0, :nt] = 1.0
        Z[1:M + 1, nt:2 * nt] = self.Seg
        Z[M + 1:, 2 * nt:] = self.Seg * self._wsign
        self._Z_upd = Z
        # filter outputs [ebar, etabar, -x_c0] from xu (-x_c0 + Seg (Theta zeta) = chi)
        rows = np.concatenate([self.ebar_rows, self.etabar_rows]).astype(np.intp)
        self._n_eta = self.etabar_rows.size
        self._n_vals = rows.size + M
        Gv = np.zeros((rows.size + M, nx + nin))
        Gv[:rows.size, self.fil] = self.Ge[rows]
        Gv[:rows.size, nx + self._in_e.start:nx + self._in_e.stop] = self.Te[rows]
        Gv[rows.size + np.arange(M), self.c0_idx] = -1.0
        # outputs: [u_d, ebar, etabar, chi] from [xu, [Theta, Theta] * [zeta, omega]]
        self._ZG_out = np.zeros((M + Gv.shape[0], nx + nin + 2 * nt))
        self._ZG_out[:M, nx + nin + nt:] = self.SegU * self._wsign
        self._ZG_out[M:, :nx + nin] = Gv
        self._ZG_out[M + rows.size:, nx + nin:nx + nin + nt] = self.Seg
        self._products = np.zeros(2 * nt)       # placeholder appended to xu (copied, not used)
        self._Gv = Gv
        # the work vector [zeta, zeta, omega, zeta zeta, Seg (Theta zeta), Seg (Theta omega), W,
        # e]: one gather (zeta, omega with an inverse, W, e) from xu
        a = 3 * nt + 1 + 2 * M
        self._sums = slice(3 * nt, a)
        self._nwork = a + nfil + M
        self._widx = np.zeros(self._nwork, dtype=np.intp)  # the sums: overwritten
        self._widx[:nt] = self.zeta_idx
        self._widx[nt:3 * nt] = self._gidx         # without an inverse omega is overwritten
        self._widx[a:] = np.arange(self.n_est, nx + M)      # W, then e = u[:M]
        # from work[2 nt:]: filter dynamics, filter outputs [ebar, etabar, chi], zeta zeta
        Gw = np.zeros((Gv.shape[0] + 1, self._nwork - 2 * nt))
        Gw[:-1, a - 2 * nt:] = Gv[:, self.n_est:nx + M]
        Gw[rows.size + np.arange(M), nt + 1 + np.arange(M)] = 1.0     # + Seg (Theta zeta)
        Gw[-1, nt] = 1.0
        self._BG = np.vstack([np.hstack([self.Bz * self._wsign, np.zeros((nfil, 1 + M)),
                                         self.Bc, self.Af, self.Be]), Gw])
        # per-row float data: the entries of [ebar, etabar] and of the estimates in row i's eps
        self._eta_terms = [(i, nt + i, tuple((M + k, nt + M + k) for k in
                                             np.flatnonzero(self.etabar_row_of == i).tolist()))
                           for i in range(M)]
        self._neg_law_gain = -self.law_gain
        self._neg_gd = (-self.gd).tolist()
        self._neg_gL = -self.gL
        self._neg_half_gP = -self.gP * 0.5
        self._eta_row = self.etabar_row_of.tolist()
        self._Ds = None if self.Ds is None else self.Ds.tolist()

    # -- signal computation ----------------------------------------------------------------
    def regressor(self, theta: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Concatenated regressor ``[omega_1, ..., omega_M]`` and ``u_d`` (eq. (66))."""
        base = self.Wx @ u[self._in_x] + self.Wr @ u[self._in_r]
        if self.s.inverse:
            w = base + self.Wo @ u[self._in_o] + self.Wa @ u[self._in_a]
            return w, self.SegU @ (theta * w)
        ud = np.zeros(self.M)
        A = self.SegU * theta
        b = A @ base
        C = A @ self.Wu  # strictly upper triangular: ud = b + C ud
        for i in range(self.M - 1, -1, -1):
            ud[i] = b[i] + C[i, i + 1:] @ ud[i + 1:]
        return base + self.Wu @ ud, ud

    def _estimation_error(self, vals: list, est: list) -> list:
        """``eps`` from the filter outputs ``vals = [ebar, etabar, chi]`` and the estimates.

        ``est`` lists all estimates: ``[Theta, d, theta_L]`` (LDU) or ``[Theta, P]`` with ``P``
        row-major (SDU).
        """
        M = self.M
        chi = vals[M + self._n_eta:2 * M + self._n_eta]
        eps = []
        if self.estimator == "ldu":
            for i, di, terms in self._eta_terms:
                corr = 0.0
                for k, kl in terms:
                    corr += est[kl] * vals[k]
                eps.append(vals[i] + corr + est[di] * chi[i])
        else:
            nt = self.n_theta
            for i in range(M):
                acc = 0.0
                for j in range(M):
                    acc += est[nt + i * M + j] * vals[j]
                eps.append(acc + self._Ds[i] * chi[i])
        return eps

    def _core(self, x: np.ndarray, u: np.ndarray, out: np.ndarray):
        """Shared evaluation of :meth:`updfcn` and :meth:`signals`.

        Fills ``out[n_est:]`` with the filter dynamics followed by ``vals = [ebar, etabar, chi,
        zeta^T zeta]`` and returns ``(work, est, estl, ud, vals, chi, eps, m2)``: the work vector
        (see :meth:`_setup_evaluation`; ``omega`` up to the signs ``_wsign`` with an inverse),
        the estimates in use (``Theta`` clipped to its box; also as a list), ``u_d`` without an
        inverse (else None) and the per-row signals as floats.
        """
        M, nt = self.M, self.n_theta
        # the estimate is the box projection of the integrator state: integration error at a
        # face (one solver step of overshoot) never lets a used estimate leave its bounds
        ext = np.minimum(np.maximum(x[self._upd_idx], self._upd_lo), self._upd_hi)
        est = ext[2 * nt:]
        work = np.concatenate((x, u))[self._widx]
        ud = None
        if not self.s.inverse:
            work[2 * nt:3 * nt], ud = self.regressor(est[:nt], u)
        np.dot(self._Z_upd, ext[:3 * nt] * work[:3 * nt], out=work[self._sums])
        np.dot(self._BG, work[2 * nt:], out=out[self.n_est:])
        vals = out[self.nstates:].tolist()
        estl = est.tolist()
        eps = self._estimation_error(vals, estl)
        k = M + self._n_eta
        chi = vals[k:k + M]
        cc = 0.0
        for c in chi:
            cc += c * c
        ee = 0.0
        for v in (vals[M:k] if self.estimator == "ldu" else vals[:M]):
            ee += v * v
        m2 = 1.0 + vals[-1] + cc + ee
        return work, est, estl, ud, vals, chi, eps, m2

    def signals(self, x: np.ndarray, u: np.ndarray) -> dict:
        """Every internal signal of the estimator at state ``x`` and input ``u``."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        M, nt = self.M, self.n_theta
        work, est, _, ud, vals, chi, eps, m2 = self._core(
            x, u, np.empty(self.nstates + self._n_vals + 1))
        theta = est[:nt]
        zeta, w = work[:nt], work[2 * nt:3 * nt]
        if self.s.inverse:
            w = self._wsign * w
        if ud is None:
            ud = self.SegU @ (theta * w)
        sig = dict(theta=theta, omega=w, ud=ud, e=u[self._in_e], ebar=np.array(vals[:M]),
                   zeta=zeta, chi=np.array(chi))
        if self.estimator == "ldu":
            sig.update(d=est[nt:nt + M], thetaL=est[nt + M:],
                       etabar=np.array(vals[M:M + self._n_eta]))
        else:
            sig.update(P=est[nt:].reshape(M, M))
        sig.update(eps=np.array(eps), m2=m2)
        return sig

    def updfcn(self, t, x, u, params=None):
        """State derivative (continuous) or next state (discrete)."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        M, nt, ne = self.M, self.n_theta, self.n_est
        # the filter outputs land after the state derivative: ``out`` is returned without them
        buf = np.empty(self.nstates + self._n_vals + 1)
        work, est, estl, _, vals, chi, eps, m2 = self._core(x, u, buf)
        zeta = work[:nt]
        out = buf[:self.nstates]
        dtheta = self._neg_law_gain * np.array(eps)[self.row_of]
        dtheta *= zeta
        np.divide(dtheta, m2, out=out[:nt])
        j = nt
        if self.estimator == "ldu":
            for g, e, c in zip(self._neg_gd, eps, chi, strict=False):
                out[j] = g * e * c / m2
                j += 1
            g = self._neg_gL
            for k, i in enumerate(self._eta_row, M):
                out[j] = g * eps[i] * vals[k] / m2
                j += 1
        else:
            g = self._neg_half_gP
            for i in range(M):
                for k in range(M):
                    out[j] = g * (eps[i] * vals[k] + eps[k] * vals[i]) / m2
                    j += 1
        k = self._nproj
        if self.discrete:
            out[:ne] += est
            out[:k] = np.minimum(np.maximum(out[:k], self._proj_lo), self._proj_hi)
            return out
        # box projection (mrac.projection.box_projection) of the Theta and d laws
        outl = out[:k].tolist()
        for j, lo, hi in self._faces:
            p, g = estl[j], outl[j]
            if (p <= lo and g < 0.0) or (p >= hi and g > 0.0):
                out[j] = 0.0
        return out

    def outfcn(self, t, x, u, params=None):
        """Outputs ``ud``, ``thetaN`` (with an inverse) and ``eps``."""
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        M, nt = self.M, self.n_theta
        ext = np.minimum(np.maximum(x[self._est_idx], self._est_lo), self._est_hi)
        est = ext[nt:]
        if self.s.inverse:
            buf = np.concatenate((x, u, self._products))
            nxu = buf.size - 2 * nt
            np.multiply(ext[:2 * nt], buf[self._gidx], out=buf[nxu:])
            res = np.dot(self._ZG_out, buf).tolist()
            ud, vals = res[:M], res[M:]
        else:
            xu = np.concatenate((x, u))
            ud = self.regressor(est[:nt], u)[1].tolist()
            vals = np.dot(self._Gv, xu).tolist()
            sz = (self.Seg @ (est[:nt] * xu[self.zeta_idx])).tolist()
            k = M + self._n_eta
            vals[k:] = [c + s for c, s in zip(vals[k:], sz, strict=True)]
        eps = self._estimation_error(vals, est.tolist())
        if self.s.inverse:
            return np.array(ud + est[self.tn_idx].tolist() + eps)
        return np.array(ud + eps)

    def lyapunov(self, xs: np.ndarray, true: dict) -> np.ndarray:
        """The Lyapunov function of the module docstring along controller states ``xs``.

        ``xs`` has shape ``(nstates, N)``; ``true`` holds ``Theta`` (list), ``d`` and ``thetaL``
        (LDU) or ``P`` (SDU).  Parameters with zero gain (frozen) do not enter ``V``.
        """
        M = self.M
        xs = np.asarray(xs, dtype=float)
        if xs.ndim == 1:
            xs = xs[:, None]
        tt = xs[:self.n_theta] - np.concatenate(true["Theta"])[:, None]
        inv = np.where(self.gT_cat > 0, 1.0 / np.where(self.gT_cat > 0, self.gT_cat, 1.0), 0.0)
        if self.estimator == "ldu":
            weight = np.abs(np.asarray(true["d"], dtype=float))[self.row_of] * inv
        else:
            weight = inv
        V = 0.5 * np.sum(weight[:, None] * tt**2, axis=0)
        if self.estimator == "ldu":
            dd = xs[self.n_theta:self.n_theta + M] - np.asarray(true["d"], float)[:, None]
            gi = np.where(self.gd > 0, 1.0 / np.where(self.gd > 0, self.gd, 1.0), 0.0)
            V += 0.5 * np.sum(gi[:, None] * dd**2, axis=0)
            if self.nL and self.gL > 0:
                tl = xs[self.n_theta + M:self.n_est] - np.concatenate(true["thetaL"])[:, None]
                V += 0.5 * np.sum(tl**2, axis=0) / self.gL
        elif self.gP > 0:
            Pt = xs[self.n_theta:self.n_est] - np.asarray(true["P"], float).ravel()[:, None]
            V += 0.5 * np.sum(Pt**2, axis=0) / self.gP
        return V


def make_controller(law: OutputTrackingLaw, x0: np.ndarray, name: str) -> control.NonlinearIOSystem:
    """Wrap a law as a ``NonlinearIOSystem`` with named signals; ``x0`` stored as ``sys.x0``."""
    sys = control.nlsys(
        law.updfcn, law.outfcn, inputs=law.inputs, outputs=law.outputs,
        states=law.state_names, dt=law.dt if law.discrete else 0, name=name,
    )
    sys.law = law
    sys.x0 = np.asarray(x0, dtype=float)
    return sys
