"""Projected SOR / Elrod–Adams Gauss–Seidel sweeps on the normalised coefficients of ``fv``.

Sweeps column by column in the direction of the Couette flow (so the fluid fraction is
carried through a cavitated zone in one sweep); within a column the odd then the even z-cells
(a two-colour ordering along z: no read-after-write chain between consecutive updates, so the
CPU overlaps them). With the full-film candidate

    p* = b′ + w_W p_W + w_E p_E + w_S p_S + w_N p_N + v_W θ_W + v_E θ_E + s′ θ_P

(the cell balance solved for p_P with θ_P = 1, divided by the pressure conductance G), the
Elrod–Adams complementarity (p > 0, θ = 1) or (p = 0, θ < 1) gives the branch-free update

    p ← max(0, p + ω(p* − p)),   θ ← clamp(1 + r p*, 0, 1),   r = G/C       (mode 0, JFO)
    p ← max(0, p + ω(p* − p)),   θ ≡ 1                                     (mode 1, Swift–Stieber)
    p ← p + ω(p* − p),           θ ≡ 1                                     (modes 2, 3: full film)

(C: the cell's outflow coefficient of θ_P; see ``fv``). Converged when, over one sweep,
max|Δp| ≤ tol·p_scale and max|Δθ| ≤ tol. State ``st`` is (nx, nz + 2, 2): p and θ interleaved,
z-padded with ghost columns (j = 0 and nz + 1) that stay 0, cells at j = 1 … nz.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# coefficient slots in co[i, j, :]
K_WW, K_WE, K_WS, K_WN, K_VW, K_VE, K_B, K_SN, K_R, K_G = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
NK = 10
U_WW, U_WE, U_WS, U_WN, U_VW, U_VE, U_B, U_SN, U_R, U_G = (
    np.uint64(k) for k in (K_WW, K_WE, K_WS, K_WN, K_VW, K_VE, K_B, K_SN, K_R, K_G)
)
NKU = np.uint64(NK)
U1 = np.uint64(1)


@njit(cache=True, fastmath=True)
def relax(
    co: np.ndarray,
    st: np.ndarray,
    nx: int,
    nz: int,
    periodic: bool,
    mode: int,
    omega: float,
    tol: float,
    p_scale: float,
    max_sweeps: int,
    reverse: bool,
    ws: np.ndarray,
    acm: int,
) -> int:
    """Sweep until converged or max_sweeps; returns the sweeps used (negative: not converged).
    acm > 0: a column correction after every ``acm`` sweeps (ws: (8, nx) work array)."""
    tol_p = tol * p_scale
    jfo = mode == 0
    clamp = mode < 2
    q = st.reshape(-1)  # flat views: explicit index arithmetic, no per-access stride loads
    cf = co.reshape(-1)
    sj = 2  # stride of j in st
    si = (nz + 2) * 2  # stride of i in st
    for it in range(1, max_sweeps + 1):
        dpm = 0.0
        dtm = 0.0
        for k in range(nx):
            i = nx - 1 - k if reverse else k
            if periodic:
                iw = i - 1 if i > 0 else nx - 1
                ie = i + 1 if i < nx - 1 else 0
            else:
                iw = i - 1 if i > 0 else 0
                ie = i + 1 if i < nx - 1 else nx - 1
            bp = i * si
            bw = iw * si
            be = ie * si
            bc = i * nz * NK
            # odd then even z-cells: no dependency chain along a column (see module doc)
            for par in range(2):
                for j in range(1 + par, nz + 1, 2):
                    # unsigned indices: no negative-index wraparound code on each access
                    m = np.uint64(bc + (j - 1) * NK)
                    o = np.uint64(bp + j * sj)
                    ow = np.uint64(bw + j * sj)
                    oe = np.uint64(be + j * sj)
                    o1 = np.uint64(bp + j * sj + 1)
                    os_ = np.uint64(bp + (j - 1) * sj)
                    on = np.uint64(bp + (j + 1) * sj)
                    ps = (
                        cf[m + U_B]
                        + cf[m + U_WW] * q[ow]
                        + cf[m + U_WE] * q[oe]
                        + cf[m + U_VW] * q[ow + U1]
                        + cf[m + U_VE] * q[oe + U1]
                        + cf[m + U_SN] * q[o1]
                        + cf[m + U_WS] * q[os_]
                        + cf[m + U_WN] * q[on]
                    )
                    po = q[o]
                    pn = po + omega * (ps - po)
                    if clamp:
                        pn = max(pn, 0.0)
                    dpm = max(dpm, abs(pn - po))
                    q[o] = pn
                    if jfo:
                        tn = min(max(1.0 + cf[m + U_R] * ps, 0.0), 1.0)
                        dtm = max(dtm, abs(tn - q[o1]))
                        q[o1] = tn
        if dpm <= tol_p and dtm <= tol:
            return it
        if acm > 0 and it % acm == 0:
            column_correction(co, st, nx, nz, periodic, mode, ws)
    return -max_sweeps


@njit(cache=True, fastmath=True)
def _thomas(
    lo: np.ndarray,
    d: np.ndarray,
    up: np.ndarray,
    r: np.ndarray,
    x: np.ndarray,
    w: np.ndarray,
    n: int,
) -> None:
    """Tridiagonal solve lo_i x_{i−1} + d_i x_i + up_i x_{i+1} = r_i (lo_0, up_{n−1} ignored)."""
    w[0] = up[0] / d[0]
    x[0] = r[0] / d[0]
    for i in range(1, n):
        m = d[i] - lo[i] * w[i - 1]
        w[i] = up[i] / m
        x[i] = (r[i] - lo[i] * x[i - 1]) / m
    for i in range(n - 2, -1, -1):
        x[i] -= w[i] * x[i + 1]


@njit(cache=True, fastmath=True)
def _cyclic_tridiag(
    lo: np.ndarray,
    d: np.ndarray,
    up: np.ndarray,
    r: np.ndarray,
    x: np.ndarray,
    ws: np.ndarray,
    n: int,
) -> None:
    """Periodic tridiagonal solve (corners lo_0, up_{n−1}) by Sherman–Morrison."""
    w = ws[5]
    u = ws[6]
    zz = ws[7]
    alpha = up[n - 1]
    beta = lo[0]
    gamma = -d[0]
    d0 = d[0]
    dn = d[n - 1]
    d[0] = d0 - gamma
    d[n - 1] = dn - alpha * beta / gamma
    _thomas(lo, d, up, r, x, w, n)
    for i in range(n):
        u[i] = 0.0
    u[0] = gamma
    u[n - 1] = alpha
    _thomas(lo, d, up, u, zz, w, n)
    fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + zz[0] + beta * zz[n - 1] / gamma)
    for i in range(n):
        x[i] -= fact * zz[i]
    d[0] = d0
    d[n - 1] = dn


@njit(cache=True, fastmath=True)
def column_correction(
    co: np.ndarray, st: np.ndarray, nx: int, nz: int, periodic: bool, mode: int, ws: np.ndarray
) -> None:
    """Additive coarse-grid correction (Hutchinson & Raithby 1986): one unknown per θ-column,
    constant over that column's full-film cells (free, p > 0), from the Galerkin-summed
    residuals; a (cyclic) tridiagonal solve. Removes the smooth error that point sweeps damp
    slowly. Branch-free activity flags; flat unsigned indexing as in ``relax``."""
    lo = ws[0]
    d = ws[1]
    up = ws[2]
    r = ws[3]
    a = ws[4]
    q = st.reshape(-1)
    cf = co.reshape(-1)
    sj = 2
    si = (nz + 2) * 2
    full = mode >= 2
    for i in range(nx):
        if periodic:
            iw = i - 1 if i > 0 else nx - 1
            ie = i + 1 if i < nx - 1 else 0
        else:
            iw = i - 1 if i > 0 else 0
            ie = i + 1 if i < nx - 1 else nx - 1
        ri = 0.0
        di = 0.0
        li = 0.0
        ui = 0.0
        for j in range(1, nz + 1):
            m = np.uint64((i * nz + j - 1) * NK)
            mw = np.uint64((iw * nz + j - 1) * NK)
            me = np.uint64((ie * nz + j - 1) * NK)
            o = np.uint64(i * si + j * sj)
            ow = np.uint64(iw * si + j * sj)
            oe = np.uint64(ie * si + j * sj)
            os_ = np.uint64(i * si + (j - 1) * sj)
            on = np.uint64(i * si + (j + 1) * sj)
            g = cf[m + U_G]
            p = q[o]
            act = 1.0 if (g > 0.0 and (full or p > 0.0)) else 0.0
            if act == 0.0:
                continue
            ps = (
                cf[m + U_B]
                + cf[m + U_WW] * q[ow]
                + cf[m + U_WE] * q[oe]
                + cf[m + U_VW] * q[ow + U1]
                + cf[m + U_VE] * q[oe + U1]
                + cf[m + U_SN] * q[o + U1]
                + cf[m + U_WS] * q[os_]
                + cf[m + U_WN] * q[on]
            )
            # neighbours in z: j ± 1 inside the column (w_S = 0 at j = 1, w_N = 0 at j = nz)
            a_s = 0.0
            a_n = 0.0
            if j > 1:
                a_s = 1.0 if (cf[m - NKU + U_G] > 0.0 and (full or q[os_] > 0.0)) else 0.0
            if j < nz:
                a_n = 1.0 if (cf[m + NKU + U_G] > 0.0 and (full or q[on] > 0.0)) else 0.0
            a_w = 1.0 if (cf[mw + U_G] > 0.0 and (full or q[ow] > 0.0)) else 0.0
            a_e = 1.0 if (cf[me + U_G] > 0.0 and (full or q[oe] > 0.0)) else 0.0
            ri += g * (ps - p)
            di += g * (1.0 - cf[m + U_WS] * a_s - cf[m + U_WN] * a_n)
            li -= g * cf[m + U_WW] * a_w
            ui -= g * cf[m + U_WE] * a_e
        if di <= 0.0:
            di = 1.0
            ri = 0.0
            li = 0.0
            ui = 0.0
        lo[i] = li
        d[i] = di
        up[i] = ui
        r[i] = ri
    if not periodic:
        lo[0] = 0.0
        up[nx - 1] = 0.0
    if periodic and nx >= 3:
        _cyclic_tridiag(lo, d, up, r, a, ws, nx)
    else:
        _thomas(lo, d, up, r, a, ws[5], nx)
    for i in range(nx):
        ai = a[i]
        if ai == 0.0:
            continue
        for j in range(1, nz + 1):
            m = np.uint64((i * nz + j - 1) * NK)
            o = np.uint64(i * si + j * sj)
            p = q[o]
            if cf[m + U_G] == 0.0 or not (full or p > 0.0):
                continue
            pn = p + ai
            if not full and pn < 0.0:
                pn = 0.0
            q[o] = pn
