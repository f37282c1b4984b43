"""Evaluation plan of the output-tracking laws: state layout, filter realisation, index maps.

:class:`adaptctl.mrac.output_tracking.OutputTrackingLaw` evaluates the laws of Tao & Burkholder
(2011), eqs. (66)-(94), with a few gathers and stacked matrix products per call.  This module builds
what those calls use: the layout of the controller state (estimates, then one filter chain per
filtered signal), the companion-form realisation of the filters ``h_i = 1/f_i`` and of
``h_i[xi_m[e]]``, the input slices, and the index arrays and stacked matrices of the per-call
evaluation (:class:`EvaluationPlan`), with the product over their nonzeros that a non-finite
point takes (:func:`structural_dot`).
"""

from __future__ import annotations

import math

import numpy as np

from adaptctl.analysis import Interactor
from adaptctl.analysis.signals import vector_names
from adaptctl.mrac.filters import proper_filter_output
from adaptctl.mrac.projection import ParameterBox
from adaptctl.mrac.structure import RowStructure

__all__ = ["EvaluationPlan", "all_finite", "checked_point", "row_gains", "structural_dot"]


def row_gains(value, sizes: list[int], name: str, allow_zero: bool = True) -> list[np.ndarray]:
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


def structural_dot(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``A @ b`` summed over the nonzero entries of ``A`` only.

    The plans evaluate their linear maps as dense matrix products, whose zeros are exact zero
    coefficients of the law; a dense product multiplies them with every operand, so one NaN or
    +-inf operand (a diverging loop) makes every row NaN (``0 * NaN`` and ``0 * inf`` are NaN),
    also the rows that do not depend on it. A law evaluates a product whose result is not
    finite (:func:`all_finite`) a second time by this function, which skips the zeros as the
    compiled kernels' sparse plans do: a row is NaN or +-inf only when one of its terms is.

    Examples
    --------
    >>> A = np.array([[1.0, 0.0], [0.0, 2.0]])
    >>> (A @ [np.nan, 1.0]).tolist(), structural_dot(A, np.array([np.nan, 1.0])).tolist()
    ([nan, nan], [nan, 2.0])
    """
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(A != 0.0, A * b, 0.0).sum(axis=-1)


def all_finite(values: list[float]) -> bool:
    """Whether the floats ``values`` are all finite (their sum is: an overflowing sum of finite
    values counts as not, and the caller then evaluates structurally, which gives the same)."""
    return math.isfinite(sum(values))


def _consecutive(**sizes: int) -> dict[str, slice]:
    """Consecutive slices of the given sizes in keyword order (``a=2, b=3``: ``0:2``, ``2:5``)."""
    out, start = {}, 0
    for key, size in sizes.items():
        out[key] = slice(start, start + size)
        start += size
    return out


def checked_point(x, u, nstates: int, ninputs: int) -> tuple[np.ndarray, np.ndarray]:
    """``x``, ``u`` as float arrays; ValueError unless of shapes ``(nstates,)``, ``(ninputs,)``."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    if x.shape != (nstates,):
        raise ValueError(f"controller state x must have shape ({nstates},), got {x.shape}")
    if u.shape != (ninputs,):
        raise ValueError(f"controller input u must have shape ({ninputs},), got {u.shape}")
    return x, u


class EvaluationPlan:
    """State layout, filter matrices and per-call index maps of an output-tracking law.

    Parameters
    ----------
    interactor_matrix : analysis.Interactor
        The interactor ``xi_m`` whose rows the error filters ``h_i[xi_m[e]]`` realise.
    structure : RowStructure
        Row parametrisation of controller (66).
    filters : list of ndarray
        The monic stable ``f_i`` of each row (``h_i = 1/f_i``), already checked.
    estimator : {"ldu", "sdu"}
    theta_bounds, d_bounds : ParameterBox
        Projection boxes of ``Theta`` and (LDU) ``d``.
    zeta_weights : ndarray, optional
        Weight of each ``zeta`` entry in the row sums ``zz_i`` (:mod:`adaptctl.mrac.normalisation`);
        default 1.
    least_squares : bool, default False
        LDU only: the estimates also hold the gain matrices ``G_i`` (row-major, row by row)
        and the accumulated information ``tau_i`` of :mod:`adaptctl.mrac.least_squares`.
    """

    def __init__(self, interactor_matrix: Interactor, structure: RowStructure,
                 filters: list[np.ndarray], estimator: str, theta_bounds: ParameterBox,
                 d_bounds: ParameterBox, zeta_weights: np.ndarray | None = None,
                 least_squares: bool = False) -> None:
        self.s = structure
        self.least_squares = bool(least_squares)
        self.zeta_weights = (np.ones(structure.total) if zeta_weights is None
                             else np.asarray(zeta_weights, dtype=float))
        M = self.M = structure.M
        self.estimator = estimator
        self.f = filters
        self.tbox = theta_bounds
        self.dbox = d_bounds
        xi = np.asarray(interactor_matrix.coeffs, dtype=float)
        sizes = structure.sizes
        e_rows = [i + 1 for i in range(M)] if estimator == "ldu" else [M] * M
        self.nf = [f.size - 1 for f in self.f]
        # ---- state layout
        self.n_theta = structure.total
        names: list[str] = vector_names("Theta", self.n_theta)
        if estimator == "ldu":
            names += vector_names("d", M)
            self.nL = M * (M - 1) // 2
            names += vector_names("thetaL", self.nL)
            if self.least_squares:
                names += [f"G{i}[{j},{k}]" for i, q in enumerate(sizes) for j in range(q)
                          for k in range(q)]
                names += vector_names("tau", M)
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
        # ---- input layout
        n, p = structure.n, structure.p
        self.inputs, self.outputs = structure.controller_signals("e", M, "eps")
        self.in_e = slice(0, M)
        self.in_x = slice(M, M + n)
        self.in_r = slice(M + n, 2 * M + n)
        self.in_o = slice(2 * M + n, 2 * M + n + M * p)
        self.in_a = slice(2 * M + n + M * p, 3 * M + n + M * p)
        self.nin = len(self.inputs)
        self._setup_evaluation()

    def _setup_evaluation(self) -> None:
        """Named layouts, index arrays and stacked matrices of the per-call evaluation.

        The per-call functions are those of :class:`adaptctl.mrac.output_tracking.OutputTrackingLaw`
        (``updfcn``, ``outfcn``, ``signals`` and their shared part ``_core``).

        Layouts (each a dict of consecutive slices; the per-call functions use the slices)

        ``est_layout``, the estimates in use
            ``[Theta, d, theta_L]`` (LDU) or ``[Theta, P]`` (SDU, ``P`` row-major): the
            estimator states (``x[:n_est]``) with ``Theta`` clipped to its box.
        ``work_layout``, the work vector of ``_core``
            ``[zeta, zeta2, omega, zz, seg_tz, seg_tw, W, e]``: the filtered regressor ``zeta``
            twice (``zeta2`` is the copy multiplied by ``Theta``), the regressor ``omega`` (with
            an inverse up to the signs ``wsign``, which the matrices using it carry), the sums
            ``zz_i = sum_k w_k zeta_k^2`` over row ``i`` (the weights of
            :mod:`adaptctl.mrac.normalisation`), ``seg_tz = Seg (Theta zeta)``, ``seg_tw = Seg
            (Theta omega)`` (the row sums), the filter states ``W = x[n_est:]`` and the tracking
            error ``e``.
        ``vals_layout``, the filter outputs
            ``[ebar, etabar, chi, zz]`` (``etabar`` empty for SDU; ``outfcn`` stops at
            ``chi``).
        ``buffer_layout``, the buffer of ``outfcn`` with an inverse
            ``[xu, th_zeta, th_omega]``: ``xu = [x, u]`` then the products ``Theta * zeta`` and
            ``Theta * omega`` (``omega`` up to its signs), written into room appended to ``xu``.

        Per call, everything linear in ``(x, u)`` costs one gather or one product:

        * ``updfcn`` and ``signals`` (``_core``): one gather ``work = xu[widx]`` (``zeta``,
          ``zeta2``, ``omega`` with an inverse, ``W``, ``e``; without an inverse ``regressor``
          then writes ``omega``), one product ``Z_upd @ ([zeta, Theta, Theta] * [zeta, zeta2,
          omega])`` writes the sums into the work vector, and one product ``BG @ work[omega:]``
          gives the filter dynamics ``Af W + Be e + Bz omega + Bc seg_tw`` followed by
          ``vals = [ebar, etabar, chi, zz]`` with the swapping signal ``chi = seg_tz - x_c0``;
        * ``outfcn`` with an inverse: ``u_d``, ``ebar``, ``etabar`` and ``chi`` from the one
          product ``ZG_out @ [xu, Theta * zeta, Theta * omega]``;
        * ``outfcn`` without an inverse: ``u_d`` from ``regressor`` (solved from the last row
          up, as ``eta_i`` holds the later rows of ``u_d``), ``[ebar, etabar, -x_c0]`` from the
          product ``Gv @ xu`` and ``chi`` by adding ``Seg (Theta zeta)`` from a separate
          product.

        The few per-row quantities (``eps``, ``m^2``, the ``d``, ``theta_L`` and ``P`` laws, the
        projection at the faces of the box) are evaluated on floats, with the arithmetic of the
        vectorised laws.
        """
        M, nt, nx = self.M, self.n_theta, self.nstates
        nin = len(self.inputs)
        ldu = self.estimator == "ldu"
        nfil = nx - self.n_est
        n_eta = self.etabar_rows.size
        e_cols = slice(nx + self.in_e.start, nx + self.in_e.stop)     # e in xu = [x, u]
        # ---- layouts (see the docstring)
        ls = self.least_squares
        nG = sum(q * q for q in self.s.sizes) if ls else 0
        self.est_layout = (_consecutive(theta=nt, d=M, thetaL=self.nL, G=nG, tau=M if ls else 0)
                           if ldu else _consecutive(theta=nt, P=M * M))
        # least squares: start of G_i in the estimates, row by row
        self.G_rows = (np.concatenate([[0], np.cumsum([q * q for q in self.s.sizes])[:-1]])
                       + self.est_layout["G"].start).astype(int) if ls else np.zeros(0, int)
        w = self.work_layout = _consecutive(zeta=nt, zeta2=nt, omega=nt, zz=M, seg_tz=M, seg_tw=M,
                                   W=nfil, e=M)
        v = self.vals_layout = _consecutive(ebar=M, etabar=n_eta, chi=M, zz=M)
        o = self.buffer_layout = _consecutive(xu=nx + nin, th_zeta=nt, th_omega=nt)
        self.nwork = w["e"].stop
        self.n_vals = v["chi"].stop                                   # vals without zz
        self.nbuf = nx + v["zz"].stop           # the buffer of _core: [state derivative, vals]
        self.w_zeta, self.w_omega = w["zeta"], w["omega"]
        self.w_factors = slice(w["zeta"].start, w["omega"].stop)      # [zeta, zeta2, omega]
        self.sums = slice(w["zz"].start, w["seg_tw"].stop)            # [zz, seg_tz, seg_tw]
        self.w_tail = slice(w["omega"].start, None)                   # operand of _BG
        self.v_chi = v["chi"]
        self.v_zz = v["zz"]
        self.v_m2 = v["etabar"] if ldu else v["ebar"]                 # enters m^2 with chi
        # the row of each v_m2 entry (etabar_i: row i; SDU ebar_i: row i)
        self.m2_row_of = self.etabar_row_of if ldu else np.arange(M)
        self.o_products = slice(o["th_zeta"].start, None)

        def in_sums(s: slice) -> slice:
            return slice(s.start - self.sums.start, s.stop - self.sums.start)

        def in_tail(s: slice) -> slice:
            return slice(s.start - self.w_tail.start, s.stop - self.w_tail.start)

        # ---- estimates in use, [Theta, Theta, d, theta_L] or [Theta, Theta, P]: Theta clipped
        # to its box (twice, for the products with [zeta, omega]), the others as they are
        free = np.full(self.n_est - nt, np.inf)
        self.est_idx = np.concatenate([np.arange(nt), np.arange(self.n_est)])
        self.est_lo = np.concatenate([self.tbox.lower, self.tbox.lower, -free])
        self.est_hi = np.concatenate([self.tbox.upper, self.tbox.upper, free])
        # the update's left factors [zeta, Theta, Theta] (zeta unclipped) then d, theta_L / P
        self.upd_idx = np.concatenate([self.zeta_idx, self.est_idx])
        self.upd_lo = np.concatenate([np.full(nt, -np.inf), self.est_lo])
        self.upd_hi = np.concatenate([np.full(nt, np.inf), self.est_hi])
        # projected estimates: Theta and (LDU) d, which come first
        self.nproj = nt + (M if ldu else 0)
        self.proj_lo = np.concatenate([self.tbox.lower] + ([self.dbox.lower] if ldu else []))
        self.proj_hi = np.concatenate([self.tbox.upper] + ([self.dbox.upper] if ldu else []))
        # projection: only entries with a finite bound can be at a face (of finite estimates)
        bounded = np.flatnonzero(np.isfinite(self.proj_lo) | np.isfinite(self.proj_hi))
        self.faces = list(zip(bounded.tolist(), self.proj_lo[bounded].tolist(),
                               self.proj_hi[bounded].tolist(), strict=True))
        # ---- gather of [zeta, omega / _wsign] from xu (omega: with an inverse only)
        self.gidx = np.zeros(2 * nt, dtype=np.intp)
        self.gidx[:nt] = self.zeta_idx
        self.wsign = np.ones(nt)
        if self.s.inverse:
            col, self.wsign = self.s.regressor_gather(n_error=M)
            self.gidx[nt:] = nx + col
        # ---- [zz, seg_tz, seg_tw] from the products [zeta, Theta, Theta] * [zeta, zeta2, omega]
        Z = np.zeros((self.sums.stop - self.sums.start, 3 * nt))
        zz0 = w["zz"].start - self.sums.start
        Z[zz0 + self.row_of, np.arange(nt)] = self.zeta_weights
        Z[in_sums(w["seg_tz"]), w["zeta2"]] = self.Seg
        Z[in_sums(w["seg_tw"]), w["omega"]] = self.Seg * self.wsign
        self.Z_upd = Z
        # ---- filter outputs [ebar, etabar, -x_c0] from xu (-x_c0 + seg_tz = chi)
        rows = np.concatenate([self.ebar_rows, self.etabar_rows]).astype(np.intp)
        ee = slice(v["ebar"].start, v["etabar"].stop)                  # the rows of Ge, Te
        Gv = np.zeros((self.n_vals, nx + nin))
        Gv[ee, self.fil] = self.Ge[rows]
        Gv[ee, e_cols] = self.Te[rows]
        Gv[v["chi"].start + np.arange(M), self.c0_idx] = -1.0
        self.Gv = Gv
        # ---- outfcn with an inverse: [u_d, ebar, etabar, chi] from [xu, th_zeta, th_omega]
        ud_rows, vals_rows = slice(0, M), slice(M, M + self.n_vals)
        chi_rows = slice(M + v["chi"].start, M + v["chi"].stop)
        ZG = np.zeros((M + self.n_vals, o["th_omega"].stop))
        ZG[ud_rows, o["th_omega"]] = self.SegU * self.wsign
        ZG[vals_rows, o["xu"]] = Gv
        ZG[chi_rows, o["th_zeta"]] = self.Seg
        self.ZG_out = ZG
        self.product_room = np.zeros(2 * nt)   # appended to xu; outfcn writes the products
        # ---- the gather of the work vector from xu; the sums are written by Z_upd (gathered
        # as x[0] first), and without an inverse omega by regressor() (gathered as x[0] first)
        self.widx = np.zeros(self.nwork, dtype=np.intp)
        self.widx[w["zeta"]] = self.zeta_idx
        self.widx[w["zeta2"]] = self.zeta_idx
        self.widx[w["omega"]] = self.gidx[nt:]
        self.widx[w["W"]] = np.arange(self.n_est, nx)
        self.widx[w["e"]] = np.arange(e_cols.start, e_cols.stop)
        # ---- one product with work[omega:]: filter dynamics (rows of W), then vals
        BG = np.zeros((nfil + v["zz"].stop, self.nwork - self.w_tail.start))
        dyn, out_rows = slice(0, nfil), slice(nfil, None)
        BG[dyn, in_tail(w["omega"])] = self.Bz * self.wsign
        BG[dyn, in_tail(w["seg_tw"])] = self.Bc
        BG[dyn, in_tail(w["W"])] = self.Af
        BG[dyn, in_tail(w["e"])] = self.Be
        Gw = BG[out_rows]                                   # a view: the rows of vals
        Gw[:v["chi"].stop, in_tail(w["W"])] = Gv[:, self.fil]
        Gw[:v["chi"].stop, in_tail(w["e"])] = Gv[:, e_cols]
        Gw[v["chi"], in_tail(w["seg_tz"])] = np.eye(M)                 # chi = -x_c0 + seg_tz
        Gw[v["zz"], in_tail(w["zz"])] = np.eye(M)
        self.BG = BG
        # ---- per-row float data
        # eps_i (LDU): (vals index of ebar_i, est index of d_i, ((vals index of etabar_k, est
        # index of theta_L,k) for the entries k of row i))
        e0 = v["etabar"].start
        d0 = self.est_layout["d"].start if ldu else 0
        L0 = self.est_layout["thetaL"].start if ldu else 0
        self.eta_terms = [(v["ebar"].start + i, d0 + i,
                           tuple((e0 + k, L0 + k) for k in
                                 np.flatnonzero(self.etabar_row_of == i).tolist()))
                          for i in range(M)]
        # eps_i (SDU): est index of P[i, 0]
        self.P_rows = ([self.est_layout["P"].start + i * M for i in range(M)] if not ldu else [])
        # theta_L,k law (LDU): (row i of the entry k, vals index of etabar_k)
        self.thetaL_terms = [(i, e0 + k) for k, i in enumerate(self.etabar_row_of.tolist())]
