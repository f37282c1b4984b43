"""Numba kernels of the output-tracking adaptive controllers (see
:mod:`analysis.simulation.kernels`).

:func:`output_tracking_kernel` packs the evaluation plan of an
:class:`mrac.output_tracking.OutputTrackingLaw` (LDU or SDU estimator, with or without an
adaptive inverse, continuous or discrete time) into one flat parameter vector; the compiled
``output_tracking_update`` and ``output_tracking_output`` repeat ``updfcn`` and ``outfcn`` of
the law step by step: the estimates in use (``Theta`` clipped to its box), the work vector and
its products, the filter dynamics and outputs, the estimation errors (eq. (83); SDU eq. (94)),
the normalisation ``m^2`` (eq. (88)), the laws (eqs. (85)-(87); SDU eq. (94)) with the box
projection (eq. (91)), and the controller (66). The large matrices of the plan are stored
sparse (CSR). The Python law stays the reference.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from analysis.simulation.kernels import Kernel, pack_params
from analysis.simulation.numba_params import csr_matvec, index, matrix, scalar, vector

__all__ = ["output_tracking_kernel"]

# entries of the integer header (slot 0)
(_M, _NT, _NEST, _NX, _NIN, _INV, _LDU, _DISC, _NPROJ, _CHI0, _ZZ, _M20, _M21, _ZETA0,
 _OM0, _OM1, _F0, _F1, _S0, _S1, _TAIL0, _NBUF, _X0, _X1, _R0, _R1, _O0, _O1, _A0, _A1,
 _NVALS) = range(31)
# slots
(_HDR, _UPD_IDX, _UPD_LO, _UPD_HI, _WIDX, _ZUPD, _BG, _NEG_LAW, _ROW_OF, _NEG_GD, _GAINS,
 _TL_I, _TL_K, _FACE_J, _FACE_LO, _FACE_HI, _PROJ_LO, _PROJ_HI, _EST_IDX, _EST_LO, _EST_HI,
 _GIDX, _ZG, _GV, _SEG, _ZETA_IDX, _TN_IDX, _EBAR, _DIDX, _TPTR, _TK, _TKL, _PROWS, _DS,
 _WX, _WR, _WO, _WA, _SEGU, _WU) = (0, 1, 2, 3, 4, 5, 8, 11, 12, 13, 14, 15, 16, 17, 18, 19,
                                    20, 21, 22, 23, 24, 25, 26, 29, 32, 35, 36, 37, 38, 39,
                                    40, 41, 42, 43, 44, 47, 50, 53, 56, 57)


def output_tracking_kernel(law) -> Kernel:
    """Kernel of a controller made by :func:`mrac.output_tracking.make_controller`.

    Examples
    --------
    >>> from analysis import interactor
    >>> from mrac import ldu_adaptive_controller
    >>> from plants import aircraft_lateral
    >>> P = aircraft_lateral(outputs=("psi", "phi"))
    >>> ctrl = ldu_adaptive_controller(interactor(P, a=0.5), P.nstates, [-1.0, 1.0])
    >>> k = output_tracking_kernel(ctrl.law)
    >>> int(k.params[0])                    # slots of the packed plan
    58

    (``tests/mrac/test_numba_kernels.py`` compares ``k.update`` and ``k.output`` with the
    law's ``updfcn`` and ``outfcn``.)
    """
    p = law.plan
    s = law.s
    ldu = law.estimator == "ldu"
    nt, M = law.n_theta, law.M
    header = [M, nt, law.n_est, law.nstates, p.nin, int(s.inverse), int(ldu), int(law.discrete),
              p.nproj, p.v_chi.start, p.v_zz, p.v_m2.start, p.v_m2.stop, p.w_zeta.start,
              p.w_omega.start, p.w_omega.stop, p.w_factors.start, p.w_factors.stop,
              p.sums.start, p.sums.stop, p.w_tail.start, p.nbuf, p.in_x.start, p.in_x.stop,
              p.in_r.start, p.in_r.stop, p.in_o.start, p.in_o.stop, p.in_a.start, p.in_a.stop,
              p.n_vals]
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
    params = pack_params(
        header, p.upd_idx, p.upd_lo, p.upd_hi, p.widx, p.Z_upd, p.BG, law._neg_law_gain,
        p.row_of, law._neg_gd, gains, tl[:, 0], tl[:, 1], faces[:, 0], faces[:, 1],
        faces[:, 2], p.proj_lo, p.proj_hi, p.est_idx, p.est_lo, p.est_hi, p.gidx, p.ZG_out,
        p.Gv, p.Seg, p.zeta_idx, p.tn_idx, [i for i, _, _ in p.eta_terms],
        [d for _, d, _ in p.eta_terms], ptr, tk, tkl, p.P_rows, ds, p.Wx, p.Wr, Wo, Wa,
        p.SegU, p.Wu, sparse=(5, 6, 22, 23, 24, 34, 35, 36, 37))
    return Kernel(output_tracking_output, output_tracking_update, params)


@njit(cache=True)
def _gather(src, p, s):
    o = int(p[1 + 3 * s])
    n = int(p[2 + 3 * s]) * int(p[3 + 3 * s])
    out = np.empty(n)
    for j in range(n):
        out[j] = src[int(p[o + j])]
    return out


@njit(cache=True)
def _clip(v, lo, hi):
    return np.minimum(np.maximum(v, lo), hi)


@njit(cache=True)
def _regressor(theta, u, p):
    """Regressor ``omega`` and ``u_d`` without an inverse (``OutputTrackingLaw.regressor``)."""
    M = index(p, _HDR, _M)
    base = (csr_matvec(p, _WX, u[index(p, _HDR, _X0):index(p, _HDR, _X1)])
            + csr_matvec(p, _WR, u[index(p, _HDR, _R0):index(p, _HDR, _R1)]))
    SegU = matrix(p, _SEGU)
    Wu = matrix(p, _WU)
    A = SegU * theta
    b = A @ base
    C = A @ Wu
    ud = np.zeros(M)
    for i in range(M - 1, -1, -1):
        acc = 0.0
        for j in range(i + 1, M):
            acc += C[i, j] * ud[j]
        ud[i] = b[i] + acc
    return base + Wu @ ud, ud


@njit(cache=True)
def _eps(vals, est, p):
    """Estimation errors (LDU eq. (83), SDU eq. (94))."""
    M = index(p, _HDR, _M)
    chi0 = index(p, _HDR, _CHI0)
    eps = np.empty(M)
    if index(p, _HDR, _LDU):
        for i in range(M):
            corr = 0.0
            for j in range(index(p, _TPTR, i), index(p, _TPTR, i + 1)):
                corr += est[index(p, _TKL, j)] * vals[index(p, _TK, j)]
            eps[i] = vals[index(p, _EBAR, i)] + corr + est[index(p, _DIDX, i)] * vals[chi0 + i]
    else:
        ds = vector(p, _DS)
        for i in range(M):
            p0 = index(p, _PROWS, i)
            acc = 0.0
            for j in range(M):
                acc += est[p0 + j] * vals[j]
            eps[i] = acc + ds[i] * vals[chi0 + i]
    return eps


@njit(cache=True)
def output_tracking_update(t, x, u, p):
    """``OutputTrackingLaw.updfcn``: the adaptive laws then the filter dynamics."""
    M, nt, ne, nx = (index(p, _HDR, _M), index(p, _HDR, _NT), index(p, _HDR, _NEST),
                     index(p, _HDR, _NX))
    xu = np.concatenate((x, u))
    ext = _clip(_gather(x, p, _UPD_IDX), vector(p, _UPD_LO), vector(p, _UPD_HI))
    est = ext[2 * nt:]
    work = _gather(xu, p, _WIDX)
    if not index(p, _HDR, _INV):
        w, _ = _regressor(est[:nt], u, p)
        work[index(p, _HDR, _OM0):index(p, _HDR, _OM1)] = w
    f0, f1 = index(p, _HDR, _F0), index(p, _HDR, _F1)
    work[index(p, _HDR, _S0):index(p, _HDR, _S1)] = csr_matvec(p, _ZUPD, ext[:3 * nt]
                                                               * work[f0:f1])
    buf = np.empty(index(p, _HDR, _NBUF))
    buf[ne:] = csr_matvec(p, _BG, work[index(p, _HDR, _TAIL0):])
    vals = buf[nx:]
    eps = _eps(vals, est, p)
    chi0 = index(p, _HDR, _CHI0)
    cc = 0.0
    for i in range(M):
        cc += vals[chi0 + i] * vals[chi0 + i]
    ee = 0.0
    for j in range(index(p, _HDR, _M20), index(p, _HDR, _M21)):
        ee += vals[j] * vals[j]
    m2 = 1.0 + vals[index(p, _HDR, _ZZ)] + cc + ee
    zeta0 = index(p, _HDR, _ZETA0)
    neg_law = vector(p, _NEG_LAW)
    for j in range(nt):
        buf[j] = neg_law[j] * eps[index(p, _ROW_OF, j)] * work[zeta0 + j] / m2
    j = nt
    if index(p, _HDR, _LDU):
        neg_gd = vector(p, _NEG_GD)
        for i in range(M):
            buf[j] = neg_gd[i] * eps[i] * vals[chi0 + i] / m2
            j += 1
        g = scalar(p, _GAINS)
        n_l = int(p[2 + 3 * _TL_I]) * int(p[3 + 3 * _TL_I])
        for q in range(n_l):
            buf[j] = g * eps[index(p, _TL_I, q)] * vals[index(p, _TL_K, q)] / m2
            j += 1
    else:
        g = vector(p, _GAINS)[1]
        for i in range(M):
            for k in range(M):
                buf[j] = g * (eps[i] * vals[k] + eps[k] * vals[i]) / m2
                j += 1
    out = buf[:nx].copy()
    nproj = index(p, _HDR, _NPROJ)
    if index(p, _HDR, _DISC):
        out[:ne] += est
        out[:nproj] = _clip(out[:nproj], vector(p, _PROJ_LO), vector(p, _PROJ_HI))
        return out
    lo, hi = vector(p, _FACE_LO), vector(p, _FACE_HI)
    for q in range(lo.size):
        jj = index(p, _FACE_J, q)
        e, gg = est[jj], out[jj]
        if (e <= lo[q] and gg < 0.0) or (e >= hi[q] and gg > 0.0):
            out[jj] = 0.0
    return out


@njit(cache=True)
def output_tracking_output(t, x, u, p):
    """``OutputTrackingLaw.outfcn``: ``u_d`` (controller (66)), ``thetaN``, ``eps``."""
    M, nt = index(p, _HDR, _M), index(p, _HDR, _NT)
    ext = _clip(_gather(x, p, _EST_IDX), vector(p, _EST_LO), vector(p, _EST_HI))
    est = ext[nt:]
    xu = np.concatenate((x, u))
    if index(p, _HDR, _INV):
        buf = np.zeros(xu.size + 2 * nt)
        buf[:xu.size] = xu
        buf[xu.size:] = ext[:2 * nt] * _gather(xu, p, _GIDX)
        res = csr_matvec(p, _ZG, buf)
        ud = res[:M].copy()
        vals = res[M:].copy()
    else:
        _, ud = _regressor(est[:nt], u, p)
        vals = csr_matvec(p, _GV, xu)
        sz = csr_matvec(p, _SEG, est[:nt] * _gather(xu, p, _ZETA_IDX))
        chi0 = index(p, _HDR, _CHI0)
        for i in range(M):
            vals[chi0 + i] += sz[i]
    eps = _eps(vals, est, p)
    if index(p, _HDR, _INV):
        ntn = int(p[2 + 3 * _TN_IDX]) * int(p[3 + 3 * _TN_IDX])
        y = np.empty(2 * M + ntn)
        y[:M] = ud
        for q in range(ntn):
            y[M + q] = est[index(p, _TN_IDX, q)]
        y[M + ntn:] = eps
        return y
    y = np.empty(2 * M)
    y[:M] = ud
    y[M:] = eps
    return y
