"""Numba kernels of the output-tracking adaptive controllers (see
:mod:`adaptctl.analysis.simulation.kernels`).

:func:`output_tracking_kernel` packs the evaluation plan of an
:class:`adaptctl.mrac.output_tracking.OutputTrackingLaw` (LDU or SDU estimator, with or without an
adaptive inverse, continuous or discrete time) into one flat parameter vector; the compiled
``output_tracking_update`` and ``output_tracking_output`` repeat ``updfcn`` and ``outfcn`` of
the law step by step: the estimates in use (``Theta`` clipped to its box), the work vector and
its products, the filter dynamics and outputs, the estimation errors (eq. (83); SDU eq. (94)),
the normalisation ``m^2`` (eq. (88), :mod:`adaptctl.mrac.normalisation`), the laws (eqs. (85)-(87);
SDU eq. (94)) with the box projection (eq. (91)), and the controller (66). The large matrices of the
plan are stored sparse (CSR). The Python law stays the reference, NaN for NaN: a non-finite
estimate or signal makes NaN or +-inf the values with a term in it, here as in the law, which
evaluates its products over their nonzero coefficients at such a point.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from adaptctl.analysis.simulation.kernels import Kernel, ParamLayout
from adaptctl.analysis.simulation.numba_params import index, offset, scalar
from adaptctl.mrac.least_squares import information_update, metric_projection

__all__ = ["output_tracking_kernel"]

# the integer header (slot 0), by name: ``header[_NAME]``
_HEADER = (
    "M", "NT", "NEST", "NX", "NIN", "INV", "LDU", "DISC", "NPROJ", "CHI0", "ZZ", "M20", "M21",
    "ZETA0", "OM0", "OM1", "F0", "F1", "S0", "S1", "TAIL0", "NBUF", "X0", "X1", "R0", "R1", "O0",
    "O1", "A0", "A1", "NVALS", "NWORK", "PERROW", "LS", "TAU0", "PBOUNDS",
)
(_M, _NT, _NEST, _NX, _NIN, _INV, _LDU, _DISC, _NPROJ, _CHI0, _ZZ, _M20, _M21, _ZETA0, _OM0, _OM1,
 _F0, _F1, _S0, _S1, _TAIL0, _NBUF, _X0, _X1, _R0, _R1, _O0, _O1, _A0, _A1, _NVALS, _NWORK,
 _PERROW, _LS, _TAU0, _PBOUNDS) = range(len(_HEADER))
# the slots of the packed plan, declared once; the constants are their first slots
_LAYOUT = ParamLayout((
    "hdr", "upd_idx", "upd_lo", "upd_hi", "widx", "zupd", "bg", "neg_law", "row_of", "neg_gd",
    "gains", "tl_i", "tl_k", "face_j", "face_lo", "face_hi", "proj_lo", "proj_hi", "est_idx",
    "est_lo", "est_hi", "gidx", "zg", "gv", "seg", "zeta_idx", "tn_idx", "ebar", "didx", "tptr",
    "tk", "tkl", "prows", "ds", "wx", "wr", "wo", "wa", "segu", "wu", "nz_c", "nz_chi", "nz_eta",
    "nz_row", "ls_w", "ls_rate", "ls_cap", "gt", "offs", "sizes", "grows", "signs", "p_bounds",
), sparse=frozenset({"zupd", "bg", "zg", "gv", "seg", "wx", "wr", "wo", "wa"}))
(_HDR, _UPD_IDX, _UPD_LO, _UPD_HI, _WIDX, _ZUPD, _BG, _NEG_LAW, _ROW_OF, _NEG_GD, _GAINS, _TL_I,
 _TL_K, _FACE_J, _FACE_LO, _FACE_HI, _PROJ_LO, _PROJ_HI, _EST_IDX, _EST_LO, _EST_HI, _GIDX, _ZG,
 _GV, _SEG, _ZETA_IDX, _TN_IDX, _EBAR, _DIDX, _TPTR, _TK, _TKL, _PROWS, _DS, _WX, _WR, _WO, _WA,
 _SEGU, _WU, _NZ_C, _NZ_CHI, _NZ_ETA, _NZ_ROW, _LS_W, _LS_RATE, _LS_CAP, _GT, _OFFS, _SIZES,
 _GROWS, _SIGNS, _P_BOUNDS) = _LAYOUT.slots
# compiled from the law's one source; numba keys the cache of this module by this file's text
# and does not see a change of mrac.least_squares compiled into it: change this text with it
_metric_projection = njit(cache=True)(metric_projection)
_information_update = njit(cache=True)(information_update)


def output_tracking_kernel(law) -> Kernel:
    """Kernel of a controller made by :func:`adaptctl.mrac.output_tracking.make_controller`.

    Examples
    --------
    >>> from adaptctl.analysis import interactor
    >>> from adaptctl.mrac import ldu_adaptive_controller
    >>> from adaptctl.plants import aircraft_lateral
    >>> P = aircraft_lateral(outputs=("psi", "phi"))
    >>> ctrl = ldu_adaptive_controller(interactor(P, a=0.5), P.nstates, [-1.0, 1.0])
    >>> k = output_tracking_kernel(ctrl.law)
    >>> int(k.params[0])                    # slots of the packed plan
    71

    (``tests/mrac/test_numba_kernels.py`` compares ``k.update`` and ``k.output`` with the
    law's ``updfcn`` and ``outfcn``.)
    """
    p = law.plan
    s = law.s
    nz = law.normalisation
    ls = law.ls
    ldu = law.estimator == "ldu"
    nt, M = law.n_theta, law.M
    values = dict(
        M=M, NT=nt, NEST=law.n_est, NX=law.nstates, NIN=p.nin, INV=int(s.inverse), LDU=int(ldu),
        DISC=int(law.discrete), NPROJ=p.nproj, CHI0=p.v_chi.start, ZZ=p.v_zz.start,
        M20=p.v_m2.start, M21=p.v_m2.stop, ZETA0=p.w_zeta.start, OM0=p.w_omega.start,
        OM1=p.w_omega.stop, F0=p.w_factors.start, F1=p.w_factors.stop, S0=p.sums.start,
        S1=p.sums.stop, TAIL0=p.w_tail.start, NBUF=p.nbuf, X0=p.in_x.start, X1=p.in_x.stop,
        R0=p.in_r.start, R1=p.in_r.stop, O0=p.in_o.start, O1=p.in_o.stop, A0=p.in_a.start,
        A1=p.in_a.stop, NVALS=p.n_vals, NWORK=_work_size(law),
        PERROW=int(law.normalisation.per_row), LS=int(law.ls is not None),
        TAU0=p.est_layout["tau"].start if ldu else 0, PBOUNDS=int(law.P_bounds is not None))
    header = [values[name] for name in _HEADER]
    faces = np.array(p.faces, dtype=float).reshape(-1, 3)
    ptr, tk, tkl = [0], [], []
    for _, _, terms in p.eta_terms:
        for k, kl in terms:
            tk.append(k)
            tkl.append(kl)
        ptr.append(len(tk))
    tl = np.array(p.thetaL_terms, dtype=float).reshape(-1, 2)
    gains = [law._neg_gL, law._neg_half_gP]
    ds = np.zeros(M) if law.Ds is None else law.Ds
    Wo, Wa = (p.Wo, p.Wa) if s.inverse else (np.zeros((nt, 0)), np.zeros((nt, 0)))
    params = _LAYOUT.pack(
        hdr=header, upd_idx=p.upd_idx, upd_lo=p.upd_lo, upd_hi=p.upd_hi, widx=p.widx,
        zupd=p.Z_upd, bg=p.BG, neg_law=law._neg_law_gain, row_of=p.row_of, neg_gd=law._neg_gd,
        gains=gains, tl_i=tl[:, 0], tl_k=tl[:, 1], face_j=faces[:, 0], face_lo=faces[:, 1],
        face_hi=faces[:, 2], proj_lo=p.proj_lo, proj_hi=p.proj_hi, est_idx=p.est_idx,
        est_lo=p.est_lo, est_hi=p.est_hi, gidx=p.gidx, zg=p.ZG_out, gv=p.Gv, seg=p.Seg,
        zeta_idx=p.zeta_idx, tn_idx=p.tn_idx, ebar=[i for i, _, _ in p.eta_terms],
        didx=[d for _, d, _ in p.eta_terms], tptr=ptr, tk=tk, tkl=tkl, prows=p.P_rows, ds=ds,
        wx=p.Wx, wr=p.Wr, wo=Wo, wa=Wa, segu=p.SegU, wu=p.Wu, nz_c=nz.constant, nz_chi=nz.chi,
        nz_eta=nz.eta, nz_row=p.m2_row_of, ls_w=ls.weight if ls else [],
        ls_rate=ls.rate if ls else [], ls_cap=ls.cap if ls else 0.0, gt=law.gT_cat,
        offs=s.offsets, sizes=s.sizes, grows=p.G_rows, signs=law.signs,
        p_bounds=[] if law.P_bounds is None else list(law.P_bounds))
    return Kernel(output_tracking_output, output_tracking_update, params,
                  output_into=output_tracking_output_into,
                  update_into=output_tracking_update_into, work_size=header[_NWORK])


def _work_size(law) -> int:
    """Scratch entries the compiled functions need (the larger of update and output)."""
    p, M = law.plan, law.M
    assert p.sums.start >= p.w_factors.stop or p.sums.stop <= p.w_factors.start
    update = (p.upd_idx.size + p.widx.size + (p.nbuf - law.nstates) + 3 * M
              + (law.n_theta if law.ls is not None else 0))
    rows = p.ZG_out.shape[0] if law.s.inverse else law.n_theta + p.Gv.shape[0]
    return int(max(update, p.est_idx.size + rows))


@njit(cache=True, inline="always")
def _size(p, s):
    """Number of entries of slot ``s``."""
    return int(p[2 + 3 * s]) * int(p[3 + 3 * s])


@njit(cache=True)
def _clip_gather(x, p, s_idx, s_lo, s_hi, w, w0):
    """``w[w0:w0 + n] = np.minimum(np.maximum(x[idx], lo), hi)`` (index slot ``s_idx``, bounds
    ``s_lo, s_hi``; NaN propagates); returns ``n``."""
    oi, ol, oh = offset(p, s_idx), offset(p, s_lo), offset(p, s_hi)
    n = _size(p, s_idx)
    for j in range(n):
        v = x[int(p[oi + j])]
        if v == v:
            lo, hi = p[ol + j], p[oh + j]
            v = v if v >= lo else lo
            v = v if v <= hi else hi
        w[w0 + j] = v
    return n


@njit(cache=True)
def _regressor_into(theta, t0, u, p, w, b0, ud, d0):
    """Regressor ``omega`` into ``w[b0:b0 + nt]`` and ``u_d`` into ``ud[d0:d0 + M]`` without
    an inverse (``OutputTrackingLaw.regressor``); ``theta = theta[t0:t0 + nt]``."""
    hdr = int(p[1])
    M, nt = int(p[hdr + _M]), int(p[hdr + _NT])
    x0, r0 = int(p[hdr + _X0]), int(p[hdr + _R0])
    for s, c0 in ((_WX, x0), (_WR, r0)):
        op, oi, ov = offset(p, s), offset(p, s + 1), offset(p, s + 2)
        for r in range(nt):
            acc = 0.0
            for j in range(int(p[op + r]), int(p[op + r + 1])):
                acc += p[ov + j] * u[c0 + int(p[oi + j])]
            if s == _WX:
                w[b0 + r] = acc
            else:
                w[b0 + r] += acc
    oseg, owu = offset(p, _SEGU), offset(p, _WU)
    for i in range(M - 1, -1, -1):
        b = 0.0
        for k in range(nt):
            b += p[oseg + i * nt + k] * theta[t0 + k] * w[b0 + k]
        acc = 0.0
        for j in range(i + 1, M):
            c = 0.0
            for k in range(nt):
                c += p[oseg + i * nt + k] * theta[t0 + k] * p[owu + k * M + j]
            acc += c * ud[d0 + j]
        ud[d0 + i] = b + acc
    for k in range(nt):
        acc = 0.0
        for j in range(M):
            acc += p[owu + k * M + j] * ud[d0 + j]
        w[b0 + k] += acc


@njit(cache=True)
def _eps_into(w, v0, e0, eps, q0, p):
    """Estimation errors (LDU eq. (83), SDU eq. (94)) into ``eps[q0:q0 + M]`` from the filter
    outputs ``vals = w[v0:]`` and the estimates ``est = w[e0:]``."""
    hdr = int(p[1])
    M = int(p[hdr + _M])
    chi0 = v0 + int(p[hdr + _CHI0])
    if int(p[hdr + _LDU]):
        optr, otk, otkl = offset(p, _TPTR), offset(p, _TK), offset(p, _TKL)
        oeb, odi = offset(p, _EBAR), offset(p, _DIDX)
        for i in range(M):
            corr = 0.0
            for j in range(int(p[optr + i]), int(p[optr + i + 1])):
                corr += w[e0 + int(p[otkl + j])] * w[v0 + int(p[otk + j])]
            eps[q0 + i] = (w[v0 + int(p[oeb + i])] + corr
                           + w[e0 + int(p[odi + i])] * w[chi0 + i])
    else:
        ods, opr = offset(p, _DS), offset(p, _PROWS)
        for i in range(M):
            r0 = int(p[opr + i])
            acc = 0.0
            for j in range(M):
                acc += w[e0 + r0 + j] * w[v0 + j]
            eps[q0 + i] = acc + p[ods + i] * w[chi0 + i]


@njit(cache=True)
def output_tracking_update_into(t, x, u, p, out, w):
    """``OutputTrackingLaw.updfcn`` into ``out``: the adaptive laws then the filter dynamics.

    ``w`` is scratch of at least ``output_tracking_kernel(law).work_size`` entries; nothing is
    allocated.
    """
    hdr = int(p[1])
    M, nt, ne, nx = (int(p[hdr + _M]), int(p[hdr + _NT]), int(p[hdr + _NEST]),
                     int(p[hdr + _NX]))
    n_ext = _clip_gather(x, p, _UPD_IDX, _UPD_LO, _UPD_HI, w, 0)
    e0 = 2 * nt                                   # est = ext[2 nt:]
    k0 = n_ext                                    # the work vector
    nxs = x.size
    owi = offset(p, _WIDX)
    nwork = _size(p, _WIDX)
    for j in range(nwork):
        c = int(p[owi + j])
        w[k0 + j] = x[c] if c < nxs else u[c - nxs]
    v0 = k0 + nwork                               # the filter outputs vals
    q0 = v0 + int(p[hdr + _NBUF]) - nx            # eps
    if not int(p[hdr + _INV]):
        _regressor_into(w, e0, u, p, w, k0 + int(p[hdr + _OM0]), w, q0 + M)
    kf, ks = k0 + int(p[hdr + _F0]), k0 + int(p[hdr + _S0])
    op, oi, ov = offset(p, _ZUPD), offset(p, _ZUPD + 1), offset(p, _ZUPD + 2)
    for r in range(_size(p, _ZUPD) - 1):
        acc = 0.0
        for j in range(int(p[op + r]), int(p[op + r + 1])):
            c = int(p[oi + j])
            acc += p[ov + j] * (w[c] * w[kf + c])
        w[ks + r] = acc
    tail = k0 + int(p[hdr + _TAIL0])
    op, oi, ov = offset(p, _BG), offset(p, _BG + 1), offset(p, _BG + 2)
    for r in range(nx - ne):                      # the filter dynamics
        acc = 0.0
        for j in range(int(p[op + r]), int(p[op + r + 1])):
            acc += p[ov + j] * w[tail + int(p[oi + j])]
        out[ne + r] = acc
    for r in range(nx - ne, _size(p, _BG) - 1):
        acc = 0.0                                 # the filter outputs vals
        for j in range(int(p[op + r]), int(p[op + r + 1])):
            acc += p[ov + j] * w[tail + int(p[oi + j])]
        w[v0 + ne + r - nx] = acc
    _eps_into(w, v0, e0, w, q0, p)
    chi0 = v0 + int(p[hdr + _CHI0])
    m0 = q0 + 2 * M                               # m^2 of each row (mrac.normalisation)
    ozz, oc, och = v0 + int(p[hdr + _ZZ]), offset(p, _NZ_C), offset(p, _NZ_CHI)
    for i in range(M):
        w[m0 + i] = w[ozz + i] + p[och + i] * w[chi0 + i] * w[chi0 + i]
    oe, oer = offset(p, _NZ_ETA), offset(p, _NZ_ROW)
    j0 = int(p[hdr + _M20])
    for j in range(j0, int(p[hdr + _M21])):
        w[m0 + int(p[oer + j - j0])] += p[oe + j - j0] * w[v0 + j] * w[v0 + j]
    if int(p[hdr + _PERROW]):
        for i in range(M):
            w[m0 + i] += p[oc + i]
    else:
        tot = p[oc]
        for i in range(M):
            tot += w[m0 + i]
        for i in range(M):
            w[m0 + i] = tot
    zeta0 = k0 + int(p[hdr + _ZETA0])
    ls = int(p[hdr + _LS])
    if ls:                      # least squares (mrac.least_squares): G_i zeta_i, then m_i^2
        gv0 = m0 + M
        for i in range(M):
            off, q, g0 = _row(p, i)
            acc = 0.0
            for a in range(q):
                va = 0.0
                for b in range(q):
                    va += w[e0 + g0 + a * q + b] * w[zeta0 + off + b]
                w[gv0 + off + a] = va
                acc += w[zeta0 + off + a] * va
            w[m0 + i] += p[offset(p, _LS_W) + i] * acc
        osg = offset(p, _SIGNS)
        for i in range(M):
            off, q, g0 = _row(p, i)
            c = -p[osg + i] * w[q0 + i] / w[m0 + i]
            for a in range(q):
                out[off + a] = c * w[gv0 + off + a]
    else:
        oneg, orow = offset(p, _NEG_LAW), offset(p, _ROW_OF)
        for j in range(nt):
            r = int(p[orow + j])
            out[j] = p[oneg + j] * w[q0 + r] * w[zeta0 + j] / w[m0 + r]
    j = nt
    if int(p[hdr + _LDU]):
        ogd = offset(p, _NEG_GD)
        for i in range(M):
            out[j] = p[ogd + i] * w[q0 + i] * w[chi0 + i] / w[m0 + i]
            j += 1
        g = p[offset(p, _GAINS)]
        oli, olk = offset(p, _TL_I), offset(p, _TL_K)
        for q in range(_size(p, _TL_I)):
            r = int(p[oli + q])
            out[j] = g * w[q0 + r] * w[v0 + int(p[olk + q])] / w[m0 + r]
            j += 1
        for q in range(j, ne):                    # least squares: G, tau follow below
            out[q] = 0.0
    else:
        g = p[offset(p, _GAINS) + 1]
        m2 = w[m0]
        for i in range(M):
            for k in range(M):
                out[j] = g * (w[q0 + i] * w[v0 + k] + w[q0 + k] * w[v0 + i]) / m2
                j += 1
    if int(p[hdr + _DISC]):
        for i in range(ne):
            out[i] += w[e0 + i]
        olo, ohi = offset(p, _PROJ_LO), offset(p, _PROJ_HI)
        for i in range(nt if ls else 0, int(p[hdr + _NPROJ])):
            v = out[i]
            if v == v:
                lo, hi = p[olo + i], p[ohi + i]
                v = v if v >= lo else lo
                out[i] = v if v <= hi else hi
        if ls:
            _least_squares_step(p, w, e0, zeta0, m0, out, olo, ohi)
        return
    if int(p[hdr + _PBOUNDS]):
        ob = offset(p, _P_BOUNDS)
        _project_p_rate(w, e0 + nt, nt, M, out, p[ob], p[ob + 1])
    oj, olo, ohi = offset(p, _FACE_J), offset(p, _FACE_LO), offset(p, _FACE_HI)
    for q in range(_size(p, _FACE_LO)):
        jj = int(p[oj + q])
        e, gg = w[e0 + jj], out[jj]
        if (e <= p[olo + q] and gg < 0.0) or (e >= p[ohi + q] and gg > 0.0):
            out[jj] = 0.0


@njit(cache=True)
def _project_p_rate(w, pe, po, M, out, lo, hi):
    """SDU ``P'`` (at ``out[po:]``) with the components that push an eigenvalue of the estimate
    ``P`` (at ``w[pe:]``, row-major) out of ``[lo, hi]`` removed in the eigenbasis of ``P``, as
    ``OutputTrackingLaw._project_P_rate``; a non-finite ``P`` leaves the rates as they are."""
    Pm = np.empty((M, M))
    D = np.empty((M, M))
    for i in range(M):
        for k in range(M):
            Pm[i, k] = 0.5 * (w[pe + i * M + k] + w[pe + k * M + i])
            D[i, k] = out[po + i * M + k]
    for i in range(M):
        for k in range(M):
            if not np.isfinite(Pm[i, k]):
                return
    ev, V = np.linalg.eigh(Pm)
    inside = True
    for k in range(M):
        if not (ev[k] > lo and ev[k] < hi):
            inside = False
    if inside:
        return
    Dm = V.T @ D @ V
    changed = False
    for k in range(M):
        if (ev[k] <= lo and Dm[k, k] < 0.0) or (ev[k] >= hi and Dm[k, k] > 0.0):
            Dm[k, k] = 0.0
            changed = True
    if changed:
        R = V @ Dm @ V.T
        for i in range(M):
            for k in range(M):
                out[po + i * M + k] = R[i, k]


@njit(cache=True)
def _row(p, i):
    """Least squares: start of ``Theta_i``, its length and the start of ``G_i`` in ``est``."""
    return index(p, _OFFS, i), index(p, _SIZES, i), index(p, _GROWS, i)


@njit(cache=True)
def _least_squares_step(p, w, e0, zeta0, m0, out, olo, ohi):
    """``OutputTrackingLaw._least_squares_step``: each row of ``Theta`` projected in the
    ``G_i^-1`` metric, then ``G_i(t+1)`` and ``tau_i(t+1)`` (:mod:`adaptctl.mrac.least_squares`)."""
    hdr = int(p[1])
    M = int(p[hdr + _M])
    t0 = int(p[hdr + _TAU0])
    ogt, orate, cap = offset(p, _GT), offset(p, _LS_RATE), scalar(p, _LS_CAP)
    for i in range(M):
        off, q, g0 = _row(p, i)
        G = w[e0 + g0:e0 + g0 + q * q].reshape(q, q)
        theta = out[off:off + q]                  # projected in place
        _metric_projection(theta, G, p[olo + off:olo + off + q], p[ohi + off:ohi + off + q],
                           theta)
        out[t0 + i] = _information_update(
            G, w[zeta0 + off:zeta0 + off + q], p[ogt + off:ogt + off + q], p[orate + i],
            w[m0 + i], w[e0 + t0 + i], cap, out[g0:g0 + q * q].reshape(q, q))


@njit(cache=True)
def output_tracking_output_into(t, x, u, p, out, w):
    """``OutputTrackingLaw.outfcn`` into ``out``: ``u_d`` (controller (66)), ``thetaN``,
    ``eps``; ``w`` is scratch as for :func:`output_tracking_update_into`."""
    hdr = int(p[1])
    M, nt = int(p[hdr + _M]), int(p[hdr + _NT])
    n_ext = _clip_gather(x, p, _EST_IDX, _EST_LO, _EST_HI, w, 0)
    e0 = nt                                       # est = ext[nt:]
    nxs = x.size
    nxu = nxs + u.size
    if int(p[hdr + _INV]):
        v0 = n_ext
        ogi = offset(p, _GIDX)
        op, oi, ov = offset(p, _ZG), offset(p, _ZG + 1), offset(p, _ZG + 2)
        for r in range(_size(p, _ZG) - 1):
            acc = 0.0
            for j in range(int(p[op + r]), int(p[op + r + 1])):
                c = int(p[oi + j])
                if c < nxu:
                    v = x[c] if c < nxs else u[c - nxs]
                else:
                    g = int(p[ogi + c - nxu])
                    v = w[c - nxu] * (x[g] if g < nxs else u[g - nxs])
                acc += p[ov + j] * v
            w[v0 + r] = acc                       # [ud, vals]
        for r in range(M):
            out[r] = w[v0 + r]
        v0 += M
        otn = offset(p, _TN_IDX)
        ntn = _size(p, _TN_IDX)
        for q in range(ntn):
            out[M + q] = w[e0 + int(p[otn + q])]
        _eps_into(w, v0, e0, out, M + ntn, p)
        return
    v0 = n_ext + nt
    _regressor_into(w, e0, u, p, w, n_ext, out, 0)
    op, oi, ov = offset(p, _GV), offset(p, _GV + 1), offset(p, _GV + 2)
    for r in range(_size(p, _GV) - 1):
        acc = 0.0
        for j in range(int(p[op + r]), int(p[op + r + 1])):
            c = int(p[oi + j])
            acc += p[ov + j] * (x[c] if c < nxs else u[c - nxs])
        w[v0 + r] = acc
    chi0 = v0 + int(p[hdr + _CHI0])
    ozi = offset(p, _ZETA_IDX)
    op, oi, ov = offset(p, _SEG), offset(p, _SEG + 1), offset(p, _SEG + 2)
    for r in range(_size(p, _SEG) - 1):
        acc = 0.0
        for j in range(int(p[op + r]), int(p[op + r + 1])):
            c = int(p[oi + j])
            g = int(p[ozi + c])
            acc += p[ov + j] * (w[e0 + c] * (x[g] if g < nxs else u[g - nxs]))
        w[chi0 + r] += acc
    _eps_into(w, v0, e0, out, M, p)


@njit(cache=True)
def output_tracking_update(t, x, u, p):
    """``OutputTrackingLaw.updfcn`` (a new array; see :func:`output_tracking_update_into`)."""
    hdr = int(p[1])
    out = np.empty(int(p[hdr + _NX]))
    output_tracking_update_into(t, x, u, p, out, np.empty(int(p[hdr + _NWORK])))
    return out


@njit(cache=True)
def output_tracking_output(t, x, u, p):
    """``OutputTrackingLaw.outfcn`` (a new array; see :func:`output_tracking_output_into`)."""
    hdr = int(p[1])
    M = int(p[hdr + _M])
    n = 2 * M + (_size(p, _TN_IDX) if int(p[hdr + _INV]) else 0)
    out = np.empty(n)
    output_tracking_output_into(t, x, u, p, out, np.empty(int(p[hdr + _NWORK])))
    return out
