"""Run state transitions on a real SQLite file and a real PostgreSQL (backend.db.repo):
duplicates and lost workers never end a live run, a fanned-out run always reaches a terminal
state, and a worker superseded by a later attempt writes nothing."""

from __future__ import annotations

import datetime as dt

import pytest
from sqlalchemy import update
from sqlalchemy.orm import undefer

from backend.api.schemas import RunOut
from backend.db import repo
from backend.db.migrate import upgrade
from backend.db.models import RunPointRow, RunResultRow, RunRow
from backend.db.session import session_factory
from tests.conftest import reduced_demo


def _session(sqlite_url: str):  # type: ignore[no-untyped-def]
    upgrade(sqlite_url)
    return session_factory(sqlite_url)()


def test_duplicate_message_does_not_end_a_live_run(sqlite_url: str) -> None:
    with _session(sqlite_url) as s:
        design = repo.add_design(s, "d", reduced_demo())
        run = repo.add_run(s, design, "quick", [2e4])
        assert repo.claim(s, run.id, "w1", 300, 3) is not None
        run.attempts = 3  # its last attempt, alive (fresh heartbeat), cancel requested
        run.cancel_requested = 1
        s.commit()
        assert repo.claim(s, run.id, "w2", 300, 3) is None  # a duplicate message
        s.refresh(run)
        assert run.status == "running" and run.worker == "w1"


def test_orphaned_run_out_of_attempts_is_failed(sqlite_url: str) -> None:
    with _session(sqlite_url) as s:
        design = repo.add_design(s, "d", reduced_demo())
        run = repo.add_run(s, design, "quick", [2e4])
        repo.claim(s, run.id, "w1", 300, 3)
        run.attempts = 3
        run.heartbeat_at = repo.utcnow() - dt.timedelta(seconds=900)
        s.commit()
        assert repo.claim(s, run.id, "w2", 300, 3) is None
        s.refresh(run)
        assert run.status == "failed" and "gave up after 3 attempts" in (run.error or "")


def test_exhausted_point_is_failed_so_the_run_can_end(sqlite_url: str) -> None:
    with _session(sqlite_url) as s:
        design = repo.add_design(s, "d", reduced_demo())
        run = repo.add_run(s, design, "quick", [2e4, 4e4], fan_out=True)
        p0 = repo.claim_point(s, run.id, 0, "w1", 300, 3)
        assert p0 is not None
        repo.end_point(s, repo.PointLease.of(p0), "succeeded", None, {"speed_points": []}, {})
        p1 = repo.claim_point(s, run.id, 1, "w1", 300, 3)
        assert p1 is not None
        p1.attempts = 3
        p1.heartbeat_at = repo.utcnow() - dt.timedelta(seconds=900)  # its worker died
        s.commit()
        assert repo.claim_point(s, run.id, 1, "w2", 300, 3) is None
        s.refresh(p1)
        assert p1.status == "failed" and "gave up" in (p1.error or "")
        assert repo.take_assembly(s, s.get(RunRow, run.id))  # all points ended: assemble
        assert s.get(RunPointRow, (run.id, 0)).status == "succeeded"


def test_cancel_of_a_queued_run_is_atomic(sqlite_url: str) -> None:
    with _session(sqlite_url) as s:
        design = repo.add_design(s, "d", reduced_demo())
        run = repo.add_run(s, design, "quick", [2e4])
        repo.claim(s, run.id, "w1", 300, 3)  # claimed between the user's read and the cancel
        repo.request_cancel(s, run)
        assert run.status == "running" and run.cancel_requested == 1  # the worker stops it


# --------------------------------------------------------------------- fencing by attempt number
@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def db_url(request: pytest.FixtureRequest, sqlite_url: str) -> str:
    return sqlite_url if request.param == "sqlite" else str(request.getfixturevalue("pg_url"))


def _go_stale(s, table, *where) -> None:  # type: ignore[no-untyped-def]
    """The holder's heartbeat is old: it looks dead (it is only frozen)."""
    s.execute(update(table).where(*where)
              .values(heartbeat_at=repo.utcnow() - dt.timedelta(seconds=900)))
    s.commit()


def _result(url: str, run_id: int) -> tuple[RunRow, RunResultRow | None]:
    with session_factory(url)() as s:
        run = s.get(RunRow, run_id)
        assert run is not None
        return run, s.get(RunResultRow, run_id, options=[undefer(RunResultRow.summary)])


