"""Four films in one compiled call, two at a time on two threads (a floating ring bearing pair).

A full-model evaluation solves four films (inner and outer at two bearings) that do not depend
on each other within one evaluation. ``solve_four`` runs film pairs (0, 1) and (2, 3) as the
two iterations of a ``prange``, so with two Numba threads each bearing's films go to one
thread; ``perturb_four`` does the same for the forward-difference Jacobian (a base solve and
four perturbed solves per film). Each film is the same ``fast.fast_step`` call on the same
state as ``FilmSolver.solve``, so results do not depend on the thread count.

Threads: ``engine_threads()`` — $RINGWHIRL_ENGINE_THREADS, else min(2, cores); Celery workers
set 1 (one worker process per core already uses the machine). More than two never helps.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from types import ModuleType

import numba
import numpy as np
from numba import njit, prange

from .cache_guard import guard
from .fast import fast_step
from .step import P_DEX, P_DEY, P_EX, P_EY, P_NFIX, P_ROTLAST

THREADS_ENV = "RINGWHIRL_ENGINE_THREADS"


def engine_threads() -> int:
    """Threads for the batched film evaluation: $RINGWHIRL_ENGINE_THREADS (≥ 1), else
    min(2, CPU count); never more than Numba's pool (NUMBA_NUM_THREADS)."""
    raw = os.environ.get(THREADS_ENV, "")
    n = int(raw) if raw.strip().isdigit() and int(raw) > 0 else min(2, os.cpu_count() or 1)
    return max(1, min(n, 2, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


def use_engine_threads() -> int:
    """Set this thread's Numba thread count to ``engine_threads()``; returns it."""
    n = engine_threads()
    numba.set_num_threads(n)
    return n


@njit(parallel=True, nogil=True, cache=True)
def solve_four(a0: tuple, a1: tuple, a2: tuple, a3: tuple) -> None:
    """fast_step on four argument tuples (``FilmSolver.kernel_args``): films 0, 1 on one
    thread, 2, 3 on the other."""
    for k in prange(2):
        if k == 0:
            fast_step(*a0)
            fast_step(*a1)
        else:
            fast_step(*a2)
            fast_step(*a3)


@njit(nogil=True, cache=True)
def _perturbed(args: tuple, steps: np.ndarray, outs: np.ndarray,
               fields: np.ndarray) -> None:
    """Base solve, then (e_x, e_y, ė_x, ė_y) each moved by ``steps`` in turn (each solve
    warm-started from the previous one); out rows into outs (5, n_out), pressure fields into
    fields (5, n_θ·n_z); the solver's state (fields and parameters, but the feed-cell cache) is
    restored afterwards."""
    P, st, out = args[0], args[9][0], args[16]
    nz = st.shape[1] - 2
    P0 = P.copy()
    st0 = st.copy()
    slots = (P_EX, P_EY, P_DEX, P_DEY)
    for j in range(5):
        if j > 0:
            P[slots[j - 1]] = P0[slots[j - 1]] + steps[j - 1]
        fast_step(*args)
        if j > 0:
            P[slots[j - 1]] = P0[slots[j - 1]]
        outs[j, :] = out
        n = 0
        for i in range(st.shape[0]):
            for m in range(1, nz + 1):
                fields[j, n] = st[i, m, 0]
                n += 1
    st[:] = st0
    rot_last, n_fix = P[P_ROTLAST], P[P_NFIX]  # the feed-cell cache follows the arrays
    P[:] = P0
    P[P_ROTLAST] = rot_last
    P[P_NFIX] = n_fix


@njit(parallel=True, nogil=True, cache=True)
def perturb_four(j0: tuple, j1: tuple, j2: tuple, j3: tuple) -> None:
    """``_perturbed`` on four (args, steps, outs, fields) tuples, two films per thread."""
    a0, s0, o0, f0 = j0  # (unpacked here: the parallel region takes no nested tuples)
    a1, s1, o1, f1 = j1
    a2, s2, o2, f2 = j2
    a3, s3, o3, f3 = j3
    for k in prange(2):
        if k == 0:
            _perturbed(a0, s0, o0, f0)
            _perturbed(a1, s1, o1, f1)
        else:
            _perturbed(a2, s2, o2, f2)
            _perturbed(a3, s3, o3, f3)


def check_four(solvers: Sequence[object]) -> None:
    """ValueError unless there are four solvers, all on the fast kernel."""
    if len(solvers) != 4 or not all(getattr(s, "batchable", False) for s in solvers):
        raise ValueError("batched films need four FilmSolvers on the fast kernel")


def _deps() -> list[ModuleType]:
    from . import fast, step

    return [fast, step, *fast._deps()]


for _f in (solve_four, perturb_four, _perturbed):
    guard(_f, _deps())
