"""run_runup / run_speed_point at fidelity "full": summary contract, arrays, callbacks.

Reference: the contract of issue 4 item 7 (key names) and the quick path's API
(docs/engine_quick.md); a round trip through RunupResult.from_arrays must reproduce the summary.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from backend.spec.design import Design
from tests.engine.test_full_linear import design
from worker.engine.results import RunupResult
from worker.engine.runup import RunCancelled, run_runup, run_speed_point

PER_BEARING = ("ring_speed_ratio", "peak_pressure_inner_MPa", "peak_pressure_outer_MPa",
               "h_min_inner_um", "h_min_outer_um")


def _design(speeds: list[float]) -> Design:
    d = design(0.1, settle=0.004, record=0.01, housing="builtin").model_dump()
    d["operating"] = {"mode": "stepped", "speeds_rpm": speeds}
    for b in d["bearings"]:
        b["outer_clearance_um"] = 30.0
    return Design.model_validate(d)


@pytest.fixture(scope="module")
def result() -> RunupResult:
    seen: list[tuple[int, int]] = []
    res = run_runup(_design([40000.0, 60000.0]), on_point=lambda i, n, r: seen.append((i, n)))
    assert seen == [(0, 2), (1, 2)]
    return res


def test_summary_contract(result: RunupResult) -> None:
    s = json.loads(json.dumps(result.summary()))
    assert s["fidelity"] == "full" and len(s["speed_points"]) == 2
    for p in s["speed_points"]:
        for k in PER_BEARING:
            assert len(p[k]) == 2 and all(np.isfinite(p[k]))
        assert p["housing_velocity_1x_mm_s"] > 0.0
        assert p["housing_velocity_subsync_max_mm_s"] >= 0.0
        assert {"frequency_Hz", "amplitude_mm_s", "label", "location"} <= set(p["peaks"][0])
        assert any(q["location"] == "housing" for q in p["peaks"])
        assert any(q["label"] == "1X" for q in p["peaks"])
        assert p["viscosity_inner_mPas"][0] > 0 and len(p["contact_share_outer"]) == 2
        for film in ("inner", "outer"):  # the spike-free peak lies between 0 and the maximum
            p99, top = p[f"peak_pressure_{film}_p99_MPa"], p[f"peak_pressure_{film}_MPa"]
            assert len(p99) == 2 and all(0.0 < a <= b for a, b in zip(p99, top, strict=True))


def test_arrays_have_housing_waterfall_and_round_trip(result: RunupResult) -> None:
    a = result.arrays()
    n_f = a["frequencies_Hz"].size
    assert a["cascade_housing_mm_s"].shape == (2, n_f)
    assert a["frequencies_Hz"][-1] <= 6400.0 + 1e-9
    back = RunupResult.from_arrays(result.summary(), a)
    assert back.summary()["speed_points"] == result.summary()["speed_points"]
    assert np.array_equal(back.arrays()["cascade_housing_mm_s"], a["cascade_housing_mm_s"])


def test_cancel_between_points() -> None:
    with pytest.raises(RunCancelled) as ei:
        run_runup(_design([40000.0]), should_cancel=lambda: True)
    assert ei.value.completed == []


def test_cancel_inside_a_point_keeps_the_points_before() -> None:
    """A cancel requested while a full-fidelity point computes stops it within
    INTERRUPT_EVERY steps (not at its end); the points completed before are kept."""
    state = {"done": 0, "asked_after": 0}

    def on_point(i: int, n: int, r: object) -> None:
        state["done"] += 1

    def should_cancel() -> bool:
        if state["done"] == 0:
            return False
        state["asked_after"] += 1  # 1: the chain's check before point 2; 2: inside it
        return state["asked_after"] >= 2

    with pytest.raises(RunCancelled) as ei:
        run_runup(_design([40000.0, 60000.0]), on_point=on_point, should_cancel=should_cancel)
    assert [p.speed_rpm for p in ei.value.completed] == [40000.0]
    assert state["asked_after"] == 2
    with pytest.raises(RunCancelled) as ei:  # a fanned-out point: cancelled from inside
        run_speed_point(_design([60000.0]), 0, should_cancel=lambda: True)
    assert ei.value.completed == []


def test_run_speed_point_from_equilibrium_matches_serial_first_point(
        result: RunupResult) -> None:
    """The first point of a serial run also starts from the static equilibrium."""
    p = run_speed_point(_design([40000.0, 60000.0]), 0)
    assert p.rotor_velocity_1x_mm_s["compressor"] == pytest.approx(
        result.points[0].rotor_velocity_1x_mm_s["compressor"], rel=1e-9)


def test_ramp_runs_in_segments_with_order_tracking() -> None:
    """A full-fidelity ramp 20 → 40 krpm over 10 ms with 5 ms windows: two constant-
    acceleration segments reported at their mean speeds (25 and 35 krpm), each with an order
    spectrum whose 1X bin is the reported 1X amplitude."""
    d = design(0.1, settle=0.005, record=0.005).model_dump()
    d["operating"] = {"mode": "ramp", "start_rpm": 20000, "end_rpm": 40000, "duration_s": 0.01}
    res = run_runup(Design.model_validate(d))
    assert res.mode == "ramp"
    assert [p.speed_rpm for p in res.points] == pytest.approx([25000.0, 35000.0])
    for p in res.points:
        assert p.orders is not None and p.order_spectrum_compressor_mm_s is not None
        k = int(np.argmin(np.abs(p.orders - 1.0)))
        assert p.rotor_velocity_1x_mm_s["compressor"] == p.order_spectrum_compressor_mm_s[k]
        assert p.rotor_velocity_1x_mm_s["compressor"] > 0.0
