"""Quick engine (rigid rotor + floating rings) against independent references."""

from __future__ import annotations

import copy
import json
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from backend.spec.design import Design
from worker.engine.integrate import bdf2_run
from worker.engine.params import from_design
from worker.engine.quick import kernels as K  # noqa: N812
from worker.engine.quick.model import QuickModel, QuickState
from worker.engine.quick.rigid_rotor import rigid_rotor
from worker.engine.quick.runup import simulate_speed_point
from worker.engine.runup import EngineFailure, RunCancelled, run_runup

DEMO = json.loads((Path(__file__).parents[2] / "examples" / "demo_turbocharger.json").read_text())


def _design(speeds, *, unbalance=None, gravity=None, settle=0.01, record=0.01, **an):
    d = copy.deepcopy(DEMO)
    d["operating"] = {"mode": "stepped", "speeds_rpm": list(speeds)}
    d["analysis"].update(settle_time_s=settle, record_time_s=record, **an)
    if gravity is not None:
        d["analysis"]["gravity_m_s2"] = gravity
    if unbalance is not None:
        for disk in d["rotor"]["disks"]:
            if disk.get("unbalance_gmm"):
                disk["unbalance_gmm"] = unbalance
    return Design.model_validate(d)


def test_rigid_rotor_properties_of_a_stepped_cylinder():
    """Reference: hand formulas m = ρπD²ℓ/4, I_p = mD²/8, I_d = m(D²/16 + ℓ²/12) + parallel axis."""
    d = copy.deepcopy(DEMO)
    d["rotor"]["shaft_elements"] = [{"length_mm": 20.0, "outer_diameter_mm": 10.0},
                                    {"length_mm": 40.0, "outer_diameter_mm": 6.0,
                                     "inner_diameter_mm": 2.0}]
    d["rotor"]["disks"] = [{"node": 2, "mass_kg": 0.1, "Ip_kgm2": 1e-5, "Id_kgm2": 6e-6}]
    d["bearings"][0]["node"], d["bearings"][1]["node"] = 0, 1
    inp = from_design(Design.model_validate(d))
    rr = rigid_rotor(inp.shaft, inp.disks)
    rho = 7850.0
    m1 = rho * math.pi * 0.010**2 / 4 * 0.020
    m2 = rho * math.pi * (0.006**2 - 0.002**2) / 4 * 0.040
    m3 = 0.1
    s = np.array([0.010, 0.040, 0.060])
    ms = np.array([m1, m2, m3])
    sg = ms @ s / ms.sum()
    Id = (m1 * (0.010**2 / 16 + 0.020**2 / 12) + m2 * ((0.006**2 + 0.002**2) / 16 + 0.040**2 / 12)
          + 6e-6 + ms @ (s - sg) ** 2)
    Ip = m1 * 0.010**2 / 8 + m2 * (0.006**2 + 0.002**2) / 8 + 1e-5
    assert rr.mass_kg == pytest.approx(ms.sum(), rel=1e-12)
    assert rr.s_g_m == pytest.approx(sg, rel=1e-12)
    assert rr.Id_kgm2 == pytest.approx(Id, rel=1e-12)
    assert rr.Ip_kgm2 == pytest.approx(Ip, rel=1e-12)


def test_gyroscopic_coupling_gives_forward_nutation():
    """Reference: Euler equations of a free symmetric rotor — the tilt velocity ȧ + iḃ rotates
    forward (with the spin) at I_p Ω / I_d (the forward mode is stiffened by the spin)."""
    model = QuickModel.build(from_design(_design([100_000.0], unbalance=0.0, gravity=0.0)))
    p = model.param_vector(100_000.0)
    for k in range(2):  # switch the films off: free rotor
        q = K.P_B0 + K.B_STRIDE * k
        p[q + K.B_MUI] = p[q + K.B_MUO] = 0.0
    y = np.zeros(K.N_STATE)
    y[6] = 1e-3  # ȧ
    dy = np.zeros(K.N_STATE)
    assert K.quick_rhs(0.0, y, dy, p) == 0
    w = complex(dy[6], dy[7]) / complex(y[6], y[7])
    om = 100_000.0 * math.pi / 30
    assert w.real == pytest.approx(0.0, abs=1e-12)
    assert w.imag == pytest.approx(model.rotor.Ip_kgm2 * om / model.rotor.Id_kgm2, rel=1e-12)


