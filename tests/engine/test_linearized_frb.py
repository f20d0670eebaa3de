"""Rotor + floating rings on films linearized at equilibrium: the oil-whirl modes sit where the
floating-ring kinematics put them (analytic.md: the inner film's tangential force vanishes at a
whirl of ½(Ω_J + Ω_R), the outer film's at ½Ω_R) and are unstable or barely damped, the known
linear result for floating ring bearings (Tanaka & Hori 1972; San Andrés & Kerth 2004)."""

from __future__ import annotations

import json
from pathlib import Path

from backend.spec.design import Design
from worker.engine.full.linearized import film_supported_modes

ROOT = Path(__file__).resolve().parents[2]


def _demo() -> Design:
    d = json.loads((ROOT / "examples" / "demo_turbocharger.json").read_text())
    g = {"n_theta": 32, "n_z": 8}
    d["analysis"]["full"] = {"inner_grid": g, "outer_grid": g}
    return Design.model_validate(d)


def test_whirl_modes_at_the_kinematic_whirl_ratios() -> None:
    rpm = 30000.0
    f_rot = rpm / 60.0
    design = _demo()
    b = design.bearings[0]
    mu_i = design.oil.viscosity_mPas(b.inner_film_temperature_C)
    mu_o = design.oil.viscosity_mPas(b.outer_film_temperature_C)
    # Petroff torque balance (analytic.md); the eccentric rings run a few per cent slower
    rsr = 1.0 / (1.0 + (mu_o / mu_i) * (b.ring_outer_radius_mm / b.journal_radius_mm) ** 3
                 * (b.outer_length_mm / b.inner_length_mm)
                 * (b.inner_clearance_um / b.outer_clearance_um))
    modes = film_supported_modes(design, [rpm], n_modes=10)[0]
    fwd = [m for m in modes if m["whirl"] == "forward"]
    outer = 0.5 * rsr * f_rot
    inner = 0.5 * (1.0 + rsr) * f_rot
    near_outer = [m for m in fwd if abs(m["frequency_Hz"] - outer) < 0.25 * outer]
    near_inner = [m for m in fwd if abs(m["frequency_Hz"] - inner) < 0.25 * inner]
    assert near_outer and near_inner, modes
    assert min(m["log_dec"] for m in near_outer) < 0.3
    assert min(m["log_dec"] for m in near_inner) < 0.3
