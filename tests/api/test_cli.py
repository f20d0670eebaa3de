"""The ``ringwhirl`` command end to end, in subprocesses: local run (summary contract, arrays,
self-contained report), film solve and rotor modes (JSON contracts), exit 2 on bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from tests.conftest import ROOT, reduced_demo


def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "backend.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=600,
                          env=None if env is None else {**os.environ, **env})


def test_run_writes_summary_arrays_and_self_contained_report(tmp_path: Path) -> None:
    design = tmp_path / "d.json"
    design.write_text(json.dumps(reduced_demo(speeds=(20000.0, 60000.0))))
    p = _cli("run", str(design), "--out", str(tmp_path / "out"))
    assert p.returncode == 0, p.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    for key in ("speed_rpm", "ring_speed_ratio", "peak_pressure_inner_MPa",
                "peak_pressure_outer_MPa", "h_min_inner_um", "h_min_outer_um",
                "housing_velocity_1x_mm_s", "housing_velocity_subsync_max_mm_s", "peaks"):
        assert key in summary["speed_points"][0]
    assert (tmp_path / "out" / "arrays" / "ring_speed_ratio.csv").exists()
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Plotly.newPlot" in html and "<script src=" not in html  # plotly.js inlined
    assert "fig-campbell_floating_rings" in html and "fig-mode_shapes" in html
    from worker.engine import engine_build

    assert summary["engine_builds"] == [engine_build(False)]
    assert f"engine build {engine_build(False)}" in html and "different engine builds" not in html


def test_run_says_when_it_builds_the_housing_first(tmp_path: Path) -> None:
    """A full run whose housing is not in the cache says so before its first point (the build
    takes about a minute at the standard mesh), and a second run on the same cache does not:
    the line follows the cache file the engine then writes. A coarse mesh and one short point
    keep it quick."""
    from tests.engine.test_full_linear import design
    from worker.housing_store import BUILDING

    spec = design(0.1, settle=0.004, record=0.01, housing="builtin").model_dump()
    spec["operating"] = {"mode": "stepped", "speeds_rpm": [40000.0]}
    (tmp_path / "d.json").write_text(json.dumps(spec))
    env = {"RINGWHIRL_CACHE_DIR": str(tmp_path / "housing")}
    first = _cli("run", str(tmp_path / "d.json"), "--out", str(tmp_path / "a"),
                 "--no-structure", env=env)
    assert first.returncode == 0, first.stderr
    assert "(1 speed point, fidelity full)" in first.stdout
    assert BUILDING in first.stdout
    assert first.stdout.index(BUILDING) < first.stdout.index("speed point 1/1")
    assert list((tmp_path / "housing").glob("*.npz"))
    again = _cli("run", str(tmp_path / "d.json"), "--out", str(tmp_path / "b"),
                 "--no-structure", env=env)
    assert again.returncode == 0, again.stderr
    assert "speed point 1/1" in again.stdout and BUILDING not in again.stdout


def test_report_warns_when_points_came_from_different_builds() -> None:
    from backend.report import render_report

    two = render_report("d", {"engine_builds": ["aaaa", "bbbb"], "speed_points": []}, {})
    assert "engine builds aaaa, bbbb" in two and "different engine builds" in two
    assert "engine build not recorded" in render_report("d", {"speed_points": []}, {})


def test_run_with_workers_fans_the_points_out_over_processes(tmp_path: Path) -> None:
    """``--workers 2``: every point an independent job (as the service's fan-out) on two
    spawned processes; the summary lists the points in speed order and each equals the same
    point computed on its own in this process (``run_speed_point``, deterministic)."""
    from backend.spec.design import Design
    from worker.engine.runup import run_speed_point

    spec = reduced_demo(speeds=(20000.0, 60000.0, 100000.0), settle=0.01, record=0.01)
    design = tmp_path / "d.json"
    design.write_text(json.dumps(spec))
    p = _cli("run", str(design), "--out", str(tmp_path / "out"), "--workers", "2",
             "--no-structure")
    assert p.returncode == 0, p.stderr
    points = json.loads((tmp_path / "out" / "summary.json").read_text())["speed_points"]
    assert [q["speed_rpm"] for q in points] == [20000.0, 60000.0, 100000.0]
    d = Design.model_validate(spec)
    for i in (0, 2):
        alone = run_speed_point(d, i).summary()
        assert points[i]["peak_pressure_inner_MPa"] == alone["peak_pressure_inner_MPa"]
        assert points[i]["ring_speed_ratio"] == alone["ring_speed_ratio"]
    ramp = dict(spec, operating={"mode": "ramp", "start_rpm": 20000, "end_rpm": 40000,
                                 "duration_s": 0.01})
    design.write_text(json.dumps(ramp))
    bad = _cli("run", str(design), "--out", str(tmp_path / "o2"), "--workers", "2")
    assert bad.returncode == 2 and "--workers" in bad.stderr and "stepped" in bad.stderr


def test_film_solve_prints_the_contract(tmp_path: Path) -> None:
    problem = {"radius_mm": 4.0, "clearance_um": 15.0, "length_mm": 5.0,
               "eccentricity_ratio": 0.5, "inner_rpm": 100000, "outer_rpm": 30000,
               "viscosity_mPas": 5.0, "cavitation": "reynolds",
               "grid": {"n_theta": 48, "n_z": 12}}
    f = tmp_path / "p.json"
    f.write_text(json.dumps(problem))
    p = _cli("film", "solve", str(f))
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("load_N", "force_radial_N", "force_tangential_N", "attitude_deg", "p_max_MPa",
                "h_min_um", "friction_torque_inner_Nm", "friction_torque_outer_Nm",
                "power_loss_W", "side_flow_m3_s", "cavitated_fraction", "sommerfeld",
                "iterations", "solve_s"):
        assert key in out
    assert abs(out["h_min_um"] - 7.5) < 0.5  # c (1 − ε) = 7.5 µm
    problem["eccentricity_ratio"] = 1.2
    f.write_text(json.dumps(problem))
    bad = _cli("film", "solve", str(f))
    assert bad.returncode == 2 and "eccentricity_ratio" in bad.stderr


def test_rotor_modes_prints_the_contract() -> None:
    p = _cli("rotor", "modes", str(ROOT / "examples" / "rotor_only.json"),
             "--speeds-rpm", "0,100000")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["speeds_rpm"] == [0.0, 100000.0] and len(out["modes"]) == 2
    mode = out["modes"][1][0]
    assert set(mode) >= {"frequency_Hz", "whirl", "log_dec"}
    assert mode["whirl"] in ("forward", "backward")
    bad = _cli("rotor", "modes", str(ROOT / "examples" / "rotor_only.json"),
               "--speeds-rpm", "zero")
    assert bad.returncode == 2 and "--speeds-rpm" in bad.stderr


def test_bad_files_exit_2_without_traceback(tmp_path: Path) -> None:
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    for args in (["run", str(tmp_path), "--out", str(tmp_path / "o")],
                 ["run", str(listed), "--out", str(tmp_path / "o"), "--fidelity", "quick"]):
        p = _cli(*args)
        assert p.returncode == 2, (args, p.stderr)
        assert "Traceback" not in p.stderr
