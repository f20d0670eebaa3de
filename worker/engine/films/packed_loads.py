"""The fast path's outputs (``loads.journal_outputs``, periodic films) over the packed state.

Forces, moments, torques, cavitated share and film content are sums over the slots of the
packed layout (``assembly``), read at unit stride from the packed state Q, the ``assembly``
inputs planes and the cell gap that ``assembly.assemble_packed`` left in c8[C_H]; the west
face gap and the storage terms are recomputed from the geometry (cheaper than storing and
reloading them). The west neighbour of a slot (the torque's pressure-gradient term) sits a
fixed number of columns away within each colour block, the periodic wrap in a ghost column.
The loop holds sums only (LLVM does not vectorise a max/min reduction): the peak pressure and
the minimum gap are separate passes; the film-end and feed-cell flows recompute their few
face conductances."""

from __future__ import annotations

from types import ModuleType

import numpy as np
from numba import njit

from ..contact import contact_pressure
from .assembly import (
    C_H,
    I_CI,
    I_SI,
    I_T1,
    I_T2,
    I_XC,
    I_XE,
    I_XN,
    I_XS,
    I_XW,
    I_ZC,
    _constants,
    geometry,
    slot_faces,
    slot_of,
    storage,
    storage_constants,
)
from .cache_guard import guard
from .loads import write_outputs
from .step import (
    P_DAX,
    P_DAY,
    P_DEX,
    P_DEY,
    P_DX,
    P_DZ,
    P_FULLSHEAR,
    P_HFLOOR,
    P_MODE,
    P_MU,
    P_OMIN,
    P_OMOUT,
    P_R,
    P_UIN,
    P_UOUT,
)

POWER = 19  # out[POWER]: power loss [W] (the reference path leaves this slot 0)


@njit(cache=True, fastmath=True, inline="always")
def _faces(
    inputs: np.ndarray, x: int | np.uint64, geo: tuple
) -> tuple[float, float, float, float, float, float]:
    """``assembly.slot_faces`` of slot x."""
    return slot_faces(inputs[I_CI, x], inputs[I_SI, x], inputs[I_ZC, x], geo, inputs[I_XC, x],
                      inputs[I_XW, x], inputs[I_XE, x], inputs[I_XS, x], inputs[I_XN, x])


@njit(cache=True, fastmath=True, inline="always")
def _slot_storage(
    inputs: np.ndarray, x: int | np.uint64, d: float, c: float, sig: float, dex: float,
    dey: float, dtx: float, dty: float, sk: tuple,
) -> tuple[float, float]:
    """(s1, s0) of slot x (centre-line offset d), as ``assembly.assemble_packed`` has them."""
    ci = inputs[I_CI, x]
    si = inputs[I_SI, x]
    zc = inputs[I_ZC, x]
    hdot = -sig * ((dex + dtx * zc) * ci + (dey + dty * zc) * si)
    return storage(c - sig * d + inputs[I_XC, x], hdot, inputs[I_T1, x], inputs[I_T2, x], sk)


