"""The REST API on a real SQLite file, enqueuing to a real Redis (no worker here)."""

from __future__ import annotations

import redis

from tests.conftest import demo_spec, reduced_demo


def _queue_len(api_client) -> int:  # type: ignore[no-untyped-def]
    from backend.settings import get_settings

    return int(redis.Redis.from_url(get_settings().broker_url).llen("runs"))


def test_health_checks_database_and_broker(api_client) -> None:  # type: ignore[no-untyped-def]
    body = api_client.get("/health").json()
    assert body == {"status": "ok", "database": "ok", "broker": "ok"}


def test_openapi_lists_routes(api_client) -> None:  # type: ignore[no-untyped-def]
    paths = api_client.get("/openapi.json").json()["paths"]
    for p in ("/api/v1/designs", "/api/v1/runs/{run_id}", "/api/v1/compare",
              "/api/v1/runs/{run_id}/figures/{name}"):
        assert p in paths
    assert api_client.get("/docs").status_code == 200


def test_design_round_trip_keeps_spec_verbatim(api_client) -> None:  # type: ignore[no-untyped-def]
    spec = demo_spec()
    r = api_client.post("/api/v1/designs", json={"name": "mine", "spec": spec})
    assert r.status_code == 201
    got = api_client.get(f"/api/v1/designs/{r.json()['id']}").json()
    assert got["spec"] == spec and got["name"] == "mine"
    listed = api_client.get("/api/v1/designs").json()
    assert [d["id"] for d in listed] == [r.json()["id"]]
    assert listed[0]["n_runs"] == 0


def test_submit_enqueues_and_reports_queued(api_client) -> None:  # type: ignore[no-untyped-def]
    design_id = api_client.post("/api/v1/designs", json={"spec": reduced_demo()}).json()["id"]
    before = _queue_len(api_client)
    run = api_client.post(f"/api/v1/designs/{design_id}/runs", json={}).json()
    assert run["status"] == "queued"
    assert run["progress"] == {"fraction": 0.0, "points_done": 0, "n_points": 3,
                               "current_speed_rpm": None, "phase": None}
    assert _queue_len(api_client) == before + 1
    # a queued run can be cancelled; the worker will then skip its message
    cancelled = api_client.post(f"/api/v1/runs/{run['id']}/cancel").json()
    assert cancelled["status"] == "cancelled"
    assert api_client.get(f"/api/v1/runs/{run['id']}/summary").status_code == 404


def test_unknown_ids_are_404(api_client) -> None:  # type: ignore[no-untyped-def]
    assert api_client.get("/api/v1/designs/999").status_code == 404
    assert api_client.get("/api/v1/runs/999").status_code == 404
    assert api_client.post("/api/v1/designs/999/runs", json={}).status_code == 404


def test_compare_lists_only_differing_fields_with_units(api_client) -> None:  # type: ignore[no-untyped-def]
    a = demo_spec()
    b = demo_spec()
    b["bearings"][0]["outer_clearance_um"] = 30.0
    b["bearings"][1]["outer_clearance_um"] = 30.0
    runs = []
    for spec in (a, b):
        d = api_client.post("/api/v1/designs", json={"spec": spec}).json()["id"]
        runs.append(api_client.post(f"/api/v1/designs/{d}/runs", json={}).json()["id"])
    body = api_client.get(f"/api/v1/compare?runs={runs[0]},{runs[1]}").json()
    assert body["differences"] == [
        {"field": "bearings.0.outer_clearance_um", "unit": "um", "values": [45.0, 30.0]},
        {"field": "bearings.1.outer_clearance_um", "unit": "um", "values": [45.0, 30.0]},
    ]
    bad = api_client.get("/api/v1/compare?runs=1")
    assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "runs"


def test_designs_table_carries_key_parameters(api_client) -> None:  # type: ignore[no-untyped-def]
    spec = demo_spec()
    api_client.post("/api/v1/designs", json={"spec": spec})
    item = api_client.get("/api/v1/designs").json()[0]
    kp = item["key_parameters"]
    assert kp["inner_clearance_um"] == [15.0, 15.0] and kp["outer_clearance_um"] == [45.0, 45.0]
    assert abs(kp["unbalance_gmm"] - 0.2) < 1e-12
    assert (kp["speed_min_rpm"], kp["speed_max_rpm"]) == (20000, 200000)
    assert item["key_results"] is None


def test_design_structure_gives_campbell_and_mode_shapes(api_client) -> None:  # type: ignore[no-untyped-def]
    d = api_client.post("/api/v1/designs", json={"spec": demo_spec()}).json()
    body = api_client.get(f"/api/v1/designs/{d['id']}/structure").json()
    assert body["supports"].startswith("none")
    assert body["figures"]["campbell"]["data"] and body["figures"]["mode_shapes"]["data"]
