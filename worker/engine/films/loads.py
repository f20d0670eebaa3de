"""Loads, torques and flows of a journal-type film from its solved p, θ fields.

Forces on the inner surface (outward normal n = (cos θ, sin θ)), pressure plus asperity contact:

    F = −∫ (p + p_c) n R dθ dz,   M = −∫ z (p + p_c) n R dθ dz          [N], [N·m]

M is conjugate to the tilt slopes a = de/dz (virtual work δW = F·δe + M·δa).
Shear torques about each surface's own centre, positive in the direction of rotation (+θ):

    T_in  = R ∫ [ φ μ (U_out − U_in)/h − (h/2) ∂p/∂x + τ_b ] dA
    T_out = R ∫ [−φ μ (U_out − U_in)/h − (h/2) ∂p/∂x − τ_b ] dA

φ = θ (fluid fraction; shear carried by the oil streamers) or 1 (full-film Couette shear over
360°, the Raimondi–Boyd convention); τ_b = f_b p_c sign(U_out − U_in) the boundary friction.
The pressure part is taken face by face, so T_in + T_out = −e·F_t up to O(Δθ²)
(analytic.md: torque difference = e W_t).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .. import contact as _contact
from ..contact import contact_pressure
from . import fv as _fv
from . import relaxation as _relaxation
from .cache_guard import guard
from .fv import HX, QX, QZ, S0, S1, H, face_fluxes

# indices into the output vector
FX, FY, MX, MY, FCX, FCY, TIN, TOUT, PMAX, HMIN = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
QSIDE, QFEED, STORE, CAVF, QX0, QXN, PCMAX, ITERS, QEND_IN = 10, 11, 12, 13, 14, 15, 16, 17, 18
NOUT = 20


@njit(cache=True, fastmath=True)
def journal_outputs(
    wk: np.ndarray,
    nx: int,
    nz: int,
    bc: np.ndarray,
    p: np.ndarray,
    th: np.ndarray,
    fixed: np.ndarray,
    trig: np.ndarray,
    zz: np.ndarray,
    mu: float,
    radius: float,
    dx: float,
    dz: float,
    u_in: float,
    u_out: float,
    mode: int,
    full_shear: bool,
    h_floor: float,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out`` (indices above). Mode 2 (half-Sommerfeld) integrates max(p, 0); mode 3 (full
    film) the raw pressure, negative values included."""
    area = dx * dz
    qx = wk[QX]
    qz = wk[QZ]
    face_fluxes(wk, nx, nz, bc, p, th, qx, qz)
    fx = 0.0
    fy = 0.0
    mx = 0.0
    my = 0.0
    fcx = 0.0
    fcy = 0.0
    tc = 0.0
    tb = 0.0
    pmax = 0.0
    pcmax = 0.0
    hmin = 1e300
    ncav = 0
    store = 0.0
    feed = 0.0
    du = u_out - u_in
    sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
    contact = cp[1] > 0.0
    for i in range(nx):
        ci = trig[0, i]
        si = trig[1, i]
        for j in range(nz):
            pij = p[i, j]
            if mode == 2 and pij < 0.0:
                pij = 0.0
            h = wk[H, i, j]
            if h < hmin:
                hmin = h
            if pij > pmax:
                pmax = pij
            pc = 0.0
            if contact:
                pc = contact_pressure(h, cp, logf52)
                if pc > pcmax:
                    pcmax = pc
                fcx -= pc * ci * area
                fcy -= pc * si * area
                tb += cp[2] * pc * sgn * area
            ptot = pij + pc
            z = zz[0, j]
            fx -= ptot * ci * area
            fy -= ptot * si * area
            mx -= ptot * ci * z * area
            my -= ptot * si * z * area
            phi = th[i, j] if (mode == 0 and not full_shear) else 1.0
            hs = h if h > h_floor else h_floor
            tc += phi * mu * du / hs * area
            if p[i, j] <= 0.0 and (mode != 0 or th[i, j] < 1.0 - 1e-12) and mode != 3:
                ncav += 1
            s = wk[S1, i, j] * th[i, j] - wk[S0, i, j]
            store += s
            if fixed[i, j] != 0:
                feed += qx[i + 1, j] - qx[i, j] + qz[i, j + 1] - qz[i, j] + s
    # pressure part of the shear torques, face by face: −(h_f/2)(p_i − p_{i−1}) Δz
    tp = 0.0
    i0 = 0 if bc[0] != 0.0 else 1
    for i in range(i0, nx):
        iw = i - 1 if i > 0 else nx - 1
        ie = i
        for j in range(nz):
            pw = p[iw, j]
            pe = p[ie, j]
            if mode == 2:
                pw = max(pw, 0.0)
                pe = max(pe, 0.0)
            tp -= 0.5 * wk[HX, i, j] * (pe - pw) * dz
    qside = 0.0
    qend_in = 0.0
    for i in range(nx):
        a = -qz[i, 0]
        b = qz[i, nz]
        qside += a + b
        qend_in += max(-a, 0.0) + max(-b, 0.0)
    qx0 = 0.0
    qxn = 0.0
    for j in range(nz):
        qx0 += qx[0, j]
        qxn += qx[nx, j]
    out[FX] = fx
    out[FY] = fy
    out[MX] = mx
    out[MY] = my
    out[FCX] = fcx
    out[FCY] = fcy
    out[TIN] = radius * (tc + tp + tb)
    out[TOUT] = radius * (-tc + tp - tb)
    out[PMAX] = pmax
    out[HMIN] = hmin
    out[QSIDE] = qside
    out[QFEED] = feed
    out[STORE] = store
    out[CAVF] = ncav / (nx * nz)
    out[QX0] = qx0
    out[QXN] = qxn
    out[PCMAX] = pcmax
    out[QEND_IN] = qend_in


@njit(cache=True, fastmath=True)
def reference_pressure(
    mu: float, radius: float, c: float, u_mean: float, vdot: float, p_bc: float
) -> float:
    """Pressure scale [Pa] for the convergence test: 6μ(|U_m|R + |ė|R²/c)/c² + |p_bc|."""
    return 6.0 * mu * (abs(u_mean) * radius + vdot * radius * radius / c) / (c * c) + p_bc + 1.0


guard(journal_outputs, [_contact, _fv, _relaxation])
