"""End to end: the API, a real Celery worker process and a real Redis run a reduced demo
(three speed points) to completion; progress is on the run row; results and figures are served."""

from __future__ import annotations

import os
import platform
import re
import time

import httpx
import pytest

from tests.conftest import ROOT, reduced_demo, wait_for_run

pytestmark = pytest.mark.e2e


_wait = wait_for_run


def test_reduced_demo_runs_through_the_queue(live_stack) -> None:  # type: ignore[no-untyped-def]
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:
        assert client.get("/health").json()["status"] == "ok"
        d = client.post("/api/v1/designs", json={"spec": reduced_demo()}).json()
        run = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()
        assert run["status"] == "queued"
        done = _wait(client, run["id"])
        assert done["status"] == "succeeded", done["error"]
        assert done["progress"] == {"fraction": 1.0, "points_done": 3, "n_points": 3,
                                    "current_speed_rpm": done["progress"]["current_speed_rpm"],
                                    "phase": None}
        assert done["wall_time_s"] > 0 and done["attempts"] == 1

        summary = client.get(f"/api/v1/runs/{run['id']}/summary").json()
        points = summary["speed_points"]
        assert [p["speed_rpm"] for p in points] == [20000.0, 100000.0, 200000.0]
        for p in points:
            assert len(p["ring_speed_ratio"]) == 2
            assert all(0.05 < r < 0.95 for r in p["ring_speed_ratio"])
            assert all(v > 0 for v in p["peak_pressure_inner_MPa"] + p["peak_pressure_outer_MPa"])
            assert any(pk["label"] == "1X" for pk in p["peaks"])

        names = client.get(f"/api/v1/runs/{run['id']}/figures").json()["names"]
        assert {"cascade_compressor", "cascade_turbine", "ring_speed_ratio",
                "peak_pressures"} <= set(names)
        fig = client.get(f"/api/v1/runs/{run['id']}/figures/cascade_compressor").json()
        assert fig["data"][0]["type"] == "heatmap" and len(fig["data"][0]["z"]) == 3

        csv = client.get(f"/api/v1/runs/{run['id']}/arrays/ring_speed_ratio.csv")
        assert csv.status_code == 200 and len(csv.text.strip().splitlines()) == 1 + 3


@pytest.mark.skipif(platform.machine() != "x86_64", reason="the tbb wheel is x86_64 only")
def test_pool_processes_run_the_fork_safe_tbb_layer(live_stack) -> None:  # type: ignore[no-untyped-def]
    """The worker's pool processes (forked by Celery's prefork pool) run Numba's TBB layer with
    two film threads (worker.engine.threading_layer), as their start-up line in the log says
    (the layer Numba started, not the one asked for), on kernels from the cache the fill child
    compiled (none compiled in the pool process)."""
    line = re.compile(rf"pool process \d+: Numba threading layer tbb, up to "
                      rf"{min(2, os.cpu_count() or 1)} film threads")
    log = live_stack.var_dir / "log" / "worker.log"
    deadline = time.monotonic() + 120  # (a pool process prints it after its warm-up)
    while not line.search(log.read_text()) and time.monotonic() < deadline:
        time.sleep(1)
    text = log.read_text()
    assert line.search(text), text[-3000:]
    assert "compiled in this process" not in text, text[-3000:]
    assert "filling the kernel cache" not in text, text[-3000:]  # (its failure message)


def test_workers_online_are_listed_and_a_stopped_one_withdrawn(live_stack) -> None:  # type: ignore[no-untyped-def]
    """``GET /api/v1/workers``: the stack's worker with its pool, layer and the engine version
    of the code it runs (this checkout's); a second worker (as on another machine) appears,
    and disappears when it shuts down (SIGTERM), not only when its entry expires."""
    from worker.engine import engine_version

    def nodes(client: httpx.Client) -> dict[str, dict]:
        return {w["node"]: w for w in client.get("/api/v1/workers").json()["workers"]}

    pids = {p.pid for p in live_stack.procs}  # (the registry may still hold other stacks'
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:  # killed workers)
        deadline = time.monotonic() + 60
        while not [w for w in nodes(client).values() if w["pid"] in pids]:
            assert time.monotonic() < deadline, nodes(client)
            time.sleep(0.5)
        (first,) = [w for w in nodes(client).values() if w["pid"] in pids]
        assert first["concurrency"] == 1 and first["engine_version"] == engine_version()
        if platform.machine() == "x86_64":
            assert first["threading_layer"] == "tbb"
        extra = live_stack.add_worker("extra")
        try:
            deadline = time.monotonic() + 300  # (its start-up loads the kernels)
            while not any(n.startswith("extra@") for n in nodes(client)):
                assert time.monotonic() < deadline and extra.poll() is None
                time.sleep(0.5)
        finally:
            extra.terminate()
            extra.wait(timeout=60)
        assert not any(n.startswith("extra@") for n in nodes(client))
        assert first["node"] in nodes(client)


