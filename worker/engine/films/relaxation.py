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
K_WW, K_WE, K_WS, K_WN, K_VW, K_VE, K_B, K_SN, K_R = 0, 1, 2, 3, 4, 5, 6, 7, 8
NK = 10
U_WW, U_WE, U_WS, U_WN, U_VW, U_VE, U_B, U_SN, U_R = (
    np.uint64(k) for k in (K_WW, K_WE, K_WS, K_WN, K_VW, K_VE, K_B, K_SN, K_R)
)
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
) -> int:
    """Sweep until converged or max_sweeps; returns the sweeps used (negative: not converged)."""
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
    return -max_sweeps
