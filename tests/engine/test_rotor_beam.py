"""Timoshenko rotor elements against closed-form beam frequencies."""

from __future__ import annotations

import numpy as np
import pytest

from worker.engine.linear import SystemAtSpeed, damped_modes
from worker.engine.rotor.elements import section_properties, shear_coefficient
from worker.engine.rotor.model import LinearSupport, Material, RotorModel, ShaftElement

E, NU, RHO = 210e9, 0.3, 7850.0
MAT = Material(E=E, G=E / (2 * (1 + NU)), density=RHO)


def _beam(L: float, d: float, n: int, pinned: bool, shear: bool = True) -> RotorModel:
    els = tuple(ShaftElement(L / n, d) for _ in range(n))
    sups: tuple[LinearSupport, ...] = ()
    if pinned:
        _, inertia = section_properties(d, 0.0)
        k = 1e9 * E * inertia / L**3
        sups = (LinearSupport(0, kxx=k, kyy=k), LinearSupport(n, kxx=k, kyy=k))
    return RotorModel(els, MAT, supports=sups, shear=shear)


def _planar_freqs(model: RotorModel, count: int) -> np.ndarray:
    """At rest each bending mode is a degenerate x/y pair: take every other frequency."""
    modes = damped_modes(*SystemAtSpeed(model)(0.0), n_modes=2 * count)
    return np.array([m.frequency_Hz for m in modes])[::2]


def _eb_scale(L: float, d: float) -> float:
    area, inertia = section_properties(d, 0.0)
    return np.sqrt(E * inertia / (RHO * area * L**4)) / (2 * np.pi)


def test_free_free_euler_bernoulli_limit() -> None:
    """Free-free slender beam -> Euler-Bernoulli roots beta L = 4.7300, 7.8532, 10.9956
    (Blevins, *Formulas for Natural Frequency and Mode Shape*, 1979, table 8-1)."""
    L, d = 0.5, 0.005  # L/d = 100: shear and rotary inertia effects << 0.1 %
    f = _planar_freqs(_beam(L, d, 30, pinned=False), 3)
    ref = np.array([4.730040745, 7.853204624, 10.99560784]) ** 2 * _eb_scale(L, d)
    np.testing.assert_allclose(f, ref, rtol=5e-3)


def test_pinned_pinned_euler_bernoulli_limit() -> None:
    """Pinned-pinned slender beam: f_n = (n pi)^2 sqrt(EI / rho A L^4) / 2 pi
    (Blevins 1979, table 8-1)."""
    L, d = 0.5, 0.005
    f = _planar_freqs(_beam(L, d, 30, pinned=True), 3)
    ref = (np.arange(1, 4) * np.pi) ** 2 * _eb_scale(L, d)
    np.testing.assert_allclose(f, ref, rtol=5e-3)


def _timoshenko_pinned(L: float, d: float, n: int) -> float:
    """Root of the Timoshenko hinged-hinged frequency equation for w = W sin(k z),
    psi = Psi cos(k z), k = n pi / L (Timoshenko 1921; Han, Benaroya & Wei, J. Sound Vib. 225
    (1999) 935, eq. 66): det [[rho A w^2 - kGA k^2, kGA k], [kGA k, rho I w^2 - EI k^2 - kGA]] = 0,
    lower root in w^2."""
    area, inertia = section_properties(d, 0.0)
    kga = shear_coefficient(d, 0.0, NU) * MAT.G * area
    k = n * np.pi / L
    a = RHO * area * RHO * inertia
    b = -(RHO * area * (E * inertia * k**2 + kga) + RHO * inertia * kga * k**2)
    c = kga * k**2 * (E * inertia * k**2 + kga) - (kga * k) ** 2
    return float(np.sqrt(np.min(np.roots([a, b, c]).real)) / (2 * np.pi))


def test_timoshenko_short_thick_pinned() -> None:
    """Short thick beam (L/d = 4): shear lowers mode 1 by ~7 % and mode 3 by ~30 % vs
    Euler-Bernoulli; the element must follow the Timoshenko frequency equation within 0.5 %."""
    L, d = 0.2, 0.05
    f = _planar_freqs(_beam(L, d, 40, pinned=True), 3)
    ref = np.array([_timoshenko_pinned(L, d, n) for n in (1, 2, 3)])
    eb = (np.arange(1, 4) * np.pi) ** 2 * _eb_scale(L, d)
    assert np.all(ref < 0.95 * eb)  # the test case is really shear-dominated
    np.testing.assert_allclose(f, ref, rtol=5e-3)