def test_cancel_stops_between_speed_points(live_stack) -> None:  # type: ignore[no-untyped-def]
    spec = reduced_demo(speeds=[20000.0 * k for k in range(1, 11)], settle=0.05, record=0.05)
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:
        d = client.post("/api/v1/designs", json={"spec": spec}).json()
        run = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()
        deadline = time.monotonic() + 120
        while client.get(f"/api/v1/runs/{run['id']}").json()["progress"]["points_done"] < 1:
            assert time.monotonic() < deadline, "no speed point finished"
            time.sleep(0.2)
        client.post(f"/api/v1/runs/{run['id']}/cancel")
        done = _wait(client, run["id"])
        assert done["status"] == "cancelled"
        assert done["progress"]["points_done"] < 10
        # what was computed before the cancel is kept
        partial = client.get(f"/api/v1/runs/{run['id']}/summary").json()
        assert 1 <= len(partial["speed_points"]) < 10


def test_fanned_out_points_are_assembled_in_speed_order(live_stack) -> None:  # type: ignore[no-untyped-def]
    """Fan-out: one task per speed point, assembled by the last one to end. Each point starts
    afresh instead of from the previous point, so after settling its ring speed ratio must agree
    with the serial run's: the ring's spin-up time constant J/(dT/dΩ) is about 50 ms for the demo
    ring (docs/engine_quick.md), so after 0.15 s (3 τ) the start's memory is below e⁻³."""
    spec = reduced_demo(speeds=(40000.0, 80000.0, 120000.0), settle=0.15, record=0.02)
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:
        d = client.post("/api/v1/designs", json={"spec": spec}).json()
        fan = client.post(f"/api/v1/designs/{d['id']}/runs", json={"fan_out": True}).json()
        serial = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()
        assert fan["fan_out"] is True and serial["fan_out"] is False
        done_fan, done_serial = _wait(client, fan["id"]), _wait(client, serial["id"])
        assert done_fan["status"] == "succeeded", done_fan["error"]
        assert done_serial["status"] == "succeeded", done_serial["error"]
        assert done_fan["progress"]["points_done"] == 3
        a = client.get(f"/api/v1/runs/{fan['id']}/summary").json()["speed_points"]
        b = client.get(f"/api/v1/runs/{serial['id']}/summary").json()["speed_points"]
        assert [p["speed_rpm"] for p in a] == [40000.0, 80000.0, 120000.0]
        for pa, pb in zip(a, b, strict=True):
            for ra, rb in zip(pa["ring_speed_ratio"], pb["ring_speed_ratio"], strict=True):
                assert abs(ra - rb) / rb < 0.03
        names = client.get(f"/api/v1/runs/{fan['id']}/figures").json()["names"]
        assert "cascade_compressor" in names
        ramp = reduced_demo()
        ramp["operating"] = {"mode": "ramp", "start_rpm": 20000, "end_rpm": 60000,
                             "duration_s": 0.05}
        rd = client.post("/api/v1/designs", json={"spec": ramp}).json()
        bad = client.post(f"/api/v1/designs/{rd['id']}/runs", json={"fan_out": True})
        assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "fan_out"


def test_unbalance_study_overlays_spectra_and_1x_grows(live_stack) -> None:  # type: ignore[no-untyped-def]
    """The seed's unbalance study in miniature: the 1X rotor velocity at one speed must grow
    with the unbalance (a forced linear response is proportional to it at small amplitude)."""
    spec = reduced_demo(speeds=(60000.0,), settle=0.05, record=0.02)
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:
        study = client.post("/api/v1/studies", json={
            "name": "unbalance", "spec": spec, "field": "rotor.disks.0.unbalance_gmm",
            "values": [0.05, 0.4]}).json()
        for run in study["runs"]:
            assert wait_for_run(client, run["id"])["status"] == "succeeded"
        got = client.get(f"/api/v1/studies/{study['id']}?speed_rpm=60000").json()
    assert len(got["spectra"]["data"]) == 2
    small, large = got["trend"]
    assert large["amplitude_1x_mm_s"] > small["amplitude_1x_mm_s"]


