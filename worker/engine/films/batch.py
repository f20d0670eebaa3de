"""Four films in one compiled call, two at a time on two threads (a floating ring bearing pair).

A full-model evaluation solves four films (inner and outer at two bearings) that do not depend
on each other within one evaluation. ``solve_four`` runs film pairs (0, 3) and (1, 2) as the
two iterations of a ``prange`` (one bearing's inner film with the other's outer film: the
pair's sweeps are closer to half the total than a bearing's two films; demo, settle and
record 10 ms, max/mean of the two threads' sweeps at 60 / 120 / 200 krpm: 1.028 / 1.027 /
1.037 against 1.074 / 1.044 / 1.076 by bearing); ``perturb_four`` does the same for the
forward-difference Jacobian (a base solve and four perturbed solves per film). Each film is
the same ``fast.fast_step`` call on the same state as ``FilmSolver.solve``, so results do not
depend on the thread count or the pairing.

Threads: ``engine_threads()`` — $RINGWHIRL_ENGINE_THREADS, else min(2, cores); Celery workers
run Numba's TBB layer with the same default, a fanned-out point its share of the node's cores
(``threading_layer``). More than two never helps. With one thread the ``*_serial`` twins run
(a threading layer's call costs ~18 % even on one thread); the thread pool itself may still
be started, when a compiled caller that holds both variants (``full.kernels.full_rhs``) is
loaded.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from types import ModuleType

import numba
import numpy as np
from numba import njit, prange

from ..threading_layer import requested_threads
from .cache_guard import guard
from .fast import fast_step
from .step import (
    P_AX,
    P_AY,
    P_DAX,
    P_DAY,
    P_DEX,
    P_DEY,
    P_DT,
    P_EX,
    P_EY,
    P_HASX,
    P_LEVELS,
    P_MU,
    P_NFIX,
    P_OMIN,
    P_OMOUT,
    P_R,
    P_ROT,
    P_ROTLAST,
    P_TOL,
    P_TOL32,
    P_UIN,
    P_UOUT,
    P_XPACK,
)

# OpenMP's wait policy is left at libgomp's default (spin a while, then sleep): waking a
# passively waiting thread at every parallel region made the threaded call slower than serial
# on a 2-vCPU Xeon, while spinning beside another job (more runnable threads than cores) made
# it ~10× slower. ``ThreadChoice`` times both and keeps the faster, so neither case costs much
# (docs/engine_full.md, "Speed"). An OMP_WAIT_POLICY in the environment is honoured.

# One film state per row of ``states`` (SI): e, tilt a, ė, ȧ (x, y each), μ, Ω_in, Ω_out, dt
# (0: steady), feed rotation, extra gap given (0/1) — the arguments of ``FilmSolver.solve``.
(S_EX, S_EY, S_AX, S_AY, S_DEX, S_DEY, S_DAX, S_DAY, S_MU, S_OMIN, S_OMOUT, S_DT, S_ROT,
 S_HASX) = range(14)
N_STATE = 14
# load_state copies the first nine slots in P's order: the two layouts must agree slot by slot
_SLOTS = (S_EY, S_AX, S_AY, S_DEX, S_DEY, S_DAX, S_DAY, S_MU)
assert [P_EX + k for k in _SLOTS] == [P_EY, P_AX, P_AY, P_DEX, P_DEY, P_DAX, P_DAY, P_MU]


def state_row(e: tuple[float, float, float, float], omegas: tuple[float, float],
              viscosity: float,
              tilt: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0)),
              extra_gap_given: bool = False, dt: float | None = None,
              feed_rotation: float = 0.0) -> np.ndarray:
    """One ``states`` row: e = (e_x, e_y, ė_x, ė_y), omegas = (Ω_in, Ω_out), tilt = (a, ȧ)."""
    (a_x, a_y), (da_x, da_y) = tilt
    return np.array([e[0], e[1], a_x, a_y, e[2], e[3], da_x, da_y, viscosity, omegas[0],
                     omegas[1], 0.0 if dt is None else dt, feed_rotation,
                     1.0 if extra_gap_given else 0.0])


@njit(nogil=True, cache=True, inline="always")
def load_state(P: np.ndarray, row: np.ndarray) -> None:
    """Write one state row into a solver's parameter vector P (as ``FilmSolver.solve`` does)."""
    for k in range(9):  # e, a, ė, ȧ, μ: the same order in P (P_EX … P_MU)
        P[P_EX + k] = row[k]
    R = P[P_R]
    P[P_UIN] = row[S_OMIN] * R
    P[P_UOUT] = row[S_OMOUT] * R
    P[P_DT] = row[S_DT]
    P[P_ROT] = row[S_ROT]
    P[P_HASX] = row[S_HASX]
    P[P_OMIN] = row[S_OMIN]
    P[P_OMOUT] = row[S_OMOUT]