@pytest.mark.parametrize(("L", "d", "min_rate"), [(0.5, 0.005, 3.0), (0.2, 0.05, 1.9)])
def test_convergence_with_element_count(L: float, d: float, min_rate: float) -> None:
    """Mode-3 error vs the Timoshenko frequency equation falls monotonically with element count:
    about h^4 for a slender beam (cubic Hermite limit, Strang & Fix 1973: O(h^{2(p+1-m)}),
    p = 3, m = 2) and about h^2 for a shear-dominated beam (the interdependent interpolation
    has a constant shear strain per element)."""
    ref = _timoshenko_pinned(L, d, 3)
    ns = np.array([4, 8, 16])
    err = np.array([abs(_planar_freqs(_beam(L, d, n, pinned=True), 3)[2] / ref - 1) for n in ns])
    rates = np.log(err[:-1] / err[1:]) / np.log(2.0)
    assert np.all(np.diff(err) < 0)
    assert np.all(rates > min_rate), rates


@pytest.mark.parametrize("nu", [0.0, 0.3])
def test_shear_coefficient_solid_limit(nu: float) -> None:
    """Hutchinson (2001) solid circle: kappa = 6 (1+nu)^2 / (7 + 12 nu + 4 nu^2); the hollow
    formula must tend to it as the bore vanishes, and give 0.5-ish for thin tubes."""
    solid = 6 * (1 + nu) ** 2 / (7 + 12 * nu + 4 * nu**2)
    assert shear_coefficient(1.0, 1e-6, nu) == pytest.approx(solid, rel=1e-9)
    assert 0.45 < shear_coefficient(1.0, 0.99, nu) < 0.6


def test_hollow_pinned_euler_bernoulli() -> None:
    """Hollow slender shaft, pinned-pinned: f_n = (n pi)^2 sqrt(EI / rho A L^4) / 2 pi with the
    annulus I = pi (D^4 - d^4) / 64, A = pi (D^2 - d^2) / 4 (Blevins 1979, table 8-1)."""
    L, do, di, n = 1.0, 0.01, 0.007, 30  # L / r_g = 330: shear + rotary inertia < 0.3 %
    els = tuple(ShaftElement(L / n, do, di) for _ in range(n))
    inertia = np.pi * (do**4 - di**4) / 64
    area = np.pi * (do**2 - di**2) / 4
    k = 1e9 * E * inertia / L**3
    model = RotorModel(
        els, MAT, supports=(LinearSupport(0, kxx=k, kyy=k), LinearSupport(n, kxx=k, kyy=k))
    )
    f = _planar_freqs(model, 3)
    ref = (np.arange(1, 4) * np.pi) ** 2 * np.sqrt(E * inertia / (RHO * area * L**4)) / (2 * np.pi)
    np.testing.assert_allclose(f, ref, rtol=5e-3)


def test_stepped_cantilever_static_deflection() -> None:
    """Stepped hollow cantilever, tip load P: by unit-load integration (Roark)
    delta = P/E [((L^3 - (L-a)^3)/3)/I1 + ((L-a)^3/3)/I2] + P [a/(k1 G A1) + (L-a)/(k2 G A2)]
    (bending + Timoshenko shear); the interdependent-interpolation element is exact in statics."""
    from worker.engine.rotor.assembly import assemble

    a, L = 0.03, 0.08
    s1, s2 = (0.012, 0.004), (0.008, 0.0)
    els = (
        ShaftElement(a / 2, *s1),
        ShaftElement(a / 2, *s1),
        ShaftElement((L - a) / 3, *s2),
        ShaftElement((L - a) / 3, *s2),
        ShaftElement((L - a) / 3, *s2),
    )
    model = RotorModel(els, MAT)
    K = assemble(model).K[4:, 4:]  # clamp node 0
    P = 100.0
    f = np.zeros(K.shape[0])
    f[-4] = P  # ux at the tip
    tip = np.linalg.solve(K, f)[-4]
    A1, I1 = section_properties(*s1)
    A2, I2 = section_properties(*s2)
    k1 = shear_coefficient(*s1, NU)
    k2 = shear_coefficient(*s2, NU)
    ref = P / E * ((L**3 - (L - a) ** 3) / 3 / I1 + (L - a) ** 3 / 3 / I2) + P * (
        a / (k1 * MAT.G * A1) + (L - a) / (k2 * MAT.G * A2)
    )
    assert tip == pytest.approx(ref, rel=1e-9)
