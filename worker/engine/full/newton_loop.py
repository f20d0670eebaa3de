"""The iterations of one modified-Newton solve of the full model in one compiled call.

Solves y − ψ − γh f(y) = 0 from the predictor in ``rhs_args[0]`` (updated in place) with a
fixed factorized Newton matrix: per iteration f(y) by ``kernels.full_rhs`` (the four films and
the structure), δ = (I − γhJ)⁻¹(y − ψ − γh f) by ``kernels.newton_update`` (through the LU
of the reduced system, ``kernels.reduced_newton_matrix``), an update that would move
a film eccentricity by more than ``max_de`` clearances shortened to that, y ← y − δ. Stops
(Hairer & Wanner, Solving ODEs II, IV.8) when ‖δ‖ ≤ 1 or η‖δ‖ ≤ 1, η = θ/(1 − θ) with θ the
contraction rate; a damped iteration neither stops nor gives a rate. The policy around it —
when to factorize, what a stall or a failure means — stays in ``transient.Integrator._newton``;
this loop returns at each point where that policy decides (``STATUS_*``).

Moved here from the Python loop (same operations in the same order, so the same bits) to save
the per-iteration interpreter work and argument unboxing (~0.1 ms per step).
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numba import njit

from worker.engine.films.batch import loosen
from worker.engine.films.cache_guard import guard
from worker.engine.films.step import P_TOL, P_TOL32
from worker.engine.full.kernels import ITER, full_rhs, newton_update

STATUS_CONVERGED = 0
STATUS_STALLED = 1  # a fresh Jacobian's Newton stalled below stall_accept: take best_*
STATUS_REFACTOR = 2  # slow or at the iteration limit on an old Jacobian: factorize at y, call again
STATUS_FAILED = 3  # the same with a fresh Jacobian
STATUS_NONFINITE = 4


@njit(nogil=True, cache=True)
def newton_iterate(rhs_args: tuple, films_given: bool, psi: np.ndarray,
                   gamma_h: float, lu: np.ndarray, piv: np.ndarray, coupling: np.ndarray,
                   scale: np.ndarray, E_all: np.ndarray, c_all: np.ndarray, max_de: float,
                   first_tol: float, max_iters: int, stall_accept: float, refreshed: bool,
                   eta: float, rate: float,
                   delta: np.ndarray, best_y: np.ndarray, best_out: np.ndarray,
                   best_q: np.ndarray, trace: np.ndarray
                   ) -> tuple[int, int, float, float, int, float]:
    """Newton iterations on ``rhs_args`` (the arguments of ``full_rhs`` but the last,
    ``solve_films``; its y, out, Q, dy are rhs_args[0], [-4], [-3], [-1], the four films'
    kernel arguments [11] … [14]) until a ``STATUS_*`` point; with ``films_given`` the first
    evaluation does not solve the films (``solve_films`` off: the Jacobian just left them
    solved at y; one tuple from Python, as a second one cost ~9 µs of unboxing per call).
    ``eta``, ``rate``: the stopping criterion's η and the last contraction rate, carried in
    (and across a refactorization). ``first_tol`` > 0: a first evaluation that solves the
    films (at the predictor) stops them at this looser tolerance (``loosen``; put back after;
    if the films' own are as loose, nothing changes) and then can neither end the iteration
    nor be its best iterate, so what is returned rests on solves at the films' own tolerance.
    (Should ``full_rhs`` raise in between, the films keep the loose tolerance: the run fails
    then anyway.) ``trace[k]`` = (index of the largest scaled update, ‖δ‖)
    of iteration k.
    Returns (status, iterations, rate, η, damped iterations, film sweeps summed over the
    evaluations that solved); after STATUS_STALLED best_y/out/q hold the best undamped iterate."""
    y = rhs_args[0]
    out = rhs_args[-4]
    q = rhs_args[-3]
    dy = rhs_args[-1]
    n = y.shape[0]
    it = 0
    prev = math.inf
    best = math.inf
    n_damped = 0
    sweeps = 0.0
    films_p = (rhs_args[11][0], rhs_args[12][0], rhs_args[13][0], rhs_args[14][0])
    kept = np.empty((4, 2))
    while True:
        loose = False
        if it == 0 and films_given:
            full_rhs(*(rhs_args + (False,)))
        else:
            if it == 0 and first_tol > 0.0:
                loose = _loosen_four(films_p, first_tol, kept)
            full_rhs(*(rhs_args + (True,)))
            if loose:
                _restore_four(films_p, kept)
            # (a film that hit its sweep limit reports its sweeps negative)
            sweeps += (abs(out[0, ITER]) + abs(out[1, ITER]) + abs(out[2, ITER])
                       + abs(out[3, ITER]))
        nrm, de, worst = newton_update(y, psi, gamma_h, dy, lu, piv, coupling, scale, E_all,
                                       c_all, delta)
        damped = de > max_de
        if damped:
            f = max_de / de
            for i in range(n):
                delta[i] *= f
            n_damped += 1
        for i in range(n):
            y[i] = y[i] - delta[i]
        if it < trace.shape[0]:
            trace[it, 0] = worst
            trace[it, 1] = nrm
        it += 1
        if not math.isfinite(nrm):
            return STATUS_NONFINITE, it, rate, eta, n_damped, sweeps
        if damped:
            prev = math.inf
            eta = math.inf  # no early stop until two undamped iterations give a rate
            if it < max_iters:
                continue
        if math.isfinite(prev):
            rate = nrm / prev
            eta = rate / (1.0 - rate) if rate < 1.0 else math.inf
        prev = nrm
        if not damped and not loose and nrm < best:
            best = nrm
            best_y[:] = y
            best_out[:, :] = out
            best_q[:] = q
        if not damped and not loose and (nrm <= 1.0 or eta * nrm <= 1.0):
            return STATUS_CONVERGED, it, rate, eta, n_damped, sweeps
        if it >= max_iters or (it >= 3 and rate > 0.9):
            if refreshed and best <= stall_accept and rate <= 1.1:
                return STATUS_STALLED, it, rate, eta, n_damped, sweeps
            return (STATUS_FAILED if refreshed else STATUS_REFACTOR), it, rate, eta, n_damped, \
                sweeps


@njit(nogil=True, cache=True)
def _loosen_four(films_p: tuple, tol: float, kept: np.ndarray) -> bool:
    """Keep the four films' (P_TOL, P_TOL32) in ``kept`` and ``loosen`` them to tol; whether
    any tolerance was raised (not when the films' own are as loose already)."""
    raised = False
    for k in range(4):
        P = films_p[k]
        kept[k, 0] = P[P_TOL]
        kept[k, 1] = P[P_TOL32]
        loosen(P, tol)
        raised = raised or P[P_TOL] != kept[k, 0]
    return raised


@njit(nogil=True, cache=True)
def _restore_four(films_p: tuple, kept: np.ndarray) -> None:
    """The four films' (P_TOL, P_TOL32) back from ``kept``."""
    for k in range(4):
        P = films_p[k]
        P[P_TOL] = kept[k, 0]
        P[P_TOL32] = kept[k, 1]


def _deps() -> list[ModuleType]:
    from worker.engine.full import kernels

    return [kernels, *kernels._deps()]


for _f in (newton_iterate, _loosen_four, _restore_four):
    guard(_f, _deps())
