"""Time accuracy of the transient JFO film content: implicit Euler (first order) and BDF2
(``FilmSolver(time_scheme='bdf2')``, second order).

Reference: a fine-step solution of the same spatially discrete film (BDF2 with 8× the finest
tested step count), and the textbook orders of the two schemes (implicit Euler 1, BDF2 2;
e.g. Hairer & Wanner, Solving ODEs II, §III.1). In a full film the storage term is A ∂h/∂t
for both schemes, so the time error lives in the fluid fraction θ of the cavitated zone: the
error measure is the RMS over the cells of θ at the end time. Both schemes must converge to
the same limit (which also checks the fine reference), Euler at rate ≈ 1, BDF2 at rate ≈ 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

R, C, LEN, MU = 4e-3, 15e-6, 5e-3, 6e-3
OJ = 100e3 * 2 * math.pi / 60
W = 0.45 * OJ  # whirl speed of the prescribed orbit
T_END = 2 * math.pi / W  # one whirl period


def _motion(t: float) -> tuple[float, float, float, float]:
    """Whirling journal with ε = 0.5 + 0.25 sin(Wt): (e_x, e_y, ė_x, ė_y), exact rates."""
    eps = 0.5 + 0.25 * math.sin(W * t)
    deps = 0.25 * W * math.cos(W * t)
    ex, ey = eps * C * math.cos(W * t), eps * C * math.sin(W * t)
    return ex, ey, deps * C * math.cos(W * t) - W * ey, deps * C * math.sin(W * t) + W * ex


def _theta_end(steps: list[float], scheme: str, kernel: str = "fast") -> np.ndarray:
    """θ at T_END after the given steps, from the steady film at t = 0 (accepted)."""
    s = FilmSolver(
        FilmGeometry(R, C, LEN), FilmGrid(32, 8), "jfo",
        Supply(feeds=(Feed(angle=math.pi, pressure=2e5, width=0.2),)),
        tol=1e-12, max_sweeps=200000, time_scheme=scheme, kernel=kernel,
    )  # fmt: skip
    s.solve(*_motion(0.0), OJ, 0.0, MU)
    s.accept()
    t = 0.0
    for dt in steps:
        t += dt
        r = s.solve(*_motion(t), OJ, 0.0, MU, dt=dt)
        assert r.converged
        s.accept()
    assert t == pytest.approx(T_END, rel=1e-12)
    assert 0.1 < r.cavitated_fraction < 0.9
    return s.fluid_fraction.copy()


def _uniform(n: int) -> list[float]:
    return [T_END / n] * n


def _alternating(n: int) -> list[float]:
    """n steps alternating 1.3 h and 0.7 h (n even): exercises the variable-step BDF2."""
    h = T_END / n
    return [h * (1.3 if k % 2 == 0 else 0.7) for k in range(n)]


def _rates(errs: list[float]) -> np.ndarray:
    e = np.array(errs)
    return np.log2(e[:-1] / e[1:])


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


NS = (100, 200, 400)


@pytest.fixture(scope="module")
def ref() -> np.ndarray:
    """The fine uniform-step BDF2 solution both convergence tests compare with."""
    return _theta_end(_uniform(8 * NS[-1]), "bdf2")


def test_bdf2_film_content_is_second_order_euler_first(ref: np.ndarray) -> None:
    e_bdf = [_rms(_theta_end(_uniform(n), "bdf2"), ref) for n in NS]
    e_eul = [_rms(_theta_end(_uniform(n), "euler"), ref) for n in NS]
    r_bdf, r_eul = _rates(e_bdf), _rates(e_eul)
    assert 1.7 < r_bdf[-1] < 2.3, (e_bdf, r_bdf)
    assert np.all(r_bdf > 1.4), (e_bdf, r_bdf)
    assert 0.8 < r_eul[-1] < 1.2, (e_eul, r_eul)
    assert e_bdf[-1] < 0.1 * e_eul[-1]


def test_bdf2_variable_step_is_second_order(ref: np.ndarray) -> None:
    e = [_rms(_theta_end(_alternating(n), "bdf2"), ref) for n in NS]
    r = _rates(e)
    assert 1.7 < r[-1] < 2.3, (e, r)


def test_bdf2_reference_kernel_same_scheme() -> None:
    """The reference kernel runs the same BDF2 discretisation (to the solver tolerance)."""
    a = _theta_end(_alternating(40), "bdf2", "fast")
    b = _theta_end(_alternating(40), "bdf2", "reference")
    assert np.abs(a - b).max() < 1e-8


def test_time_scheme_argument_checked() -> None:
    with pytest.raises(ValueError, match="time_scheme"):
        FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(32, 8), time_scheme="rk4")


def test_bdf2_state_round_trip_and_reset() -> None:
    """get_state/set_state carry the BDF2 history; after reset the first step is Euler."""
    mk = lambda sch: FilmSolver(  # noqa: E731
        FilmGeometry(R, C, LEN), FilmGrid(32, 8), "jfo",
        Supply(feeds=(Feed(angle=math.pi, pressure=2e5, width=0.2),)), time_scheme=sch,
    )  # fmt: skip
    s, e = mk("bdf2"), mk("euler")
    dt = T_END / 50
    for k in range(3):
        s.solve(*_motion(k * dt), OJ, 0.0, MU, dt=dt)
        s.accept()
    st = s.get_state()
    a = s.solve(*_motion(3 * dt), OJ, 0.0, MU, dt=0.5 * dt, copy_fields=True)
    s.solve(*_motion(5 * dt), OJ, 0.0, MU, dt=2 * dt)
    s.accept()
    s.set_state(st)
    b = s.solve(*_motion(3 * dt), OJ, 0.0, MU, dt=0.5 * dt)
    assert a.force == b.force and np.array_equal(a.fluid_fraction, b.fluid_fraction)
    s.reset()
    e.reset()
    ra = s.solve(*_motion(0.0), OJ, 0.0, MU, dt=dt, copy_fields=True)
    rb = e.solve(*_motion(0.0), OJ, 0.0, MU, dt=dt)
    assert ra.force == rb.force and np.array_equal(ra.fluid_fraction, rb.fluid_fraction)
