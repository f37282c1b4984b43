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
    ``P' = -Gamma_P sym(eps ebar^T) / m^2`` with ``m^2 = 1 + zeta^T zeta + chi^T chi + ebar^T
    ebar``; ``V = 1/2 (sum Theta~_i^T Gamma_i^-1 Theta~_i +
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

import numpy as np

from analysis.simulation import AdaptiveIOSystem
from mrac.filters import default_filters, monic_stable, proper_filter_output
from mrac.parameters import LDUParameters, SDUParameters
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


def _consecutive(**sizes: int) -> dict[str, slice]:
    """Consecutive slices of the given sizes in keyword order (``a=2, b=3``: ``0:2``, ``2:5``)."""
    out, start = {}, 0
    for key, size in sizes.items():
        out[key] = slice(start, start + size)
        start += size
    return out


def _checked_point(x, u, nstates: int, ninputs: int) -> tuple[np.ndarray, np.ndarray]:
    """``x``, ``u`` as float arrays; ValueError unless of shapes ``(nstates,)``, ``(ninputs,)``."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    if x.shape != (nstates,):
        raise ValueError(f"controller state x must have shape ({nstates},), got {x.shape}")
    if u.shape != (ninputs,):
        raise ValueError(f"controller input u must have shape ({ninputs},), got {u.shape}")
    return x, u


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
        self._nin = len(self.inputs)
        self._setup_evaluation()

    def _setup_evaluation(self) -> None:
        """Named layouts, index arrays and stacked matrices of the per-call evaluation.

        Layouts (each a dict of consecutive slices; the per-call functions use the slices)

        ``_est``, the estimates in use
            ``[Theta, d, theta_L]`` (LDU) or ``[Theta, P]`` (SDU, ``P`` row-major): the
            estimator states (``x[:n_est]``) with ``Theta`` clipped to its box.
        ``_w``, the work vector of :meth:`_core`
            ``[zeta, zeta2, omega, zz, seg_tz, seg_tw, W, e]``: the filtered regressor ``zeta``
            twice (``zeta2`` is the copy multiplied by ``Theta``), the regressor ``omega`` (with
            an inverse up to the signs ``_wsign``, which the matrices using it carry), the sums
            ``zz = zeta^T zeta``, ``seg_tz = Seg (Theta zeta)``, ``seg_tw = Seg (Theta omega)``
            (the row sums), the filter states ``W = x[n_est:]`` and the tracking error ``e``.
        ``_v``, the filter outputs
            ``[ebar, etabar, chi, zz]`` (``etabar`` empty for SDU; :meth:`outfcn` stops at
            ``chi``).
        ``_o``, the buffer of :meth:`outfcn` with an inverse
            ``[xu, th_zeta, th_omega]``: ``xu = [x, u]`` then the products ``Theta * zeta`` and
            ``Theta * omega`` (``omega`` up to its signs), written into room appended to ``xu``.

        Per call, everything linear in ``(x, u)`` costs one gather or one product:

        * :meth:`updfcn` and :meth:`signals` (:meth:`_core`): one gather ``work = xu[_widx]``
          (``zeta``, ``zeta2``, ``omega`` with an inverse, ``W``, ``e``; without an inverse
          :meth:`regressor` then writes ``omega``), one product ``_Z_upd @ ([zeta, Theta,
          Theta] * [zeta, zeta2, omega])`` writes the sums into the work vector, and one product
          ``_BG @ work[omega:]`` gives the filter dynamics ``Af W + Be e + Bz omega + Bc
          seg_tw`` followed by ``vals = [ebar, etabar, chi, zz]`` with the swapping signal
          ``chi = seg_tz - x_c0``;
        * :meth:`outfcn` with an inverse: ``u_d``, ``ebar``, ``etabar`` and ``chi`` from the
          one product ``_ZG_out @ [xu, Theta * zeta, Theta * omega]``;
        * :meth:`outfcn` without an inverse: ``u_d`` from :meth:`regressor` (solved from the
          last row up, as ``eta_i`` holds the later rows of ``u_d``), ``[ebar, etabar, -x_c0]``
          from the product ``_Gv @ xu`` and ``chi`` by adding ``Seg (Theta zeta)`` from a
          separate product.

        The few per-row quantities (``eps``, ``m^2``, the ``d``, ``theta_L`` and ``P`` laws, the
        projection at the faces of the box) are evaluated on floats, with the arithmetic of the
        vectorised laws.
        """
        M, nt, nx = self.M, self.n_theta, self.nstates
        nin = len(self.inputs)
        ldu = self.estimator == "ldu"
        nfil = nx - self.n_est
        n_eta = self.etabar_rows.size
        e_cols = slice(nx + self._in_e.start, nx + self._in_e.stop)     # e in xu = [x, u]
        # ---- layouts (see the docstring)
        self._est = (_consecutive(theta=nt, d=M, thetaL=self.nL) if ldu
                     else _consecutive(theta=nt, P=M * M))
        w = self._w = _consecutive(zeta=nt, zeta2=nt, omega=nt, zz=1, seg_tz=M, seg_tw=M,
                                   W=nfil, e=M)
        v = self._v = _consecutive(ebar=M, etabar=n_eta, chi=M, zz=1)
        o = self._o = _consecutive(xu=nx + nin, th_zeta=nt, th_omega=nt)
        self._nwork = w["e"].stop
        self._n_vals = v["chi"].stop                                   # vals without zz
        self._nbuf = nx + v["zz"].stop           # the buffer of _core: [state derivative, vals]
        self._w_zeta, self._w_omega = w["zeta"], w["omega"]
        self._w_factors = slice(w["zeta"].start, w["omega"].stop)      # [zeta, zeta2, omega]
        self._sums = slice(w["zz"].start, w["seg_tw"].stop)            # [zz, seg_tz, seg_tw]
        self._w_tail = slice(w["omega"].start, None)                   # operand of _BG
        self._v_chi = v["chi"]
        self._v_zz = v["zz"].start
        self._v_m2 = v["etabar"] if ldu else v["ebar"]                 # enters m^2 with chi
        self._o_products = slice(o["th_zeta"].start, None)

        def in_sums(s: slice) -> slice:
            return slice(s.start - self._sums.start, s.stop - self._sums.start)

        def in_tail(s: slice) -> slice:
            return slice(s.start - self._w_tail.start, s.stop - self._w_tail.start)

        # ---- estimates in use, [Theta, Theta, d, theta_L] or [Theta, Theta, P]: Theta clipped
        # to its box (twice, for the products with [zeta, omega]), the others as they are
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
        # ---- gather of [zeta, omega / _wsign] from xu (omega: with an inverse only)
        self._gidx = np.zeros(2 * nt, dtype=np.intp)
        self._gidx[:nt] = self.zeta_idx
        self._wsign = np.ones(nt)
        if self.s.inverse:
            col, self._wsign = self.s.regressor_gather(n_error=M)
            self._gidx[nt:] = nx + col
        # ---- [zz, seg_tz, seg_tw] from the products [zeta, Theta, Theta] * [zeta, zeta2, omega]
        Z = np.zeros((self._sums.stop - self._sums.start, 3 * nt))
        Z[in_sums(w["zz"]), w["zeta"]] = 1.0
        Z[in_sums(w["seg_tz"]), w["zeta2"]] = self.Seg
        Z[in_sums(w["seg_tw"]), w["omega"]] = self.Seg * self._wsign
        self._Z_upd = Z
        # ---- filter outputs [ebar, etabar, -x_c0] from xu (-x_c0 + seg_tz = chi)
        rows = np.concatenate([self.ebar_rows, self.etabar_rows]).astype(np.intp)
        ee = slice(v["ebar"].start, v["etabar"].stop)                  # the rows of Ge, Te
        Gv = np.zeros((self._n_vals, nx + nin))
        Gv[ee, self.fil] = self.Ge[rows]
        Gv[ee, e_cols] = self.Te[rows]
        Gv[v["chi"].start + np.arange(M), self.c0_idx] = -1.0
        self._Gv = Gv
        # ---- outfcn with an inverse: [u_d, ebar, etabar, chi] from [xu, th_zeta, th_omega]
        ud_rows, vals_rows = slice(0, M), slice(M, M + self._n_vals)
        chi_rows = slice(M + v["chi"].start, M + v["chi"].stop)
        ZG = np.zeros((M + self._n_vals, o["th_omega"].stop))
        ZG[ud_rows, o["th_omega"]] = self.SegU * self._wsign
        ZG[vals_rows, o["xu"]] = Gv
        ZG[chi_rows, o["th_zeta"]] = self.Seg
        self._ZG_out = ZG
        self._product_room = np.zeros(2 * nt)   # appended to xu; outfcn writes the products
        # ---- the gather of the work vector from xu; the sums are written by _Z_upd (gathered
        # as x[0] first), and without an inverse omega by regressor() (gathered as x[0] first)
        self._widx = np.zeros(self._nwork, dtype=np.intp)
        self._widx[w["zeta"]] = self.zeta_idx
        self._widx[w["zeta2"]] = self.zeta_idx
        self._widx[w["omega"]] = self._gidx[nt:]
        self._widx[w["W"]] = np.arange(self.n_est, nx)
        self._widx[w["e"]] = np.arange(e_cols.start, e_cols.stop)
        # ---- one product with work[omega:]: filter dynamics (rows of W), then vals
        BG = np.zeros((nfil + v["zz"].stop, self._nwork - self._w_tail.start))
        dyn, out_rows = slice(0, nfil), slice(nfil, None)
        BG[dyn, in_tail(w["omega"])] = self.Bz * self._wsign
        BG[dyn, in_tail(w["seg_tw"])] = self.Bc
        BG[dyn, in_tail(w["W"])] = self.Af
        BG[dyn, in_tail(w["e"])] = self.Be
        Gw = BG[out_rows]                                   # a view: the rows of vals
        Gw[:v["chi"].stop, in_tail(w["W"])] = Gv[:, self.fil]
        Gw[:v["chi"].stop, in_tail(w["e"])] = Gv[:, e_cols]
        Gw[v["chi"], in_tail(w["seg_tz"])] = np.eye(M)                 # chi = -x_c0 + seg_tz
        Gw[v["zz"], in_tail(w["zz"])] = 1.0
        self._BG = BG
        # ---- per-row float data
        # eps_i (LDU): (vals index of ebar_i, est index of d_i, ((vals index of etabar_k, est
        # index of theta_L,k) for the entries k of row i))
        e0 = v["etabar"].start
        d0 = self._est["d"].start if ldu else 0
        L0 = self._est["thetaL"].start if ldu else 0
        self._eta_terms = [(v["ebar"].start + i, d0 + i,
                            tuple((e0 + k, L0 + k) for k in
                                  np.flatnonzero(self.etabar_row_of == i).tolist()))
                           for i in range(M)]
        # eps_i (SDU): est index of P[i, 0]
        self._P_rows = ([self._est["P"].start + i * M for i in range(M)] if not ldu else [])
        # theta_L,k law (LDU): (row i of the entry k, vals index of etabar_k)
        self._thetaL_terms = [(i, e0 + k) for k, i in enumerate(self.etabar_row_of.tolist())]
        self._neg_law_gain = -self.law_gain
        self._neg_gd = (-self.gd).tolist()
        self._neg_gL = -self.gL
        self._neg_half_gP = -self.gP * 0.5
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
        """``eps`` from the filter outputs ``vals`` (layout ``_v``) and the estimates ``est``.

        ``est`` lists all estimates in the layout ``_est``: ``[Theta, d, theta_L]`` (LDU) or
        ``[Theta, P]`` with ``P`` row-major (SDU).
        """
        chi = vals[self._v_chi]
        eps = []
        if self.estimator == "ldu":
            for i, di, terms in self._eta_terms:
                corr = 0.0
                for k, kl in terms:
                    corr += est[kl] * vals[k]
                eps.append(vals[i] + corr + est[di] * chi[i])
        else:
            M = self.M
            for i, p0 in enumerate(self._P_rows):
                acc = 0.0
                for j in range(M):
                    acc += est[p0 + j] * vals[j]        # P[i, j] ebar_j
                eps.append(acc + self._Ds[i] * chi[i])
        return eps

    def _core(self, x: np.ndarray, u: np.ndarray, out: np.ndarray):
        """Shared evaluation of :meth:`updfcn` and :meth:`signals`.

        Fills ``out[n_est:]`` with the filter dynamics followed by ``vals = [ebar, etabar, chi,
        zz]`` and returns ``(work, est, estl, ud, vals, chi, eps, m2)``: the work vector
        (layout ``_w`` of :meth:`_setup_evaluation`; ``omega`` up to the signs ``_wsign`` with
        an inverse), the estimates in use (``Theta`` clipped to its box; also as a list),
        ``u_d`` without an inverse (else None) and the per-row signals as floats.
        """
        nt = self.n_theta
        # the estimate is the box projection of the integrator state: integration error at a
        # face (one solver step of overshoot) never lets a used estimate leave its bounds
        ext = np.minimum(np.maximum(x[self._upd_idx], self._upd_lo), self._upd_hi)
        est = ext[2 * nt:]                          # ext = [zeta, Theta, Theta] + est[nt:]
        work = np.concatenate((x, u))[self._widx]
        ud = None
        if not self.s.inverse:
            work[self._w_omega], ud = self.regressor(est[:nt], u)
        np.dot(self._Z_upd, ext[:3 * nt] * work[self._w_factors], out=work[self._sums])
        np.dot(self._BG, work[self._w_tail], out=out[self.n_est:])
        vals = out[self.nstates:].tolist()
        estl = est.tolist()
        eps = self._estimation_error(vals, estl)
        chi = vals[self._v_chi]
        cc = 0.0
        for c in chi:
            cc += c * c
        ee = 0.0
        for e in vals[self._v_m2]:
            ee += e * e
        m2 = 1.0 + vals[self._v_zz] + cc + ee
        return work, est, estl, ud, vals, chi, eps, m2

    def signals(self, x: np.ndarray, u: np.ndarray) -> dict:
        """Every internal signal of the estimator at state ``x`` and input ``u``."""
        x, u = _checked_point(x, u, self.nstates, self._nin)
        nt = self.n_theta
        work, est, _, ud, vals, chi, eps, m2 = self._core(
            x, u, np.empty(self._nbuf))
        theta = est[:nt]
        zeta, w = work[self._w_zeta], work[self._w_omega]
        if self.s.inverse:
            w = self._wsign * w
        if ud is None:
            ud = self.SegU @ (theta * w)
        sig = dict(theta=theta, omega=w, ud=ud, e=u[self._in_e],
                   ebar=np.array(vals[self._v["ebar"]]), zeta=zeta, chi=np.array(chi))
        if self.estimator == "ldu":
            sig.update(d=est[self._est["d"]], thetaL=est[self._est["thetaL"]],
                       etabar=np.array(vals[self._v["etabar"]]))
        else:
            sig.update(P=est[self._est["P"]].reshape(self.M, self.M))
        sig.update(eps=np.array(eps), m2=m2)
        return sig

    def updfcn(self, t, x, u, params=None):
        """State derivative (continuous) or next state (discrete)."""
        x, u = _checked_point(x, u, self.nstates, self._nin)
        nt, ne = self.n_theta, self.n_est
        # the filter outputs vals land after the state derivative; ``out`` is the derivative
        buf = np.empty(self._nbuf)
        work, est, estl, _, vals, chi, eps, m2 = self._core(x, u, buf)
        zeta = work[self._w_zeta]
        out = buf[:self.nstates]
        dtheta = self._neg_law_gain * np.array(eps)[self.row_of]
        dtheta *= zeta
        np.divide(dtheta, m2, out=out[:nt])
        j = nt                                  # the d, theta_L (LDU) or P (SDU) laws follow
        if self.estimator == "ldu":
            for g, e, c in zip(self._neg_gd, eps, chi, strict=True):
                out[j] = g * e * c / m2
                j += 1
            g = self._neg_gL
            for i, k in self._thetaL_terms:
                out[j] = g * eps[i] * vals[k] / m2
                j += 1
        else:
            g = self._neg_half_gP
            M = self.M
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
        x, u = _checked_point(x, u, self.nstates, self._nin)
        M, nt = self.M, self.n_theta
        ext = np.minimum(np.maximum(x[self._est_idx], self._est_lo), self._est_hi)
        est = ext[nt:]                              # ext = [Theta, Theta] + est[nt:]
        if self.s.inverse:
            buf = np.concatenate((x, u, self._product_room))
            np.multiply(ext[:2 * nt], buf[self._gidx], out=buf[self._o_products])
            res = np.dot(self._ZG_out, buf).tolist()
            ud, vals = res[:M], res[M:]
        else:
            xu = np.concatenate((x, u))
            ud = self.regressor(est[:nt], u)[1].tolist()
            vals = np.dot(self._Gv, xu).tolist()    # [ebar, etabar, -x_c0]
            sz = (self.Seg @ (est[:nt] * xu[self.zeta_idx])).tolist()
            vals[self._v_chi] = [c + s for c, s in zip(vals[self._v_chi], sz, strict=True)]
        eps = self._estimation_error(vals, est.tolist())
        if self.s.inverse:
            return np.array(ud + est[self.tn_idx].tolist() + eps)
        return np.array(ud + eps)

    def lyapunov(self, xs: np.ndarray, true: LDUParameters | SDUParameters) -> np.ndarray:
        """The Lyapunov function of the module docstring along controller states ``xs``.

        ``xs`` has shape ``(nstates, N)``; ``true`` holds the true parameters: ``Theta``, ``d``
        and ``thetaL`` (LDU) or ``P`` (SDU).  Parameters with zero gain (frozen) do not enter
        ``V``.
        """
        M = self.M
        xs = np.asarray(xs, dtype=float)
        if xs.ndim == 1:
            xs = xs[:, None]
        tt = xs[:self.n_theta] - np.concatenate(true.Theta)[:, None]
        inv = np.where(self.gT_cat > 0, 1.0 / np.where(self.gT_cat > 0, self.gT_cat, 1.0), 0.0)
        if self.estimator == "ldu":
            weight = np.abs(np.asarray(true.d, dtype=float))[self.row_of] * inv
        else:
            weight = inv
        V = 0.5 * np.sum(weight[:, None] * tt**2, axis=0)
        if self.estimator == "ldu":
            dd = xs[self.n_theta:self.n_theta + M] - np.asarray(true.d, float)[:, None]
            gi = np.where(self.gd > 0, 1.0 / np.where(self.gd > 0, self.gd, 1.0), 0.0)
            V += 0.5 * np.sum(gi[:, None] * dd**2, axis=0)
            if self.nL and self.gL > 0:
                tl = xs[self.n_theta + M:self.n_est] - np.concatenate(true.thetaL)[:, None]
                V += 0.5 * np.sum(tl**2, axis=0) / self.gL
        elif self.gP > 0:
            Pt = xs[self.n_theta:self.n_est] - np.asarray(true.P, float).ravel()[:, None]
            V += 0.5 * np.sum(Pt**2, axis=0) / self.gP
        return V


def make_controller(law: OutputTrackingLaw, x0: np.ndarray, name: str) -> AdaptiveIOSystem:
    """Wrap a law as an :class:`~analysis.simulation.AdaptiveIOSystem` with named signals."""
    return AdaptiveIOSystem(
        law.updfcn, law.outfcn, x0=x0, law=law, inputs=law.inputs, outputs=law.outputs,
        states=law.state_names, dt=law.dt if law.discrete else 0, name=name,
    )
