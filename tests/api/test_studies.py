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


def test_study_names_the_engine_builds_of_its_runs(sqlite_url: str,
                                                   api_client) -> None:  # type: ignore[no-untyped-def]
    """The study's runs computed by the real quick engine in-process (``run_design`` on the
    API's SQLite file): each trend row and the study name the build; a run stored by another
    build makes the study list both (its trend may then carry the builds' differences)."""
    from sqlalchemy import select

    from backend.db.models import RunResultRow
    from backend.db.session import session_factory
    from worker.engine import engine_build
    from worker.tasks import run_design

    body = {"name": "u", "spec": reduced_demo(speeds=(20000.0, 60000.0)),
            "field": "rotor.disks.0.unbalance_gmm", "values": [0.05, 0.4]}
    study = api_client.post("/api/v1/studies", json=body).json()
    ids = [r["id"] for r in study["runs"]]
    for run_id in ids:
        assert run_design(run_id) == "succeeded"
    got = api_client.get(f"/api/v1/studies/{study['id']}").json()
    assert [t["engine_builds"] for t in got["trend"]] == [[engine_build(False)]] * 2
    assert got["engine_builds"] == [engine_build(False)]
    with session_factory(sqlite_url)() as s:
        row = s.scalars(select(RunResultRow).where(RunResultRow.run_id == ids[1])).one()
        row.summary = {**row.summary, "engine_builds": ["0ther0build0"]}
        s.commit()
    got = api_client.get(f"/api/v1/studies/{study['id']}").json()
    assert got["engine_builds"] == sorted(["0ther0build0", engine_build(False)])
