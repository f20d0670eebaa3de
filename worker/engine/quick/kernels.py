"""Numba right-hand side and observables of the quick model (rigid rotor + 2 floating rings).

State y (18): rotor [x_g, y_g, a, b, ẋ_g, ẏ_g, ȧ, ḃ], then per bearing k (base 8 + 5k)
[x_R, y_R, ẋ_R, ẏ_R, Ω_R]. Rotor spin Ω is imposed (p[P_OMEGA]).

    m ẍ_g = ΣF_x ;  m ÿ_g = ΣF_y − m g
    I_d ä = Σ s_i F_x,i − I_p Ω ḃ ;  I_d b̈ = Σ s_i F_y,i + I_p Ω ȧ     (s_i from the CG)
    m_R r̈_R = F_outer,on ring − F_inner,on journal − m_R g ŷ
    J_R Ω̇_R = T_inner film,on ring bore + T_outer film,on ring
Spin on a ramp: Ω(t) = Ω₀ + Ω̇ τ, rotor angle ϑ = ϑ₀ + Ω₀ τ + ½ Ω̇ τ², τ = t − t₀ (Ω̇ = 0 when
held). Unbalance on disk d: u Ω² (cos(ϑ + φ), sin(ϑ + φ)) + u Ω̇ (−sin, cos).
Inner film: inner surface = journal (rotor at the bearing node, Ω), outer = ring bore (Ω_R).
Outer film: inner surface = ring outer surface (Ω_R), outer = rigid housing at rest.
rhs returns 1 + 2k + f (f = 0 inner, 1 outer) when a film reaches ε ≥ EPS_CONTACT.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from worker.engine.films.short_bearing import EPS_CONTACT, short_bearing_film
from worker.engine.integrate import OBS_SIG, RHS_SIG

# ---- parameter vector layout
P_OMEGA, P_M, P_ID, P_IP, P_G, P_ND, P_NG, P_S0, P_SN, P_OMDOT, P_T0, P_PHI0 = range(12)
P_B0 = 12
B_STRIDE = 12
B_S, B_RI, B_LI, B_CI, B_MUI, B_RO, B_LO, B_CO, B_MUO, B_MR, B_JR = range(11)
P_D0 = P_B0 + 2 * B_STRIDE
D_STRIDE = 3
N_STATE = 18

# ---- observable columns
O_END0 = 0  # node 0: x, y, vx, vy
O_ENDN = 4  # last node: x, y, vx, vy
O_B0 = 8
O_STRIDE = 14
(OB_XJ, OB_YJ, OB_XR, OB_YR, OB_OMR, OB_EPSI, OB_EPSO, OB_PI, OB_PO, OB_POWI, OB_POWO,
 OB_TJ, OB_TRI, OB_TRO) = range(14)
O_ANGLE = O_B0 + 2 * O_STRIDE  # rotor angle ϑ (rad, unwrapped), then spin Ω (rad/s)
O_OMEGA = O_ANGLE + 1
N_OBS = O_OMEGA + 1


@njit(cache=True)
def _gauss(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The half-circle quadrature rule stored at the end of p: x, w, cos φ, sin φ."""
    nd = int(p[P_ND])
    ng = int(p[P_NG])
    g0 = P_D0 + D_STRIDE * nd
    return (p[g0:g0 + ng], p[g0 + ng:g0 + 2 * ng], p[g0 + 2 * ng:g0 + 3 * ng],
            p[g0 + 3 * ng:g0 + 4 * ng])


@njit(cache=True)
def _bearing_films(y, p, k, om, xg_n, wg_n, cg_n, sg_n, refine):
    """Bearing k: journal point (x, y, ẋ, ẏ at the bearing's axial position s), ring state
    (x, y, ẋ, ẏ, Ω_R) and both short-bearing films (inner: journal ↔ ring, outer: ring ↔
    housing), as ``short_bearing_film`` returns them; returns (s, journal 4, ring 5, inner,
    outer)."""
    q = P_B0 + B_STRIDE * k
    s = p[q + B_S]
    xj = y[0] + s * y[2]
    yj = y[1] + s * y[3]
    vxj = y[4] + s * y[6]
    vyj = y[5] + s * y[7]
    r0 = 8 + 5 * k
    xr = y[r0]
    yr = y[r0 + 1]
    vxr = y[r0 + 2]
    vyr = y[r0 + 3]
    omr = y[r0 + 4]
    fi = short_bearing_film(
        xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr,
        p[q + B_RI], p[q + B_LI], p[q + B_CI], p[q + B_MUI], xg_n, wg_n, cg_n, sg_n, refine)
    fo = short_bearing_film(
        xr, yr, vxr, vyr, omr, 0.0,
        p[q + B_RO], p[q + B_LO], p[q + B_CO], p[q + B_MUO], xg_n, wg_n, cg_n, sg_n, refine)
    return s, xj, yj, vxj, vyj, xr, yr, vxr, vyr, omr, fi, fo


