"""Linear rotor analyses against closed forms: Jeffcott critical speed, gyroscopic splitting."""

from __future__ import annotations

import numpy as np
import pytest

from worker.engine.linear import (
    RPM,
    SystemAtSpeed,
    campbell,
    damped_modes,
    undamped_synchronous_critical_speeds,
)
from worker.engine.rotor.elements import section_properties
from worker.engine.rotor.model import Disk, LinearSupport, Material, RotorModel, ShaftElement

E = 200e9
MAT_LIGHT = Material(E=E, G=E / 2.6, density=1e-3)  # practically massless shaft


def _jeffcott(k_sup: float, c_sup: float = 0.0) -> tuple[RotorModel, float, float]:
    L, d, m = 0.4, 0.012, 2.0
    els = tuple(ShaftElement(L / 4, d) for _ in range(4))
    sups = tuple(LinearSupport(n, kxx=k_sup, kyy=k_sup, cxx=c_sup, cyy=c_sup) for n in (0, 4))
    model = RotorModel(els, MAT_LIGHT, disks=(Disk(2, m, 0.0, 0.0),), supports=sups, shear=False)
    _, inertia = section_properties(d, 0.0)
    k_shaft = 48 * E * inertia / L**3  # midspan load on a simply supported beam (Roark)
    k = 1.0 / (1.0 / k_shaft + 1.0 / (2 * k_sup))  # shaft in series with the two supports
    return model, k, m


def test_jeffcott_critical_speed() -> None:
    """Jeffcott (1919): a massless shaft with a central disk whirls critically at sqrt(k/m),
    k = 48 EI / L^3 in series with the supports (Friswell et al. 2010, section 3.2)."""
    model, k, m = _jeffcott(k_sup=5e5)
    ref_rpm = np.sqrt(k / m) / RPM
    ncs = undamped_synchronous_critical_speeds(model, n=1)
    assert ncs[0] == pytest.approx(ref_rpm, rel=1e-4)
    res = campbell(model, np.linspace(0.0, 2 * ref_rpm, 9), n_modes=4)
    fwd = [c for c in res.critical_speeds if c.whirl == "forward"]
    assert fwd[0].speed_rpm == pytest.approx(ref_rpm, rel=1e-4)


def test_jeffcott_damped_log_dec() -> None:
    """Jeffcott rotor on damped flexible supports (Friswell et al. 2010, section 3.5): disk x,
    massless support points s, k_sh (x - s) = 2 k s + 2 c s'. Eliminating s gives the cubic
    (m l^2 + k_sh)(k_sh + 2k + 2c l) - k_sh^2 = 0; its complex root l = -s + i w gives the
    damped frequency w / 2 pi and log dec 2 pi s / w."""
    k_sup, c_sup = 1e4, 5.0
    model, k, m = _jeffcott(k_sup=k_sup, c_sup=c_sup)
    k_sh = 1.0 / (1.0 / k - 1.0 / (2 * k_sup))
    poly = np.polynomial.polynomial.polymul([k_sh, 0.0, m], [k_sh + 2 * k_sup, 2 * c_sup])
    poly[0] -= k_sh**2
    lam = np.polynomial.polynomial.polyroots(poly)
    lam = lam[np.argmax(lam.imag)]
    mode = damped_modes(*SystemAtSpeed(model)(0.0), n_modes=1)[0]
    assert mode.frequency_Hz == pytest.approx(lam.imag / (2 * np.pi), rel=1e-5)
    assert mode.log_dec == pytest.approx(-2 * np.pi * lam.real / lam.imag, rel=1e-4)


