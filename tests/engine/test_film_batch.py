"""Batched films (``films.batch``: four films in one compiled call, two per thread) against
the same films solved one by one with ``FilmSolver.solve`` and, for the Jacobian, against the
forward differences of single solves.

Each film is the same kernel on the same state, so the batch must agree with the one-by-one
solves to rounding (compiled in another unit, fastmath may reorder a few operations), whatever
the thread count; a wrong argument, a state leak between films or a state not restored after
the perturbations shows up as a difference far above that.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from worker.engine.films import loads as ld
from worker.engine.films.batch import (
    check_four,
    engine_threads,
    perturb_four,
    perturb_four_serial,
    solve_four,
    solve_four_serial,
    state_row,
)
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

OJ = 120e3 * 2 * math.pi / 60
OR = 0.25 * OJ
DT = 1.5e-5
MU = 6e-3
POOL = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
# inner films (journal ↔ ring, feeds rotate with the ring) and outer films (ring ↔ housing)
FILMS = [
    (FilmGeometry(4e-3, 15e-6, 5e-3), 0.4, OJ, OR, 1.2),
    (FilmGeometry(6.5e-3, 45e-6, 5e-3), 0.7, OR, 0.0, 0.0),
    (FilmGeometry(4e-3, 12e-6, 5e-3), 0.6, OJ, OR, 2.5),
    (FilmGeometry(6.5e-3, 40e-6, 5e-3), 0.85, OR, 0.0, 0.0),
]


def _solvers() -> list[FilmSolver]:
    out = []
    for g, _eps, _oi, _oo, _r in FILMS:
        feeds = tuple(Feed(angle=k * math.pi / 2, pressure=3e5, width=1e-3 / g.radius,
                           axial_length=1e-3) for k in range(4))
        out.append(FilmSolver(g, FilmGrid(32, 8), "jfo", Supply(feeds=feeds), tol=1e-8,
                              time_scheme="bdf2"))
    return out


def _state(f: int, step: int) -> tuple[float, float, float, float]:
    """A whirling orbit per film: e = ε c (cos ωt, sin ωt) with ω = 0.4 Ω_J."""
    g, eps, *_ = FILMS[f]
    w = 0.4 * OJ
    t = step * DT
    e = eps * g.clearance
    return (e * math.cos(w * t), e * math.sin(w * t), -e * w * math.sin(w * t),
            e * w * math.cos(w * t))


def _rot(f: int, step: int) -> float:
    """Feed rotation: the ring's angle for inner films (feeds turn with the ring), else 0."""
    return FILMS[f][4] + OR * step * DT if f % 2 == 0 else 0.0


def _row(f: int, step: int) -> np.ndarray:
    _g, _eps, oi, oo, _r = FILMS[f]
    return state_row(_state(f, step), (oi, oo), MU, dt=DT, feed_rotation=_rot(f, step))


def _solve(s: FilmSolver, f: int, step: int) -> np.ndarray:
    ex, ey, dex, dey = _state(f, step)
    _g, _eps, oi, oo, _r = FILMS[f]
    return s.solve(ex, ey, dex, dey, oi, oo, MU, dt=DT, feed_rotation=_rot(f, step)).out.copy()


@pytest.mark.parametrize("threads", [0, 1, 2])
def test_batched_transient_equals_one_by_one(threads: int) -> None:
    """12 transient steps (BDF2 content, accepted each step): forces, torques, p_max and the
    pressure fields of the batch equal the one-by-one solves (rel. 1e-9 of the film's scale).
    threads 0: the serial twin (no threading layer)."""
    numba.set_num_threads(max(1, min(threads, POOL)))
    solve = solve_four_serial if threads == 0 else solve_four
    one, four = _solvers(), _solvers()
    check_four(four)
    for step in range(12):
        ref = [_solve(s, f, step) for f, s in enumerate(one)]
        a = [s.kernel_args() for s in four]
        solve(a[0], a[1], a[2], a[3], np.array([_row(f, step) for f in range(4)]))
        for f in range(4):
            got = four[f].kernel_result().out
            scale = max(abs(ref[f][ld.FX]), abs(ref[f][ld.FY]))
            for k in (ld.FX, ld.FY):
                assert abs(got[k] - ref[f][k]) <= 1e-9 * scale, (step, f, k)
            for k in (ld.TIN, ld.TOUT, ld.PMAX):
                assert got[k] == pytest.approx(ref[f][k], rel=1e-9), (step, f, k)
            np.testing.assert_allclose(four[f].pressure, one[f].pressure, rtol=0,
                                       atol=1e-9 * float(one[f].pressure.max()))
        for s in one + four:
            s.accept()


