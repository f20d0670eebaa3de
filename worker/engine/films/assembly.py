"""The fast path's gap, storage and sweep coefficients, computed slot by slot in one pass.

Slot x = (par·n_θ + g)·W + m of the packed layout (``fast.relax_rb``: W = ⌈n_z/2⌉, g =
``column_position(i)`` − 1) holds cell (i, j = 2m + par). ``assemble_packed`` computes
all of a slot's coefficients from the analytic geometry of its own cell and four faces (each
face gap twice, once for each cell it bounds): the same discretisation as
``thickness.journal_thickness`` + ``fv.assemble`` (docs/films.md),

    h_f = c − (e_x + a_x z) cos θ_f − (e_y + a_y z) sin θ_f + δ_f ≥ h_floor on each face,
    G_w,e = k_x h_f³ Δz/(12 μ R Δθ), G_s,n = k_z h_f³ R Δθ/(12 μ Δz) (×2 at a film end),
    Couette C_w,e = U_m h_f Δz, storage s1, s0 from the cell averages of h and ∂h/∂t,

with the face angles θ ∓ Δθ/2 rotated from the cell's (cos, sin) and the face z = z ∓ Δz/2,
so that a slot reads only its cell's cos θ, sin θ and z, the extra gap at its cell and faces
(outer films) and its θ of the two accepted levels: the ``inputs`` planes. LLVM vectorises the
loop only while it reads one array and writes one (the runtime alias checks of more planes
exceed its limit), so the float32 copy of the coefficients is a second loop
(``single_copy``). Results agree with the stage-by-stage assembly to rounding."""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numba import njit

from .cache_guard import guard
from .fv import storage_coefficients
from .step import (
    P_AX,
    P_AY,
    P_BDF,
    P_C,
    P_DAX,
    P_DAY,
    P_DEX,
    P_DEY,
    P_DT,
    P_DTPREV,
    P_DX,
    P_DZ,
    P_EX,
    P_EY,
    P_HFLOOR,
    P_KX,
    P_KZ,
    P_MU,
    P_UIN,
    P_UOUT,
)

# planes of the per-slot inputs: the cell's cos θ, sin θ, z (fixed per grid); the extra gap
# δ at the cell and its west, east, south, north faces (``packed_extra``); θ of the last two
# accepted levels (``gather_levels``)
I_CI, I_SI, I_ZC, I_XC, I_XW, I_XE, I_XS, I_XN, I_T1, I_T2 = range(10)
N_INPUTS = 10
C_H = 8  # the plane after the eight sweep coefficients: the cell gap h [m] (for the outputs)
N_PLANES = 9  # planes of the coefficient array c8 (``fast.packed_shapes``)
R32_CAP = 1e20  # cap of the θ coefficient C_R in float32 (|p*| up to 1e15 Pa where surfaces
# overlap: C_R·p* must stay finite; clamped to [0, 1] the θ is the same unless |p*| < 1e-20)


