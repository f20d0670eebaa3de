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
from .fv import CX, GX, GZ, HX, S0, S1, H

# indices into the output vector
FX, FY, MX, MY, FCX, FCY, TIN, TOUT, PMAX, HMIN = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
QSIDE, QFEED, STORE, CAVF, QX0, QXN, PCMAX, ITERS, QEND_IN = 10, 11, 12, 13, 14, 15, 16, 17, 18
ITERS32 = 20  # of the sweeps ITERS, those in single precision (fast path; < 0: discarded)
NOUT = 21


@njit(cache=True, fastmath=True, inline="always")
def _qx(wk: np.ndarray, st: np.ndarray, k: int, j: int, nx: int, bc: np.ndarray) -> float:
    """Flux [m³/s] along +x through x-face k (between cells k − 1 and k), z-cell j."""
    periodic = bc[0] != 0.0
    if periodic:
        iw = k - 1 if k > 0 else nx - 1
        ie = k if k < nx else 0
        pw, tw, pe, te = st[iw, j + 1, 0], st[iw, j + 1, 1], st[ie, j + 1, 0], st[ie, j + 1, 1]
    else:
        if k == 0:
            pw, tw = bc[1], bc[3]
        else:
            pw, tw = st[k - 1, j + 1, 0], st[k - 1, j + 1, 1]
        if k == nx:
            pe, te = bc[2], bc[4]
        else:
            pe, te = st[k, j + 1, 0], st[k, j + 1, 1]
    cx = wk[CX, k, j]
    tup = tw if cx >= 0.0 else te
    return cx * tup - wk[GX, k, j] * (pe - pw)


@njit(cache=True, fastmath=True, inline="always")
def _qz(wk: np.ndarray, st: np.ndarray, i: int, k: int, nz: int, bc: np.ndarray) -> float:
    """Flux [m³/s] along +z through z-face k (between cells k − 1 and k) of column i."""
    ps = st[i, k, 0] if k > 0 else bc[6]
    pn = st[i, k + 1, 0] if k < nz else bc[7]
    return -wk[GZ, i, k] * (pn - ps)


@njit(cache=True, fastmath=True)
def journal_outputs(
    wk: np.ndarray,
    nx: int,
    nz: int,
    bc: np.ndarray,
    st: np.ndarray,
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
    """Fill ``out`` (indices above) from the state ``st`` (see ``relaxation``). Mode 2
    (half-Sommerfeld) integrates max(p, 0); mode 3 (full film) the raw pressure. One pass over
    the cells; face fluxes only where needed (film ends, feed cells)."""
    area = dx * dz
    fx = 0.0
    fy = 0.0
    mx = 0.0
    my = 0.0
    fcx = 0.0
    fcy = 0.0
    tc = 0.0
    tb = 0.0
    tp = 0.0
    pmax = 0.0
    pcmax = 0.0
    hmin = 1e300
    ncav = 0
    store = 0.0
    feed = 0.0
    qside = 0.0
    qend_in = 0.0
    du = u_out - u_in
    sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
    contact = cp[1] > 0.0
    periodic = bc[0] != 0.0
    clamp = mode == 2
    jfo_shear = mode == 0 and not full_shear
    for i in range(nx):
        ci = trig[0, i]
        si = trig[1, i]
        iw = i - 1 if i > 0 else nx - 1
        west = periodic or i > 0
        for j in range(nz):
            praw = st[i, j + 1, 0]
            th = st[i, j + 1, 1]
            pij = max(praw, 0.0) if clamp else praw
            h = wk[H, i, j]
            hmin = min(hmin, h)
            pmax = max(pmax, pij)
            pc = 0.0
            if contact:
                pc = contact_pressure(h, cp, logf52)
                pcmax = max(pcmax, pc)
                fcx -= pc * ci * area
                fcy -= pc * si * area
                tb += cp[2] * pc * sgn * area
            ptot = pij + pc
            z = zz[0, j]
            fx -= ptot * ci * area
            fy -= ptot * si * area
            mx -= ptot * ci * z * area
            my -= ptot * si * z * area
            phi = th if jfo_shear else 1.0
            tc += phi * mu * du / max(h, h_floor) * area
            if praw <= 0.0 and (mode != 0 or th < 1.0 - 1e-12) and mode != 3:
                ncav += 1
            s = wk[S1, i, j] * th - wk[S0, i, j]
            store += s
            if west:  # pressure part of the shear torques on the west face: −(h_f/2) Δp Δz
                pw = st[iw, j + 1, 0]
                if clamp:
                    pw = max(pw, 0.0)
                tp -= 0.5 * wk[HX, i, j] * (pij - pw) * dz
            if j == 0:
                a = -_qz(wk, st, i, 0, nz, bc)
                qside += a
                qend_in += max(-a, 0.0)
            if j == nz - 1:
                b = _qz(wk, st, i, nz, nz, bc)
                qside += b
                qend_in += max(-b, 0.0)
            if fixed[i, j] != 0:
                feed += (
                    _qx(wk, st, i + 1, j, nx, bc)
                    - _qx(wk, st, i, j, nx, bc)
                    + _qz(wk, st, i, j + 1, nz, bc)
                    - _qz(wk, st, i, j, nz, bc)
                    + s
                )
    write_outputs(out, fx, fy, mx, my, fcx, fcy, radius * (tc + tp + tb),
                  radius * (-tc + tp - tb), pmax, hmin, qside, feed, store, ncav / (nx * nz),
                  pcmax, qend_in)


@njit(cache=True, inline="always")
def write_outputs(
    out: np.ndarray, fx: float, fy: float, mx: float, my: float, fcx: float, fcy: float,
    tin: float, tout: float, pmax: float, hmin: float, qside: float, feed: float,
    store: float, cavf: float, pcmax: float, qend_in: float,
) -> None:
    """The out slots of a periodic film (QX0, QXN: 0, no x-ends)."""
    out[FX] = fx
    out[FY] = fy
    out[MX] = mx
    out[MY] = my
    out[FCX] = fcx
    out[FCY] = fcy
    out[TIN] = tin
    out[TOUT] = tout
    out[PMAX] = pmax
    out[HMIN] = hmin
    out[QSIDE] = qside
    out[QFEED] = feed
    out[STORE] = store
    out[CAVF] = cavf
    out[QX0] = 0.0
    out[QXN] = 0.0
    out[PCMAX] = pcmax
    out[QEND_IN] = qend_in


@njit(cache=True, fastmath=True)
def reference_pressure(
    mu: float, radius: float, c: float, u_mean: float, vdot: float, p_bc: float
) -> float:
    """Pressure scale [Pa] for the convergence test: 6μ(|U_m|R + |ė|R²/c)/c² + |p_bc|."""
    return 6.0 * mu * (abs(u_mean) * radius + vdot * radius * radius / c) / (c * c) + p_bc + 1.0


guard(journal_outputs, [_contact, _fv, _relaxation])
guard(write_outputs, [_contact, _fv, _relaxation])