@njit(cache=True, fastmath=True, error_model="numpy")
def packed_outputs(
    P: np.ndarray,
    bc: np.ndarray,
    inputs: np.ndarray,
    c8: np.ndarray,
    q3: np.ndarray,
    st: np.ndarray,
    flist: np.ndarray,
    nfix: int,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
) -> None:
    """The out slots of ``loads.journal_outputs`` and out[POWER] from the packed state q3
    (4, n_θ + 2, W; ghost columns current), the inputs planes and c8[C_H] of the same solve,
    and the unpacked state st (feed cells only)."""
    nx = q3.shape[1] - 2
    w = q3.shape[2]
    nz = st.shape[1] - 2
    nb = nx // 2
    mu = P[P_MU]
    radius = P[P_R]
    dz = P[P_DZ]
    area = P[P_DX] * dz
    du = P[P_UOUT] - P[P_UIN]
    sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
    mode = int(P[P_MODE])
    plo = 0.0 if mode == 2 else -np.inf  # half-Sommerfeld integrates max(p, 0)
    jfo_shear = mode == 0 and P[P_FULLSHEAR] == 0.0
    th_cav = 1.0 - 1e-12 if mode == 0 else 2.0  # θ threshold of a cavitated JFO cell
    hf = P[P_HFLOOR]
    geo = geometry(P, nx)
    c = geo[0]
    kc = _constants(P, bc, inputs, nx, nz)
    dex, dey, dtx, dty = kc[0], kc[1], kc[2], kc[3]
    az_, zend, sig, pz0, pz1 = kc[7], kc[8], kc[11], kc[12], kc[13]
    sk = storage_constants(P)
    q = q3.reshape(-1)
    rowlen = (nx + 2) * w
    fx = fy = mx = my = 0.0
    sphi = stp = ncav = store = 0.0
    n = nb * w
    for par in range(2):
        for blk in range(2):
            # unsigned offsets (a signed index would carry Numba's wraparound select, which
            # keeps the loop from vectorising)
            x0 = np.uint64((par * nx + blk * nb) * w)  # first slot of the block
            qp0 = np.uint64(2 * par * rowlen + (1 + blk * nb) * w)  # its p in q
            qt0 = qp0 + np.uint64(rowlen)  # its θ
            # the west neighbours' p: nb columns on (block 0), nb + 1 back (block 1)
            qw0 = qp0 + np.uint64(nb * w) if blk == 0 else qp0 - np.uint64((nb + 1) * w)
            for ki in range(n):
                k = np.uint64(ki)
                x = x0 + k
                praw = q[qp0 + k]
                th = q[qt0 + k]
                pij = max(praw, plo)
                ci = inputs[I_CI, x]
                si = inputs[I_SI, x]
                zc = inputs[I_ZC, x]
                fx -= pij * ci
                fy -= pij * si
                mx -= pij * zc * ci
                my -= pij * zc * si
                _, d, hw, _, _, _ = _faces(inputs, x, geo)
                stp += hw * (pij - max(q[qw0 + k], plo))
                sphi += (th if jfo_shear else 1.0) / max(c8[C_H, x], hf)
                ncav += 1.0 if ((praw <= 0.0) & (th < th_cav)) else 0.0
                s1, s0 = _slot_storage(inputs, x, d, c, sig, dex, dey, dtx, dty, sk)
                store += s1 * th - s0
    if nz % 2 == 1:  # the unused slots (p = 0, θ = 1) added to the shear, storage and (for
        # th_cav > 1: every p ≤ 0 counts) cavitation sums
        for g in range(nx):
            xu = (nx + g) * w + w - 1
            ncav -= 1.0 if th_cav > 1.0 else 0.0
            sphi -= 1.0 / max(c8[C_H, xu], hf)
            s1, s0 = _slot_storage(inputs, xu, _faces(inputs, xu, geo)[1], c, sig, dex, dey,
                                   dtx, dty, sk)
            store -= s1 - s0
    pmax = packed_peak(q3, False)
    hmin = _least(c8[C_H], inputs.shape[1])
    fx *= area
    fy *= area
    mx *= area
    my *= area
    tc = sphi * mu * du * area
    tp = -0.5 * stp * dz
    if mode == 3:
        ncav = 0.0
    # film-end flows: the end z-faces of every column
    qside = 0.0
    qend_in = 0.0
    jn = nz - 1
    for g in range(nx):
        xs = g * w
        xn = ((jn & 1) * nx + g) * w + (jn >> 1)
        hs = _faces(inputs, xs, geo)[4]
        hn = _faces(inputs, xn, geo)[5]
        a = zend * az_ * hs * hs * hs * (q[(1 + g) * w] - pz0)  # −q_z at z0 (outflow > 0)
        qside += a
        qend_in += max(-a, 0.0)
        b = -zend * az_ * hn * hn * hn * (pz1 - q[2 * (jn & 1) * rowlen + (1 + g) * w
                                                   + (jn >> 1)])
        qside += b
        qend_in += max(-b, 0.0)
    fcx = fcy = tb = pcmax = 0.0
    if cp[1] > 0.0:
        for y in range(inputs.shape[1]):
            if nz % 2 == 1 and y >= nx * w and y % w == w - 1:
                continue  # an unused slot
            ci = inputs[I_CI, y]
            si = inputs[I_SI, y]
            pc = contact_pressure(c8[C_H, y], cp, logf52)
            pcmax = max(pcmax, pc)
            fcx -= pc * ci * area
            fcy -= pc * si * area
            tb += cp[2] * pc * sgn * area
            mx -= pc * ci * inputs[I_ZC, y] * area
            my -= pc * si * inputs[I_ZC, y] * area
        fx += fcx
        fy += fcy
    feed = _feed_inflow(P, bc, inputs, geo, sk, st, flist, nfix)
    tin = radius * (tc + tp + tb)
    tout = radius * (-tc + tp - tb)
    write_outputs(out, fx, fy, mx, my, fcx, fcy, tin, tout, pmax, hmin, qside, feed, store,
                  ncav / (nx * nz), pcmax, qend_in)
    out[POWER] = -(tin * P[P_OMIN] + tout * P[P_OMOUT]) - (
        fx * P[P_DEX] + fy * P[P_DEY] + mx * P[P_DAX] + my * P[P_DAY]
    )


