"""Foundation (engine-order) excitation of the full model.

Reference: the linear base-excitation response of the same system with the films linearized at
the static equilibrium (``test_full_linear.linearized_matrices``). In coordinates relative to
the mount, [−ω²M + iω C_t + K_t] U = −M r a (every body loaded by −m a), and the absolute
velocity at a rotor end is iω X_rel + a/(iω) — the classic transmissibility of a base-excited
system (e.g. Rao, Mechanical Vibrations, §3.6). At 200 Hz the turbine end is isolated (0.54 of
the mount's velocity) while the compressor end follows it, so both ends test the relative part.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from backend.spec.design import Design
from backend.spec.errors import describe_errors
from tests.engine.test_full_linear import design, linearized_matrices
from worker.engine.full.films import FilmSet
from worker.engine.full.foundation import BaseExcitation
from worker.engine.full.model import FullModel
from worker.engine.full.runup import simulate_speed_point_full, static_equilibrium

RPM = 30000.0
ORDER = 2
F_EX = 200.0  # order 2 of a 6000 rpm engine
ACC = 1.0  # m/s², small: linear range


def _foundation(**kw: object) -> dict:
    return {"engine_speed_map": [{"turbo_rpm": 20000, "engine_rpm": 60 * F_EX / ORDER}],
            "orders": [{"order": ORDER, "acceleration_m_s2": ACC, "direction_deg": 90.0, **kw}]}


def test_engine_orders_follow_the_speed_map_and_integrate_consistently() -> None:
    d = design(0.0).model_dump()
    d["foundation"] = {"engine_speed_map": [{"turbo_rpm": 20000, "engine_rpm": 1000},
                                            {"turbo_rpm": 200000, "engine_rpm": 5500}],
                       "orders": [{"order": 2, "acceleration_m_s2": 3.0}]}
    fnd = Design.model_validate(d).foundation
    assert fnd is not None
    assert fnd.engine_rpm(110000) == pytest.approx(3250.0)  # linear map
    assert fnd.engine_rpm(10000) == 1000.0 and fnd.engine_rpm(300000) == 5500.0  # held ends
    b = BaseExcitation.from_spec(fnd, 110000)
    assert b.frequencies_Hz()[0] == pytest.approx(2 * 3250 / 60)
    # v_b is the time integral of a_b (trapezoidal quadrature over 0.1 s, 20 000 steps)
    t = np.linspace(0.0, 0.1, 20001)
    a = np.array([b.acceleration(x)[1] for x in t])
    v = np.array([b.velocity(x)[1] for x in t])
    v_int = v[0] + np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * (t[1] - t[0]))])
    assert np.max(np.abs(v_int - v)) < 1e-3 * np.max(np.abs(v))


def test_foundation_response_matches_linear_base_excitation() -> None:
    d = design(0.0, settle=0.03, record=0.02, journal_tilt=False).model_dump()
    d["foundation"] = _foundation()
    des = Design.model_validate(d)
    model = FullModel.build(des)
    films = FilmSet(model)
    st = static_equilibrium(model, films, RPM)
    Kt, Ct = linearized_matrices(model, films, st.y, RPM)
    w = 2.0 * math.pi * F_EX
    acc = np.array([0.0, ACC])
    U = np.linalg.solve(-w**2 * np.diag(model.mass) + 1j * w * Ct + Kt, -(acc @ model.weight_xy))
    vb = acc / (1j * w)
    ref = {loc: float(np.max(np.abs(1j * w * (rows @ U[:model.n_r]) + vb))) * 1e3
           for loc, rows in (("compressor", model.end_rows[0]), ("turbine", model.end_rows[1]))}
    assert ref["turbine"] < 0.7 * abs(vb[1]) * 1e3  # the relative motion matters here
    # from the equilibrium itself, so the excitation fades in (as a fanned-out point does)
    res, _ = simulate_speed_point_full(model, RPM, "equilibrium", films)
    k = int(round(F_EX / res.frequencies_Hz[1]))
    got = {"compressor": res.spectrum_compressor_mm_s[k], "turbine": res.spectrum_turbine_mm_s[k]}
    print("foundation transient", got, "linear", ref)
    # the transient runs on the inner-whirl limit cycle (≈ 0.2 mm/s at 325 Hz here), the
    # reference is linearized about the static equilibrium: 5 % where the rotor follows the
    # mount, 8 % at the isolated turbine end, whose response is the relative motion itself
    assert got["compressor"] == pytest.approx(ref["compressor"], rel=0.05)
    assert got["turbine"] == pytest.approx(ref["turbine"], rel=0.08)
    labels = {p["label"] for p in res.peaks if abs(p["frequency_Hz"] - F_EX) < 1.0}
    assert labels == {"engine_order_2"}


def test_foundation_needs_full_fidelity_and_an_increasing_map() -> None:
    d = design(0.0).model_dump()
    d["analysis"]["fidelity"] = "quick"
    d["foundation"] = _foundation()
    with pytest.raises(ValidationError) as e:
        Design.model_validate(d)
    assert describe_errors(e.value)[0]["field"] == "foundation"
    d["analysis"]["fidelity"] = "full"
    d["foundation"]["engine_speed_map"] = [{"turbo_rpm": 50000, "engine_rpm": 2000},
                                           {"turbo_rpm": 40000, "engine_rpm": 3000}]
    with pytest.raises(ValidationError) as e:
        Design.model_validate(d)
    err = describe_errors(e.value)[0]
    assert err["field"] == "foundation.engine_speed_map.1.turbo_rpm" and err["value"] == 40000
    d["foundation"] = _foundation()
    d["foundation"]["orders"][0]["order"] = 40  # 40 × 6000 rpm / 60 = 4 kHz > 3.2 kHz
    d["analysis"]["max_frequency_Hz"] = 3200.0
    with pytest.raises(ValidationError) as e:
        Design.model_validate(d)
    err = describe_errors(e.value)[0]
    assert err["field"] == "foundation.orders.0.order" and "max_frequency_Hz" in err["rule"]


def test_weight_vectors_are_the_consistent_mass_times_a_rigid_translation() -> None:
    """The mount's inertial load −M r a uses ``weight_xy`` = M r: gravity is the same field
    (f_grav = −g w_y exactly), and w·(unit translation) is the rotor + ring mass (the rotor's
    element masses ρAL, the disks, two rings — summed independently here)."""
    des = design(0.0)
    model = FullModel.build(des)
    g = des.analysis.gravity_m_s2
    assert np.allclose(model.f_grav, -g * model.weight_xy[1], rtol=0, atol=1e-12)
    rotor = des.rotor
    shaft = sum(des.rotor.material.density_kg_m3 * math.pi / 4.0
                * ((e.outer_diameter_mm * 1e-3) ** 2 - (e.inner_diameter_mm * 1e-3) ** 2)
                * e.length_mm * 1e-3 for e in rotor.shaft_elements)
    disks = sum(d.mass_kg for d in rotor.disks)
    rings = sum(b.ring_mass_g * 1e-3 for b in des.bearings)
    # a rigid x-translation of the rotor in modal coordinates: the reduced basis holds it
    # exactly (journal translations are interface coordinates), so wᵀ Φ⁺ r = total mass
    r = np.zeros(model.rotor.Phi.shape[0])
    r[0::4] = 1.0
    eta = np.linalg.lstsq(model.rotor.Phi, r, rcond=None)[0]
    assert np.allclose(model.rotor.Phi @ eta, r, atol=1e-9)  # rigid motion is in the basis
    u = np.zeros(model.n_d)
    u[:model.n_r] = eta
    for k in range(2):
        u[model.ring_slice(k).start] = 1.0
    assert float(model.weight_xy[0] @ u) == pytest.approx(shaft + disks + rings, rel=1e-9)


def test_excitation_is_continuous_across_points_and_ramp_segments() -> None:
    """The crank angle carried from one point/segment to the next (``theta0``) makes the mount
    acceleration continuous where the engine speed changes — here a held point at 60 krpm
    followed by a ramp segment 60 → 100 krpm, and a non-integer order (1.5) — while a restart
    from angle 0 would jump. Reference: the analytic a(t) of one continuous crank angle."""
    d = design(0.0).model_dump()
    d["foundation"] = {"engine_speed_map": [{"turbo_rpm": 20000, "engine_rpm": 1000},
                                            {"turbo_rpm": 200000, "engine_rpm": 5000}],
                       "orders": [{"order": 1.5, "acceleration_m_s2": 2.0},
                                  {"order": 2, "acceleration_m_s2": 1.0, "phase_deg": 40.0}]}
    fnd = Design.model_validate(d).foundation
    assert fnd is not None
    held = BaseExcitation.from_spec(fnd, 60000)
    t1 = 0.0173
    ramp = BaseExcitation.from_spec(fnd, 60000, 100000, 0.05, theta0=held.crank_angle(t1))
    assert np.allclose(ramp.acceleration(0.0), held.acceleration(t1), rtol=0, atol=1e-12)
    assert np.allclose(ramp.velocity(0.0), held.velocity(t1), rtol=0, atol=1e-12)
    restarted = BaseExcitation.from_spec(fnd, 60000, 100000, 0.05)
    assert np.max(np.abs(restarted.acceleration(0.0) - held.acceleration(t1))) > 0.1
    # the ramp's crank angle is the integral of the linear engine speed
    w0, w1 = (fnd.engine_rpm(r) * math.pi / 30.0 for r in (60000, 100000))
    assert ramp.crank_angle(0.05) - ramp.crank_angle(0.0) == pytest.approx(0.5 * (w0 + w1) * 0.05)
