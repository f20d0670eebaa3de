"""Short- and long-bearing limits of the 2D film solver (closed forms in analytic.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

R, C, MU = 0.01, 1e-5, 0.01
OMEGA = 2 * math.pi * 50.0
U = OMEGA * R


def _orders(err: list[float]) -> np.ndarray:
    e = np.abs(np.asarray(err))
    return np.log2(e[:-1] / e[1:])


@pytest.mark.parametrize("eps", [0.3, 0.7])
def test_short_bearing_converges_to_ocvirk_second_order_in_nz(eps: float) -> None:
    """Reference: Ocvirk short bearing, half-Sommerfeld film (analytic.md):
    W_r = μUL³ε²/(c²(1−ε²)²), W_t = πμUL³ε/(4c²(1−ε²)^{3/2}). With the circumferential
    pressure-flow term off the 2D solver must converge at second order in n_z."""
    L = 0.005
    wr = MU * U * L**3 * eps**2 / (C**2 * (1 - eps**2) ** 2)
    wt = math.pi * MU * U * L**3 * eps / (4 * C**2 * (1 - eps**2) ** 1.5)
    er, et = [], []
    for nz in (4, 8, 16, 32):
        s = FilmSolver(
            FilmGeometry(R, C, L), FilmGrid(720, nz), "half_sommerfeld",
            short_bearing=True, tol=1e-12, max_sweeps=100000, omega=1.8,
        )  # fmt: skip
        r = s.solve(eps * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU)
        assert r.converged
        # e along +x: line of centres +x, direction of rotation at h_min +y
        er.append(-r.force_x / wr - 1.0)
        et.append(r.force_y / wt - 1.0)
    assert np.all(np.abs(_orders(er) - 2.0) < 0.15), er
    assert np.all(np.abs(_orders(et) - 2.0) < 0.15), et
    assert abs(er[-1]) < 3e-3 and abs(et[-1]) < 3e-3
    phi = math.degrees(math.atan2(wt, wr))
    assert phi == pytest.approx(
        math.degrees(math.atan(math.pi * math.sqrt(1 - eps**2) / (4 * eps)))
    )


def _long(model: str, nx: int, eps: float) -> tuple[float, float]:
    s = FilmSolver(
        FilmGeometry(R, C, 0.02), FilmGrid(nx, 1), model, Supply(feeds=(Feed(0.0),)),
        long_bearing=True, tol=1e-13, max_sweeps=1_000_000, omega=1.9,
    )  # fmt: skip
    r = s.solve(-eps * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU)  # h_max on the feed line θ = 0
    assert r.converged
    return r.force_x, -r.force_y  # (W_r, W_t): e along −x, rotation direction at h_min −y


@pytest.mark.parametrize("eps", [0.4, 0.8])
def test_long_bearing_sommerfeld_and_guembel_second_order_in_ntheta(eps: float) -> None:
    """Reference: long bearing (analytic.md). Full film (Sommerfeld):
    W_r = 0, W_t = 12πμUR²Lε/(c²(2+ε²)√(1−ε²)); half-Sommerfeld (Gümbel):
    W_r = 12μUR²Lε²/(c²(2+ε²)(1−ε²)), W_t = half the Sommerfeld W_t. With the axial
    pressure-flow term off the solver must converge at second order in n_θ."""
    L = 0.02
    wts = 12 * math.pi * MU * U * R**2 * L * eps / (C**2 * (2 + eps**2) * math.sqrt(1 - eps**2))
    wrg = 12 * MU * U * R**2 * L * eps**2 / (C**2 * (2 + eps**2) * (1 - eps**2))
    es, egr, egt = [], [], []
    for nx in (32, 64, 128):
        wr, wt = _long("full_film", nx, eps)
        assert abs(wr) < 1e-9 * wts
        es.append(wt / wts - 1.0)
        wr, wt = _long("half_sommerfeld", nx, eps)
        egr.append(wr / wrg - 1.0)
        egt.append(wt / (0.5 * wts) - 1.0)
    for err in (es, egr, egt):
        assert np.all(np.abs(_orders(err) - 2.0) < 0.2), err
        assert abs(err[-1]) < 2e-3
