"""Projected SOR / Elrod–Adams Gauss–Seidel sweeps on the coefficients of ``fv``.

Lexicographic sweeps in the direction of the Couette flow (so fluid fraction is transported
through a cavitated zone in one sweep), z fastest. Branch-free update (see ``fv``):

    p ← max(0, p + ω((N − C)/G − p)),  θ ← min(1, N/C)              (mode 0, JFO)
    p ← max(0, p + ω((N − C)/G − p)),  θ ≡ 1                        (mode 1, Reynolds/Swift–Stieber)
    p ← p + ω((N − C)/G − p),          θ ≡ 1                        (mode 2, full film)

At a fixed point every free cell satisfies its mass balance with either p > 0, θ = 1 or
p = 0, θ ≤ 1 (mode 0). Converged when max|Δp| ≤ tol·p_scale and max|Δθ| ≤ tol over a sweep.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .fv import AE, AN, AS, AW, INE, INVC, INVG, INW, SN, B, C


@njit(cache=True)
def relax(
    wk: np.ndarray,
    nx: int,
    nz: int,
    periodic: bool,
    p: np.ndarray,
    th: np.ndarray,
    mode: int,
    omega: float,
    tol: float,
    p_scale: float,
    max_sweeps: int,
    reverse: bool,
) -> int:
    """Sweep until converged or max_sweeps; returns the number of sweeps (negative if not
    converged)."""
    tol_p = tol * p_scale
    aw = wk[AW]
    ae = wk[AE]
    a_s = wk[AS]
    a_n = wk[AN]
    inw = wk[INW]
    ine = wk[INE]
    bb = wk[B]
    sn = wk[SN]
    cc = wk[C]
    ig = wk[INVG]
    ic = wk[INVC]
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
            for j in range(nz):
                n = (
                    bb[i, j]
                    + aw[i, j] * p[iw, j]
                    + ae[i, j] * p[ie, j]
                    + inw[i, j] * th[iw, j]
                    + ine[i, j] * th[ie, j]
                    + sn[i, j] * th[i, j]
                )
                if j > 0:
                    n += a_s[i, j] * p[i, j - 1]
                if j < nz - 1:
                    n += a_n[i, j] * p[i, j + 1]
                po = p[i, j]
                pn = po + omega * ((n - cc[i, j]) * ig[i, j] - po)
                if mode != 2 and pn < 0.0:
                    pn = 0.0
                d = abs(pn - po)
                if d > dpm:
                    dpm = d
                p[i, j] = pn
                if mode == 0:
                    tn = n * ic[i, j]
                    if tn > 1.0:
                        tn = 1.0
                    d = abs(tn - th[i, j])
                    if d > dtm:
                        dtm = d
                    th[i, j] = tn
        if dpm <= tol_p and dtm <= tol:
            return it
    return -max_sweeps
