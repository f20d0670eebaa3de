"""Accuracy control of the full transient (``analysis.full.step_error_tol``).

Reference: time-step convergence. A step whose local error estimate exceeds the tolerance is
redone as two half steps (variable-step BDF2); with a tolerance below every estimate each step
is split, so the run is a second-order solution on the half step and must agree with the
uniform half-step run far better than the unsplit run does (BDF2's error falls 4× per halving;
the bound below asks for 2×: the turbine end gains 2.3× at 30 krpm, the compressor end 10×).
"""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from backend.spec.errors import describe_errors
from tests.engine.test_full_linear import design
from worker.engine.runup import run_runup


def _point(spr: int, tol: float | None):  # noqa: ANN202 - SpeedPointResult
    return run_runup(design(0.1, spr=spr, settle=0.006, record=0.004,
                            step_error_tol=tol)).points[0]


def test_split_steps_converge_to_the_half_step_solution() -> None:
    coarse, fine, split = _point(32, None), _point(64, None), _point(32, 1e-12)
    assert coarse.stats["n_split_steps"] == 0
    assert split.stats["n_split_steps"] >= 0.95 * split.stats["n_steps"]
    for loc in ("compressor", "turbine"):
        ref = fine.rotor_velocity_1x_mm_s[loc]
        err_coarse = abs(coarse.rotor_velocity_1x_mm_s[loc] - ref)
        err_split = abs(split.rotor_velocity_1x_mm_s[loc] - ref)
        assert err_coarse > 1e-3 * ref  # the step matters here (else the test checks nothing)
        assert err_split < err_coarse / 2.0


def test_a_loose_tolerance_splits_nothing() -> None:
    p = _point(32, 1.0)
    assert p.stats["n_split_steps"] == 0


def test_step_error_tol_is_validated_at_the_field() -> None:
    with pytest.raises(ValidationError) as ei:
        design(0.1, step_error_tol=0.0)
    err = describe_errors(ei.value)[0]
    assert err["field"] == "analysis.full.step_error_tol"


def test_film_tol_reaches_the_four_films_and_is_validated() -> None:
    from worker.engine.films.step import P_TOL
    from worker.engine.full.films import FilmSet
    from worker.engine.full.model import FullModel

    films = FilmSet(FullModel.build(design(0.1, film_tol=1e-6)))
    assert [s.kernel_args()[0][P_TOL] for s in films.solvers] == [1e-6] * 4
    with pytest.raises(ValidationError) as ei:
        design(0.1, film_tol=1e-2)
    assert describe_errors(ei.value)[0]["field"] == "analysis.full.film_tol"


@pytest.mark.parametrize("failing", [1, 2])
def test_a_split_whose_half_step_fails_keeps_the_full_step(failing: int) -> None:
    """``Integrator._split`` falls back to the full step when its first or its second half
    step's Newton fails (the second after the films accepted the first). Reference: the same
    step taken without accuracy control — the fallback must return it and leave the films as
    that step left them, bitwise, and count no split."""
    import numpy as np

    from worker.engine.full.films import FilmSet
    from worker.engine.full.model import FullModel
    from worker.engine.full.runup import static_equilibrium
    from worker.engine.full.transient import Integrator, TransientFailure

    m = FullModel.build(design(0.1, housing="builtin"))  # (coarse mesh)
    rpm, dt = 30000.0, 2e-5
    films = FilmSet(m)
    st = static_equilibrium(m, films, rpm)
    itg = Integrator(m, films, rpm, dt, 1e-4)
    om = rpm * np.pi / 30.0
    hist = [st.y.copy()]
    for k in range(2):  # a history of three levels (the split needs it)
        y, _, _ = itg.step(k * dt, hist, om * (k + 1) * dt, st.ring_angle)
        hist = [y, *hist[:2]]
    t, phi = 2 * dt, om * 3 * dt
    start = films.save_states()
    newton = (itg.lu, itg.gamma_lu, itg.age, itg.eta)

    y_ref, out_ref, _ = itg.step(t, hist, phi, st.ring_angle)
    films_ref = films.save_states()

    films.restore_states(start)
    itg.lu, itg.gamma_lu, itg.age, itg.eta = newton
    itg.lte_tol = 1e-12  # every step above it is split
    full_newton = itg._newton
    half_steps = []

    def failing_half_steps(t1, psi, y0, gh, phi1, ring_angle, h):
        if h < dt:
            half_steps.append(h)
            if len(half_steps) == failing:
                raise TransientFailure("half step fails (test)", t1, y0)
        return full_newton(t1, psi, y0, gh, phi1, ring_angle, h)

    itg._newton = failing_half_steps  # type: ignore[method-assign]
    n_split = itg.stats.n_split
    y, out, _ = itg.step(t, hist, phi, st.ring_angle)
    assert half_steps == [0.5 * dt] * failing  # the split was tried and that half step failed
    assert itg.stats.n_split == n_split
    assert np.array_equal(y, y_ref) and np.array_equal(out, out_ref)
    for a, b in zip(films.save_states(), films_ref, strict=True):
        for xa, xb in zip(a, b, strict=True):
            assert np.array_equal(np.asarray(xa), np.asarray(xb))