def test_stale_attempt_writes_are_refused_after_takeover(db_url: str) -> None:
    """Attempt 1 is presumed dead and attempt 2 claims the run: every write of attempt 1
    (heartbeat beat, progress, result, end state) is refused and changes nothing, before and
    after attempt 2 ends the run; attempt 2's writes land."""
    upgrade(db_url)
    with session_factory(db_url)() as s1, session_factory(db_url)() as s2:
        run_id = repo.add_run(s1, repo.add_design(s1, "d", reduced_demo()), "quick",
                              [2e4, 4e4]).id
        run1 = repo.claim(s1, run_id, "w1", 300, 3)
        assert run1 is not None
        old = repo.Lease.of(run1)
        assert old.number == 1 and repo.touch(s1, old)
        repo.heartbeat(s1, old, 1, 2, 4e4)
        _go_stale(s1, RunRow, RunRow.id == run_id)
        run2 = repo.claim(s2, run_id, "w2", 300, 3)  # the takeover
        assert run2 is not None
        new = repo.Lease.of(run2)
        assert new.number == 2
        repo.heartbeat(s2, new, 0, 2, 2e4)

        assert not repo.touch(s1, old) and not repo.still_holds(s1, old)
        with pytest.raises(repo.Superseded):
            repo.heartbeat(s1, old, 2, 2, None)
        with pytest.raises(repo.Superseded):
            repo.store_result(s1, run1, {"speed_points": [], "by": "w1"}, {}, complete=True,
                              lease=old)
        with pytest.raises(repo.Superseded):
            repo.finish(s1, old, "succeeded")
        run, result = _result(db_url, run_id)
        assert (run.status, run.worker, run.attempts, run.points_done) == ("running", "w2", 2, 0)
        assert result is None and run.key_results is None

        repo.heartbeat(s2, new, 2, 2, None)
        repo.store_result(s2, run2, {"speed_points": [], "by": "w2"}, {}, complete=True,
                          lease=new)
        repo.finish(s2, new, "succeeded")
        for late in (lambda: repo.heartbeat(s1, old, 1, 2, 4e4),
                     lambda: repo.store_result(s1, run1, {"speed_points": [], "by": "w1"}, {},
                                               complete=False, lease=old),
                     lambda: repo.finish(s1, old, "failed", "attempt 1 woke up")):
            with pytest.raises(repo.Superseded):
                late()
        assert not repo.touch(s1, old)
    run, result = _result(db_url, run_id)
    assert (run.status, run.error, run.points_done, run.progress_fraction) == (
        "succeeded", None, 2, 1.0)
    assert result is not None and result.summary["by"] == "w2" and result.complete == 1


def test_run_ended_while_its_worker_is_frozen_refuses_its_writes(db_url: str) -> None:
    """The orphan rule ended the run (cancel requested, heartbeat stale) with the attempt
    number unchanged: the frozen holder's writes are still refused (status is part of the
    lease)."""
    upgrade(db_url)
    with session_factory(db_url)() as s:
        run_id = repo.add_run(s, repo.add_design(s, "d", reduced_demo()), "quick", [2e4]).id
        run = repo.claim(s, run_id, "w1", 300, 3)
        assert run is not None
        lease = repo.Lease.of(run)
        repo.request_cancel(s, run)
        _go_stale(s, RunRow, RunRow.id == run_id)
        assert repo.claim(s, run_id, "w2", 300, 3) is None  # ends it: nobody is on it
        with pytest.raises(repo.Superseded):
            repo.finish(s, lease, "succeeded")
    run, _ = _result(db_url, run_id)
    assert run.status == "cancelled" and run.attempts == 1


def test_stale_point_attempt_writes_are_refused(db_url: str) -> None:
    """Fan-out: a point's writes are fenced by the point's attempt number."""
    upgrade(db_url)
    with session_factory(db_url)() as s1, session_factory(db_url)() as s2:
        run_id = repo.add_run(s1, repo.add_design(s1, "d", reduced_demo()), "quick",
                              [2e4, 4e4], fan_out=True).id
        p_old = repo.claim_point(s1, run_id, 0, "w1", 300, 3)
        assert p_old is not None
        old = repo.PointLease.of(p_old)
        assert repo.touch(s1, old)
        _go_stale(s1, RunPointRow, RunPointRow.run_id == run_id, RunPointRow.idx == 0)
        p_new = repo.claim_point(s2, run_id, 0, "w2", 300, 3)
        assert p_new is not None
        new = repo.PointLease.of(p_new)
        assert (old.number, new.number) == (1, 2)

        assert not repo.touch(s1, old)
        with pytest.raises(repo.Superseded):
            repo.end_point(s1, old, "succeeded", None, {"speed_points": [], "by": "w1"}, {})
        with session_factory(db_url)() as s:
            point = s.get(RunPointRow, (run_id, 0))
            assert point is not None
            assert (point.status, point.worker, point.summary) == ("running", "w2", None)
            assert s.get(RunRow, run_id).points_done == 0  # type: ignore[union-attr]

        repo.end_point(s2, new, "succeeded", None, {"speed_points": [], "by": "w2"}, {})
        with pytest.raises(repo.Superseded):
            repo.end_point(s1, old, "failed", "attempt 1 woke up")
        with session_factory(db_url)() as s:
            point = s.get(RunPointRow, (run_id, 0))
            assert point is not None
            assert (point.status, point.error, point.summary["by"]) == ("succeeded", None, "w2")
            assert s.get(RunRow, run_id).points_done == 1  # type: ignore[union-attr]


