"""The step's two Newton solvers against the equation they solve.

``Integrator._newton`` (modified Newton, one Jacobian reused) and ``Integrator._full_newton``
(a fresh Jacobian at every iterate: the rescue of a step whose modified Newton failed next to
a near-contact film) both solve the backward-Euler step y − y_n − h f(y) = 0. Reference: that
equation evaluated again at the returned y — one more Newton update, from a Jacobian taken
afresh there and solved densely (``numpy.linalg.solve`` instead of the solvers' LU) — must be
within the tolerance (‖Δ‖ ≤ 1 in the solver's scaled norm) for full Newton, which stops on the
update itself, and within 2 for modified Newton, which stops on its contraction estimate
η‖Δ‖ ≤ 1; the two answers must agree to 2. This checks the Newton loops, not the model (the
same right-hand side and Jacobian). And ``Integrator.step`` hands a step whose modified Newton
failed to full Newton, not to sub-steps, after backward-Euler and BDF2 steps (a failed step is
never split; a split whose half step fails is tested in ``test_full_step_control.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.engine.test_full_linear import design
from worker.engine.full import transient
from worker.engine.full.films import FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.runup import static_equilibrium
from worker.engine.full.transient import Integrator


def _kicked_step(tol: float = 1e-4) -> tuple[Integrator, np.ndarray, np.ndarray, list]:
    """(integrator, y_n, ring angles, the films' state at y_n): the static equilibrium at
    90 krpm with the rings kicked outward (0.3 c_o Ω), for one step of 10 µs."""
    m = FullModel.build(design(0.5, housing="builtin"))
    rpm, dt = 90000.0, 1e-5
    films = FilmSet(m)
    st = static_equilibrium(m, films, rpm)
    y_n = st.y.copy()
    n_d = m.n_d
    c_o = min(b.c_o for b in m.inputs.bearings)
    y_n[n_d + m.n_r + m.n_h:2 * n_d] += 0.3 * c_o * rpm * math.pi / 30.0 * np.array(
        [1.0, 0.0, 0.0, -1.0])
    itg = Integrator(m, films, rpm, dt, tol)
    itg._freeze_bore(y_n)
    itg.rhs(0.0, y_n, 0.0, st.ring_angle, dt)  # the films warm at y_n
    itg.films.frozen_q = None
    return itg, y_n, st.ring_angle, films.save_states()


@pytest.mark.slow
def test_full_newton_solves_the_step_equation_as_modified_newton_does() -> None:
    """Measured: the independent update 2e-4 after full Newton (3 Jacobians), 0.96 after
    modified Newton (stopped on its contraction estimate), apart by 0.97."""
    itg, y_n, ring, start = _kicked_step()
    films, dt, tol = itg.films, itg.dt, itg.tol
    itg._freeze_bore(y_n)

    y_full, _, _ = itg._full_newton(dt, y_n, y_n, dt, 0.0, ring, dt)
    n_jac = itg.stats.n_jac
    assert n_jac >= 2  # it iterated, each time on a fresh Jacobian

    films.restore_states(start)
    itg.lu = None
    y_mod, _, _ = itg._newton(dt, y_n, y_n.copy(), dt, 0.0, ring, dt)
    assert itg.stats.n_jac == n_jac + 1  # modified Newton: one Jacobian for all iterations

    scale = tol * itg.typ
    measured = {"difference": float(np.max(np.abs(y_full - y_mod) / scale))}
    assert measured["difference"] <= 2.0, measured
    for name, y in (("full", y_full), ("modified", y_mod)):
        J = itg.jacobian(dt, y, ring, dt)
        f = itg.rhs(dt, y, 0.0, ring, dt)[0]
        delta = np.linalg.solve(np.eye(J.shape[0]) - dt * J, y - y_n - dt * f)
        measured[name] = float(np.max(np.abs(delta) / scale))
        assert measured[name] <= (1.0 if name == "full" else 2.0), measured


@pytest.mark.slow
@pytest.mark.parametrize("history", [1, 2])
def test_a_step_whose_modified_newton_fails_is_taken_by_full_newton(
        monkeypatch: pytest.MonkeyPatch, history: int) -> None:
    """``Integrator.step``'s failure policy: with modified Newton held to one iteration (it
    then fails from this start, ‖Δ‖ ≈ 190 ≫ the stall limit), the step is taken by full
    Newton — not by sub-steps — and lands where the unrestricted step does. One history entry:
    a backward-Euler step, no re-prediction; two (y_n twice: a BDF2 step from rest): the
    re-prediction from y_n fails first, then full Newton takes it."""
    itg, y_n, ring, start = _kicked_step()
    hist = [y_n] * history
    y_ref, _, _ = itg.step(0.0, hist, 0.0, ring)
    assert itg.stats.n_full_newton == 0

    monkeypatch.setattr(transient, "MAX_ITERS", 1)
    itg.films.restore_states(start)
    itg2 = Integrator(itg.m, itg.films, 90000.0, itg.dt, itg.tol)
    y, _, _ = itg2.step(0.0, hist, 0.0, ring)
    assert itg2.stats.n_full_newton == 1
    assert itg2.stats.n_repredicted == 0 and itg2.stats.n_substepped == 0
    assert float(np.max(np.abs(y - y_ref) / (itg.tol * itg.typ))) <= 2.0


def _tolerances(films: FilmSet) -> list[tuple[float, float]]:
    from worker.engine.films.step import P_TOL, P_TOL32

    return [(float(s._P[P_TOL]), float(s._P[P_TOL32])) for s in films.solvers]


@pytest.mark.slow
def test_a_loose_predictor_evaluation_never_ends_newton() -> None:
    """``newton_iterate`` with ``first_tol``: the first evaluation (at the predictor, when it
    solves the films) stops the films at that looser tolerance — fewer sweeps than the films'
    own from the same start — cannot end the iteration however small its update, and every
    film's tolerance (and float32 stage) is as before afterwards; a first_tol that loosens
    nothing (the films' own is looser) changes nothing."""
    from worker.engine.full.newton_loop import STATUS_CONVERGED, newton_iterate

    itg, y_n, ring, start = _kicked_step()
    films, dt = itg.films, itg.dt
    itg._freeze_bore(y_n)
    itg._factor(dt, y_n, ring, dt, dt)
    assert itg.lu is not None
    y0 = y_n + dt * itg.rhs(0.0, y_n, 0.0, ring, dt)[0]  # an explicit-Euler predictor
    before = _tolerances(films)
    runs = {}
    for first_tol in (0.0, 1e-4, 1e-9):  # 1e-9: tighter than the films' own, nothing loosened
        films.restore_states(start)
        w = {k: v.copy() for k, v in itg._work.items()}
        args = itg._rhs_args(dt, y0.copy(), 0.0, ring, dt)
        # a huge scale and no damping: the first update "converges" unless the loose rule holds it
        status, it, _, _, _, sweeps = newton_iterate(
            args, False, y_n, dt, itg.lu[0], itg.lu[1], itg.lu[2], np.full(y_n.size, 1e30),
            films.E_all, itg.c_all, 1e9, first_tol, 1, transient.STALL_ACCEPT,
            False, 1.0, 0.0, w["delta"], w["y"], w["out"], w["Q"], w["trace"])
        runs[first_tol] = (status, it, sweeps)
        assert _tolerances(films) == before
    assert runs[0.0][0] == STATUS_CONVERGED and runs[0.0][1] == 1
    assert runs[1e-4][0] != STATUS_CONVERGED and runs[1e-4][1] == 1
    assert runs[1e-4][2] < runs[0.0][2], runs
    assert runs[1e-9] == runs[0.0], runs


@pytest.mark.slow
def test_newton_from_a_loose_predictor_evaluation_solves_the_step_equation(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Modified Newton whose first evaluation solves the films at ``PREDICTOR_FILM_TOL``
    (1e-2 here, far looser than the default) against the equation it solves: reference as in
    the first test — an independent dense Newton update at the returned y, from a fresh
    Jacobian — within 2 in the solver's scaled norm, and within 2 of the same step taken with
    every evaluation at the films' own tolerance."""
    itg, y_n, ring, start = _kicked_step()
    films, dt, tol = itg.films, itg.dt, itg.tol
    itg._freeze_bore(y_n)
    itg._factor(dt, y_n, ring, dt, dt)  # so that the first evaluation solves the films
    lu = itg.lu
    y0 = y_n + dt * itg.rhs(0.0, y_n, 0.0, ring, dt)[0]  # an explicit-Euler predictor
    answers = {}
    for first_tol in (0.0, 1e-2):
        monkeypatch.setattr(transient, "PREDICTOR_FILM_TOL", first_tol)
        films.restore_states(start)
        itg.lu, itg.age, itg.eta = lu, 0, 1.0
        answers[first_tol] = itg._newton(dt, y_n, y0.copy(), dt, 0.0, ring, dt)[0]
    scale = tol * itg.typ
    apart = float(np.max(np.abs(answers[0.0] - answers[1e-2]) / scale))
    assert apart <= 2.0, apart
    y = answers[1e-2]
    films.restore_states(start)
    J = itg.jacobian(dt, y, ring, dt)
    f = itg.rhs(dt, y, 0.0, ring, dt)[0]
    delta = np.linalg.solve(np.eye(J.shape[0]) - dt * J, y - y_n - dt * f)
    residual = float(np.max(np.abs(delta) / scale))
    assert residual <= 2.0, residual