def test_ring_spin_up_follows_petroff_time_constant():
    """Reference: concentric Petroff torques give J_R Ω̇_R = k_i (Ω − Ω_R) − k_o Ω_R with
    k = 2πμR³L/c, so Ω_R(t) = Ω_∞ (1 − e^{−t/τ}), τ = J_R/(k_i + k_o), Ω_∞ = RSR·Ω (analytic.md)."""
    speed = 20_000.0
    model = QuickModel.build(from_design(_design([speed], unbalance=0.0, gravity=0.0)))
    om = speed * math.pi / 30
    y0 = np.zeros(K.N_STATE)  # centred, rings at rest
    dt = 2 * math.pi / (om * 64)
    p = model.param_vector(speed)
    atol, typ = model.scales(speed)
    status, _, rec, _ = bdf2_run(K.quick_rhs, K.quick_obs, y0, 0.0, dt, 0, 2000, p, atol, typ,
                                 1e-6, K.N_OBS)
    assert status == 0
    t = (np.arange(2000) + 1) * dt
    for k, b in enumerate(model.inputs.bearings):
        ki = 2 * math.pi * b.mu_i * b.R_i**3 * b.L_i / b.c_i
        ko = 2 * math.pi * b.mu_o * b.R_o**3 * b.L_o / b.c_o
        tau = b.ring_J_kgm2 / (ki + ko)
        om_inf = b.petroff_ring_speed_ratio() * om
        ref = om_inf * (1 - np.exp(-t / tau))
        got = rec[:, K.O_B0 + K.O_STRIDE * k + K.OB_OMR]
        assert np.max(np.abs(got - ref)) < 2e-3 * om_inf


def test_ring_settles_at_petroff_ratio_and_power_at_light_load():
    """Reference: concentric isothermal Petroff torque balance (analytic.md),
    RSR = 1/(1 + (μ_o/μ_i)(R_o/R_i)³(L_o/L_i)(c_i/c_o)), and Petroff power
    P = 2πμ_i R_i³ L_i (Ω − Ω_R)²/c_i + 2πμ_o R_o³ L_o Ω_R²/c_o.
    Light load: 1e-6 g mm unbalance, no gravity; rings start at 0.8 × the Petroff speed and spin
    up for 3 τ (0.15 s). (An unloaded floating ring bearing is unstable — outer-film whirl grows
    at ~80 1/s here — so the window ends while the orbits are still sub-micron.)"""
    speed = 20_000.0
    model = QuickModel.build(from_design(_design([speed], unbalance=1e-6, gravity=0.0,
                                                 settle=0.14, record=0.01)))
    y0 = model.initial_state(speed).y.copy()
    y0[8 + 4] *= 0.8
    y0[13 + 4] *= 0.8
    res, _ = simulate_speed_point(model, speed, QuickState(y0, speed))
    om = speed * math.pi / 30
    for k, b in enumerate(model.inputs.bearings):
        rsr = b.petroff_ring_speed_ratio()
        assert res.ring_speed_ratio[k] == pytest.approx(rsr, rel=0.02)
        om_r = rsr * om
        p_ref = (2 * math.pi * b.mu_i * b.R_i**3 * b.L_i * (om - om_r) ** 2 / b.c_i
                 + 2 * math.pi * b.mu_o * b.R_o**3 * b.L_o * om_r**2 / b.c_o)
        assert res.power_loss_W[k] == pytest.approx(p_ref, rel=0.03)
        assert res.eccentricity_inner_max[k] < 0.1