def test_cli_submit_fans_out_and_waits(live_stack, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """`ringwhirl submit --fan-out --wait` against the live server: one task per speed point,
    the last reply the finished run; a fan-out the server refuses (a ramp) exits 2 naming the
    field."""
    import json
    import subprocess
    import sys

    def submit(spec: dict, *flags: str) -> subprocess.CompletedProcess:
        path = tmp_path / f"design_{len(list(tmp_path.iterdir()))}.json"
        path.write_text(json.dumps(spec))
        return subprocess.run([sys.executable, "-m", "backend.cli", "submit", str(path),
                               "--server", live_stack.api_url, *flags],
                              capture_output=True, text=True, timeout=300, cwd=ROOT)

    done = submit(reduced_demo(speeds=(20000.0, 60000.0)), "--fan-out", "--wait")
    assert done.returncode == 0, done.stderr
    run = json.loads(done.stdout.strip().splitlines()[-1])
    assert run["status"] == "succeeded" and run["fan_out"] is True
    assert run["progress"]["points_done"] == 2
    said = [ln for ln in done.stderr.splitlines() if ln.startswith("  ")]
    assert all(a != b for a, b in zip(said, said[1:], strict=False)), said  # on change only

    ramp = reduced_demo()
    ramp["operating"] = {"mode": "ramp", "start_rpm": 20000.0, "end_rpm": 40000.0,
                         "duration_s": 0.04}
    refused = submit(ramp, "--fan-out")
    assert refused.returncode == 2
    assert "fan_out" in refused.stderr and "stepped" in refused.stderr


def test_serial_run_shows_its_points_so_far(live_stack) -> None:  # type: ignore[no-untyped-def]
    """While a serial run goes on, the points computed so far are its (partial) result: the
    summary and figures are served with results_complete false, then replaced by the complete
    result."""
    spec = reduced_demo(speeds=(20000.0, 100000.0, 200000.0), settle=0.5, record=0.1)
    seen: set[int] = set()
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:
        d = client.post("/api/v1/designs", json={"spec": spec}).json()
        run = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()
        deadline = time.monotonic() + 240
        while run["status"] in ("queued", "running") and time.monotonic() < deadline:
            if run["status"] == "running" and run["has_results"]:
                # read after `run` (so it may hold one point more); the points so far are
                # stored at most every SO_FAR_MIN_INTERVAL_S after the first (so maybe fewer)
                summary = client.get(f"/api/v1/runs/{run['id']}/summary").json()
                n = len(summary["speed_points"])
                assert 1 <= n <= run["progress"]["points_done"] + 1
                assert run["results_points"] <= n  # (the run read first: maybe one fewer)
                assert run["results_points"] >= 1
                if run["results_complete"]:  # stored, not yet marked succeeded
                    assert n == 3
                elif n < 3:
                    assert "cascade_compressor" in client.get(
                        f"/api/v1/runs/{run['id']}/figures").json()["names"]
                    seen.add(n)
            time.sleep(0.05)
            run = client.get(f"/api/v1/runs/{run['id']}").json()
        assert run["status"] == "succeeded", run["error"]
        assert run["results_points"] == 3
        assert run["results_complete"] is True
        assert seen & {1, 2}, "no partial result was seen while the run went on"
        final = client.get(f"/api/v1/runs/{run['id']}/summary").json()
        assert [p["speed_rpm"] for p in final["speed_points"]] == [20000.0, 100000.0, 200000.0]


def test_cancel_stops_a_full_fidelity_point_while_it_computes(live_stack) -> None:  # type: ignore[no-untyped-def]
    """A cancel during a long full-fidelity speed point ends the run within seconds (checked
    every 256 steps inside the point), serial and fanned out alike; uncancelled, this point
    (1 s settle at 60 krpm, ~32,000 steps) would take minutes on a Celery worker."""
    import json

    spec = json.loads((ROOT / "examples" / "demo_turbocharger_full.json").read_text())
    spec["name"] = "long full point"
    spec["housing"] = {"model": "rigid"}  # (no housing build in the test's fresh var dir)
    spec["operating"] = {"mode": "stepped", "speeds_rpm": [60000.0]}
    spec["analysis"].update(settle_time_s=1.0, record_time_s=0.02)
    with httpx.Client(base_url=live_stack.api_url, timeout=30) as client:
        d = client.post("/api/v1/designs", json={"spec": spec}).json()
        for fan_out in (False, True):
            run = client.post(f"/api/v1/designs/{d['id']}/runs",
                              json={"fan_out": fan_out}).json()
            deadline = time.monotonic() + 120
            while run["status"] == "queued" and time.monotonic() < deadline:
                time.sleep(0.2)
                run = client.get(f"/api/v1/runs/{run['id']}").json()
            time.sleep(2.0)  # inside the point (its static equilibrium takes well under 2 s)
            asked = time.monotonic()
            assert client.post(f"/api/v1/runs/{run['id']}/cancel").status_code == 200
            done = _wait(client, run["id"], timeout_s=60)
            assert done["status"] == "cancelled", (fan_out, done["status"], done["error"])
            assert time.monotonic() - asked < 20.0, fan_out
