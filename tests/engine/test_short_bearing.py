"""Short-bearing film kernel vs closed forms (shared/reference/analytic.md) and quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from worker.engine.films.short_bearing import half_circle_rule, short_bearing_film

R, L, C, MU = 4e-3, 5e-3, 15e-6, 5e-3  # m, m, m, Pa s
OM = 1.0e4  # rad/s
RULE = half_circle_rule(32)
EPS = [0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95]


def _film(ex, ey, dex=0.0, dey=0.0, om_in=OM, om_out=0.0, refine=True):
    return short_bearing_film(ex, ey, dex, dey, om_in, om_out, R, L, C, MU, *RULE, refine)


def _ocvirk(eps):
    """W_r, W_t, φ, S(L/D)² of analytic.md (Ocvirk, half-Sommerfeld), journal at ω, sleeve still."""
    U = OM * R
    Wr = MU * U * L**3 * eps**2 / (C**2 * (1 - eps**2) ** 2)
    Wt = math.pi * MU * U * L**3 * eps / (4 * C**2 * (1 - eps**2) ** 1.5)
    phi = math.atan(math.pi * math.sqrt(1 - eps**2) / (4 * eps))
    SLD2 = (1 - eps**2) ** 2 / (math.pi * eps * math.sqrt(math.pi**2 * (1 - eps**2) + 16 * eps**2))
    return Wr, Wt, phi, SLD2


@pytest.mark.parametrize("eps", EPS)
@pytest.mark.parametrize("alpha", [0.0, 2.1])
def test_static_forces_match_ocvirk(eps, alpha):
    """Reference: Ocvirk W_r, W_t, tan φ, S (L/D)² closed forms (analytic.md)."""
    ex, ey = eps * C * math.cos(alpha), eps * C * math.sin(alpha)
    Fx, Fy, _, _, _, e_out = _film(ex, ey)
    er = np.array([math.cos(alpha), math.sin(alpha)])
    et = np.array([-math.sin(alpha), math.cos(alpha)])  # rotation direction
    F = np.array([Fx, Fy])
    Wr_ref, Wt_ref, phi_ref, SLD2_ref = _ocvirk(eps)
    Wr, Wt = -F @ er, F @ et  # radial component points to the bearing centre
    assert e_out == pytest.approx(eps, rel=1e-12)
    assert Wr == pytest.approx(Wr_ref, rel=1e-9)
    assert Wt == pytest.approx(Wt_ref, rel=1e-9)
    assert math.atan2(Wt, Wr) == pytest.approx(phi_ref, rel=1e-9)
    W = math.hypot(Wr, Wt)
    S = (R / C) ** 2 * MU * (OM / (2 * math.pi)) / (W / (L * 2 * R))
    s_ld2 = S * (L / (2 * R)) ** 2
    assert s_ld2 == pytest.approx(SLD2_ref, rel=1e-9)


@pytest.mark.parametrize("eps", [0.1, 0.5, 0.9])
def test_peak_pressure_matches_ocvirk_profile(eps):
    """Reference: max over θ of the Ocvirk p(θ, 0) = 3μU/(Rc²)·(L²/4)·ε sinθ/(1+ε cosθ)³."""
    th = np.linspace(0.0, math.pi, 400001)
    p_ref = (3 * MU * OM * R / (R * C**2) * L**2 / 4 * eps * np.sin(th)
             / (1 + eps * np.cos(th)) ** 3).max()
    assert _film(eps * C, 0.0)[4] == pytest.approx(p_ref, rel=1e-6)


def test_pure_squeeze_at_centre():
    """Reference: short-bearing squeeze at ε = 0, half film: F = −π μ R L³ v / (2 c³).

    Derivation: p = 6μ v cosθ (L²/4 − z²)/c³ for cosθ > 0, F_x = −R·(L³/6)·(6μv/c³)·∫cos²θ dθ
    over (−π/2, π/2) = −π μ R L³ v / (2c³).
    """
    v = 0.01
    Fx, Fy, *_ = _film(0.0, 0.0, dex=v, om_in=0.0)
    assert Fx == pytest.approx(-math.pi * MU * R * L**3 * v / (2 * C**3), rel=1e-12)
    assert abs(Fy) < 1e-9 * abs(Fx)


def _quadrature_force(ex, ey, dex, dey, om_in, om_out):
    """Independent reference: brute-force θ-z quadrature of p⁺ from the Reynolds short form."""
    th = np.linspace(0.0, 2 * math.pi, 200001)[:-1]
    z = np.linspace(-L / 2, L / 2, 201)
    h = C - ex * np.cos(th) - ey * np.sin(th)
    dh_dth = ex * np.sin(th) - ey * np.cos(th)
    dh_dt = -(dex * np.cos(th) + dey * np.sin(th))
    G = 0.5 * (om_in + om_out) * dh_dth + dh_dt
    p = np.maximum(-6 * MU * G[:, None] / h[:, None] ** 3 * (L**2 / 4 - z[None, :] ** 2), 0.0)
    pz = np.trapezoid(p, z, axis=1)  # exact for a parabola up to O(dz²) → tiny
    dth = th[1] - th[0]
    Fx = -R * np.sum(pz * np.cos(th)) * dth
    Fy = -R * np.sum(pz * np.sin(th)) * dth
    Tp = R * np.sum(pz * dh_dth) * dth
    return Fx, Fy, Tp


@pytest.mark.parametrize("state", [
    (0.3, -0.2, 0.05, 0.02, 8000.0, 2500.0),
    (-0.5, 0.4, -0.08, 0.03, 5000.0, 0.0),
    (0.1, 0.7, 0.0, -0.1, 3000.0, -1000.0),
])
def test_combined_rotation_and_squeeze_vs_quadrature(state):
    """Reference: direct quadrature of max(p, 0) with p from the Reynolds short-bearing form."""
    ex, ey, dex, dey, wi, wo = state
    ex, ey = ex * C, ey * C
    dex, dey = dex * C * OM, dey * C * OM
    Fx, Fy, Ti, To, _, _ = _film(ex, ey, dex, dey, wi, wo)
    rFx, rFy, rTp = _quadrature_force(ex, ey, dex, dey, wi, wo)
    scale = math.hypot(rFx, rFy)
    assert Fx == pytest.approx(rFx, abs=2e-4 * scale)
    assert Fy == pytest.approx(rFy, abs=2e-4 * scale)
    assert Ti + To == pytest.approx(rTp, rel=1e-3)


@pytest.mark.parametrize("eps", [0.1, 0.5, 0.8])
def test_torque_identities(eps):
    """References (analytic.md): torque difference of one film = e·W_t, and the Raimondi–Boyd
    journal friction (R/c) f = 2π² S / √(1 − ε²) + (ε/2) sin φ; T_c = μΔΩR³L∫dθ/h by quadrature.
    """
    Fx, Fy, Ti, To, _, _ = _film(eps * C, 0.0)
    _, Wt_ref, phi, _ = _ocvirk(eps)
    # T_in + T_out = −(e × F_in) and |·| = e W_t
    assert Ti + To == pytest.approx(-(eps * C * Fy - 0.0 * Fx), rel=1e-12)
    assert abs(Ti + To) == pytest.approx(eps * C * Wt_ref, rel=1e-9)
    W = math.hypot(Fx, Fy)
    S = (R / C) ** 2 * MU * (OM / (2 * math.pi)) / (W / (L * 2 * R))
    f = abs(Ti) / (W * R)
    assert (R / C) * f == pytest.approx(
        2 * math.pi**2 * S / math.sqrt(1 - eps**2) + 0.5 * eps * math.sin(phi), rel=1e-9)
    assert Ti < 0  # the film brakes the journal
    th = np.linspace(0, 2 * math.pi, 100001)[:-1]
    Tc_ref = MU * OM * R**3 * L * np.sum(1.0 / (C * (1 - eps * np.cos(th)))) * (th[1] - th[0])
    assert (To - Ti) / 2 == pytest.approx(Tc_ref, rel=1e-9)


def test_contact_is_reported_and_finite():
    """ε ≥ 1 is flagged through the returned ε; forces stay finite (clipped geometry)."""
    out = _film(1.2 * C, 0.0)
    assert out[5] == pytest.approx(1.2)
    assert all(np.isfinite(out))


@pytest.mark.parametrize("whirl", [0.0, 0.25, 0.5, 0.8])
def test_floating_ring_kinematics_pressure_speed(whirl):
    """Reference (analytic.md, floating ring kinematics): with the journal centre whirling at γ̇
    the pressure-generating speed is Ω_J + Ω_R − 2γ̇; the force vanishes at γ̇ = (Ω_J + Ω_R)/2."""
    om_j, om_r = OM, 0.3 * OM
    gd = whirl * (om_j + om_r)
    ex, ey = 0.4 * C * math.cos(0.7), 0.4 * C * math.sin(0.7)
    dex, dey = -gd * ey, gd * ex  # circular whirl ė = γ̇ ẑ × e
    Fx, Fy, *_ = _film(ex, ey, dex, dey, om_j, om_r)
    sign = 1.0 if (om_j + om_r - 2 * gd) >= 0 else -1.0
    Fx_s, Fy_s, *_ = _film(ex, ey, 0.0, 0.0, abs(om_j + om_r - 2 * gd), 0.0)
    if whirl == 0.5:
        assert math.hypot(Fx, Fy) < 1e-12
    else:
        # reversed pressure speed mirrors the film: same magnitude, mirrored tangential part
        f_mag, f_ref = math.hypot(Fx, Fy), math.hypot(Fx_s, Fy_s)
        assert f_mag == pytest.approx(f_ref, rel=1e-10)
        if sign > 0:
            assert (Fx, Fy) == pytest.approx((Fx_s, Fy_s), rel=1e-10)