@pytest.mark.parametrize("threaded", [False, True])
@pytest.mark.parametrize("keep_base", [False, True])
def test_batched_jacobian_equals_single_differences(threaded: bool, keep_base: bool) -> None:
    """``perturb_four`` gives the forward differences of single solves (base, then e_x, e_y,
    ė_x, ė_y moved in turn, each warm-started from the previous solve) and leaves every
    solver's state as it was: the next step's solve equals that of an untouched solver; with
    ``keep_base`` as after the base solve: field, outputs and the next solve bitwise those of a
    solver that solved once in the base state."""
    numba.set_num_threads(min(2, POOL))
    one, four, untouched = _solvers(), _solvers(), _solvers()
    for step in range(3):
        for group in (one, four, untouched):
            for f, s in enumerate(group):
                _solve(s, f, step)
                s.accept()
    step = 3
    jobs = []
    for f, s in enumerate(four):
        g = s.geometry
        de = 1e-3 * g.clearance
        steps = np.array([de, de, de * OJ / 2, de * OJ / 2])
        n = s.grid.n_theta * s.grid.n_z
        jobs.append((s.kernel_args(), _row(f, step), steps, np.zeros((5, ld.NOUT)),
                     np.zeros((5, n))))
    perturb = perturb_four if threaded else perturb_four_serial
    perturb(jobs[0], jobs[1], jobs[2], jobs[3], keep_base, 0.0)  # the films' own tolerance
    if keep_base:
        for f in range(4):
            base = _solve(untouched[f], f, step)
            np.testing.assert_array_equal(four[f].kernel_result().out, base)
            np.testing.assert_array_equal(four[f].get_state()[0], untouched[f].get_state()[0])
            assert jobs[f][3][0].tolist() == base.tolist()
            four[f].accept()
            untouched[f].accept()
            np.testing.assert_array_equal(_solve(four[f], f, step + 1),
                                          _solve(untouched[f], f, step + 1))
        return
    for f, s in enumerate(one):
        _g, _eps, oi, oo, _r = FILMS[f]
        x0 = np.array(_state(f, step))
        state = s.get_state()
        rows = []
        for j in range(5):
            x = x0.copy()
            if j > 0:
                x[j - 1] += jobs[f][2][j - 1]
            rows.append(s.solve(x[0], x[1], x[2], x[3], oi, oo, MU, dt=DT,
                                feed_rotation=_rot(f, step)).out.copy())
        s.set_state(state)
        ref = np.array(rows)
        got = jobs[f][3]
        for k in (ld.FX, ld.FY, ld.TIN, ld.TOUT):
            d_ref = ref[1:, k] - ref[0, k]
            d_got = got[1:, k] - got[0, k]
            assert np.max(np.abs(d_got - d_ref)) <= 1e-6 * np.max(np.abs(d_ref)), (f, k)
    # the solver state was restored: the same next solve as an untouched solver
    for f in range(4):
        np.testing.assert_array_equal(_solve(four[f], f, step), _solve(untouched[f], f, step))


def test_thread_count_from_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RINGWHIRL_ENGINE_THREADS", "1")
    assert engine_threads() == 1
    monkeypatch.setenv("RINGWHIRL_ENGINE_THREADS", "7")
    assert engine_threads() == min(2, POOL)
    monkeypatch.setenv("RINGWHIRL_ENGINE_THREADS", "zero")
    assert engine_threads() == max(1, min(2, POOL,
                                          __import__("os").cpu_count() or 1))


def test_reference_kernel_refused() -> None:
    s = _solvers()
    s[2] = FilmSolver(FILMS[2][0], FilmGrid(32, 8), kernel="reference")
    with pytest.raises(ValueError, match="fast kernel"):
        check_four(s)


def test_thread_choice_keeps_the_faster_mode_and_backs_off_when_threads_lose() -> None:
    from worker.engine.films.batch import ThreadChoice

    def round_(tc: ThreadChoice, t_threaded: float, t_serial: float) -> None:
        for _ in range(2 * (tc.WARM + tc.PROBE)):
            tc.record(t_threaded if tc.threaded else t_serial, 100.0)

    tc = ThreadChoice(True)
    assert tc.threaded  # a round starts threaded
    round_(tc, 1.0, 2.0)
    assert tc.threaded and tc.hold == tc.HOLD
    for _ in range(tc.hold):
        tc.record(1.0, 100.0)
    round_(tc, 3.0, 2.0)  # threads lose by 1.5×: serial, and the next round comes later
    assert not tc.threaded and tc.hold == 2 * tc.HOLD
    assert tc.per_sweep_s == [pytest.approx(0.02), pytest.approx(0.03)]
    for _ in range(tc.hold):
        tc.record(2.0, 100.0)
    round_(tc, 2.2, 2.0)  # within LOSS: serial kept, the hold back to HOLD
    assert not tc.threaded and tc.hold == tc.HOLD
    off = ThreadChoice(False)
    for _ in range(1000):
        off.record(1.0, 100.0)
        assert not off.threaded
