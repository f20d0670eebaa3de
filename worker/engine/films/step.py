"""One journal-film evaluation in a single Numba call: gap → coefficients → sweeps → loads.

Keeping the whole evaluation in one compiled call avoids per-call NumPy overhead; the arrays
are the solver's persistent work arrays (allocated once) and p, θ are updated in place, so the
next call warm-starts from this one's solution.

Parameter vector ``P`` (float64, SI units), indices below.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fv import HDOT, HX, HZ, H, cell_coefficients, face_coefficients
from .loads import ITERS, journal_outputs, reference_pressure
from .relaxation import relax
from .thickness import journal_thickness

(
    P_C,
    P_EX,
    P_EY,
    P_AX,
    P_AY,
    P_DEX,
    P_DEY,
    P_DAX,
    P_DAY,
    P_MU,
    P_R,
    P_DX,
    P_DZ,
    P_UIN,
    P_UOUT,
    P_DT,
    P_KX,
    P_KZ,
    P_OMEGA,
    P_TOL,
    P_MAXIT,
    P_MODE,
    P_HFLOOR,
    P_FULLSHEAR,
    P_LEN,
) = range(25)
NP = 25


@njit(cache=True)
def journal_step(
    P: np.ndarray,
    bc: np.ndarray,
    trig: np.ndarray,
    zz: np.ndarray,
    extra: np.ndarray,
    fixed: np.ndarray,
    pfix: np.ndarray,
    theta_prev: np.ndarray,
    p: np.ndarray,
    th: np.ndarray,
    wk: np.ndarray,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
) -> int:
    """Solve one film state; returns sweeps used (negative if the sweep limit was hit)."""
    nx, nz = p.shape
    c = P[P_C]
    mu = P[P_MU]
    radius = P[P_R]
    dx = P[P_DX]
    dz = P[P_DZ]
    u_in = P[P_UIN]
    u_out = P[P_UOUT]
    u_mean = 0.5 * (u_in + u_out)
    mode = int(P[P_MODE])
    h_floor = P[P_HFLOOR]
    journal_thickness(
        c,
        P[P_EX],
        P[P_EY],
        P[P_AX],
        P[P_AY],
        P[P_DEX],
        P[P_DEY],
        P[P_DAX],
        P[P_DAY],
        trig,
        zz,
        extra,
        wk[H],
        wk[HDOT],
        wk[HX],
        wk[HZ],
        h_floor,
        nx,
        nz,
    )
    face_coefficients(wk, nx, nz, mu, dx, dz, u_mean, P[P_KX], P[P_KZ], bc, P[P_DT], theta_prev)
    cell_coefficients(wk, nx, nz, bc, fixed, pfix)
    half_l = 0.5 * P[P_LEN]
    vdot = math.hypot(P[P_DEX], P[P_DEY]) + half_l * math.hypot(P[P_DAX], P[P_DAY])
    pbc = max(abs(bc[1]), abs(bc[2]), abs(bc[6]), abs(bc[7]))
    for i in range(nx):
        for j in range(nz):
            if fixed[i, j] != 0:
                p[i, j] = pfix[i, j]
                th[i, j] = 1.0
                if abs(pfix[i, j]) > pbc:
                    pbc = abs(pfix[i, j])
    p_scale = reference_pressure(mu, radius, c, u_mean, vdot, pbc)
    if mode != 0:
        for i in range(nx):
            for j in range(nz):
                th[i, j] = 1.0
    its = relax(
        wk,
        nx,
        nz,
        bc[0] != 0.0,
        p,
        th,
        mode,
        P[P_OMEGA],
        P[P_TOL],
        p_scale,
        int(P[P_MAXIT]),
        u_mean < 0.0,
    )
    journal_outputs(
        wk,
        nx,
        nz,
        bc,
        p,
        th,
        fixed,
        trig,
        zz,
        mu,
        radius,
        dx,
        dz,
        u_in,
        u_out,
        mode,
        P[P_FULLSHEAR] != 0.0,
        h_floor,
        cp,
        logf52,
        out,
    )
    out[ITERS] = its
    return its
