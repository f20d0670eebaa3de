"""Fast path of one journal-film evaluation (``FilmSolver(kernel='fast')``, the default).

Same discretisation, sweep ordering and convergence test as the reference path
(``step.journal_step`` → ``thickness``, ``fv.assemble``, ``relaxation.relax``,
``loads.journal_outputs``); it differs only in how the work is laid out:

* one compiled call does feeds → gap → coefficients → start → sweeps → loads → power;
  the gap and the coefficients are computed in one pass, the loads in one pass with the
  per-column sums factored (results agree with the reference to rounding);
* the sweep reads 8 coefficients per cell (one 64-byte line): of the two Couette inflow
  coefficients v_W, v_E only the upstream one can be non-zero (c_x has the sign of U_m since
  h ≥ h_floor > 0), and the conductance G (used by the column correction only) is not stored;
* p* is summed as a tree (shorter dependency chain than the left-to-right sum);
* no extra-gap reads when ``extra_gap`` is None.

Periodic (journal) films only; ``coarse_every`` > 0 falls back to the reference path.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numba import njit

from ..contact import contact_pressure
from .cache_guard import guard
from .fv import CX, GX, GZ, HAVG, HDOT, HX, S0, S1, H, storage_coefficients
from .loads import (
    CAVF,
    FCX,
    FCY,
    FX,
    FY,
    HMIN,
    ITERS,
    ITERS32,
    MX,
    MY,
    PCMAX,
    PMAX,
    QEND_IN,
    QFEED,
    QSIDE,
    QX0,
    QXN,
    STORE,
    TIN,
    TOUT,
    reference_pressure,
)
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
    P_DTLAST,
    P_DTPREV,
    P_DX,
    P_DZ,
    P_EX,
    P_EXTRAP,
    P_EY,
    P_FULLSHEAR,
    P_HASX,
    P_HFLOOR,
    P_KX,
    P_KZ,
    P_LEN,
    P_MAXIT,
    P_MODE,
    P_MU,
    P_NFIX,
    P_OMEGA,
    P_OMIN,
    P_OMOUT,
    P_R,
    P_ROT,
    P_ROTLAST,
    P_TOL,
    P_TOL32,
    P_UIN,
    P_UOUT,
    feed_cells,
)

# coefficient planes of the fast sweep, c8[k, (parity·nx + column)·W + slot]
C_B, C_WW, C_WE, C_VU, C_SN, C_WS, C_WN, C_R = 0, 1, 2, 3, 4, 5, 6, 7
NC = 8
CHECK_EVERY = 2  # at least this many sweeps between convergence tests (tracking |Δ| costs ~1/4
# of a sweep; ``_sweeps_to_next_test`` places them by the observed decrease)
STALL_SWEEPS = 200  # ω safeguard interval of ``relax_rb``
MAX_SKIP = 16  # at most this many sweeps between two convergence tests
# |Δp| test floor relative to max |p|: ~450 ulp, the rounding noise of a sweep. It matters only
# where max |p| ≫ p_scale (overlapping surfaces, face gaps at h_floor, p ~ 1e15 Pa), where
# tol·p_scale can lie below what double precision resolves and the test could never be met.
ROUNDING = 1e-13
# The same floor for the single-precision sweeps (~2 ulp of float32 at max |p|).
ROUNDING32 = 2.5e-7
MAX_SWEEPS32 = 60  # a float32 stage not converged by then is discarded (float64 from the start)
EXP32 = 0x7F800000  # float32 exponent mask (inf/NaN when all set)
# float32 sweeps only where their rounding floor at the start's max |p| lies below this share of
# the hand-over change (near contact, max |p| ≫ p_scale, they stop at the floor far from the
# solution: ε 0.98 bench orbit, median sweeps 54 with them against 46 without; 47 with the rule)
F32_REACH = 0.3
R32_CAP = 1e20  # cap of the θ coefficient C_R in float32 (``_single_copy``)
POWER = 19  # out[POWER]: power loss [W] (the reference path leaves this slot 0)

Real = float | np.float32  # scalars of the sweeps (float32 in ``single_precision_sweeps``)

_U = tuple(np.uint64(k) for k in range(NC))
U_B, U_WW, U_WE, U_VU, U_SN, U_WS, U_WN, U_R = _U
U1 = _U[1]  # the next slot (parity offset)


@njit(cache=True, fastmath=True)
def feed_list(fixed: np.ndarray, nx: int, nz: int, flist: np.ndarray) -> int:
    """Flat indices i·n_z + j of the fixed (feed) cells into flist; returns their number."""
    nf = 0
    for i in range(nx):
        for j in range(nz):
            if fixed[i, j] != 0:
                flist[nf] = i * nz + j
                nf += 1
    return nf


@njit(cache=True, fastmath=True)
def gap_and_coefficients(
    P: np.ndarray,
    bc: np.ndarray,
    trig: np.ndarray,
    zz: np.ndarray,
    extra: np.ndarray,
    pfix: np.ndarray,
    flist: np.ndarray,
    nfix: int,
    theta_prev: np.ndarray,
    theta_prev2: np.ndarray,
    wk: np.ndarray,
    c8: np.ndarray,
    nx: int,
    nz: int,
    c8f: np.ndarray,
    single: bool,
) -> bool:
    """``thickness.journal_thickness`` + ``fv.assemble`` (periodic x): fills wk (H, HX, GX,
    CX, GZ, S1, S0; not HZ, which only feeds GZ; HAVG and HDOT are used as scratch) and the
    sweep coefficients c8 (packed layout, see
    ``relax_rb``; slots never written stay 0), and when ``single`` their float32 copy c8f
    (same shape). Branch-free inner loops over z (vectorised);
    the film-end terms by selects on j, the feed cells (flist[:nfix]) patched afterwards.
    theta_prev, theta_prev2: the last two accepted states (nx, nz + 2, 2), θ at [..., 1]; the
    storage terms from ``fv.storage_coefficients`` (implicit Euler or BDF2, P[P_BDF]).
    Returns whether any s1 < 0 (then the sweep needs the θ_P coefficient: steady squeeze, or
    a transient with a negative cell gap)."""
    c = P[P_C]
    ex = P[P_EX]
    ey = P[P_EY]
    tx = P[P_AX]
    ty = P[P_AY]
    dex = P[P_DEX]
    dey = P[P_DEY]
    dtx = P[P_DAX]
    dty = P[P_DAY]
    hf = P[P_HFLOOR]
    mu = P[P_MU]
    dx = P[P_DX]
    dz = P[P_DZ]
    u_mean = 0.5 * (P[P_UIN] + P[P_UOUT])
    dt = P[P_DT]
    has_x = P[P_HASX] != 0.0
    forward = not (u_mean < 0.0)
    half = math.pi / nx
    sig = math.sin(half) / half
    area = dx * dz
    ax_ = P[P_KX] * dz / (12.0 * mu * dx)
    az_ = P[P_KZ] * dx / (12.0 * mu * dz)
    zend = 2.0 if bc[5] == 0.0 else 0.0  # end-face conductance factor (Dirichlet / no flux)
    transient = dt > 0.0
    a0, c1, c2, t1, t2 = storage_coefficients(dt, P[P_DTPREV], P[P_BDF] != 0.0)
    st_w = area * a0  # s1 = st_w·h̄ + st_s·∂h̄/∂t
    st_s = 0.0 if transient else area
    ac1 = area * c1
    ac2 = area * c2
    pz0 = bc[6]
    pz1 = bc[7]
    zc = zz[0]
    zf = zz[1]
    hx = wk[HX]
    wgz = wk[GZ]
    # θ-face gaps (nx + 1 faces; face nx duplicates face 0) and z-face gaps (only the
    # conductances GZ are kept; plane HZ is not filled), without / with the extra gap field
    if not has_x:
        for i in range(nx + 1):
            cf = trig[2, i]
            sf = trig[3, i]
            for j in range(nz):
                v = c - (ex + tx * zc[j]) * cf - (ey + ty * zc[j]) * sf
                hx[i, j] = max(v, hf)
        for i in range(nx):
            ci = trig[0, i]
            si = trig[1, i]
            for j in range(nz + 1):
                v = max(c - (ex + tx * zf[j]) * ci - (ey + ty * zf[j]) * si, hf)
                fe = zend if (j == 0 or j == nz) else 1.0
                wgz[i, j] = fe * (az_ * v * v * v)
    else:
        for i in range(nx + 1):
            iw = i - 1 if i > 0 else nx - 1
            ie = i if i < nx else 0
            cf = trig[2, i]
            sf = trig[3, i]
            for j in range(nz):
                v = c - (ex + tx * zc[j]) * cf - (ey + ty * zc[j]) * sf
                hx[i, j] = max(v + 0.5 * (extra[iw, j] + extra[ie, j]), hf)
        for i in range(nx):
            ci = trig[0, i]
            si = trig[1, i]
            for j in range(nz + 1):
                if 0 < j < nz:
                    dz_ = 0.5 * (extra[i, j - 1] + extra[i, j])
                elif nz == 1:
                    dz_ = extra[i, 0]
                elif j == 0:
                    dz_ = 1.5 * extra[i, 0] - 0.5 * extra[i, 1]
                else:
                    dz_ = 1.5 * extra[i, nz - 1] - 0.5 * extra[i, nz - 2]
                v = max(c - (ex + tx * zf[j]) * ci - (ey + ty * zf[j]) * si + dz_, hf)
                fe = zend if (j == 0 or j == nz) else 1.0
                wgz[i, j] = fe * (az_ * v * v * v)
    # cell gaps, face coefficients, storage (unit stride in z)
    wh = wk[H]
    wgx = wk[GX]
    wcx = wk[CX]
    ws1 = wk[S1]
    ws0 = wk[S0]
    for i in range(nx + 1):
        for j in range(nz):
            hw = hx[i, j]
            wgx[i, j] = ax_ * hw * hw * hw
            wcx[i, j] = u_mean * hw * dz
    for i in range(nx):
        ci = trig[0, i]
        si = trig[1, i]
        for j in range(nz):
            d = (ex + tx * zc[j]) * ci + (ey + ty * zc[j]) * si
            xv = extra[i, j] if has_x else 0.0
            wh[i, j] = c - d + xv
            havg = c - sig * d + xv  # cell averages (not stored)
            hdot = -sig * ((dex + dtx * zc[j]) * ci + (dey + dty * zc[j]) * si)
            ws1[i, j] = st_w * havg + st_s * hdot
            ws0[i, j] = ac1 * theta_prev[i, j + 1, 1] * (havg - t1 * hdot) - ac2 * theta_prev2[
                i, j + 1, 1
            ] * (havg - t2 * hdot)
    # 1/(G·C) per cell, unit stride (plane HAVG as scratch): a division in the stride-2
    # coefficient loop below would keep LLVM from vectorising it
    # (and 1/max(h, h_floor) for the Couette shear in ``outputs``, plane HDOT as scratch)
    wri = wk[HAVG]
    wrh = wk[HDOT]
    s1min = 0.0
    for i in range(nx):
        for j in range(nz):
            g = (wgx[i, j] + wgx[i + 1, j]) + (wgz[i, j] + wgz[i, j + 1])
            s1min = min(s1min, ws1[i, j])
            s1p = max(ws1[i, j], 0.0)
            cc = (wcx[i + 1, j] + s1p) if forward else (s1p - wcx[i, j])
            gc = max(g, 1e-150) * max(cc, 1e-150)
            hh = max(wh[i, j], hf)
            # both reciprocals from one division (gc ≥ g·1e-150 with g ≥ a_x h_floor³, so the
            # product stays far above the 1e-300 guard in any film): −1 µs at 64×16
            rr = 1.0 / max(gc * hh, 1e-300)
            wri[i, j] = rr * hh
            wrh[i, j] = rr * gc
    # normalised sweep coefficients, per column: cells j = 2m (parity 0) and 2m + 1 (parity 1)
    # in the same iteration, so that the wk planes are read as unit-stride pairs (an
    # interleaved load group the vectoriser handles) and c8 is written as two unit-stride
    # streams; flat unsigned indices
    nb = nx // 2
    wf = wk.reshape(-1)
    cf8 = c8.reshape(-1)
    cf8f = c8f.reshape(-1)
    w8 = (nz + 1) // 2
    cs = c8.shape[1]  # stride of a coefficient plane (padded, see ``packed_shapes``)
    sp = wk.shape[1] * wk.shape[2]  # stride of a wk plane
    sr = wk.shape[2]  # stride of a wk row
    npair = nz // 2
    ucs = np.uint64(cs)
    for i in range(nx):
        g_i = column_position(i, nb) - 1
        uo = np.uint64(i * sr)  # wk offset of cell (i, 0)
        ua = np.uint64(g_i * w8)  # c8 offsets of slot 0, parity 0 and 1
        ub = np.uint64((nx + g_i) * w8)
        for mi in range(npair):
            m = np.uint64(mi)
            j = 2 * mi
            a = _cell_coefficients(wf, uo + m + m, sp, sr, j, nz, forward, pz0, pz1)
            b = _cell_coefficients(wf, uo + m + m + U1, sp, sr, j + 1, nz, forward, pz0, pz1)
            _store8(cf8, ua + m, ucs, a)
            _store8(cf8, ub + m, ucs, b)
        if nz % 2 == 1:  # the last cell (parity 0, slot npair) alone
            a = _cell_coefficients(
                wf, uo + np.uint64(nz - 1), sp, sr, nz - 1, nz, forward, pz0, pz1
            )
            _store8(cf8, ua + np.uint64(npair), ucs, a)
    for f in range(nfix):
        i = flist[f] // nz
        j = flist[f] - i * nz
        g_i = column_position(i, nb) - 1
        par = j & 1
        sl = j >> 1
        _fix_cell(cf8, (par * nx + g_i) * w8 + sl, cs, pfix[i, j])
    if single:
        _single_copy(cf8, cf8f, cs)
    return s1min < 0.0


@njit(cache=True, fastmath=True)
def _single_copy(cf8: np.ndarray, cf8f: np.ndarray, cs: int) -> None:
    """The float32 coefficients of the float32 sweeps: a unit-stride conversion of the whole
    packed array (padding included), C_R (1e30 where a cell has no outflow) capped at R32_CAP
    so that C_R·p* stays finite in float32 (|p*| up to 1e15 Pa where surfaces overlap); the θ
    it gives is the same after clamping to [0, 1] unless |p*| < 1/R32_CAP. (Converting cell by
    cell inside the stride-2 coefficient loop cost ~4.6 of its ~18 µs at 64×16.)"""
    n_r = C_R * cs
    for k in range(n_r):
        cf8f[k] = np.float32(cf8[k])
    for k in range(n_r, n_r + cs):
        cf8f[k] = np.float32(min(cf8[k], R32_CAP))


@njit(cache=True, fastmath=True, inline="always")
def _cell_coefficients(
    wf: np.ndarray,
    o: np.uint64,
    sp: int,
    sr: int,
    j: int,
    nz: int,
    forward: bool,
    pz0: float,
    pz1: float,
) -> tuple[float, float, float, float, float, float, float, float]:
    """The normalised sweep coefficients (planes C_B … C_R) of the cell at flat wk offset o,
    z-cell j, from the face and storage planes of ``gap_and_coefficients`` (HAVG: 1/(G·C))."""
    gw = wf[np.uint64(GX * sp) + o]
    ge = wf[np.uint64(GX * sp + sr) + o]
    gs = wf[np.uint64(GZ * sp) + o]
    gn = wf[np.uint64(GZ * sp + 1) + o]
    cw = wf[np.uint64(CX * sp) + o]
    ce = wf[np.uint64(CX * sp + sr) + o]
    s1 = wf[np.uint64(S1 * sp) + o]
    s1p = max(s1, 0.0)
    cc = (ce + s1p) if forward else (s1p - cw)
    vu = cw if forward else -ce
    g = (gw + ge) + (gs + gn)
    b = wf[np.uint64(S0 * sp) + o]
    b = b + (gs * pz0 if j == 0 else 0.0) + (gn * pz1 if j == nz - 1 else 0.0)
    # 1/G and G/C from r_ = 1/(G·C) (one division per cell, in the unit-stride loop before)
    gg = max(g, 1e-150)
    cq = max(cc, 1e-150)
    r_ = wf[np.uint64(HAVG * sp) + o]
    ig = cq * r_ if g > 0.0 else 0.0
    return (
        (b - cc) * ig,
        gw * ig,
        ge * ig,
        vu * ig,
        max(-s1, 0.0) * ig,
        (0.0 if j == 0 else gs) * ig,
        (0.0 if j == nz - 1 else gn) * ig,
        gg * gg * r_ if cc * 1e30 > g else 1e30,
    )


@njit(cache=True, fastmath=True, inline="always")
def _fix_cell(cf: np.ndarray, u: int, cs: int, p: float) -> None:
    """A cell held at pressure p: p* = C_B = p, every other coefficient 0."""
    for k in range(NC):
        cf[k * cs + u] = 0.0
    cf[C_B * cs + u] = p


@njit(cache=True, fastmath=True, inline="always")
def _store8(
    cf8: np.ndarray,
    u: np.uint64,
    ucs: np.uint64,
    a: tuple[float, float, float, float, float, float, float, float],
) -> None:
    """cf8[u + k·cs] = a[k] for the NC coefficient planes (explicit: no inner loop, so the
    calling loop stays innermost for the vectoriser)."""
    cf8[u] = a[C_B]
    cf8[u + ucs] = a[C_WW]
    cf8[u + U_WE * ucs] = a[C_WE]
    cf8[u + U_VU * ucs] = a[C_VU]
    cf8[u + U_SN * ucs] = a[C_SN]
    cf8[u + U_WS * ucs] = a[C_WS]
    cf8[u + U_WN * ucs] = a[C_WN]
    cf8[u + U_R * ucs] = a[C_R]


def packed_shapes(nx: int, nz: int) -> tuple[tuple[int, int, int], tuple[int, int]]:
    """Shapes of the packed state Q (4, nx + 2, W) and coefficients c8 (NC, ≥ 2·nx·W): plane
    k holds [parity][column][slot]."""
    w = (nz + 1) // 2
    # coefficient planes (k) of 2·nx·W values, padded by 24 so that the 8 planes do not sit
    # a multiple of 4 KiB apart (same L1 sets) on the grids in use
    return (4, nx + 2, w), (NC, 2 * nx * w + 24)


@njit(cache=True, inline="always")
def column_position(i: int, nb: int) -> int:
    """Position of θ-column i in the packed layout (1 … nx; 0 and nx + 1 are ghosts)."""
    if i % 2 == 0:
        return 1 + i // 2
    return 1 + nb + ((i + 1) // 2) % nb


@njit(cache=True, fastmath=True)
def pack(st: np.ndarray, q: np.ndarray, nx: int, nz: int) -> None:
    """st (nx, nz + 2, 2) → Q; ghost slots p = 0, θ = 1; ghost columns refreshed."""
    nb = nx // 2
    w = q.shape[2]
    for r in range(4):
        v = 0.0 if r % 2 == 0 else 1.0
        for c in range(nx + 2):
            for m in range(w):
                q[r, c, m] = v
    for i in range(nx):
        c = column_position(i, nb)
        for j in range(nz):
            par = j & 1
            sl = j >> 1
            q[2 * par, c, sl] = st[i, j + 1, 0]
            q[2 * par + 1, c, sl] = st[i, j + 1, 1]
    _refresh_ghosts(q, nb)


@njit(cache=True, fastmath=True, inline="always")
def _refresh_ghosts(q: np.ndarray, nb: int) -> None:
    """Ghost columns 0 and 2·nb + 1 of the packed state ← their θ-periodic neighbours."""
    for r in range(4):
        for m in range(q.shape[2]):
            q[r, 0, m] = q[r, nb, m]
            q[r, 2 * nb + 1, m] = q[r, nb + 1, m]


@njit(cache=True, fastmath=True)
def unpack(q: np.ndarray, st: np.ndarray, nx: int, nz: int) -> None:
    """Q → st (cells only)."""
    nb = nx // 2
    for i in range(nx):
        c = column_position(i, nb)
        for j in range(nz):
            par = j & 1
            sl = j >> 1
            st[i, j + 1, 0] = q[2 * par, c, sl]
            st[i, j + 1, 1] = q[2 * par + 1, c, sl]


@njit(cache=True, fastmath=True)
def _phase(
    q: np.ndarray,
    cf: np.ndarray,
    acc: np.ndarray,
    n: int,
    bp: int,
    bt: int,
    bw: int,
    be: int,
    bu: int,
    bs: int,
    bn: int,
    cb: int,
    cs: int,
    omega: Real,
    jfo: bool,
    clamp: bool,
    track: bool,
    sn: bool,
    zero: Real,
    one: Real,
) -> None:
    """Update n independent cells (one colour block, one z-parity) as a vector loop;
    track: keep the per-slot maxima of |Δp|, |Δθ| in acc (only on convergence-test sweeps);
    sn: read the θ_P coefficient (zero where s1 ≥ 0: a transient with positive gaps);
    zero, one: 0 and 1 in the arrays' precision (a float64 literal would widen a float32
    loop)."""
    ubp = np.uint64(bp)
    ubt = np.uint64(bt)
    ubw = np.uint64(bw)
    ube = np.uint64(be)
    ubu = np.uint64(bu)
    ubs = np.uint64(bs)
    ubn = np.uint64(bn)
    c_b = np.uint64(cb + C_B * cs)
    c_ww = np.uint64(cb + C_WW * cs)
    c_we = np.uint64(cb + C_WE * cs)
    c_vu = np.uint64(cb + C_VU * cs)
    c_sn = np.uint64(cb + C_SN * cs)
    c_ws = np.uint64(cb + C_WS * cs)
    c_wn = np.uint64(cb + C_WN * cs)
    c_r = np.uint64(cb + C_R * cs)
    un = np.uint64(n)
    if jfo and not track and not sn:
        for xi in range(n):
            x = np.uint64(xi)
            ps = _pstar(cf, q, x, c_b, c_ww, c_we, c_vu, c_ws, c_wn, ubw, ube, ubu, ubs, ubn)
            po = q[ubp + x]
            q[ubp + x] = max(po + omega * (ps - po), zero)
            q[ubt + x] = min(max(one + cf[c_r + x] * ps, zero), one)
    elif jfo and not track:
        for xi in range(n):
            x = np.uint64(xi)
            ps = _pstar(cf, q, x, c_b, c_ww, c_we, c_vu, c_ws, c_wn, ubw, ube, ubu, ubs, ubn)
            ps += cf[c_sn + x] * q[ubt + x]
            po = q[ubp + x]
            q[ubp + x] = max(po + omega * (ps - po), zero)
            q[ubt + x] = min(max(one + cf[c_r + x] * ps, zero), one)
    elif jfo:  # the θ_P term always (0 unless some s1 < 0): θ_P is loaded for |Δθ| anyway
        for xi in range(n):
            x = np.uint64(xi)
            to = q[ubt + x]
            ps = _pstar(cf, q, x, c_b, c_ww, c_we, c_vu, c_ws, c_wn, ubw, ube, ubu, ubs, ubn)
            ps += cf[c_sn + x] * to
            po = q[ubp + x]
            pn = max(po + omega * (ps - po), zero)
            acc[x] = max(acc[x], abs(pn - po))
            q[ubp + x] = pn
            tn = min(max(one + cf[c_r + x] * ps, zero), one)
            acc[x + un] = max(acc[x + un], abs(tn - to))
            q[ubt + x] = tn
    else:
        for xi in range(n):
            x = np.uint64(xi)
            ps = _pstar(cf, q, x, c_b, c_ww, c_we, c_vu, c_ws, c_wn, ubw, ube, ubu, ubs, ubn)
            if sn:
                ps += cf[c_sn + x] * q[ubt + x]
            po = q[ubp + x]
            pn = po + omega * (ps - po)
            if clamp:
                pn = max(pn, zero)
            if track:
                acc[x] = max(acc[x], abs(pn - po))
            q[ubp + x] = pn


@njit(cache=True, fastmath=True, inline="always")
def _pstar(
    cf: np.ndarray,
    q: np.ndarray,
    x: np.uint64,
    c_b: np.uint64,
    c_ww: np.uint64,
    c_we: np.uint64,
    c_vu: np.uint64,
    c_ws: np.uint64,
    c_wn: np.uint64,
    ubw: np.uint64,
    ube: np.uint64,
    ubu: np.uint64,
    ubs: np.uint64,
    ubn: np.uint64,
) -> float:
    """The full-film candidate p* of slot x without the θ_P term (summed as a tree)."""
    a = cf[c_b + x] + cf[c_ww + x] * q[ubw + x]
    b = cf[c_we + x] * q[ube + x] + cf[c_vu + x] * q[ubu + x]
    e = cf[c_ws + x] * q[ubs + x] + cf[c_wn + x] * q[ubn + x]
    return (a + b) + e


@njit(cache=True, fastmath=True)
def relax_rb(
    c8: np.ndarray,
    q3: np.ndarray,
    acc: np.ndarray,
    nx: int,
    nz: int,
    mode: int,
    omega: Real,
    tol: float,
    p_scale: float,
    max_sweeps: int,
    reverse: bool,
    sn: bool,
    zero: Real = 0.0,
    one: Real = 1.0,
    rounding: float = ROUNDING,
) -> int:
    """Elrod–Adams / projected SOR sweeps, red-black in θ × two-colour in z (nx even).

    Per sweep: the even θ-columns (block 0), even then odd z-cells, then the odd θ-columns
    (block 1) likewise (reversed block order when U_m < 0). Each of the four phases updates
    independent cells with the update of ``relaxation.relax``, as one unit-stride vector loop
    over a colour block. Q rows: p, θ of the even z-cells, p, θ of the odd z-cells, W = ⌈n_z/2⌉
    slots per column (cell j in slot j // 2), columns at ``column_position``; so the south and
    north neighbours of slot m are the other parity's slots m − 1, m (even cells) or m, m + 1
    (odd cells). Reads past a column's end land in the next column with a zero coefficient
    (film ends); ghost columns 0 and nx + 1 mirror the θ-periodic neighbours; an unused slot
    (odd n_z) has zero coefficients and stays p = 0, θ = 1. Same convergence test as
    ``relax`` (max |Δp| ≤ tol·p_scale and max |Δθ| ≤ tol over a sweep), applied on the
    CHECK_EVERY-th sweep and then where the geometric decrease seen between the last two
    tests predicts convergence (``_sweeps_to_next_test``: 0.8 of the predicted sweeps, at
    least CHECK_EVERY, at most MAX_SKIP later; and on the last sweep): the other sweeps skip
    the |Δ| bookkeeping (about 1/4 of a sweep). The |Δp| test is also met at ROUNDING·max |p|
    (the rounding noise of a sweep: below it the test cannot be met; for the films in use
    max |p| < p_scale, so this is ~1e-13 relative, far below any tol). Safeguard: if max |Δp|
    has not at least halved over STALL_SWEEPS sweeps (a limit cycle of the cavitation
    boundary under over-relaxation, seen only far from the warm-start regime), ω is moved
    half-way to 1 (Gauss–Seidel, which converges for this M-matrix complementarity problem);
    the fixed point does not depend on ω.
    sn: the θ_P coefficient is used (it is 0 unless some s1 < 0: steady squeeze, or a
    transient with a negative cell gap).
    acc: work array ≥ 2·(nx/2)·W. The arrays may be float32 (then ω, zero and one too, and
    ``rounding`` = ROUNDING32). Returns the sweeps used (negative: not converged)."""
    tol_p = tol * p_scale
    jfo = mode == 0
    clamp = mode < 2
    nb = nx // 2
    w = q3.shape[2]
    cp_ = nx + 2  # columns per Q row
    n = nb * w
    q = q3.reshape(-1)
    cf = c8.reshape(-1)
    cs = c8.shape[1]  # stride of a coefficient plane
    dp_mark = np.inf  # max |Δp| at the last stall check
    it_mark = 0
    next_check = CHECK_EVERY
    it_last = 0  # the last test sweep and its max |Δp|, |Δθ|
    dp_last = 0.0
    dt_last = 0.0
    for it in range(1, max_sweeps + 1):
        track = it >= next_check or it == max_sweeps
        if track:
            for x in range(2 * n):
                acc[x] = 0.0
        for kb in range(2):
            blk = 1 - kb if reverse else kb
            p0 = 1 + blk * nb  # first column of the block
            offw = nb if blk == 0 else -(nb + 1)
            offe = nb + 1 if blk == 0 else -nb
            offu = offe if reverse else offw
            for par in range(2):
                bp = (2 * par * cp_ + p0) * w
                bt = ((2 * par + 1) * cp_ + p0) * w
                bo = (2 * (1 - par) * cp_ + p0) * w
                _phase(
                    q, cf, acc, n, bp, bt, bp + offw * w, bp + offe * w, bt + offu * w,
                    bo - 1 + par, bo + par, (par * nx + p0 - 1) * w, cs, omega, jfo, clamp,
                    track, sn, zero, one,
                )  # fmt: skip
            # refresh the ghost column that mirrors this block's periodic neighbour
            src = nb if blk == 0 else nb + 1
            dst = 0 if blk == 0 else 2 * nb + 1
            for r in range(4):
                for m in range(w):
                    q3[r, dst, m] = q3[r, src, m]
        if not track:
            continue
        # max over the slots: 8 independent chains (a single running max is latency-bound)
        m0 = m1 = m2 = m3 = 0.0
        t0 = t1 = t2 = t3 = 0.0
        for x in range(0, n - 3, 4):
            m0 = max(m0, acc[x])
            m1 = max(m1, acc[x + 1])
            m2 = max(m2, acc[x + 2])
            m3 = max(m3, acc[x + 3])
            t0 = max(t0, acc[n + x])
            t1 = max(t1, acc[n + x + 1])
            t2 = max(t2, acc[n + x + 2])
            t3 = max(t3, acc[n + x + 3])
        for x in range(n - n % 4, n):
            m0 = max(m0, acc[x])
            t0 = max(t0, acc[n + x])
        dpm = max(max(m0, m1), max(m2, m3))
        dtm = max(max(t0, t1), max(t2, t3))
        if dtm <= tol and (dpm <= tol_p or dpm <= rounding * _pmax(q3, nx)):
            return it
        if it - it_mark >= STALL_SWEEPS:
            if dpm > 0.5 * dp_mark:
                omega = one + (omega - one) / (one + one)
            dp_mark = dpm
            it_mark = it
        next_check = it + _sweeps_to_next_test(
            it - it_last, dpm, dp_last, tol_p, dtm, dt_last, tol
        )  # fmt: skip
        it_last = it
        dp_last = dpm
        dt_last = dtm
    return -max_sweeps


@njit(cache=True, fastmath=True)
def single_precision_sweeps(
    c8f: np.ndarray,
    qp: np.ndarray,
    acc_w: np.ndarray,
    w32: np.ndarray,
    nx: int,
    nz: int,
    mode: int,
    omega: float,
    tol32: float,
    p_scale: float,
    max_sweeps: int,
    reverse: bool,
    sn: bool,
) -> int:
    """``relax_rb`` in float32 on c8f (the coefficients' float32 copy, the head of w32) and a
    float32 copy of qp (in w32) down to tol32, then the result back into qp: the
    double-precision sweeps that follow start there. A float32 sweep costs ~0.6 of a float64
    one (twice the vector lanes; coefficients and state fit L1d); the float64 sweeps then
    remove the float32 rounding (~1e-7 relative) down to tol, so the converged solution and
    its test are those of the float64 sweeps alone. Returns the float32 sweeps used, negative
    when the stage was discarded (qp left at its start)."""
    n8 = c8f.size
    nq = qp.size
    qpf = w32[n8:n8 + nq].reshape(qp.shape)
    accf = w32[n8 + nq:n8 + nq + acc_w.size]
    qpl = qp.reshape(-1)
    for k in range(nq):
        w32[n8 + k] = qpl[k]
    one = np.float32(1.0)
    its = relax_rb(
        c8f, qpf, accf, nx, nz, mode, np.float32(omega), tol32, p_scale, max_sweeps, reverse,
        sn, np.float32(0.0), one, ROUNDING32,
    )  # fmt: skip
    # a float32 stage that did not converge, or a non-finite float32 value (exponent bits all
    # set; fastmath folds isfinite away), leaves qp at its start: the float64 sweeps then do
    # all the work
    bits = qpf.reshape(-1).view(np.int32)
    bad = its < 0
    for k in range(nq):
        bad |= (bits[k] & EXP32) == EXP32
    if bad:
        return -abs(its)
    for k in range(nq):
        qpl[k] = w32[n8 + k]
    return abs(its)


@njit(cache=True, fastmath=True)
def _hold_fixed_cells(qp: np.ndarray, flist: np.ndarray, nfix: int, pfix: np.ndarray,
                      nx: int, nz: int) -> None:
    """Feed cells back to their exact supply pressure (θ = 1) after the float32 stage (the
    float64 sweeps keep a fixed cell's start value), and the ghost columns refreshed."""
    nb = nx // 2
    for f in range(nfix):
        i = flist[f] // nz
        j = flist[f] - i * nz
        c = column_position(i, nb)
        par = j & 1
        qp[2 * par, c, j >> 1] = pfix[i, j]
        qp[2 * par + 1, c, j >> 1] = 1.0
    _refresh_ghosts(qp, nb)


@njit(cache=True, fastmath=True)
def _pmax(q3: np.ndarray, nx: int) -> float:
    """max |p| over the cells of the packed state (both z-parity rows, columns 1 … nx)."""
    pm = 0.0
    for r in (0, 2):
        for c in range(1, nx + 1):
            for m in range(q3.shape[2]):
                pm = max(pm, abs(q3[r, c, m]))
    return pm


@njit(cache=True, fastmath=True)
def _sweeps_to_next_test(
    k: int, dp: float, dp0: float, tol_p: float, dth: float, dth0: float, tol: float
) -> int:
    """Sweeps until the next convergence test: 0.8 of the sweeps the per-sweep changes need to
    reach the tolerances at the geometric rate seen since the last test (k sweeps earlier,
    changes dp0, dth0), between CHECK_EVERY and MAX_SKIP; CHECK_EVERY without a rate (first
    test, or no decrease). The test itself is unchanged, so this only decides where to look."""
    n = 0.0
    if dp > tol_p:
        if not (dp0 > dp > 0.0):
            return CHECK_EVERY
        n = math.log(tol_p / dp) / math.log(dp / dp0) * k
    if dth > tol:
        if not (dth0 > dth > 0.0):
            return CHECK_EVERY
        n = max(n, math.log(tol / dth) / math.log(dth / dth0) * k)
    return min(max(int(0.8 * n), CHECK_EVERY), MAX_SKIP)


@njit(cache=True, fastmath=True)
def outputs(
    P: np.ndarray,
    wk: np.ndarray,
    nx: int,
    nz: int,
    bc: np.ndarray,
    st: np.ndarray,
    flist: np.ndarray,
    nfix: int,
    trig: np.ndarray,
    zz: np.ndarray,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
) -> None:
    """``loads.journal_outputs`` (periodic x) with per-column sums over unit-stride copies of
    the column's p and θ (vectorised); feed-cell flows over flist[:nfix]; also out[POWER]."""
    mu = P[P_MU]
    radius = P[P_R]
    dx = P[P_DX]
    dz = P[P_DZ]
    u_in = P[P_UIN]
    u_out = P[P_UOUT]
    mode = int(P[P_MODE])
    full_shear = P[P_FULLSHEAR] != 0.0
    area = dx * dz
    du = u_out - u_in
    sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
    contact = cp[1] > 0.0
    plo = 0.0 if mode == 2 else -np.inf  # half-Sommerfeld integrates max(p, 0)
    jfo_shear = mode == 0 and not full_shear
    cav_on = mode != 3
    th_cav = 1.0 - 1e-12 if mode == 0 else 2.0  # θ threshold of a cavitated JFO cell
    zc = zz[0]
    wh = wk[H]
    wrh = wk[HDOT]
    whx = wk[HX]
    ws1 = wk[S1]
    ws0 = wk[S0]
    wgz = wk[GZ]
    pz0 = bc[6]
    pz1 = bc[7]
    fx = 0.0
    fy = 0.0
    mx = 0.0
    my = 0.0
    tc = 0.0
    tp = 0.0
    ncav = 0.0
    store = 0.0
    qside = 0.0
    qend_in = 0.0
    buf = np.empty((5, nz))
    pr = buf[0]  # raw p of column i
    pc_ = buf[1]  # max(p, plo) of column i
    pw_ = buf[2]  # max(p, plo) of column i − 1
    pm = buf[3]
    hm = buf[4]
    for j in range(nz):
        pw_[j] = max(st[nx - 1, j + 1, 0], plo)
        pm[j] = 0.0
        hm[j] = 1e300
    for i in range(nx):
        ci = trig[0, i]
        si = trig[1, i]
        sp = 0.0
        spz = 0.0
        sphi = 0.0
        stp = 0.0
        sst = 0.0
        scav = 0.0
        for j in range(nz):
            praw = st[i, j + 1, 0]
            th = st[i, j + 1, 1]
            pr[j] = praw
            pij = max(praw, plo)
            pc_[j] = pij
            phi = th if jfo_shear else 1.0
            sphi += phi * wrh[i, j]  # 1/max(h, h_floor) from ``gap_and_coefficients``
            scav += 1.0 if ((praw <= 0.0) & (th < th_cav)) else 0.0  # no short-circuit
            sst += ws1[i, j] * th - ws0[i, j]
        for j in range(nz):
            pij = pc_[j]
            sp += pij
            spz += pij * zc[j]
            stp += whx[i, j] * (pij - pw_[j])
            pm[j] = max(pm[j], pr[j])
            hm[j] = min(hm[j], wh[i, j])
            pw_[j] = pij
        fx -= sp * ci * area
        fy -= sp * si * area
        mx -= spz * ci * area
        my -= spz * si * area
        tc += sphi * mu * du * area
        tp -= 0.5 * stp * dz
        ncav += scav if cav_on else 0.0
        store += sst
        a = wgz[i, 0] * (pr[0] - pz0)  # −q_z at the z0 end (outflow positive)
        qside += a
        qend_in += max(-a, 0.0)
        b = wgz[i, nz] * (pz1 - pr[nz - 1])
        b = -b
        qside += b
        qend_in += max(-b, 0.0)
    pmax = 0.0  # max(p, 0) for every model
    hmin = 1e300
    for j in range(nz):
        pmax = max(pmax, pm[j])
        hmin = min(hmin, hm[j])
    fcx = 0.0
    fcy = 0.0
    tb = 0.0
    pcmax = 0.0
    if contact:
        for i in range(nx):
            ci = trig[0, i]
            si = trig[1, i]
            for j in range(nz):
                pc = contact_pressure(wh[i, j], cp, logf52)
                pcmax = max(pcmax, pc)
                fcx -= pc * ci * area
                fcy -= pc * si * area
                tb += cp[2] * pc * sgn * area
                fx -= pc * ci * area
                fy -= pc * si * area
                mx -= pc * ci * zc[j] * area
                my -= pc * si * zc[j] * area
    feed = 0.0
    wcx = wk[CX]
    wgx = wk[GX]
    for f in range(nfix):
        k = flist[f]
        i = k // nz
        j = k - i * nz
        iw = i - 1 if i > 0 else nx - 1
        ie = i + 1 if i < nx - 1 else 0
        p = st[i, j + 1, 0]
        t = st[i, j + 1, 1]
        cw = wcx[i, j]
        ce = wcx[i + 1, j]
        qw = cw * (st[iw, j + 1, 1] if cw >= 0.0 else t) - wgx[i, j] * (p - st[iw, j + 1, 0])
        qe = ce * (t if ce >= 0.0 else st[ie, j + 1, 1]) - wgx[i + 1, j] * (st[ie, j + 1, 0] - p)
        ps = st[i, j, 0] if j > 0 else pz0
        pn = st[i, j + 2, 0] if j < nz - 1 else pz1
        qs = -wgz[i, j] * (p - ps)
        qn = -wgz[i, j + 1] * (pn - p)
        feed += qe - qw + qn - qs + (ws1[i, j] * t - ws0[i, j])
    out[FX] = fx
    out[FY] = fy
    out[MX] = mx
    out[MY] = my
    out[FCX] = fcx
    out[FCY] = fcy
    tin = radius * (tc + tp + tb)
    tout = radius * (-tc + tp - tb)
    out[TIN] = tin
    out[TOUT] = tout
    out[PMAX] = pmax
    out[HMIN] = hmin
    out[QSIDE] = qside
    out[QFEED] = feed
    out[STORE] = store
    out[CAVF] = ncav / (nx * nz)
    out[QX0] = 0.0
    out[QXN] = 0.0
    out[PCMAX] = pcmax
    out[QEND_IN] = qend_in
    out[POWER] = -(tin * P[P_OMIN] + tout * P[P_OMOUT]) - (
        fx * P[P_DEX] + fy * P[P_DEY] + mx * P[P_DAX] + my * P[P_DAY]
    )


@njit(cache=True, fastmath=True, nogil=True)
def fast_step(
    P: np.ndarray,
    bc: np.ndarray,
    trig: np.ndarray,
    zz: np.ndarray,
    extra: np.ndarray,
    feeds: np.ndarray,
    fixed: np.ndarray,
    pfix: np.ndarray,
    flist: np.ndarray,
    stall: np.ndarray,
    wk: np.ndarray,
    c8: np.ndarray,
    qp: np.ndarray,
    acc_w: np.ndarray,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
    w32: np.ndarray,
) -> int:
    """One film evaluation (see the module doc); stall = (st, acc, acc2) stacked, (3, nx,
    nz + 2, 2); flist (nx·nz,) int64 work array; w32 float32 work array of c8.size + qp.size +
    acc_w.size (``single_precision_sweeps``). Clears P[P_EXTRAP], sets P[P_DTLAST] and the
    feed-cell cache P[P_ROTLAST], P[P_NFIX]. Returns the sweeps used (negative: limit hit)."""
    st = stall[0]
    acc = stall[1]
    acc2 = stall[2]
    nx = st.shape[0]
    nz = st.shape[1] - 2
    mode = int(P[P_MODE])
    nfix = 0
    if feeds.shape[0] > 0:
        if P[P_ROT] != P[P_ROTLAST]:  # (re-solves of a step keep the feed cells)
            feed_cells(feeds, P[P_ROT], nx, nz, zz, fixed, pfix)
            P[P_NFIX] = feed_list(fixed, nx, nz, flist)
            P[P_ROTLAST] = P[P_ROT]
        nfix = int(P[P_NFIX])
    single = P[P_TOL32] > P[P_TOL]
    c8f = w32[:c8.size].reshape(c8.shape)
    sn = gap_and_coefficients(
        P, bc, trig, zz, extra, pfix, flist, nfix, acc, acc2, wk, c8, nx, nz, c8f, single
    )  # fmt: skip
    P[P_DTLAST] = P[P_DT]
    if P[P_EXTRAP] != 0.0:
        full = mode >= 2
        for i in range(nx):
            for j in range(1, nz + 1):
                pe = 2.0 * acc[i, j, 0] - acc2[i, j, 0]
                st[i, j, 0] = pe if (full or pe > 0.0) else 0.0
                st[i, j, 1] = min(max(2.0 * acc[i, j, 1] - acc2[i, j, 1], 0.0), 1.0)
        P[P_EXTRAP] = 0.0
    u_mean = 0.5 * (P[P_UIN] + P[P_UOUT])
    half_l = 0.5 * P[P_LEN]
    vdot = math.hypot(P[P_DEX], P[P_DEY]) + half_l * math.hypot(P[P_DAX], P[P_DAY])
    pbc = max(abs(bc[1]), abs(bc[2]), abs(bc[6]), abs(bc[7]))
    for f in range(nfix):
        i = flist[f] // nz
        j = flist[f] - i * nz
        st[i, j + 1, 0] = pfix[i, j]
        st[i, j + 1, 1] = 1.0
        pbc = max(pbc, abs(pfix[i, j]))
    if mode != 0:
        for i in range(nx):
            for j in range(1, nz + 1):
                st[i, j, 1] = 1.0
    p_scale = reference_pressure(P[P_MU], P[P_R], P[P_C], u_mean, vdot, pbc)
    pack(st, qp, nx, nz)
    its32 = 0
    # not where the surfaces overlap in a transient (s1 < 0 there): the per-sweep change is no
    # error measure in cells at h_floor, so the float64 sweeps start where they always did; nor
    # where float32 cannot resolve tol32 at the start's peak pressure (near contact)
    if single and not (sn and P[P_DT] > 0.0) and (
            ROUNDING32 * _pmax(qp, nx) < F32_REACH * P[P_TOL32] * p_scale):
        its32 = single_precision_sweeps(
            c8f, qp, acc_w, w32, nx, nz, mode, P[P_OMEGA], P[P_TOL32], p_scale,
            min(int(P[P_MAXIT]), MAX_SWEEPS32), u_mean < 0.0, sn,
        )  # fmt: skip
        if its32 > 0 and nfix > 0:
            _hold_fixed_cells(qp, flist, nfix, pfix, nx, nz)
    its = relax_rb(
        c8, qp, acc_w, nx, nz, mode, P[P_OMEGA], P[P_TOL], p_scale, int(P[P_MAXIT]),
        u_mean < 0.0, sn,
    )  # fmt: skip
    its = its + abs(its32) if its > 0 else its - abs(its32)
    unpack(qp, st, nx, nz)
    outputs(P, wk, nx, nz, bc, st, flist, nfix, trig, zz, cp, logf52, out)
    out[ITERS] = its
    out[ITERS32] = its32
    return its


def _deps() -> list[ModuleType]:
    from .. import contact
    from . import fv, loads, relaxation, step, thickness

    return [contact, fv, loads, relaxation, step, thickness]


for _f in (
    fast_step,
    gap_and_coefficients,
    _cell_coefficients,
    _store8,
    _sweeps_to_next_test,
    _pmax,
    relax_rb,
    single_precision_sweeps,
    _hold_fixed_cells,
    _refresh_ghosts,
    _fix_cell,
    _single_copy,
    outputs,
    pack,
    unpack,
    _phase,
    _pstar,
    feed_list,
):
    guard(_f, _deps())
