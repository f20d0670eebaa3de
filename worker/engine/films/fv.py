"""Finite-volume coefficients of the mass-conserving Reynolds equation (Elrod–Adams p–θ form).

Cell-centred grid, x (θ R or a slider coordinate) × z. Volume flux through an x-face, from cell
i−1 to cell i, and through a z-face (Elrod & Adams 1974; Vijayaraghavan & Keith 1989):

    Q_x = U_m h_f θ_up Δz − h_f³ Δz/(12 μ Δx) (p_i − p_{i−1})       [m³/s]
    Q_z = − h_f³ Δx/(12 μ Δz) (p_j − p_{j−1})

with U_m the mean surface speed (U_in + U_out)/2 and θ_up the fluid fraction of the upwind cell
(θ = 1 where p > 0, p = 0 where θ < 1). Cell balance (outflow positive):

    Σ Q_out + s1 θ − s0 = 0

steady with squeeze (``dt <= 0``): s1 = A ∂h/∂t, s0 = 0 (film content θh, ∂θ/∂t neglected);
transient implicit Euler: s1 = A h/dt, s0 = A θ_n (h − dt ∂h/∂t)/dt; transient BDF2 (variable
step, r = dt/dt_prev; r = 1: (θh)_{n+1} − (4(θh)_n − (θh)_{n−1})/3 = (2/3) dt · fluxes):

    s1 = A h (1 + 2r)/((1 + r) dt),
    s0 = A [θ_n (h − dt ∂h/∂t)(1 + r) − θ_{n−1} (h − (dt + dt_prev) ∂h/∂t) r²/(1 + r)]/dt

(``storage_coefficients``). The earlier gaps are h − dt ∂h/∂t and h − (dt + dt_prev) ∂h/∂t
(exact for a motion at constant ∂h/∂t; the BDF2 error of this reconstruction is O(dt²)·∂θ/∂t
∂²h/∂t², second order). In these storage terms h and ∂h/∂t are cell averages (plane HAVG and
HDOT), so that A ∂h/∂t equals the Couette term's face difference exactly for a rigid motion
(no spurious force at the whirl speed); for a full film (θ ≡ 1) both schemes reduce to A ∂h/∂t.

Work array ``wk`` (NW, nx+1, nz+1) holds, by plane index (constants below), the gaps, face
coefficients and face fluxes; ``assemble`` also writes the normalised per-cell coefficients
``co`` (nx, nz, NK) used by ``relaxation.relax``.

Boundary vector ``bc``: [periodic_x, p_x0, p_x1, θ_x0, θ_x1, zmode (0 Dirichlet, 1 no flux),
p_z0, p_z1] (pressures in Pa, gauge relative to the cavitation pressure).
Fixed cells (feed holes/grooves, ``fixed`` != 0) keep p = pfix, θ = 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import relaxation as _relaxation
from .cache_guard import guard
from .relaxation import K_B, K_G, K_R, K_SN, K_VE, K_VW, K_WE, K_WN, K_WS, K_WW, NK

H, HDOT, HX, HZ, GX, CX, GZ, S1, S0, QX, QZ, HAVG = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11
NW = 12


def new_work(nx: int, nz: int) -> tuple[np.ndarray, np.ndarray]:
    """Allocate the work arrays (wk, co) for an nx × nz grid."""
    return np.zeros((NW, nx + 1, nz + 1)), np.zeros((nx, nz, NK))


@njit(cache=True, fastmath=True)
def storage_coefficients(
    dt: float, dt_prev: float, bdf2: bool
) -> tuple[float, float, float, float, float]:
    """(a0, c1, c2, t1, t2) of the transient storage A·[a0 θ h − c1 θ_n (h − t1 ḣ) + c2 θ_{n−1}
    (h − t2 ḣ)]: implicit Euler (a0 = c1 = 1/dt, c2 = 0), or BDF2 when ``bdf2`` and
    dt_prev > 0 (variable-step coefficients, r = dt/dt_prev); all 0 for a steady film."""
    if not dt > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    idt = 1.0 / dt
    if bdf2 and dt_prev > 0.0:
        r = dt / dt_prev
        return (
            (1.0 + 2.0 * r) / (1.0 + r) * idt,
            (1.0 + r) * idt,
            r * r / (1.0 + r) * idt,
            dt,
            (dt + dt_prev),
        )
    return idt, idt, 0.0, dt, 0.0


@njit(cache=True, fastmath=True)
def assemble(
    wk: np.ndarray,
    co: np.ndarray,
    nx: int,
    nz: int,
    mu: float,
    dx: float,
    dz: float,
    u_mean: float,
    kx: float,
    kz: float,
    bc: np.ndarray,
    dt: float,
    theta_prev: np.ndarray,
    fixed: np.ndarray,
    pfix: np.ndarray,
    theta_prev2: np.ndarray,
    dt_prev: float,
    bdf2: bool,
) -> None:
    """Face coefficients (planes GX, CX, GZ), storage (S1, S0) and the normalised per-cell
    coefficients co[i, j, :] (see ``relaxation``) from the gaps in wk, in one pass.

    kx, kz (1 or 0) switch the x- and z-pressure-flow terms (short-/long-bearing limits).
    G = Σ face conductances, C = θ_P outflow coefficient; boundary values from ``bc``.
    theta_prev, theta_prev2: θ of the last two accepted levels (the second is read by BDF2
    only); dt_prev: the step that led to theta_prev.
    """
    area = dx * dz
    ax = kx * dz / (12.0 * mu * dx)
    az = kz * dx / (12.0 * mu * dz)
    periodic = bc[0] != 0.0
    zdir = bc[5] == 0.0
    transient = dt > 0.0
    a0, c1, c2, t1, t2 = storage_coefficients(dt, dt_prev, bdf2)
    for i in range(nx):
        fbw = 2.0 if (not periodic and i == 0) else 1.0
        fbe = 2.0 if (not periodic and i == nx - 1) else 1.0
        for j in range(nz):
            hw = wk[HX, i, j]
            he = wk[HX, i + 1, j]
            hs = wk[HZ, i, j]
            hn = wk[HZ, i, j + 1]
            gw = fbw * ax * hw * hw * hw
            ge = fbe * ax * he * he * he
            gs = az * hs * hs * hs
            gn = az * hn * hn * hn
            if j == 0:
                gs = 2.0 * gs if zdir else 0.0
            if j == nz - 1:
                gn = 2.0 * gn if zdir else 0.0
            cw = u_mean * hw * dz
            ce = u_mean * he * dz
            wk[GX, i, j] = gw
            wk[CX, i, j] = cw
            wk[GZ, i, j] = gs
            if i == nx - 1:
                wk[GX, nx, j] = ge
                wk[CX, nx, j] = ce
            if j == nz - 1:
                wk[GZ, i, nz] = gn
            if transient:
                h = wk[HAVG, i, j]
                hd = wk[HDOT, i, j]
                s1 = area * a0 * h
                b = area * (c1 * theta_prev[i, j] * (h - t1 * hd))
                if c2 != 0.0:
                    b -= area * (c2 * theta_prev2[i, j] * (h - t2 * hd))
            else:
                s1 = area * wk[HDOT, i, j]
                b = 0.0
            wk[S1, i, j] = s1
            wk[S0, i, j] = b
            if fixed[i, j] != 0:
                for k in range(NK):
                    co[i, j, k] = 0.0
                co[i, j, K_B] = pfix[i, j]
                continue
            g = gw + ge + gs + gn
            cc = max(ce, 0.0) + max(-cw, 0.0) + max(s1, 0.0)
            aw, ae, inw, ine = gw, ge, max(cw, 0.0), max(-ce, 0.0)
            if not periodic:
                if i == 0:
                    b += gw * bc[1] + inw * bc[3]
                    aw = 0.0
                    inw = 0.0
                if i == nx - 1:
                    b += ge * bc[2] + ine * bc[4]
                    ae = 0.0
                    ine = 0.0
            a_s, a_n = gs, gn
            if j == 0:
                b += gs * bc[6]
                a_s = 0.0
            if j == nz - 1:
                b += gn * bc[7]
                a_n = 0.0
            ig = 1.0 / g if g > 0.0 else 0.0
            co[i, j, K_WW] = aw * ig
            co[i, j, K_WE] = ae * ig
            co[i, j, K_WS] = a_s * ig
            co[i, j, K_WN] = a_n * ig
            co[i, j, K_VW] = inw * ig
            co[i, j, K_VE] = ine * ig
            co[i, j, K_B] = (b - cc) * ig
            co[i, j, K_SN] = -min(s1, 0.0) * ig
            co[i, j, K_R] = g / cc if cc * 1e30 > g else 1e30
            co[i, j, K_G] = g


@njit(cache=True, fastmath=True)
def face_fluxes(
    wk: np.ndarray,
    nx: int,
    nz: int,
    bc: np.ndarray,
    p: np.ndarray,
    th: np.ndarray,
    qx: np.ndarray,
    qz: np.ndarray,
) -> None:
    """Volume fluxes [m³/s] through every x-face qx (nx+1, nz; + along x) and z-face qz
    (nx, nz+1; + along z), using the same upwinding as the cell balance."""
    periodic = bc[0] != 0.0
    for i in range(nx + 1):
        for j in range(nz):
            if periodic:
                iw = i - 1 if i > 0 else nx - 1
                ie = i if i < nx else 0
                pw, tw, pe, te = p[iw, j], th[iw, j], p[ie, j], th[ie, j]
            else:
                if i == 0:
                    pw, tw = bc[1], bc[3]
                else:
                    pw, tw = p[i - 1, j], th[i - 1, j]
                if i == nx:
                    pe, te = bc[2], bc[4]
                else:
                    pe, te = p[i, j], th[i, j]
            cx = wk[CX, i, j]
            tup = tw if cx >= 0.0 else te
            qx[i, j] = cx * tup - wk[GX, i, j] * (pe - pw)
    for i in range(nx):
        for j in range(nz + 1):
            ps = p[i, j - 1] if j > 0 else bc[6]
            pn = p[i, j] if j < nz else bc[7]
            qz[i, j] = -wk[GZ, i, j] * (pn - ps)


guard(assemble, [_relaxation])