def _ocvirk_eps(W, R, L, c, mu, om):
    """ε from S(L/D)² = (1 − ε²)²/(π ε √(π²(1 − ε²) + 16ε²)) (analytic.md), N = ω/2π."""
    S = (R / c) ** 2 * mu * (om / (2 * math.pi)) / (W / (L * 2 * R)) * (L / (2 * R)) ** 2
    return brentq(lambda e: (1 - e**2) ** 2 / (math.pi * e * math.sqrt(
        math.pi**2 * (1 - e**2) + 16 * e**2)) - S, 1e-9, 1 - 1e-12)


def test_static_equilibrium_on_floating_rings_matches_ocvirk():
    """Reference: statics + Ocvirk closed form per film (analytic.md). Gravity only (100 m/s²,
    no unbalance), 10 krpm: bearing loads W_k from the CG lever arms; the inner film carries W_k
    at pressure speed Ω_J + Ω_R, the outer film W_k + m_R g at Ω_R (Ω_R from the run)."""
    speed, g = 10_000.0, 100.0
    model = QuickModel.build(from_design(_design([speed], unbalance=0.0, gravity=g,
                                                 settle=0.3, record=0.01)))
    res, _ = simulate_speed_point(model, speed, None)
    rr = model.rotor
    b0, b1 = model.inputs.bearings
    span = b1.s_m - b0.s_m
    w = rr.mass_kg * g
    loads = [w * (b1.s_m - rr.s_g_m) / span, w * (rr.s_g_m - b0.s_m) / span]
    om = speed * math.pi / 30
    for k, b in enumerate((b0, b1)):
        rsr = res.ring_speed_ratio[k]
        e_i = _ocvirk_eps(loads[k], b.R_i, b.L_i, b.c_i, b.mu_i, om * (1 + rsr))
        e_o = _ocvirk_eps(loads[k] + b.ring_mass_kg * g, b.R_o, b.L_o, b.c_o, b.mu_o, om * rsr)
        assert res.eccentricity_inner_mean[k] == pytest.approx(e_i, rel=1e-4)
        assert res.eccentricity_outer_mean[k] == pytest.approx(e_o, rel=1e-4)
        assert res.eccentricity_inner_max[k] - res.eccentricity_inner_mean[k] < 1e-4  # steady


def test_three_point_runup_summary_arrays_and_round_trip():
    """Contract: summary keys/JSON, array shapes, on_point calls, from_arrays round trip."""
    design = _design([40_000.0, 80_000.0, 120_000.0])
    calls = []
    res = run_runup(design, on_point=lambda i, n, r: calls.append((i, n, r.speed_rpm)))
    assert calls == [(0, 3, 40_000.0), (1, 3, 80_000.0), (2, 3, 120_000.0)]
    s = res.summary()
    json.dumps(s)
    assert {"speed_points", "bearings", "fidelity", "wall_time_s", "engine_version"} <= set(s)
    assert s["fidelity"] == "quick" and s["bearings"] == ["compressor side", "turbine side"]
    keys = {"speed_rpm", "ring_speed_ratio", "peak_pressure_inner_MPa", "peak_pressure_outer_MPa",
            "h_min_inner_um", "h_min_outer_um", "power_loss_W", "housing_velocity_1x_mm_s",
            "housing_velocity_subsync_max_mm_s", "rotor_velocity_1x_mm_s", "peaks"}
    for sp in s["speed_points"]:
        assert keys <= set(sp)
        assert sp["housing_velocity_1x_mm_s"] is None
        assert set(sp["rotor_velocity_1x_mm_s"]) == {"compressor", "turbine"}
        assert len(sp["ring_speed_ratio"]) == 2 and all(0 < r < 1 for r in sp["ring_speed_ratio"])
        assert any(pk["label"] == "1X" for pk in sp["peaks"])
        for pk in sp["peaks"]:
            assert set(pk) == {"frequency_Hz", "amplitude_mm_s", "label", "location"}
    a = res.arrays()
    n_f = a["frequencies_Hz"].size
    assert a["frequencies_Hz"][1] == pytest.approx(1 / 0.01)
    assert a["cascade_compressor_mm_s"].shape == (3, n_f) == a["cascade_turbine_mm_s"].shape
    for k in ("ring_speed_ratio", "peak_pressure_inner_MPa", "peak_pressure_outer_MPa",
              "h_min_inner_um", "h_min_outer_um"):
        assert a[k].shape == (3, 2)
    assert a["orbit_compressor_um"].shape[0] == 3 and a["orbit_compressor_um"].shape[2] == 2
    back = type(res).from_arrays(json.loads(json.dumps(s)), a)
    assert back.summary() == s
    np.testing.assert_array_equal(back.arrays()["cascade_turbine_mm_s"], a["cascade_turbine_mm_s"])
    np.testing.assert_array_equal(back.points[1].velocity_turbine_mm_s,
                                  res.points[1].velocity_turbine_mm_s)