def test_stale_assembler_writes_are_refused(db_url: str) -> None:
    """Fan-out: the assembler's writes are fenced by the run's assembly number; a run whose
    assembler looks dead is reopened (conditionally) and assembled anew."""
    upgrade(db_url)
    with session_factory(db_url)() as s1, session_factory(db_url)() as s2:
        run_id = repo.add_run(s1, repo.add_design(s1, "d", reduced_demo()), "quick", [2e4],
                              fan_out=True).id
        p = repo.claim_point(s1, run_id, 0, "w1", 300, 3)
        assert p is not None
        repo.end_point(s1, repo.PointLease.of(p), "succeeded", None, {"speed_points": []}, {})
        run1 = s1.get(RunRow, run_id)
        assert run1 is not None
        first = repo.take_assembly(s1, run1)
        assert first is not None and first.number == 1 and first.assembling
        assert repo.take_assembly(s2, s2.get(RunRow, run_id)) is None  # type: ignore[arg-type]
        assert not repo.reopen_assembly(s2, run_id, 300)  # its heartbeat is fresh
        _go_stale(s2, RunRow, RunRow.id == run_id)
        assert repo.reopen_assembly(s2, run_id, 300)
        run2 = s2.get(RunRow, run_id)
        assert run2 is not None
        second = repo.take_assembly(s2, run2)
        assert second is not None and second.number == 2

        assert not repo.touch(s1, first)
        with pytest.raises(repo.Superseded):
            repo.store_result(s1, run1, {"speed_points": [], "by": "first"}, {}, complete=True,
                              lease=first)
        with pytest.raises(repo.Superseded):
            repo.finish(s1, first, "failed", "first assembler woke up")
        assert repo.touch(s2, second)
        repo.store_result(s2, run2, {"speed_points": [], "by": "second"}, {}, complete=True,
                          lease=second)
        repo.finish(s2, second, "succeeded")
        with pytest.raises(repo.Superseded):
            repo.finish(s1, first, "failed", "first assembler woke up")
        assert not repo.reopen_assembly(s2, run_id, 0)  # ended: never reopened
    run, result = _result(db_url, run_id)
    assert run.status == "succeeded" and run.assembly_attempts == 2
    assert result is not None and result.summary["by"] == "second"


def test_progress_names_the_speed_being_computed() -> None:
    """A serial run's progress shows the speed point it is computing (the next one after each
    completed point; none once all are done); a ramp's, where its next segment starts."""
    from backend.spec import Design
    from worker.engine.params import from_design
    from worker.engine.points import ramp_segments
    from worker.tasks import speed_in_progress

    spec = reduced_demo()
    spec["operating"] = {"mode": "stepped", "speeds_rpm": [2e4, 1e5, 2e5]}
    stepped = Design.model_validate(spec)
    assert [speed_in_progress(stepped, k, 3) for k in range(4)] == [2e4, 1e5, 2e5, None]
    spec["operating"] = {"mode": "ramp", "start_rpm": 2e4, "end_rpm": 1e5, "duration_s": 0.2}
    ramp = Design.model_validate(spec)
    segments, _, _ = ramp_segments(from_design(ramp))  # the engine's segments
    n = len(segments)
    assert n > 1
    assert [speed_in_progress(ramp, k, n) for k in range(n + 1)] == pytest.approx(
        [start for start, _ in segments] + [None])


