"""Film thickness of a journal-type film on the cell-centred (θ, z) grid.

    h(θ, z) = c − (e_x + a_x z) cos θ − (e_y + a_y z) sin θ + δ(θ, z)              [m]
    ∂h/∂t   = −(ė_x + ȧ_x z) cos θ − (ė_y + ȧ_y z) sin θ                           [m/s]

e = centre of the inner surface relative to the outer one [m]; a = (a_x, a_y) = de/dz, the tilt
(misalignment) slopes [rad]; z from the film's mid-plane [m]; δ an optional additive field
(deformation, grooves, measured bore) given at cell centres and averaged to faces.
Thin-film (first-order in e/R) geometry: h_min at θ = atan2(e_y, e_x).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, fastmath=True)
def journal_thickness(
    c: float,
    ex: float,
    ey: float,
    ax: float,
    ay: float,
    dex: float,
    dey: float,
    dax: float,
    day: float,
    trig: np.ndarray,
    zz: np.ndarray,
    extra: np.ndarray,
    h: np.ndarray,
    hdot: np.ndarray,
    hx: np.ndarray,
    hz: np.ndarray,
    h_floor: float,
    nx: int,
    nz: int,
    havg: np.ndarray,
) -> None:
    """Fill h, ∂h/∂t at cells (nx, nz), h at θ-faces hx (nx+1, nz) and z-faces hz (nx, nz+1).

    trig rows: cos θ_i, sin θ_i (cells), cos θ_{i−1/2}, sin θ_{i−1/2} (faces, nx+1 entries).
    ``havg`` and ``hdot`` are cell averages over θ (⟨cos θ⟩ = σ cos θ_i, σ = sinc(Δθ/2)), the
    finite-volume film content and its rate; ``h`` is the point value at the cell centre.
    zz rows: z_j (cells, nz entries), z_{j−1/2} (faces, nz+1 entries). Face gaps used for the
    flow coefficients are floored at ``h_floor`` (the cell gap ``h`` is not). δ at faces: mean
    of the two cells; at the film ends linearly extrapolated from the two last cells.
    """
    half = math.pi / nx
    sig = math.sin(half) / half
    for i in range(nx):
        ci = trig[0, i]
        si = trig[1, i]
        for j in range(nz):
            z = zz[0, j]
            d = (ex + ax * z) * ci + (ey + ay * z) * si
            h[i, j] = c - d + extra[i, j]
            havg[i, j] = c - sig * d + extra[i, j]
            hdot[i, j] = -sig * ((dex + dax * z) * ci + (dey + day * z) * si)
    for i in range(nx + 1):
        cf = trig[2, i]
        sf = trig[3, i]
        iw = i - 1 if i > 0 else nx - 1
        ie = i if i < nx else 0
        for j in range(nz):
            z = zz[0, j]
            v = c - (ex + ax * z) * cf - (ey + ay * z) * sf + 0.5 * (extra[iw, j] + extra[ie, j])
            hx[i, j] = v if v > h_floor else h_floor
    for i in range(nx):
        ci = trig[0, i]
        si = trig[1, i]
        for j in range(nz + 1):
            z = zz[1, j]
            if 0 < j < nz:
                dz_ = 0.5 * (extra[i, j - 1] + extra[i, j])
            elif nz == 1:
                dz_ = extra[i, 0]
            elif j == 0:  # end faces: linear extrapolation of δ from the two last cells
                dz_ = 1.5 * extra[i, 0] - 0.5 * extra[i, 1]
            else:
                dz_ = 1.5 * extra[i, nz - 1] - 0.5 * extra[i, nz - 2]
            v = c - (ex + ax * z) * ci - (ey + ay * z) * si + dz_
            hz[i, j] = v if v > h_floor else h_floor
