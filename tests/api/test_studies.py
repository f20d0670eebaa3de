"""Parameter studies through the API: one design and run per value, all-or-nothing validation."""

from __future__ import annotations

from tests.conftest import reduced_demo


def test_study_stores_one_design_and_run_per_value(api_client) -> None:  # type: ignore[no-untyped-def]
    body = {"name": "c_o", "spec": reduced_demo(), "field": "bearings.*.outer_clearance_um",
            "values": [30.0, 25.0, 20.0]}
    r = api_client.post("/api/v1/studies", json=body)
    assert r.status_code == 201, r.text
    study = r.json()
    assert len(study["runs"]) == 3 and all(x["status"] == "queued" for x in study["runs"])
    specs = [api_client.get(f"/api/v1/designs/{x['design_id']}").json()["spec"]
             for x in study["runs"]]
    assert [[b["outer_clearance_um"] for b in s["bearings"]] for s in specs] == [
        [30.0, 30.0], [25.0, 25.0], [20.0, 20.0]]
    got = api_client.get(f"/api/v1/studies/{study['id']}").json()
    assert got["spectra"]["data"] == [] and got["trend"] == []  # nothing has run yet


def test_study_refuses_bad_field_or_value_and_stores_nothing(api_client) -> None:  # type: ignore[no-untyped-def]
    before = len(api_client.get("/api/v1/designs").json())
    bad_field = api_client.post("/api/v1/studies", json={
        "spec": reduced_demo(), "field": "bearings.*.outer_clearence_um", "values": [1, 2]})
    assert bad_field.status_code == 422 and bad_field.json()["detail"][0]["field"] == "field"
    bad_value = api_client.post("/api/v1/studies", json={
        "spec": reduced_demo(), "field": "bearings.0.inner_clearance_um", "values": [15, -1]})
    assert bad_value.status_code == 422
    assert bad_value.json()["detail"][0]["field"] == "bearings.0.inner_clearance_um"
    assert len(api_client.get("/api/v1/designs").json()) == before
