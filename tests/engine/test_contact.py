"""Greenwood–Tripp asperity contact: exact integrals and their use in the film solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from worker.engine.contact import F2, F52, GreenwoodTripp, gt_integral_exact
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply


def _quad_f(n: float, lam: float) -> float:
    val, _ = quad(lambda s: (s - lam) ** n * math.exp(-(s**2) / 2), lam, np.inf, epsabs=0,
                  epsrel=1e-12, limit=200)  # fmt: skip
    return val / math.sqrt(2 * math.pi)


LAMS = [-2.0, -0.5, 0.0, 0.3, 1.0, 1.7, 2.5, 3.0, 3.6, 3.99]


@pytest.mark.parametrize("lam", LAMS)
def test_gt_integrals_against_quadrature(lam: float) -> None:
    """Reference: definition F_n(λ) = (1/√(2π)) ∫_λ^∞ (s − λ)^n e^{−s²/2} ds
    (Greenwood & Tripp 1970; analytic.md) by scipy.integrate.quad; the table is
    interpolated in log F and must agree to 1e-6."""
    for n, tab in ((2.5, F52), (2.0, F2)):
        ref = _quad_f(n, lam)
        assert float(gt_integral_exact(n, lam)) == pytest.approx(ref, rel=1e-9)
        assert float(tab(lam)) == pytest.approx(ref, rel=1e-6)


def test_gt_values_at_zero_and_not_the_power_law_fit() -> None:
    """Reference: analytic.md: F_{5/2}(0) = 0.616634, F_2(0) = 0.5; the power-law fit
    4.4086e-5 (4 − λ)^6.804 is 35–75 % low for λ = 2.5–3 (so the code must not be it)."""
    assert float(F52(0.0)) == pytest.approx(0.616634, abs=1e-6)
    assert float(F2(0.0)) == pytest.approx(0.5, abs=1e-9)
    for lam in (2.5, 3.0):
        fit = 4.4086e-5 * (4 - lam) ** 6.804
        assert fit < 0.7 * float(F52(lam))


def test_contact_pressure_formula_and_threshold() -> None:
    """Reference: p_c = (16√2/15)π(ηβσ)²√(σ/β)E′F_{5/2}(h/σ), A_c/A = π²(ηβσ)²F_2(h/σ)
    (analytic.md); contact engages only below h/σ = λ_max."""
    gt = GreenwoodTripp(sigma=0.4e-6, beta=20e-6, eta=0.05 / (0.4e-6 * 20e-6), lambda_max=4.0)
    e_star = 1 / (2 * (1 - 0.3**2) / 210e9)
    k = 16 * math.sqrt(2) / 15 * math.pi * 0.05**2 * math.sqrt(0.4 / 20) * e_star
    h = 1.2 * 0.4e-6
    assert float(gt.pressure(h)) == pytest.approx(k * _quad_f(2.5, 1.2), rel=1e-6)
    assert float(gt.area_fraction(h)) == pytest.approx(
        math.pi**2 * 0.05**2 * _quad_f(2.0, 1.2), rel=1e-6
    )
    assert float(gt.pressure(4.0 * 0.4e-6)) == 0.0
    assert float(gt.pressure(4.01 * 0.4e-6)) == 0.0
    assert float(gt.pressure(3.99 * 0.4e-6)) > 0.0


def test_contact_in_film_solver_engages_only_at_small_h() -> None:
    """Reference: Greenwood–Tripp load sharing (analytic.md formulas, integrated here by the
    midpoint rule independently of the solver): the asperity force is added to the film
    force, boundary friction f_b·p_c to the torque, and nothing happens above λ_max."""
    R, C, L, mu = 0.01, 5e-6, 0.01, 0.01
    gt = GreenwoodTripp(sigma=0.3e-6, friction_coefficient=0.12)
    nx, nz = 256, 8
    sup = Supply(feeds=(Feed(angle=math.pi, pressure=2e5),))  # axial groove at h_max
    s = FilmSolver(FilmGeometry(R, C, L), FilmGrid(nx, nz), "jfo", sup, contact=gt, tol=1e-9)
    far = s.solve(0.5 * C, 0, 0, 0, 500.0, 0.0, mu)
    assert far.contact_force_x == 0.0 and far.p_contact_max == 0.0
    eps = 1 - 0.8e-6 / C  # h_min = 0.8 µm ≈ 2.7 σ
    near = s.solve(eps * C, 0, 0, 0, 500.0, 0.0, mu)
    th = s.theta
    h = C - eps * C * np.cos(th)
    pc = gt.pressure(h)
    area = R * (2 * math.pi / nx) * L
    fx_ref = -float(np.sum(pc * np.cos(th))) * area
    assert near.contact_force_x == pytest.approx(fx_ref, rel=1e-6)
    assert near.contact_force_x < 0  # pushes the journal back towards the centre
    assert near.p_contact_max == pytest.approx(float(pc.max()), rel=1e-6)
    s2 = FilmSolver(FilmGeometry(R, C, L), FilmGrid(nx, nz), "jfo", sup, tol=1e-9)
    film = s2.solve(eps * C, 0, 0, 0, 500.0, 0.0, mu)
    assert film.p_max > 1e6  # a real film carries most of the load
    assert near.force_x == pytest.approx(film.force_x + fx_ref, rel=1e-6)
    t_b = -0.12 * float(np.sum(pc)) * area * R  # inner surface faster: friction brakes it
    assert near.torque_inner - film.torque_inner == pytest.approx(t_b, rel=1e-6)