@njit(RHS_SIG, cache=True)
def quick_rhs(t, y, dy, p):
    """dy = f(t, y) of the quick model; returns 0 or a film-contact code."""
    tau = t - p[P_T0]
    omdot = p[P_OMDOT]
    om = p[P_OMEGA] + omdot * tau
    m = p[P_M]
    Id = p[P_ID]
    Ip = p[P_IP]
    g = p[P_G]
    xg_n, wg_n, cg_n, sg_n = _gauss(p)
    Fx = 0.0
    Fy = -m * g
    Ma = 0.0
    Mb = 0.0
    nd = int(p[P_ND])
    om2 = om * om
    phi0 = p[P_PHI0] + (p[P_OMEGA] + 0.5 * omdot * tau) * tau
    for d in range(nd):
        q = P_D0 + D_STRIDE * d
        s = p[q]
        u = p[q + 1]
        ph = phi0 + p[q + 2]
        c = math.cos(ph)
        sn = math.sin(ph)
        fx = u * (om2 * c - omdot * sn)
        fy = u * (om2 * sn + omdot * c)
        Fx += fx
        Fy += fy
        Ma += s * fx
        Mb += s * fy
    code = 0
    for k in range(2):
        q = P_B0 + B_STRIDE * k
        r0 = 8 + 5 * k
        s, _xj, _yj, _vxj, _vyj, _xr, _yr, vxr, vyr, _omr, fi, fo = _bearing_films(
            y, p, k, om, xg_n, wg_n, cg_n, sg_n, False)
        fix, fiy, _tij, tir, _pi, epsi = fi
        fox, foy, tor, _tho, _po, epso = fo
        if code == 0:
            if epsi >= EPS_CONTACT:
                code = 1 + 2 * k
            elif epso >= EPS_CONTACT:
                code = 2 + 2 * k
        Fx += fix
        Fy += fiy
        Ma += s * fix
        Mb += s * fiy
        mr = p[q + B_MR]
        dy[r0] = vxr
        dy[r0 + 1] = vyr
        dy[r0 + 2] = (fox - fix) / mr
        dy[r0 + 3] = (foy - fiy) / mr - g
        dy[r0 + 4] = (tir + tor) / p[q + B_JR]
    dy[0] = y[4]
    dy[1] = y[5]
    dy[2] = y[6]
    dy[3] = y[7]
    dy[4] = Fx / m
    dy[5] = Fy / m
    # on a ramp the spin-up adds I_p Ω̇ (a, b) terms: d(I_p Ω a)/dt
    dy[6] = (Ma - Ip * om * y[7] - Ip * omdot * y[3]) / Id
    dy[7] = (Mb + Ip * om * y[6] + Ip * omdot * y[2]) / Id
    return code


@njit(OBS_SIG, cache=True)
def quick_obs(t, y, p, row):
    """One row of observables (see the O_* / OB_* column constants); SI units."""
    tau = t - p[P_T0]
    om = p[P_OMEGA] + p[P_OMDOT] * tau
    row[O_ANGLE] = p[P_PHI0] + (p[P_OMEGA] + 0.5 * p[P_OMDOT] * tau) * tau
    row[O_OMEGA] = om
    xg_n, wg_n, cg_n, sg_n = _gauss(p)
    s0 = p[P_S0]
    sn = p[P_SN]
    row[O_END0] = y[0] + s0 * y[2]
    row[O_END0 + 1] = y[1] + s0 * y[3]
    row[O_END0 + 2] = y[4] + s0 * y[6]
    row[O_END0 + 3] = y[5] + s0 * y[7]
    row[O_ENDN] = y[0] + sn * y[2]
    row[O_ENDN + 1] = y[1] + sn * y[3]
    row[O_ENDN + 2] = y[4] + sn * y[6]
    row[O_ENDN + 3] = y[5] + sn * y[7]
    for k in range(2):
        _s, xj, yj, vxj, vyj, xr, yr, vxr, vyr, omr, fi, fo = _bearing_films(
            y, p, k, om, xg_n, wg_n, cg_n, sg_n, True)
        fix, fiy, tij, tir, pi, epsi = fi
        fox, foy, tor, _tho, po, epso = fo
        o = O_B0 + O_STRIDE * k
        row[o + OB_XJ] = xj
        row[o + OB_YJ] = yj
        row[o + OB_XR] = xr
        row[o + OB_YR] = yr
        row[o + OB_OMR] = omr
        row[o + OB_EPSI] = epsi
        row[o + OB_EPSO] = epso
        row[o + OB_PI] = pi
        row[o + OB_PO] = po
        # dissipation = −(work rate of the film on both surfaces)
        row[o + OB_POWI] = -(fix * (vxj - vxr) + fiy * (vyj - vyr) + tij * om + tir * omr)
        row[o + OB_POWO] = -(fox * vxr + foy * vyr + tor * omr)
        row[o + OB_TJ] = tij
        row[o + OB_TRI] = tir
        row[o + OB_TRO] = tor
    return 0
