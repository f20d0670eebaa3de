"""Which engine build computed a result (``RunupResult.engine_builds``, the hash of the engine's
sources): a serial run records this process's; a fanned-out run whose points were computed by
workers on different builds records both (the point tasks run in-process on a real SQLite file
and the real quick engine); compare lists each run's builds."""

from __future__ import annotations

from sqlalchemy import select

from backend.db import repo
from backend.db.migrate import upgrade
from backend.db.models import RunPointRow, RunRow
from backend.db.session import session_factory
from tests.conftest import reduced_demo
from worker.engine import engine_build
from worker.engine.results import RunupResult

OTHER = "0ther0build0"  # a worker on another engine version


def test_a_fanned_out_run_records_every_build_that_computed_its_points(
        sqlite_url: str, api_client) -> None:  # type: ignore[no-untyped-def]
    from worker.tasks import run_point

    spec = reduced_demo(speeds=(20000.0, 60000.0))
    upgrade(sqlite_url)
    with session_factory(sqlite_url)() as s:
        design = repo.add_design(s, "builds", spec)
        run_id = repo.add_run(s, design, "quick", [20000.0, 60000.0], fan_out=True).id
        same_id = repo.add_run(s, design, "quick", [20000.0, 60000.0], fan_out=True).id
    assert run_point(run_id, 0) == "point done"
    with session_factory(sqlite_url)() as s:  # as if another worker's build had computed it
        point = s.scalars(select(RunPointRow).where(RunPointRow.run_id == run_id,
                                                    RunPointRow.idx == 0)).one()
        assert point.summary is not None
        assert point.summary["engine_builds"] == [engine_build(False)]
        point.summary = {**point.summary, "engine_builds": [OTHER]}
        s.commit()
    assert run_point(run_id, 1) == "assembled"
    assert [run_point(same_id, i) for i in (0, 1)] == ["point done", "assembled"]
    with session_factory(sqlite_url)() as s:
        run = s.get(RunRow, run_id)
        assert run is not None and run.status == "succeeded" and run.result is not None
        assert run.result.summary["engine_builds"] == sorted([OTHER, engine_build(False)])
        same = s.get(RunRow, same_id)
        assert same is not None and same.result is not None
        assert same.result.summary["engine_builds"] == [engine_build(False)]

    cmp = api_client.get(f"/api/v1/compare?runs={run_id},{same_id}").json()
    assert cmp["engine_builds"] == [sorted([OTHER, engine_build(False)]), [engine_build(False)]]


def test_a_result_stored_before_builds_were_recorded_reads_as_unknown() -> None:
    summary = {"fidelity": "quick", "bearings": ["a", "b"], "wall_time_s": 1.0,
               "engine_version": "quick-0.1.0", "speed_points": []}
    old = RunupResult.from_arrays(summary, {"speeds_rpm": [], "frequencies_Hz": []})
    assert old.engine_builds == []
    assert old.summary()["engine_builds"] == []


def test_a_point_without_a_recorded_build_makes_the_merge_unknown() -> None:
    """A point stored by a worker on an engine before ``engine_builds`` (rolling upgrade)."""
    from worker.tasks import _merged_builds

    summary = {"fidelity": "quick", "bearings": ["a", "b"], "wall_time_s": 1.0,
               "engine_version": "quick-0.1.0", "speed_points": []}
    arrays = {"speeds_rpm": [], "frequencies_Hz": []}
    new = RunupResult.from_arrays({**summary, "engine_builds": [engine_build(False)]}, arrays)
    old = RunupResult.from_arrays(summary, arrays)
    assert _merged_builds([new, old]) == sorted(["unknown", engine_build(False)])
    assert _merged_builds([new, new]) == [engine_build(False)]
