"""Figure builders: which figures a run's arrays can draw, and that they draw those arrays."""

from __future__ import annotations

import numpy as np

from backend.figures.runup import available, build, build_all, overlay


def _arrays(housing: bool) -> dict[str, np.ndarray]:
    s = np.array([20000.0, 40000.0, 60000.0])
    f = np.arange(0, 6401, 20.0)
    casc = np.zeros((3, f.size))
    for i, rpm in enumerate(s):  # a 1X line of 1, 2, 3 mm/s
        casc[i, int(round(rpm / 60 / 20))] = i + 1.0
    a = {"speeds_rpm": s, "frequencies_Hz": f, "cascade_compressor_mm_s": casc,
         "cascade_turbine_mm_s": casc, "ring_speed_ratio": np.full((3, 2), 0.3),
         "peak_pressure_inner_MPa": np.ones((3, 2)), "peak_pressure_outer_MPa": np.ones((3, 2)),
         "h_min_inner_um": np.ones((3, 2)), "h_min_outer_um": np.ones((3, 2))}
    if housing:
        a["cascade_housing_mm_s"] = casc
    return a


def test_housing_figures_only_when_the_housing_exists() -> None:
    assert "cascade_housing" not in available({}, _arrays(False))
    assert {"cascade_housing", "waterfall_housing"} <= set(available({}, _arrays(True)))


def test_cascade_heatmap_carries_the_arrays_and_order_lines() -> None:
    a = _arrays(False)
    fig = build("cascade_compressor", {}, a)
    heat, one_x = fig["data"][0], fig["data"][1]
    assert np.array_equal(np.array(heat["z"]), a["cascade_compressor_mm_s"])
    assert one_x["name"] == "1X" and one_x["x"] == [s / 60 for s in a["speeds_rpm"]]


def test_waterfall_lines_sit_at_their_speed() -> None:
    fig = build("waterfall_compressor", {}, _arrays(False))
    lines = [d for d in fig["data"] if d["name"].endswith("rpm")]
    assert [min(d["y"]) for d in lines] == [20000.0, 40000.0, 60000.0]
    # the largest peak rises 0.9 of the speed step above its baseline
    assert abs(max(lines[2]["y"]) - 60000.0 - 0.9 * 20000.0) < 1e-6


def test_overlay_skips_runs_without_results() -> None:
    summ = {"bearings": ["c", "t"], "speed_points": [
        {"speed_rpm": 2e4, "ring_speed_ratio": [0.3, 0.25], "peak_pressure_inner_MPa": [1, 2],
         "peak_pressure_outer_MPa": [1, 2]}]}
    figs = overlay(["a", "b"], [summ, None])
    assert len(figs["ring_speed_ratio"]["data"]) == 2  # two bearings of the one run
    assert set(build_all({}, _arrays(True))) >= {"ring_speed_ratio", "peak_pressures"}


def test_housing_mode_table_lists_modes_below_9600_hz() -> None:
    summary = {"housing": {"frequencies_Hz": [2790.0, 2980.0, 12000.0],
                           "damping_ratio": [0.02, 0.02, 0.02], "highest_Hz": 288000.0,
                           "n_coordinates": 3, "n_fe_dofs": 41397}}
    assert "housing_modes" in available(summary, _arrays(True))
    cells = build("housing_modes", summary, _arrays(True))["data"][0]["cells"]["values"]
    assert cells[1] == ["2790.0", "2980.0", "288000"]


def test_orbits_are_drawn_relative_to_their_bores() -> None:
    """The engine records journal and ring centres in the fixed frame; the journal's orbit in
    the ring bore (the inner film, bounded by its clearance) is their difference."""
    a = _arrays(False)
    t = np.linspace(0.0, 2.0 * np.pi, 64)
    circle = np.stack([np.cos(t), np.sin(t)], axis=-1)  # n_t × 2
    ring = np.broadcast_to(20.0 * circle, (3, 2, 64, 2)).copy()  # ring whirling at 20 µm
    journal = ring + 5.0 * circle[::-1]  # 5 µm about the ring centre
    a.update(orbit_journal_um=journal, orbit_ring_um=ring)
    assert {"orbits", "ring_orbits"} <= set(available({}, a))
    for name, radius in (("orbits", 5.0), ("ring_orbits", 20.0)):
        for line in build(name, {}, a)["data"]:
            assert np.allclose(np.hypot(line["x"], line["y"]), radius)


def test_p99_pressure_figure_only_when_the_run_has_percentiles() -> None:
    a = _arrays(False)
    assert "peak_pressures_p99" not in available({}, a)  # e.g. a quick run's arrays
    a.update(peak_pressure_inner_p99_MPa=np.full((3, 2), 0.5),
             peak_pressure_outer_p99_MPa=np.full((3, 2), 0.25))
    fig = build("peak_pressures_p99", {}, a)
    assert [line["y"] for line in fig["data"]] == [[0.5] * 3, [0.5] * 3, [0.25] * 3, [0.25] * 3]
