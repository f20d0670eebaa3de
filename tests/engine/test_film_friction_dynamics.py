"""Friction identities and dynamic coefficients (analytic.md identities, Ocvirk closed forms)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from worker.engine.films.problem import solve_problem
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

R, C, MU = 0.01, 1e-5, 0.01


@pytest.mark.parametrize("ld,eps", [(1.0, 0.3), (0.5, 0.6), (1.0, 0.85)])
def test_friction_identity_raimondi_boyd_convention(ld: float, eps: float) -> None:
    """Reference: analytic.md, identities for any L/D (full-film Couette shear over 360°):
    (R/c) f = 2π² S/√(1 − ε²) + (ε/2) sin φ, and torque difference = e·W_t."""
    o = solve_problem(
        {
            "radius_mm": 10, "clearance_um": 10, "length_mm": 20 * ld,
            "eccentricity_ratio": eps, "inner_rpm": 3000, "viscosity_mPas": 10,
            "cavitation": "reynolds", "grid": {"n_theta": 96, "n_z": 16},
            "solver": {"tol": 1e-10},
        }
    )  # fmt: skip
    s, phi = o["sommerfeld"], math.radians(o["attitude_deg"])
    rhs = 2 * math.pi**2 * s / math.sqrt(1 - eps**2) + 0.5 * eps * math.sin(phi)
    assert o["friction_variable"] == pytest.approx(rhs, rel=1e-3)
    t_journal, t_bearing = -o["friction_torque_inner_Nm"], o["friction_torque_outer_Nm"]
    assert t_journal - t_bearing == pytest.approx(eps * C * o["force_tangential_N"], rel=1e-3)
    # power = journal torque × speed
    assert o["power_loss_W"] == pytest.approx(t_journal * 3000 * math.pi / 30, rel=1e-12)


@pytest.mark.parametrize("model", ["jfo", "reynolds", "half_sommerfeld"])
def test_torque_difference_identity_both_surfaces_turning(model: str) -> None:
    """Reference: analytic.md, 'torque difference between the two surfaces of one film =
    e·W_t', for any cavitation model and shear model, both surfaces turning."""
    s = FilmSolver(
        FilmGeometry(R, C, 0.01), FilmGrid(128, 16), model,
        Supply(feeds=(Feed(angle=1.0, pressure=2e5, width=0.1, axial_length=0.003),)),
        tol=1e-11, max_sweeps=100000,
    )  # fmt: skip
    ex, ey = 0.4 * C, -0.3 * C
    r = s.solve(ex, ey, 0.0, 0.0, 800.0, 300.0, MU)
    e = math.hypot(ex, ey)
    t_hat = (-ey / e, ex / e)  # direction of rotation at h_min
    w_t = r.force_x * t_hat[0] + r.force_y * t_hat[1]
    assert -r.torque_inner - r.torque_outer == pytest.approx(e * w_t, rel=2e-3)


def test_pressure_vanishes_at_inner_film_whirl_speed() -> None:
    """Reference: analytic.md floating-ring kinematics: the pressure-generating speed is
    Ω_J + Ω_R − 2γ̇, so the film force vanishes at γ̇ = (Ω_J + Ω_R)/2."""
    s = FilmSolver(FilmGeometry(R, C, 0.01), FilmGrid(64, 12), "reynolds", tol=1e-12)
    om_j, om_r, e = 1000.0, 400.0, 0.5 * C
    f0 = math.hypot(*s.solve(e, 0, 0, 0, om_j, om_r, MU).force)
    g = 0.5 * (om_j + om_r)
    fw = math.hypot(*s.solve(e, 0, 0, e * g, om_j, om_r, MU).force)
    assert f0 > 0 and fw < 1e-9 * f0


def test_stiffness_damping_short_bearing_vs_ocvirk() -> None:
    """Reference: Ocvirk short bearing (analytic.md): K from the ε-derivatives of
    W_r = Aε²/(1−ε²)², W_t = Bε/(1−ε²)^{3/2} and, by rotational symmetry, W/e; damping
    C_·y = 2F/(e(Ω_in+Ω_out)) from the pressure-generating speed Ω_in + Ω_out − 2γ̇."""
    L, om, eps = 0.005, 2 * math.pi * 50, 0.5
    u = om * R
    a = MU * u * L**3 / C**2
    b = math.pi * a / 4
    wr = a * eps**2 / (1 - eps**2) ** 2
    wt = b * eps / (1 - eps**2) ** 1.5
    dwr = a * 2 * eps * (1 + eps**2) / (1 - eps**2) ** 3
    dwt = b * (1 + 2 * eps**2) / (1 - eps**2) ** 2.5
    e = eps * C
    s = FilmSolver(
        FilmGeometry(R, C, L), FilmGrid(360, 24), "half_sommerfeld", short_bearing=True,
        omega=1.8,
    )  # fmt: skip
    kd = s.stiffness_damping(e, 0.0, om, 0.0, MU)
    # e along +x: F_x = −W_r, F_y = +W_t
    k_ref = np.array([[dwr / C, wt / e], [-dwt / C, wr / e]])
    np.testing.assert_allclose(kd.K, k_ref, rtol=0.01)
    assert kd.C[0, 1] == pytest.approx(2 * (-wr) / (e * om), rel=0.01)
    assert kd.C[1, 1] == pytest.approx(2 * wt / (e * om), rel=0.01)
    assert kd.C[0, 0] > 0 and kd.C[1, 1] > 0


def test_tilt_equals_additive_gap_field_and_restoring_moment() -> None:
    """Reference: the film-thickness definition h = c − (e + a z)·n(θ) + δ(θ, z): a tilt must
    give the same film as the equivalent additive field δ = −a_x z cos θ (to the O(Δθ²) of
    averaging δ to faces); a pure tilt of a
    centred journal gives no net force (antisymmetric in z) and a moment opposing the tilt."""
    nx, nz = 64, 12
    g = FilmGeometry(R, C, 0.01)
    sup = Supply(p_end_lo=1e5, p_end_hi=1e5)  # flooded ends at 1 bar above cavitation
    s1 = FilmSolver(g, FilmGrid(nx, nz), "jfo", sup, tol=1e-11, max_sweeps=100000)
    s2 = FilmSolver(g, FilmGrid(nx, nz), "jfo", sup, tol=1e-11, max_sweeps=100000)
    a = 0.6 * C / 0.005  # edge eccentricity 0.6 c
    r1 = s1.solve(0.0, 0.0, 0.0, 0.0, 1000.0, 0.0, MU, tilt=(a, 0.0))
    delta = -a * s2.z[None, :] * np.cos(s2.theta)[:, None]
    r2 = s2.solve(0.0, 0.0, 0.0, 0.0, 1000.0, 0.0, MU, extra_gap=delta)
    # δ is given at cell centres and averaged to the θ-faces: equal up to O(Δθ²) (~1e-3 here)
    assert r1.moment_x == pytest.approx(r2.moment_x, rel=3e-3)
    assert r1.moment_y == pytest.approx(r2.moment_y, rel=3e-3, abs=3e-3 * abs(r1.moment_x))
    scale = math.hypot(r1.moment_x, r1.moment_y) / 0.005
    assert abs(r1.force_x) < 1e-6 * scale and abs(r1.force_y) < 1e-6 * scale
    assert r1.p_max > 1e6 and r1.cavitated_fraction > 0.1
    assert r1.moment_x < 0.0  # opposes a_x > 0 (the tilt's conjugate, virtual work M·δa)