def test_phase_is_written_under_the_lease_and_cleared_when_the_run_ends(db_url: str) -> None:
    """A run's phase (building its housing, waiting for another machine's build) reaches the
    API while its lease holds, from the run's worker or a fanned-out point's; a superseded
    holder's phase is not written; the end of the run clears it."""
    upgrade(db_url)
    with session_factory(db_url)() as s1, session_factory(db_url)() as s2:
        design = repo.add_design(s1, "d", reduced_demo())
        run_id = repo.add_run(s1, design, "full", [2e4]).id
        run = repo.claim(s1, run_id, "w1", 300, 3)
        assert run is not None
        old = repo.Lease.of(run)
        repo.set_phase(s1, old, "building the housing model")
        s1.refresh(run)
        assert RunOut.of(run).progress.phase == "building the housing model"
        _go_stale(s1, RunRow, RunRow.id == run_id)
        run2 = repo.claim(s2, run_id, "w2", 300, 3)  # the takeover starts without a phase
        assert run2 is not None and run2.phase is None
        repo.set_phase(s1, old, "attempt 1 woke up")  # refused quietly
        s2.refresh(run2)
        assert run2.phase is None
        new = repo.Lease.of(run2)
        repo.set_phase(s2, new, "waiting for m:1 to build the housing model")
        repo.finish(s2, new, "succeeded")
        s2.refresh(run2)
        assert run2.phase is None and RunOut.of(run2).progress.phase is None

        fan = repo.add_run(s1, design, "full", [2e4, 4e4], fan_out=True)
        p_old = repo.claim_point(s1, fan.id, 0, "w1", 300, 3)  # a point's phase is the run's
        assert p_old is not None
        point_lease = repo.PointLease.of(p_old)
        repo.set_phase(s1, point_lease, "building the housing model")
        s1.refresh(fan)
        assert RunOut.of(fan).progress.phase == "building the housing model"
        _go_stale(s1, RunPointRow, RunPointRow.run_id == fan.id, RunPointRow.idx == 0)
        p_new = repo.claim_point(s2, fan.id, 0, "w2", 300, 3)  # its worker died mid-build
        assert p_new is not None
        repo.set_phase(s1, point_lease, "attempt 1 woke up")  # refused
        s1.refresh(fan)
        for p in fan.points:
            s1.refresh(p)
        assert RunOut.of(fan).progress.phase is None  # the new attempt starts without one
        repo.set_phase(s2, repo.PointLease.of(p_new), "waiting for m:1 to build it")
        repo.end_point(s2, repo.PointLease.of(p_new), "failed", "x")
        s1.refresh(fan)
        for p in fan.points:
            s1.refresh(p)
        assert fan.points[0].phase is None


@pytest.mark.postgres
def test_a_worker_with_a_fast_clock_takes_over_no_live_claim(
        pg_url: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Workers on several machines judge staleness by the PostgreSQL server's clock
    (``repo.db_now``), not by their own: a worker whose clock runs 10 min ahead sees worker
    A's fresh claims as fresh, so it takes over neither A's run, nor A's point of a fanned-out
    run, nor A's housing build claim, and the reconciler does not list A's run. Reference: a
    600 s skew is 2× and 5× the stale thresholds here (300 s, 120 s), so a worker judging by
    its own clock would take all three. (SQLite is one machine's database: one clock.)"""
    upgrade(pg_url)
    with session_factory(pg_url)() as s:
        design = repo.add_design(s, "skew", reduced_demo())
        run = repo.add_run(s, design, "quick", [2e4])
        fan = repo.add_run(s, design, "quick", [2e4, 4e4], fan_out=True)
        assert repo.claim(s, run.id, "A", 300, 3) is not None
        assert repo.claim_point(s, fan.id, 0, "A", 300, 3) is not None
        assert repo.claim_housing_build(s, "skew-housing", "A", 120) is None

        def fast_clock() -> dt.datetime:
            return dt.datetime.now(dt.UTC) + dt.timedelta(seconds=600)

        monkeypatch.setattr(repo, "utcnow", fast_clock)  # worker B's machine from here on
        assert repo.claim(s, run.id, "B", 300, 3) is None
        assert repo.claim_point(s, fan.id, 0, "B", 300, 3) is None
        assert repo.claim_housing_build(s, "skew-housing", "B", 120) == "A"
        assert run.id not in [r.id for r in repo.runs_to_reconcile(s, 3600, 300)]
        s.refresh(run)
        assert (run.status, run.worker, run.attempts) == ("running", "A", 1)


@pytest.mark.postgres
def test_the_database_clock_is_read_in_utc_whatever_the_session_time_zone(pg_url: str) -> None:
    """``repo.db_now`` on a session in a zone with daylight saving (as a server's initdb or
    PGTZ may set it) is UTC: Python's arithmetic on a ZoneInfo time is wall-clock arithmetic,
    so a stale cutoff ``now − 300 s`` or a wall time would be an hour off across the change.
    Reference: the local UTC clock on the same machine, within 5 s."""
    from sqlalchemy import text

    upgrade(pg_url)
    with session_factory(pg_url)() as s:
        s.execute(text("SET TIME ZONE 'Europe/Berlin'"))
        now = repo.db_now(s)
        assert now.utcoffset() == dt.timedelta(0) and now.tzinfo is dt.UTC
        assert abs((now - dt.datetime.now(dt.UTC)).total_seconds()) < 5
