"""Settle until steady (``worker/engine/full/settle.py``): the window measures against closed
forms, the steadiness test on signals whose answer is known, and the full model at 20 krpm,
where a fixed 50 ms settle from the static equilibrium leaves the ring speeds drifting."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from backend.spec.design import Design
from worker.engine.full import record as R  # noqa: N812
from worker.engine.full.settle import (
    SettleRule,
    is_steady,
    ring_speed_drift,
    settled_after,
    window_measures,
)

DEMO_FULL = Path(__file__).parents[2] / "examples" / "demo_turbocharger_full.json"
OM = 2.0 * math.pi * 1000.0  # shaft speed [rad/s]
DT = 1e-5


def _rows(n: int, amplitude: np.ndarray, ratio: np.ndarray, whirl_Hz: float = 400.0) -> np.ndarray:
    """Recorded rows of a circular whirl orbit of radius ``amplitude[k]`` [m] at both rotor
    ends and ring speeds ``ratio[k]`` Ω (per row)."""
    rows = np.zeros((n, R.N_COLS))
    w = 2.0 * math.pi * whirl_Hz
    t = np.arange(n) * DT
    for vx in (R.C_VX0, R.C_VXN):
        rows[:, vx] = -amplitude * w * np.sin(w * t)
        rows[:, vx + 1] = amplitude * w * np.cos(w * t)
    for k in range(2):
        R.bearing_column(rows, k, R.B_OMR)[:] = ratio * OM
    return rows


def test_window_measures_of_a_circular_orbit() -> None:
    """|v| of a circular orbit of radius A at whirl frequency ω is A ω at every instant, so the
    RMS is A ω exactly; the ring speed ratio is the mean of Ω_R/Ω."""
    n = 1000
    rows = _rows(n, np.full(n, 20e-6), np.linspace(0.30, 0.32, n))
    m = window_measures(rows, OM)
    assert m[0] == m[1]
    assert abs(m[0] - 0.31) < 1e-12
    assert np.allclose(m[2:], 20e-6 * 2.0 * math.pi * 400.0, rtol=1e-12)


def test_steadiness_of_known_signals() -> None:
    """A stationary orbit with a constant ring speed is steady; a ring speed drifting 2 % per
    window, or an orbit growing 2.5× per window, is not; 1.8× is (tolerances 1.5 % and 50 %:
    relative to the last window, 50 % admits growth up to 1/(1 − 0.5) = 2× per window)."""
    n = 2000
    half = slice(0, n // 2), slice(n // 2, n)
    still = _rows(n, np.full(n, 10e-6), np.full(n, 0.25))
    drift = _rows(n, np.full(n, 10e-6), np.linspace(0.25, 0.25 * 1.04, n))
    grow = _rows(n, 10e-6 * 2.5 ** (np.arange(n) / (n // 2)), np.full(n, 0.25))
    slow = _rows(n, 10e-6 * 1.8 ** (np.arange(n) / (n // 2)), np.full(n, 0.25))
    for rows, steady in ((still, True), (drift, False), (grow, False), (slow, True)):
        a, b = (window_measures(rows[h], OM) for h in half)
        assert is_steady(a, b, 0.015, 0.5) is steady
        rule = SettleRule(n_window=n // 2, n_max=2 * n, om=OM, ring_tol=0.015,
                          rms_tol=0.5)
        assert settled_after(rows, rule) is steady


def test_ring_speed_drift_of_a_ramp() -> None:
    """A ratio rising linearly from r0 to r1: the halves' means are r0 + (r1 − r0)/4 and
    r0 + 3(r1 − r0)/4, so the drift is (r1 − r0)/2 / (r0 + 3(r1 − r0)/4)."""
    r0, r1 = 0.20, 0.22
    n = 100_000
    expected = 0.5 * (r1 - r0) / (r0 + 0.75 * (r1 - r0))
    assert abs(ring_speed_drift(np.linspace(r0, r1, n)) - expected) < 1e-6


def test_demo_at_20krpm_settles_until_its_ring_speeds_stop_drifting() -> None:
    """From the static equilibrium the demo's whirl orbit grows and then the ring speeds
    follow it for ~100 ms (module docstring of settle.py). A fixed 50 ms settle records the
    ratios still rising (the halves of the recording differ by several per cent); settling
    until steady records them stationary. Measured: 4.2 % / 11.1 % fixed, −0.3 % / −0.6 %
    until steady; the bounds leave room for the chaotic whirl (after settling, the ratios move
    by up to 2.7 % between 25 ms windows)."""
    from worker.engine.runup import run_speed_point

    d = json.loads(DEMO_FULL.read_text())
    d["operating"]["speeds_rpm"] = [20000.0]
    fixed = run_speed_point(Design.model_validate(d), 0)
    d["analysis"]["full"]["max_settle_time_s"] = 0.25
    steady = run_speed_point(Design.model_validate(d), 0)
    assert fixed.stats["settle_time_s"] == pytest.approx(0.05)
    assert 0.075 <= steady.stats["settle_time_s"] <= 0.25
    drift_fixed = max(abs(x) for x in fixed.extra_per_bearing["ring_speed_drift"])
    drift_steady = max(abs(x) for x in steady.extra_per_bearing["ring_speed_drift"])
    assert drift_fixed > 0.06, drift_fixed
    assert drift_steady < 0.03, drift_steady


def test_a_settle_that_never_becomes_steady_stops_at_its_maximum() -> None:
    """With tolerances no chaotic whirl meets, the settle grows window by window (25 ms) to
    exactly max_settle_time_s and the recording keeps its length: steps = (max + record)/dt."""
    from worker.engine.runup import run_speed_point

    d = json.loads(DEMO_FULL.read_text())
    d["operating"]["speeds_rpm"] = [20000.0]
    d["analysis"]["full"].update(max_settle_time_s=0.1, settle_ring_speed_tol=1e-9,
                                 settle_velocity_rms_tol=1e-9)
    r = run_speed_point(Design.model_validate(d), 0)
    dt = r.stats["dt_s"]
    assert r.stats["settle_time_s"] == pytest.approx(0.1, abs=0.5 * dt)
    assert r.stats["n_steps"] == round((0.1 + 0.05) / dt)
    assert r.frequencies_Hz[1] == pytest.approx(1.0 / 0.05, rel=1e-9)  # 1 / record length


def test_a_ramp_start_settles_by_the_same_rule() -> None:
    """A full-fidelity ramp starts from the static equilibrium at its start speed: with
    tolerances no whirl meets, its start settles to max_settle_time_s (reported by the first
    segment), the segments are unchanged in number and speed."""
    from tests.engine.test_full_linear import design
    from worker.engine.runup import run_runup

    d = design(0.1, settle=0.005, record=0.005).model_dump()
    d["operating"] = {"mode": "ramp", "start_rpm": 20000, "end_rpm": 30000, "duration_s": 0.01}
    d["analysis"]["full"].update(max_settle_time_s=0.015, settle_ring_speed_tol=1e-9,
                                 settle_velocity_rms_tol=1e-9)
    res = run_runup(Design.model_validate(d))
    assert [p.speed_rpm for p in res.points] == pytest.approx([22500.0, 27500.0])
    assert res.points[0].stats["settle_time_s"] == pytest.approx(0.015, rel=0.02)
    assert "settle_time_s" not in res.points[1].stats
