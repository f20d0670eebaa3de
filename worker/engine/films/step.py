"""One journal-film evaluation in a single Numba call: feeds → gap → coefficients → sweeps →
loads.

Keeping the whole evaluation in one compiled call avoids per-call NumPy overhead; the arrays
are the solver's persistent work arrays (allocated once) and the state ``st`` (p, θ) is updated
in place, so the next call warm-starts from this one's solution. On the first solve of a new
time level (``P[P_EXTRAP]`` = 1) the start is extrapolated linearly from the two last accepted
levels (error O(Δt²) instead of O(Δt)).

Parameter vector ``P`` (float64, SI units), indices below. Feed table ``feeds`` (n_f, 5):
[angle (rad), half width (rad), z centre (m), half axial length (m, < 0: full length),
pressure (Pa)].
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numba import njit

from .cache_guard import guard
from .fv import HAVG, HDOT, HX, HZ, H, assemble
from .loads import ITERS, journal_outputs, reference_pressure
from .relaxation import relax
from .thickness import journal_thickness

(
    P_C, P_EX, P_EY, P_AX, P_AY, P_DEX, P_DEY, P_DAX, P_DAY, P_MU, P_R, P_DX, P_DZ, P_UIN,
    P_UOUT, P_DT, P_KX, P_KZ, P_OMEGA, P_TOL, P_MAXIT, P_MODE, P_HFLOOR, P_FULLSHEAR, P_LEN,
    P_ROT, P_EXTRAP, P_ACM, P_HASX, P_OMIN, P_OMOUT, P_BDF, P_DTPREV, P_DTLAST, P_ROTLAST,
    P_NFIX, P_TOL32, P_XPACK, P_LEVELS,
) = range(39)  # fmt: skip
NP = 39  # P_HASX (extra gap given), P_OMIN, P_OMOUT (Ω_in, Ω_out): used by ``fast`` only
# P_BDF: BDF2 film content for the next transient solve (set by ``FilmSolver.accept``);
# P_DTPREV: the step of the last accepted level; P_DTLAST: dt of the last solve (written by
# the kernels); P_ROTLAST, P_NFIX: feed rotation and fixed-cell count of the last solve
# (``fast`` skips the feed-cell search when the rotation is unchanged; NaN: unknown);
# P_TOL32: tolerance of ``fast``'s single-precision sweeps before the double-precision ones
# (0: none); P_XPACK: what ``fast``'s inputs planes hold of the extra gap (0: zeros, 1: the
# extra gap array of the last solve, −1: stale, repack: set by whoever changes that array);
# P_LEVELS: 1 while they hold θ of the accepted levels (0: stale, set when the levels change)


@njit(cache=True, fastmath=True)
def feed_cells(
    feeds: np.ndarray,
    rotation: float,
    nx: int,
    nz: int,
    zz: np.ndarray,
    fixed: np.ndarray,
    pfix: np.ndarray,
) -> None:
    """Mark the cells of each feed (rotated by ``rotation``): centres inside the feed's
    rectangle, at least the nearest cell in each direction."""
    dth = 2.0 * math.pi / nx
    dz = zz[1, 1] - zz[1, 0]
    for i in range(nx):
        for j in range(nz):
            fixed[i, j] = 0
            pfix[i, j] = 0.0
    for f in range(feeds.shape[0]):
        a = feeds[f, 0] + rotation
        hw = feeds[f, 1]
        lo = int(math.ceil((a - hw) / dth - 1e-9))
        hi = int(math.floor((a + hw) / dth + 1e-9))
        if hi < lo:
            lo = int(math.floor(a / dth + 0.5))
            hi = lo
        if hi - lo + 1 > nx:
            hi = lo + nx - 1
        hl = feeds[f, 3]
        if hl < 0.0:
            j0, j1 = 0, nz - 1
        else:
            z0 = zz[1, 0]
            j0 = int(math.ceil((feeds[f, 2] - hl - z0) / dz - 0.5 - 1e-9))
            j1 = int(math.floor((feeds[f, 2] + hl - z0) / dz - 0.5 + 1e-9))
            if j1 < j0:
                j0 = int(math.floor((feeds[f, 2] - z0) / dz))
                j1 = j0
            j0 = max(j0, 0)
            j1 = min(j1, nz - 1)
        for k in range(lo, hi + 1):
            i = k % nx
            for j in range(j0, j1 + 1):
                fixed[i, j] = 1
                pfix[i, j] = feeds[f, 4]


@njit(cache=True, fastmath=True, nogil=True)
def journal_step(
    P: np.ndarray,
    bc: np.ndarray,
    trig: np.ndarray,
    zz: np.ndarray,
    extra: np.ndarray,
    feeds: np.ndarray,
    fixed: np.ndarray,
    pfix: np.ndarray,
    st: np.ndarray,
    acc: np.ndarray,
    acc2: np.ndarray,
    wk: np.ndarray,
    co: np.ndarray,
    cp: np.ndarray,
    logf52: np.ndarray,
    out: np.ndarray,
    ws: np.ndarray,
) -> int:
    """Solve one film state; returns sweeps used (negative if the sweep limit was hit)."""
    nx = st.shape[0]
    nz = st.shape[1] - 2
    c = P[P_C]
    mu = P[P_MU]
    radius = P[P_R]
    dx = P[P_DX]
    dz = P[P_DZ]
    u_in = P[P_UIN]
    u_out = P[P_UOUT]
    u_mean = 0.5 * (u_in + u_out)
    mode = int(P[P_MODE])
    h_floor = P[P_HFLOOR]
    if feeds.shape[0] > 0:
        feed_cells(feeds, P[P_ROT], nx, nz, zz, fixed, pfix)
    gaps_and_coefficients(P, bc, trig, zz, extra, fixed, pfix, acc, acc2, wk, co)
    P[P_DTLAST] = P[P_DT]
    if P[P_EXTRAP] != 0.0:
        for i in range(nx):
            for j in range(1, nz + 1):
                pe = 2.0 * acc[i, j, 0] - acc2[i, j, 0]
                st[i, j, 0] = pe if (mode >= 2 or pe > 0.0) else 0.0
                st[i, j, 1] = min(max(2.0 * acc[i, j, 1] - acc2[i, j, 1], 0.0), 1.0)
    half_l = 0.5 * P[P_LEN]
    vdot = math.hypot(P[P_DEX], P[P_DEY]) + half_l * math.hypot(P[P_DAX], P[P_DAY])
    pbc = max(abs(bc[1]), abs(bc[2]), abs(bc[6]), abs(bc[7]))
    for i in range(nx):
        for j in range(nz):
            if fixed[i, j] != 0:
                st[i, j + 1, 0] = pfix[i, j]
                st[i, j + 1, 1] = 1.0
                pbc = max(pbc, abs(pfix[i, j]))
            if mode != 0:
                st[i, j + 1, 1] = 1.0
    p_scale = reference_pressure(mu, radius, c, u_mean, vdot, pbc)
    its = relax(
        co, st, nx, nz, bc[0] != 0.0, mode, P[P_OMEGA], P[P_TOL], p_scale,
        int(P[P_MAXIT]), u_mean < 0.0, ws, int(P[P_ACM]),
    )  # fmt: skip
    journal_outputs(
        wk, nx, nz, bc, st, fixed, trig, zz, mu, radius, dx, dz, u_in, u_out, mode,
        P[P_FULLSHEAR] != 0.0, h_floor, cp, logf52, out,
    )  # fmt: skip
    out[ITERS] = its
    return its


@njit(cache=True, fastmath=True)
def gaps_and_coefficients(
    P: np.ndarray,
    bc: np.ndarray,
    trig: np.ndarray,
    zz: np.ndarray,
    extra: np.ndarray,
    fixed: np.ndarray,
    pfix: np.ndarray,
    acc: np.ndarray,
    acc2: np.ndarray,
    wk: np.ndarray,
    co: np.ndarray,
) -> None:
    """The reference path's gaps (``thickness.journal_thickness``) and cell coefficients
    (``fv.assemble``) for the state in P into wk and co (fixed cells as in ``fixed``)."""
    nx = acc.shape[0]
    nz = acc.shape[1] - 2
    journal_thickness(
        P[P_C], P[P_EX], P[P_EY], P[P_AX], P[P_AY], P[P_DEX], P[P_DEY], P[P_DAX], P[P_DAY],
        trig, zz, extra, wk[H], wk[HDOT], wk[HX], wk[HZ], P[P_HFLOOR], nx, nz, wk[HAVG],
    )  # fmt: skip
    assemble(
        wk, co, nx, nz, P[P_MU], P[P_DX], P[P_DZ], 0.5 * (P[P_UIN] + P[P_UOUT]), P[P_KX],
        P[P_KZ], bc, P[P_DT], acc[:, 1 : nz + 1, 1], fixed, pfix, acc2[:, 1 : nz + 1, 1],
        P[P_DTPREV], P[P_BDF] != 0.0,
    )  # fmt: skip


def _deps() -> list[ModuleType]:
    from .. import contact
    from . import fv, loads, relaxation, thickness

    return [contact, fv, loads, relaxation, thickness]


guard(journal_step, _deps())
guard(gaps_and_coefficients, _deps())
guard(feed_cells, _deps())