@njit(cache=True, inline="always")
def column_position(i: int, nb: int) -> int:
    """Position of θ-column i in the packed state (1 … n_θ; 0 and n_θ + 1 are ghosts); nb =
    n_θ/2. The column's slots sit at ``column_position`` − 1."""
    if i % 2 == 0:
        return 1 + i // 2
    return 1 + nb + ((i + 1) // 2) % nb


@njit(cache=True, inline="always")
def slot_of(i: int, j: int, nx: int, w: int) -> int:
    """Slot of cell (i, j) in the packed layout (w = ⌈n_z/2⌉)."""
    return ((j & 1) * nx + column_position(i, nx // 2) - 1) * w + (j >> 1)


def slot_count(nx: int, nz: int) -> int:
    """Slots of the packed layout: 2·n_θ·⌈n_z/2⌉ (one unused slot per column for odd n_z)."""
    return 2 * nx * ((nz + 1) // 2)


def slot_cells(nx: int, nz: int) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) of every slot; j = n_z marks an unused slot (odd n_z)."""
    w = (nz + 1) // 2
    ii = np.zeros(slot_count(nx, nz), dtype=np.int64)
    jj = np.full_like(ii, nz)
    for i in range(nx):
        for j in range(nz):
            ii[slot_of(i, j, nx, w)] = i
            jj[slot_of(i, j, nx, w)] = j
        if nz % 2 == 1:  # the column's unused slot (parity 1, slot W − 1)
            ii[slot_of(i, nz, nx, w)] = i
    return ii, jj


def new_inputs(theta: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The inputs planes (N_INPUTS, slots) for cell angles ``theta`` (n_θ, even) and cell
    centres ``z`` (n_z): the fixed planes filled (an unused slot repeats its column's last
    cell), δ = 0, θ levels 1."""
    nx, nz = theta.size, z.size
    ii, jj = slot_cells(nx, nz)
    jc = np.minimum(jj, nz - 1)
    out = np.zeros((N_INPUTS, ii.size))
    out[I_CI] = np.cos(theta[ii])
    out[I_SI] = np.sin(theta[ii])
    out[I_ZC] = z[jc]
    out[I_T1:] = 1.0
    return out


@njit(cache=True, fastmath=True)
def packed_extra(extra: np.ndarray, inputs: np.ndarray) -> None:
    """The extra gap δ (n_θ, n_z) at each slot's cell and faces (planes I_XC … I_XN): θ-faces
    the mean of the two cells (periodic), interior z-faces likewise, film-end z-faces
    extrapolated linearly (``thickness.journal_thickness``)."""
    nx, nz = extra.shape
    w = (nz + 1) // 2
    for i in range(nx):
        iw = i - 1 if i > 0 else nx - 1
        ie = i + 1 if i < nx - 1 else 0
        for j in range(nz):
            x = slot_of(i, j, nx, w)
            e = extra[i, j]
            inputs[I_XC, x] = e
            inputs[I_XW, x] = 0.5 * (extra[iw, j] + e)
            inputs[I_XE, x] = 0.5 * (e + extra[ie, j])
            if nz == 1:
                inputs[I_XS, x] = e
                inputs[I_XN, x] = e
            else:
                inputs[I_XS, x] = (0.5 * (extra[i, j - 1] + e) if j > 0
                                   else 1.5 * e - 0.5 * extra[i, 1])
                inputs[I_XN, x] = (0.5 * (e + extra[i, j + 1]) if j < nz - 1
                                   else 1.5 * e - 0.5 * extra[i, nz - 2])
        if nz % 2 == 1:  # the unused slot repeats the column's last cell (as ``new_inputs``)
            for p in range(I_XC, I_XN + 1):
                inputs[p, slot_of(i, nz, nx, w)] = inputs[p, slot_of(i, nz - 1, nx, w)]


@njit(cache=True, fastmath=True)
def clear_extra(inputs: np.ndarray) -> None:
    """δ = 0 in the extra-gap planes (a solve without an extra gap after one with)."""
    for p in range(I_XC, I_XN + 1):
        for x in range(inputs.shape[1]):
            inputs[p, x] = 0.0


@njit(cache=True, fastmath=True)
def gather_levels(acc: np.ndarray, acc2: np.ndarray, inputs: np.ndarray) -> None:
    """θ of the two accepted levels (n_θ, n_z + 2, 2 each) into planes I_T1, I_T2."""
    nx = acc.shape[0]
    nz = acc.shape[1] - 2
    w = (nz + 1) // 2
    for i in range(nx):
        for j in range(nz):
            x = slot_of(i, j, nx, w)
            inputs[I_T1, x] = acc[i, j + 1, 1]
            inputs[I_T2, x] = acc2[i, j + 1, 1]


@njit(cache=True, fastmath=True, inline="always")
def slot_faces(
    ci: float, si: float, zc: float, g: tuple, xc: float, xw: float, xe: float, xs: float,
    xn: float,
) -> tuple[float, float, float, float, float, float]:
    """A slot's cell gap h, the centre line's offset d = (e_x + a_x z) cos θ + (e_y + a_y z)
    sin θ, and the west, east, south, north face gaps (≥ h_floor) [m]; g = (c, h_floor, e_x,
    e_y, a_x, a_y, cos Δθ/2, sin Δθ/2, Δz/2) (``geometry``), xc … xn the extra gap at the cell
    and faces."""
    c, hf, ex, ey, tx, ty, ch, sh, hdz = g
    ax = ex + tx * zc
    ay = ey + ty * zc
    d = ax * ci + ay * si
    # cos, sin of θ ∓ Δθ/2
    cw = ci * ch + si * sh
    sw = si * ch - ci * sh
    ce = ci * ch - si * sh
    se = si * ch + ci * sh
    hw = max(c - ax * cw - ay * sw + xw, hf)
    he = max(c - ax * ce - ay * se + xe, hf)
    zs = zc - hdz
    zn = zc + hdz
    hs = max(c - (ex + tx * zs) * ci - (ey + ty * zs) * si + xs, hf)
    hn = max(c - (ex + tx * zn) * ci - (ey + ty * zn) * si + xn, hf)
    return c - d + xc, d, hw, he, hs, hn


@njit(cache=True, fastmath=True, inline="always")
def storage(havg: float, hdot: float, th1: float, th2: float, k: tuple) -> tuple[float, float]:
    """A cell's storage terms (s1, s0) from its cell-average gap and rate and its θ at the
    last two accepted levels (``fv.storage_coefficients``); k = (A a0, A for a steady
    film's squeeze else 0, A c1, A c2, t1, t2) (``_constants``)."""
    st_w, st_s, ac1, ac2, t1, t2 = k
    return (st_w * havg + st_s * hdot,
            ac1 * th1 * (havg - t1 * hdot) - ac2 * th2 * (havg - t2 * hdot))


@njit(cache=True, inline="always")
def geometry(P: np.ndarray, nx: int) -> tuple:
    """``slot_faces``' g from a solver's parameter vector P (locals: a loop that read P would
    reload it after every store, since P might alias the arrays written)."""
    half = math.pi / nx
    return (P[P_C], P[P_HFLOOR], P[P_EX], P[P_EY], P[P_AX], P[P_AY], math.cos(half),
            math.sin(half), 0.5 * P[P_DZ])


@njit(cache=True, fastmath=True, inline="always")
def end_flags(zc: float, zlo: float, zhi: float) -> tuple[float, float]:
    """(1 if the cell touches the film end z = −L/2 else 0, the same for +L/2): z below the
    midpoint of the first two cell centres (zlo), above that of the last two (zhi)."""
    return (1.0 if zc < zlo else 0.0), (1.0 if zc > zhi else 0.0)


@njit(cache=True, fastmath=True, inline="always")
def _constants(P: np.ndarray, bc: np.ndarray, inputs: np.ndarray, nx: int, nz: int) -> tuple:
    """The per-solve constants of ``assemble_packed``'s loop besides ``geometry``, in this
    order (``packed_loads`` indexes them): 0–3 ė_x, ė_y, ȧ_x, ȧ_y; 4, 5 the z below / above
    which a cell touches a film end (midpoints of the first and last two cell centres); 6, 7
    the Poiseuille factors k_x Δz/(12 μ R Δθ), k_z R Δθ/(12 μ Δz); 8 the end-face factor (2
    for a pressure end, 0 sealed); 9 U_m Δz; 10 U_m ≥ 0; 11 sin(Δθ/2)/(Δθ/2) (cell averages
    of cos, sin); 12, 13 the end pressures."""
    mu = P[P_MU]
    dx = P[P_DX]
    dz = P[P_DZ]
    half = math.pi / nx
    u_mean = 0.5 * (P[P_UIN] + P[P_UOUT])
    hdz = 0.5 * dz
    zc0 = inputs[I_ZC, 0]  # cell (0, 0)
    zc1 = inputs[I_ZC, slot_of(0, nz - 1, nx, (nz + 1) // 2)]
    return (P[P_DEX], P[P_DEY], P[P_DAX], P[P_DAY], zc0 + hdz if nz > 1 else 1e300,
            zc1 - hdz if nz > 1 else -1e300, P[P_KX] * dz / (12.0 * mu * dx),
            P[P_KZ] * dx / (12.0 * mu * dz), 2.0 if bc[5] == 0.0 else 0.0, u_mean * dz,
            not (u_mean < 0.0), math.sin(half) / half, bc[6], bc[7])


@njit(cache=True, inline="always")
def storage_constants(P: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """``storage``'s k for a solver's parameter vector P (implicit Euler or BDF2 by
    P[P_BDF]; a steady film's s1 = A ∂h̄/∂t)."""
    area = P[P_DX] * P[P_DZ]
    a0, c1, c2, t1, t2 = storage_coefficients(P[P_DT], P[P_DTPREV], P[P_BDF] != 0.0)
    return area * a0, 0.0 if P[P_DT] > 0.0 else area, area * c1, area * c2, t1, t2


@njit(cache=True, fastmath=True, error_model="numpy")
def assemble_packed(P: np.ndarray, bc: np.ndarray, inputs: np.ndarray, c8: np.ndarray,
                    nx: int, nz: int) -> bool:
    """The sweep coefficients c8[C_B … C_R] and the cell gap c8[C_H] of every slot from the
    inputs planes (extra gap and θ levels filled); unused slots (odd n_z) get zero
    coefficients. Feed cells are not patched here. Returns whether any s1 < 0 (then the sweep
    needs the θ_P coefficient). One loop body without tuple-returning helpers, P read into
    locals, error_model 'numpy' (the division is guarded; Python's zero-division check): each
    of these kept LLVM from vectorising it (measured 17 against 5 µs at 64×16)."""
    ns = inputs.shape[1]
    geo = geometry(P, nx)
    c = geo[0]
    (dex, dey, dtx, dty, zlo, zhi, ax_, az_, zend, cu, forward, sig, pz0,
     pz1) = _constants(P, bc, inputs, nx, nz)
    sk = storage_constants(P)
    neg = 0.0
    for x in range(ns):
        ci = inputs[I_CI, x]
        si = inputs[I_SI, x]
        zc = inputs[I_ZC, x]
        xc = inputs[I_XC, x]
        h, d, hw, he, hs, hn = slot_faces(ci, si, zc, geo, xc, inputs[I_XW, x],
                                          inputs[I_XE, x], inputs[I_XS, x], inputs[I_XN, x])
        j0, j1 = end_flags(zc, zlo, zhi)
        gw = ax_ * hw * hw * hw
        ge = ax_ * he * he * he
        gs = (1.0 + (zend - 1.0) * j0) * (az_ * hs * hs * hs)
        gn = (1.0 + (zend - 1.0) * j1) * (az_ * hn * hn * hn)
        cw = cu * hw
        ce = cu * he
        havg = c - sig * d + xc  # cell averages
        hdot = -sig * ((dex + dtx * zc) * ci + (dey + dty * zc) * si)
        s1, s0 = storage(havg, hdot, inputs[I_T1, x], inputs[I_T2, x], sk)
        neg += 1.0 if s1 < 0.0 else 0.0
        s1p = max(s1, 0.0)
        cc = (ce + s1p) if forward else (s1p - cw)
        vu = cw if forward else -ce
        g = (gw + ge) + (gs + gn)
        b = s0 + gs * pz0 * j0 + gn * pz1 * j1
        # 1/G and G/C from one division
        gg = max(g, 1e-150)
        cq = max(cc, 1e-150)
        r_ = 1.0 / max(gg * cq, 1e-300)
        ig = cq * r_ if g > 0.0 else 0.0
        c8[0, x] = (b - cc) * ig
        c8[1, x] = gw * ig
        c8[2, x] = ge * ig
        c8[3, x] = vu * ig
        c8[4, x] = max(-s1, 0.0) * ig
        c8[5, x] = gs * (1.0 - j0) * ig
        c8[6, x] = gn * (1.0 - j1) * ig
        c8[7, x] = gg * gg * r_ if cc * 1e30 > g else 1e30
        c8[C_H, x] = h
    if nz % 2 == 1:  # the unused slot of each column (parity 1, slot W − 1): no coefficients
        w = (nz + 1) // 2
        for gcol in range(nx):
            for p in range(8):
                c8[p, (nx + gcol) * w + w - 1] = 0.0
    return neg > 0.0


@njit(cache=True, fastmath=True)
def single_copy(c8: np.ndarray, c8f: np.ndarray, ns: int) -> None:
    """The float32 coefficients of the float32 sweeps (planes C_B … C_R over the ns slots),
    C_R (1e30 where a cell has no outflow) capped at R32_CAP so that C_R·p* stays finite in
    float32 (|p*| up to 1e15 Pa where surfaces overlap)."""
    for p in range(7):
        for x in range(ns):
            c8f[p, x] = np.float32(c8[p, x])
    for x in range(ns):
        c8f[7, x] = np.float32(min(c8[7, x], R32_CAP))


def _deps() -> list[ModuleType]:
    from . import fv, step

    return [fv, step]


for _f in (packed_extra, clear_extra, gather_levels, slot_faces, storage, geometry,
           storage_constants, end_flags, _constants, assemble_packed, single_copy,
           column_position, slot_of):
    guard(_f, _deps())