def _overhung(L: float, d: float, m: float, Ip: float, Id: float) -> tuple[RotorModel, np.ndarray]:
    """Cantilever (clamped at node 0 through a very stiff 4x4 support) with a tip disk."""
    _, inertia = section_properties(d, 0.0)
    EI = E * inertia
    clamp = np.diag([3 * EI / L**3, 3 * EI / L**3, EI / L, EI / L]) * 1e7

    def coeffs(omega: float) -> tuple[np.ndarray, np.ndarray]:
        return clamp, np.zeros((4, 4))

    model = RotorModel(
        (ShaftElement(L / 2, d), ShaftElement(L / 2, d)),
        MAT_LIGHT,
        disks=(Disk(2, m, Ip, Id),),
        supports=(LinearSupport(0, coefficients=coeffs),),
        shear=False,  # the closed forms are Euler-Bernoulli
    )
    F = np.array([[L**3 / (3 * EI), L**2 / (2 * EI)], [L**2 / (2 * EI), L / EI]])
    return model, np.linalg.inv(F)


@pytest.mark.parametrize("speed_rpm", [0.0, 30_000.0, 100_000.0])
def test_gyroscopic_overhung_disk(speed_rpm: float) -> None:
    """Overhung disk on a massless cantilever (Friswell et al. 2010, section 3.6; Genta,
    *Dynamics of Rotating Systems* 2005, section 4.4): with the tip stiffness K = F^-1,
    F = [[L^3/3EI, L^2/2EI], [L^2/2EI, L/EI]], whirl at omega (forward > 0, backward < 0) solves
    (k11 - m w^2)(k22 - Id w^2 + Ip Omega w) - k12^2 = 0."""
    L, d, m, Ip, Id = 0.15, 0.015, 1.5, 4e-3, 2.2e-3
    model, K = _overhung(L, d, m, Ip, Id)
    Om = speed_rpm * RPM
    k11, k12, k22 = K[0, 0], K[0, 1], K[1, 1]
    poly = np.polynomial.polynomial.polymul([k11, 0, -m], [k22, Ip * Om, -Id])
    poly[0] -= k12**2
    roots = np.polynomial.polynomial.polyroots(poly).real
    fwd = np.sort(roots[roots > 0]) / (2 * np.pi)
    bwd = np.sort(-roots[roots < 0]) / (2 * np.pi)
    modes = damped_modes(*SystemAtSpeed(model)(Om), n_modes=4)
    f_fw = [mo.frequency_Hz for mo in modes if mo.whirl == "forward"]
    f_bw = [mo.frequency_Hz for mo in modes if mo.whirl == "backward"]
    if speed_rpm == 0.0:
        got = np.sort([mo.frequency_Hz for mo in modes])
        np.testing.assert_allclose(got, np.sort(np.concatenate([fwd, bwd])), rtol=1e-4)
        return
    np.testing.assert_allclose(f_fw, fwd, rtol=1e-4)
    np.testing.assert_allclose(f_bw, bwd, rtol=1e-4)
    assert fwd[0] > bwd[0]  # gyroscopic splitting: forward stiffens, backward softens


def test_speed_dependent_support_callable() -> None:
    """A support given as a callable omega -> (K4, C4) is evaluated at each speed: with
    k(Omega) = k0 (1 + Omega / Omega0) the Jeffcott frequency follows sqrt(k_eff(Omega) / m),
    k_eff = shaft in series with both supports (Friswell et al. 2010, section 3.2)."""
    model, _, m = _jeffcott(k_sup=1.0)
    L, d = 0.4, 0.012
    _, inertia = section_properties(d, 0.0)
    k_shaft = 48 * E * inertia / L**3
    k0, om0 = 2e5, 5000.0

    def coeffs(omega: float) -> tuple[np.ndarray, np.ndarray]:
        K = np.zeros((4, 4))
        K[0, 0] = K[1, 1] = k0 * (1 + omega / om0)
        return K, np.zeros((4, 4))

    sups = tuple(LinearSupport(n, coefficients=coeffs) for n in (0, 4))
    model = RotorModel(model.elements, MAT_LIGHT, disks=model.disks, supports=sups, shear=False)
    for om in (0.0, 5000.0):
        k = 1 / (1 / k_shaft + 1 / (2 * k0 * (1 + om / om0)))
        f = damped_modes(*SystemAtSpeed(model)(om), n_modes=1)[0].frequency_Hz
        assert f == pytest.approx(np.sqrt(k / m) / (2 * np.pi), rel=1e-4)
