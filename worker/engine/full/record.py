"""The recorded row of one full-fidelity time step: its column layout and the compiled fill.

Columns (SI): time, rotor angle; displacement (relative to the mount) and absolute velocity at
the rotor's first and last node; housing output displacement and normal velocity; the power
bookkeeping of the energy theorem (drive power against the inner films, external power of
unbalance, gravity and mount motion, structural damping, film friction, kinetic + strain
energy), then per bearing: journal and ring centres, ring speed, eccentricity ratios, peak
pressures, minimum film thicknesses, film powers, film loads and contact loads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from worker.engine.full.kernels import FC, FX, FY, HMIN, PMAX, POW, T_IN

(C_T, C_ANG, C_X0, C_Y0, C_VX0, C_VY0, C_XN, C_YN, C_VXN, C_VYN, C_HU, C_HV,
 C_PDRIVE, C_PEXT, C_PDAMP, C_PFILM, C_ENERGY) = range(17)
C_B0 = 17
(B_XJ, B_YJ, B_XR, B_YR, B_OMR, B_EPSI, B_EPSO, B_PI, B_PO, B_HI, B_HO, B_POWI, B_POWO,
 B_WI, B_WO, B_FCI, B_FCO) = range(17)
B_STRIDE = 17
N_COLS = C_B0 + 2 * B_STRIDE


def bearing_column(rows: np.ndarray, k: int, col: int) -> np.ndarray:
    """Column ``col`` (a ``B_*``) of bearing k (0: compressor side) over recorded rows."""
    return rows[:, C_B0 + B_STRIDE * k + col]


@njit(nogil=True, cache=True, inline="always")
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(nogil=True, cache=True)
def fill_row(row: np.ndarray, t: float, phi: float, y: np.ndarray, out: np.ndarray, om: float,
             unb_scale: float, v_base: np.ndarray, a_base: np.ndarray, out_dir: np.ndarray,
             end_rows: np.ndarray, h_out: np.ndarray, n_r: int, n_h: int,
             unb_cos: np.ndarray, unb_sin: np.ndarray, f_grav: np.ndarray,
             weight_xy: np.ndarray, D: np.ndarray, K: np.ndarray, mass: np.ndarray,
             J_R: np.ndarray, journal_rows: np.ndarray, E_all: np.ndarray,
             c_film: np.ndarray) -> None:
    """Fill ``row`` (N_COLS) for the state y = [u, u̇, Ω_R] at t (rotor angle phi, speed om).
    end_rows (4, n_r): x, y of node 0 then of the last node; h_out (n_h,): the housing output
    row; v_base, a_base (2): mount velocity and acceleration; out (4 × N_OUT): film outputs;
    E_all (8, n_d): film kinematic maps in film order; c_film (4): clearances."""
    n_d = mass.shape[0]
    u = y[:n_d]
    v = y[n_d:2 * n_d]
    omr = y[2 * n_d:]
    row[C_T] = t
    row[C_ANG] = phi
    for j, c in ((0, C_X0), (2, C_XN)):
        for a in range(2):
            x = 0.0
            dx = 0.0
            for i in range(n_r):
                x += end_rows[j + a, i] * u[i]
                dx += end_rows[j + a, i] * v[i]
            row[c + a] = x
            row[c + 2 + a] = dx + v_base[a]
    if n_h > 0:
        hu = 0.0
        hv = 0.0
        for i in range(n_h):
            hu += h_out[i] * u[n_r + i]
            hv += h_out[i] * v[n_r + i]
        row[C_HU] = hu
        row[C_HV] = hv + v_base[0] * out_dir[0] + v_base[1] * out_dir[1]
    s = unb_scale * om * om
    cph = math.cos(phi)
    sph = math.sin(phi)
    pext = 0.0
    pdamp = 0.0
    energy = 0.0
    for i in range(n_d):
        f = (s * (cph * unb_cos[i] + sph * unb_sin[i]) + f_grav[i]
             - a_base[0] * weight_xy[0, i] - a_base[1] * weight_xy[1, i])
        pext += f * v[i]
        pdamp += v[i] * _dot(D[i], v)
        energy += 0.5 * (mass[i] * v[i] * v[i] + u[i] * _dot(K[i], u))
    for k in range(omr.shape[0]):
        energy += 0.5 * J_R[k] * omr[k] * omr[k]
    row[C_PEXT] = pext
    row[C_PDAMP] = pdamp
    row[C_ENERGY] = energy
    pdrive = 0.0
    pfilm = 0.0
    for k in range(2):
        fi = out[2 * k]
        fo = out[2 * k + 1]
        pdrive -= fi[T_IN] * om  # torque the drive supplies against the inner film
        pfilm += fi[POW] + fo[POW]
        o = C_B0 + B_STRIDE * k
        for a in range(2):
            xj = 0.0
            for i in range(n_r):
                xj += journal_rows[2 * k + a, i] * u[i]
            row[o + B_XJ + a] = xj
            row[o + B_XR + a] = u[n_r + n_h + 2 * k + a]
        ei = math.hypot(_dot(E_all[4 * k], u), _dot(E_all[4 * k + 1], u))
        eo = math.hypot(_dot(E_all[4 * k + 2], u), _dot(E_all[4 * k + 3], u))
        row[o + B_OMR] = omr[k]
        row[o + B_EPSI] = ei / c_film[2 * k]
        row[o + B_EPSO] = eo / c_film[2 * k + 1]
        row[o + B_PI] = fi[PMAX]
        row[o + B_PO] = fo[PMAX]
        row[o + B_HI] = fi[HMIN]
        row[o + B_HO] = fo[HMIN]
        row[o + B_POWI] = fi[POW]
        row[o + B_POWO] = fo[POW]
        row[o + B_WI] = math.hypot(fi[FX], fi[FY])
        row[o + B_WO] = math.hypot(fo[FX], fo[FY])
        row[o + B_FCI] = fi[FC]
        row[o + B_FCO] = fo[FC]
    row[C_PDRIVE] = pdrive
    row[C_PFILM] = pfilm