@njit(cache=True, fastmath=True)
def _feed_inflow(P: np.ndarray, bc: np.ndarray, inputs: np.ndarray, geo: tuple, sk: tuple,
                 st: np.ndarray, flist: np.ndarray, nfix: int) -> float:
    """Net inflow through the fixed (feed) cells flist[:nfix]: each cell's outflow balance
    (Couette upwind, Poiseuille, storage), as ``loads.journal_outputs``."""
    nx = st.shape[0]
    nz = st.shape[1] - 2
    w = (nz + 1) // 2
    kc = _constants(P, bc, inputs, nx, nz)
    dex, dey, dtx, dty = kc[0], kc[1], kc[2], kc[3]
    ax_, az_, zend, cu, sig, pz0, pz1 = kc[6], kc[7], kc[8], kc[9], kc[11], kc[12], kc[13]
    c = geo[0]
    feed = 0.0
    for f in range(nfix):
        i = flist[f] // nz
        j = flist[f] - i * nz
        x = slot_of(i, j, nx, w)
        _, d, hw, he, hs, hn = _faces(inputs, x, geo)
        fs = zend if j == 0 else 1.0
        fn = zend if j == nz - 1 else 1.0
        gw = ax_ * hw * hw * hw
        ge = ax_ * he * he * he
        gs = fs * az_ * hs * hs * hs
        gn = fn * az_ * hn * hn * hn
        cw = cu * hw
        ce = cu * he
        s1, s0 = _slot_storage(inputs, x, d, c, sig, dex, dey, dtx, dty, sk)
        iw = i - 1 if i > 0 else nx - 1
        ie = i + 1 if i < nx - 1 else 0
        p = st[i, j + 1, 0]
        t = st[i, j + 1, 1]
        qw = cw * (st[iw, j + 1, 1] if cw >= 0.0 else t) - gw * (p - st[iw, j + 1, 0])
        qe = ce * (t if ce >= 0.0 else st[ie, j + 1, 1]) - ge * (st[ie, j + 1, 0] - p)
        ps = st[i, j, 0] if j > 0 else pz0
        pn = st[i, j + 2, 0] if j < nz - 1 else pz1
        feed += qe - qw - gn * (pn - p) + gs * (p - ps) + (s1 * t - s0)
    return feed


@njit(cache=True, fastmath=True)
def packed_peak(q3: np.ndarray, absolute: bool) -> float:
    """max(0, max p), or max |p| when ``absolute``, over the cells of the packed state q3
    (both z-parity rows, columns 1 … n_θ; unused slots hold p = 0; float64 or float32). Four
    chains: a single running max is latency-bound (~1.4 against ~0.4 µs at 64×16)."""
    nx = q3.shape[1] - 2
    w = q3.shape[2]
    lo = w
    hi = (nx + 1) * w
    m0 = m1 = m2 = m3 = 0.0
    for r in (0, 2):
        row = q3[r].reshape(-1)
        if absolute:
            for k in range(lo, hi - 3, 4):
                m0 = max(m0, abs(row[k]))
                m1 = max(m1, abs(row[k + 1]))
                m2 = max(m2, abs(row[k + 2]))
                m3 = max(m3, abs(row[k + 3]))
            for k in range(hi - (hi - lo) % 4, hi):
                m0 = max(m0, abs(row[k]))
        else:
            for k in range(lo, hi - 3, 4):
                m0 = max(m0, row[k])
                m1 = max(m1, row[k + 1])
                m2 = max(m2, row[k + 2])
                m3 = max(m3, row[k + 3])
            for k in range(hi - (hi - lo) % 4, hi):
                m0 = max(m0, row[k])
    return max(max(m0, m1), max(m2, m3))


@njit(cache=True, fastmath=True)
def _least(h: np.ndarray, ns: int) -> float:
    """min h[:ns] (four chains; an unused slot repeats its column's last cell)."""
    m0 = m1 = m2 = m3 = 1e300
    for k in range(0, ns - 3, 4):
        m0 = min(m0, h[k])
        m1 = min(m1, h[k + 1])
        m2 = min(m2, h[k + 2])
        m3 = min(m3, h[k + 3])
    for k in range(ns - ns % 4, ns):
        m0 = min(m0, h[k])
    return min(min(m0, m1), min(m2, m3))


def _deps() -> list[ModuleType]:
    from .. import contact
    from . import assembly, fv, loads, step

    return [contact, assembly, fv, loads, step]


for _f in (_faces, _slot_storage, packed_outputs, _feed_inflow, packed_peak,
           _least):
    guard(_f, _deps())
