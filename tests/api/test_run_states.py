"""Run state transitions on a real SQLite file (backend.db.repo): duplicates and lost workers
never end a live run, and a fanned-out run always reaches a terminal state."""

from __future__ import annotations

import datetime as dt

from backend.db import repo
from backend.db.migrate import upgrade
from backend.db.models import RunPointRow, RunRow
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
        repo.end_point(s, p0, "succeeded", None, {"speed_points": []}, {})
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
