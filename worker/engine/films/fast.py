"""Fast path of one journal-film evaluation (``FilmSolver(kernel='fast')``, the default).

Same discretisation, sweep ordering and convergence test as the reference path
(``step.journal_step`` → ``thickness``, ``fv.assemble``, ``relaxation.relax``,
``loads.journal_outputs``); it differs only in how the work is laid out:

* one compiled call does feeds → coefficients → start → sweeps → loads → power;
* the coefficients are computed slot by slot in the packed layout of the sweep, each from its
  own cell's geometry (``assembly``), and the loads are sums over the same slots
  (``packed_loads``): unit-stride loops that vectorise; results agree with the reference to
  rounding;
* the sweep reads 8 coefficients per cell (one 64-byte line): of the two Couette inflow
  coefficients v_W, v_E only the upstream one can be non-zero (c_x has the sign of U_m since
  h ≥ h_floor > 0), and the conductance G (used by the column correction only) is not stored;
* p* is summed as a tree (shorter dependency chain than the left-to-right sum).

Periodic (journal) films only; ``coarse_every`` > 0 falls back to the reference path.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numba import njit

from .assembly import (
    N_PLANES,
    assemble_packed,
    column_position,
    gather_levels,
    packed_extra,
    single_copy,
    slot_of,
)
from .assembly import clear_extra as _clear_extra
from .cache_guard import guard
from .loads import ITERS, ITERS32, reference_pressure
from .packed_loads import POWER, packed_outputs, packed_peak
from .step import (
    P_C,
    P_DAX,
    P_DAY,
    P_DEX,
    P_DEY,
    P_DT,
    P_DTLAST,
    P_EXTRAP,
    P_HASX,
    P_LEN,
    P_LEVELS,
    P_MAXIT,
    P_MODE,
    P_MU,
    P_NFIX,
    P_OMEGA,
    P_R,
    P_ROT,
    P_ROTLAST,
    P_TOL,
    P_TOL32,
    P_UIN,
    P_UOUT,
    P_XPACK,
    feed_cells,
)

__all__ = ["POWER", "fast_step", "packed_shapes"]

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


@njit(cache=True, fastmath=True, inline="always")
def _fix_cell(cf: np.ndarray, u: int, cs: int, p: float) -> None:
    """A cell held at pressure p: p* = C_B = p, every other coefficient 0."""
    for k in range(NC):
        cf[k * cs + u] = 0.0
    cf[C_B * cs + u] = p


def packed_shapes(nx: int, nz: int) -> tuple[tuple[int, int, int], tuple[int, int]]:
    """Shapes of the packed state Q (4, nx + 2, W) and coefficients c8 (N_PLANES, ≥ 2·nx·W):
    plane k holds [parity][column][slot]; planes C_B … C_R the sweep's, the last the cell gap
    (``assembly.C_H``)."""
    w = (nz + 1) // 2
    # coefficient planes (k) of 2·nx·W values, padded by 24 so that the 8 planes do not sit
    # a multiple of 4 KiB apart (same L1 sets) on the grids in use
    return (4, nx + 2, w), (N_PLANES, 2 * nx * w + 24)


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
        if dtm <= tol and (dpm <= tol_p or dpm <= rounding * packed_peak(q3, True)):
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
    qfl = w32[n8:n8 + nq]  # (a view: w32[n8 + k] with a signed offset would not vectorise)
    for k in range(nq):
        qfl[k] = qpl[k]
    one = np.float32(1.0)
    its = relax_rb(
        c8f, qpf, accf, nx, nz, mode, np.float32(omega), tol32, p_scale, max_sweeps, reverse,
        sn, np.float32(0.0), one, ROUNDING32,
    )  # fmt: skip
    # a float32 stage that did not converge, or a non-finite float32 value (exponent bits all
    # set; fastmath folds isfinite away), leaves qp at its start: the float64 sweeps then do
    # all the work
    bits = qfl.view(np.int32)
    n_bad = 0  # (an integer sum: a boolean or-reduction does not vectorise)
    for k in range(nq):
        n_bad += 1 if (bits[k] & EXP32) == EXP32 else 0
    if its < 0 or n_bad > 0:
        return -abs(its)
    for k in range(nq):
        qpl[k] = qfl[k]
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
    inputs: np.ndarray,
    c8: np.ndarray,
    qp: np.ndarray,
    acc_w: np.ndarray,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
    w32: np.ndarray,
) -> int:
    """One film evaluation (see the module doc); trig: unused here (the argument list is the
    reference path's, ``FilmSolver.kernel_args``); stall = (st, acc, acc2) stacked, (3, nx,
    nz + 2, 2); inputs: the per-slot planes of ``assembly`` (``assembly.new_inputs``); flist
    (nx·nz,) int64 work array; w32 float32 work array of c8.size + qp.size + acc_w.size
    (``single_precision_sweeps``). Clears P[P_EXTRAP], sets P[P_DTLAST] and the feed-cell
    cache P[P_ROTLAST], P[P_NFIX]; repacks the extra gap unless P[P_XPACK] says the inputs
    hold it, regathers the accepted levels' θ unless P[P_LEVELS] does. Returns the sweeps used
    (negative: limit hit)."""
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
    if P[P_HASX] != 0.0:
        if P[P_XPACK] != 1.0:
            packed_extra(extra, inputs)
            P[P_XPACK] = 1.0
    elif P[P_XPACK] != 0.0:
        _clear_extra(inputs)
        P[P_XPACK] = 0.0
    if P[P_DT] > 0.0 and P[P_LEVELS] == 0.0:  # (a steady film does not read them)
        gather_levels(acc, acc2, inputs)
        P[P_LEVELS] = 1.0
    sn = assemble_packed(P, bc, inputs, c8, nx, nz)
    cf8 = c8.reshape(-1)
    w8 = (nz + 1) // 2
    for f in range(nfix):
        i = flist[f] // nz
        j = flist[f] - i * nz
        _fix_cell(cf8, slot_of(i, j, nx, w8), c8.shape[1], pfix[i, j])
    c8f = w32[:c8.size].reshape(c8.shape)
    if single:
        single_copy(c8, c8f, 2 * nx * w8)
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
            ROUNDING32 * packed_peak(qp, True) < F32_REACH * P[P_TOL32] * p_scale):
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
    packed_outputs(P, bc, inputs, c8, qp, st, flist, nfix, cp, logf52, out)
    out[ITERS] = its
    out[ITERS32] = its32
    return its


def _deps() -> list[ModuleType]:
    from .. import contact
    from . import assembly, fv, loads, packed_loads, relaxation, step, thickness

    return [contact, assembly, fv, loads, packed_loads, relaxation, step, thickness]


for _f in (
    fast_step,
    _sweeps_to_next_test,
    relax_rb,
    single_precision_sweeps,
    _hold_fixed_cells,
    _refresh_ghosts,
    _fix_cell,
    pack,
    unpack,
    _phase,
    _pstar,
    feed_list,
):
    guard(_f, _deps())