def test_cancel_between_points_keeps_completed():
    design = _design([40_000.0, 60_000.0, 80_000.0], settle=0.005, record=0.005)
    n_done = []
    with pytest.raises(RunCancelled) as ei:
        run_runup(design, on_point=lambda i, n, r: n_done.append(i),
                  should_cancel=lambda: len(n_done) >= 1)
    assert [p.speed_rpm for p in ei.value.completed] == [40_000.0]
    again = pickle.loads(pickle.dumps(ei.value))  # the worker may ship exceptions across processes
    assert isinstance(again, RunCancelled) and len(again.completed) == 1


def test_huge_unbalance_raises_physical_failure_with_completed_points():
    """100 g mm per wheel: 25 kN at 150 krpm on an 8 × 5 mm bearing cannot be carried by a film."""
    design = _design([20_000.0, 150_000.0], unbalance=100.0)
    with pytest.raises(EngineFailure) as ei:
        run_runup(design)
    err = ei.value
    assert "rupture" in err.reason and "eccentricity" in err.reason
    assert "150000 rpm" in err.reason
    assert [p.speed_rpm for p in err.completed] == [20_000.0]
    again = pickle.loads(pickle.dumps(err))
    assert again.reason == err.reason and len(again.completed) == 1


def test_full_fidelity_dispatches_to_the_full_engine():
    """Issue 4 implemented: fidelity "full" runs worker.engine.full (tests/engine/test_full_*)."""
    d = _design([20_000.0]).model_dump()
    g = {"n_theta": 16, "n_z": 4}
    d["analysis"].update(fidelity="full", settle_time_s=0.0, record_time_s=0.002,
                         full={"inner_grid": g, "outer_grid": g})
    d["housing"] = {"model": "rigid"}
    res = run_runup(Design.model_validate(d))
    assert res.fidelity == "full" and len(res.points) == 1


def test_short_ramp_runup_with_order_tracking():
    """Ramp 40 → 80 krpm in 20 ms, windows of 10 ms: two segments, order-tracked 1X, round trip.
    Reference for the ring: during a fast ramp the ring lags its Petroff ratio (τ ≈ 50 ms)."""
    ramp = copy.deepcopy(DEMO)
    ramp["operating"] = {"mode": "ramp", "start_rpm": 40_000, "end_rpm": 80_000,
                         "duration_s": 0.02}
    ramp["analysis"].update(settle_time_s=0.005, record_time_s=0.01)
    res = run_runup(Design.model_validate(ramp))
    s = res.summary()
    assert s["mode"] == "ramp"
    assert [p["speed_rpm"] for p in s["speed_points"]] == [50_000.0, 70_000.0]
    a = res.arrays()
    n_rev = int(40_000 / 60 * 0.01)
    assert a["orders"][n_rev] == pytest.approx(1.0)
    assert a["order_cascade_compressor_mm_s"].shape == (2, 8 * n_rev + 1)
    for sp, oc in zip(s["speed_points"], a["order_cascade_compressor_mm_s"], strict=True):
        assert sp["rotor_velocity_1x_mm_s"]["compressor"] == oc[n_rev] > 0
        rsr = 0.3263  # Petroff ratio of the demo films
        assert all(0.5 * rsr < r < 1.05 * rsr for r in sp["ring_speed_ratio"])
    back = type(res).from_arrays(json.loads(json.dumps(s)), a)
    np.testing.assert_array_equal(back.arrays()["order_cascade_turbine_mm_s"],
                                  a["order_cascade_turbine_mm_s"])