def engine_threads() -> int:
    """Threads for the batched film evaluation: $RINGWHIRL_ENGINE_THREADS (≥ 1), else
    min(2, CPU count); never more than Numba's pool (NUMBA_NUM_THREADS)."""
    n = requested_threads() or min(2, os.cpu_count() or 1)
    return max(1, min(n, 2, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


def use_engine_threads() -> int:
    """Set this thread's Numba thread count to ``engine_threads()``; returns it."""
    n = engine_threads()
    if n > 1:  # (setting it launches Numba's thread pool, which one thread does not need)
        numba.set_num_threads(n)
    return n


class ThreadChoice:
    """Threaded or serial batched films, whichever runs faster here and now.

    The two give bitwise the same results (each film is solved whole by one thread), so the
    choice is free to follow the machine: whether the second thread pays depends on how fast
    it wakes between parallel regions and on other jobs sharing the cores (measured: beside a
    second run, spinning OpenMP threads made the threaded call ~10× slower). Each round times
    ``PROBE`` evaluations threaded, then ``PROBE`` serial (after ``WARM`` unbooked ones each,
    while the threads wake or settle), per SOR sweep since the films' work varies along the
    orbit, and keeps the faster for ``hold`` evaluations: ``HOLD``, doubled up to ``MAX_HOLD``
    while threading loses by more than ``LOSS`` (the probes then cost time themselves)."""

    PROBE = 64
    WARM = 8
    HOLD = 4000
    MAX_HOLD = 64000
    LOSS = 1.25

    def __init__(self, available: bool) -> None:
        self.available = available
        self.hold = self.HOLD
        self.per_sweep_s = [math.nan, math.nan]  # serial, threaded: the last round's timings
        self.n_booked = [0, 0]  # evaluations booked serial, threaded (stats)
        self._begin_round()

    def _begin_round(self) -> None:
        self.threaded = self.available
        self._phase = 0  # 0: timing threaded, 1: timing serial, 2: holding the choice
        self._n = 0
        self._seconds = 0.0
        self._sweeps = 0.0

    def record(self, seconds: float, sweeps: float) -> None:
        """Book one evaluation (its wall time and its films' SOR sweeps); may switch."""
        if not self.available:
            return
        self.n_booked[int(self.threaded)] += 1
        self._n += 1
        if self._phase == 2:
            if self._n >= self.hold:
                self._begin_round()
            return
        if self._n > self.WARM:
            self._seconds += seconds
            self._sweeps += max(sweeps, 1.0)
        if self._n < self.WARM + self.PROBE:
            return
        self.per_sweep_s[1 - self._phase] = self._seconds / self._sweeps
        self._n, self._seconds, self._sweeps = 0, 0.0, 0.0
        if self._phase == 0:
            self._phase, self.threaded = 1, False
            return
        serial, threaded = self.per_sweep_s
        self._phase, self.threaded = 2, threaded < serial
        self.hold = (min(2 * self.hold, self.MAX_HOLD) if threaded > self.LOSS * serial
                     else self.HOLD)


@njit(nogil=True, cache=True, inline="always")
def solve_pair(a: tuple, b: tuple, states: np.ndarray, fa: int, fb: int) -> None:
    """Films fa, fb in states[fa], states[fb]."""
    load_state(a[0], states[fa])
    fast_step(*a)
    load_state(b[0], states[fb])
    fast_step(*b)


@njit(parallel=True, nogil=True, cache=True)
def solve_four(a0: tuple, a1: tuple, a2: tuple, a3: tuple, states: np.ndarray) -> None:
    """Film f in state ``states[f]`` by fast_step on its arguments (``FilmSolver.kernel_args``):
    films 0, 3 on one thread, 1, 2 on the other."""
    for k in prange(2):
        if k == 0:
            solve_pair(a0, a3, states, 0, 3)
        else:
            solve_pair(a1, a2, states, 1, 2)


@njit(nogil=True, cache=True)
def solve_four_serial(a0: tuple, a1: tuple, a2: tuple, a3: tuple, states: np.ndarray) -> None:
    """``solve_four`` on the calling thread only (no threading layer: one engine thread)."""
    solve_pair(a0, a1, states, 0, 1)
    solve_pair(a2, a3, states, 2, 3)


@njit(nogil=True, cache=True, inline="always")
def loosen(P: np.ndarray, tol: float) -> None:
    """Raise a solver's tolerance P[P_TOL] to ``tol`` if that is looser, its float32 stage (if
    any) to just above it, so that the float32 sweeps still do the work."""
    if tol > P[P_TOL]:
        if P[P_TOL32] > P[P_TOL]:
            P[P_TOL32] = max(P[P_TOL32], 1.01 * tol)
        P[P_TOL] = tol


@njit(nogil=True, cache=True)
def _perturbed(args: tuple, state: np.ndarray, steps: np.ndarray, outs: np.ndarray,
               fields: np.ndarray, keep_base: bool, tol_perturbed: float) -> None:
    """In ``state``: base solve, then (e_x, e_y, ė_x, ė_y) each moved by ``steps`` in turn
    (each solve warm-started from the previous one); out rows into outs (5, n_out), pressure
    fields into fields (5, n_θ·n_z). Afterwards the solver is as before the call (fields and
    parameters, but the feed-cell cache), or with ``keep_base`` as after the base solve alone
    (its field, parameters and outputs): the same as a solve in ``state``, which a caller
    evaluating there next need not repeat. ``tol_perturbed`` above the solver's tolerance:
    the four perturbed solves stop at it (their float32 stage too), the base solve does not."""
    P, st, out = args[0], args[9][0], args[16]
    nz = st.shape[1] - 2
    P0 = P.copy()
    load_state(P, state)
    P1 = P.copy()
    st0 = st.copy()
    slots = (P_EX, P_EY, P_DEX, P_DEY)
    for j in range(5):
        if j > 0:
            P[slots[j - 1]] = P1[slots[j - 1]] + steps[j - 1]
            if j == 1:
                loosen(P, tol_perturbed)
        fast_step(*args)
        if j > 0:
            P[slots[j - 1]] = P1[slots[j - 1]]
        elif keep_base:
            P_base = P.copy()
            st_base = st.copy()
        outs[j, :] = out
        n = 0
        for i in range(st.shape[0]):
            for m in range(1, nz + 1):
                fields[j, n] = st[i, m, 0]
                n += 1
    # the feed-cell cache and what the inputs planes hold follow the arrays
    rot_last, n_fix, xpack, levels = P[P_ROTLAST], P[P_NFIX], P[P_XPACK], P[P_LEVELS]
    if keep_base:
        copy_into(st, st_base)
        P[:] = P_base
        out[:] = outs[0]
    else:
        copy_into(st, st0)
        P[:] = P0
    P[P_ROTLAST] = rot_last
    P[P_NFIX] = n_fix
    P[P_XPACK] = xpack
    P[P_LEVELS] = levels


@njit(parallel=True, nogil=True, cache=True)
def perturb_four(j0: tuple, j1: tuple, j2: tuple, j3: tuple, keep_base: bool,
                 tol_perturbed: float) -> None:
    """``_perturbed`` on four (args, state, steps, outs, fields) tuples, two films per
    thread (0, 3 and 1, 2, as ``solve_four``)."""
    a0, x0, s0, o0, f0 = j0  # (unpacked here: the parallel region takes no nested tuples)
    a1, x1, s1, o1, f1 = j1
    a2, x2, s2, o2, f2 = j2
    a3, x3, s3, o3, f3 = j3
    for k in prange(2):
        if k == 0:
            _perturbed(a0, x0, s0, o0, f0, keep_base, tol_perturbed)
            _perturbed(a3, x3, s3, o3, f3, keep_base, tol_perturbed)
        else:
            _perturbed(a1, x1, s1, o1, f1, keep_base, tol_perturbed)
            _perturbed(a2, x2, s2, o2, f2, keep_base, tol_perturbed)


@njit(nogil=True, cache=True)
def perturb_four_serial(j0: tuple, j1: tuple, j2: tuple, j3: tuple, keep_base: bool,
                        tol_perturbed: float) -> None:
    """``perturb_four`` on the calling thread only."""
    for a, x, s, o, f in (j0, j1, j2, j3):
        _perturbed(a, x, s, o, f, keep_base, tol_perturbed)


@njit(nogil=True, cache=True)
def accept_four(f0: np.ndarray, f1: np.ndarray, f2: np.ndarray, f3: np.ndarray) -> None:
    """The field copies of ``FilmSolver.accept`` for four films (``FilmSolver.fields``:
    level 2 ← level 1 ← level 0, the current solve), as flat unit-stride copies (the
    sliced assignment ``f[2] = f[1]`` took ~40 µs for the four 64×16 films, these ~7)."""
    for f in (f0, f1, f2, f3):
        n = f[0].size
        flat = f.reshape(-1)
        for k in range(n):
            flat[2 * n + k] = flat[n + k]
            flat[n + k] = flat[k]


@njit(nogil=True, cache=True, inline="always")
def copy_into(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[...] = src for C-contiguous arrays of one size, as one flat loop."""
    d = dst.reshape(-1)
    s = src.reshape(-1)
    for k in range(d.size):
        d[k] = s[k]


def check_four(solvers: Sequence[object]) -> None:
    """ValueError unless there are four solvers, all on the fast kernel."""
    if len(solvers) != 4 or not all(getattr(s, "batchable", False) for s in solvers):
        raise ValueError("batched films need four FilmSolvers on the fast kernel")


def _deps() -> list[ModuleType]:
    from . import fast, step

    return [fast, step, *fast._deps()]


for _f in (solve_four, solve_four_serial, perturb_four, perturb_four_serial, _perturbed,
           solve_pair, load_state, loosen, accept_four, copy_into):
    guard(_f, _deps())
