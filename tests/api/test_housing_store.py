"""Built housings shared through the database (worker/housing_store.py) on real SQLite and
PostgreSQL: a housing one worker built is published, a worker with an empty cache folder
(another machine) fetches it instead of building it and runs on the same bits; while one
machine builds a housing the others wait for it (a dead builder's claim is taken over); the
shared housings are kept within their budget by use; a database without the table never
fails a run.
"""

from __future__ import annotations

import datetime as dt
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import delete, select, update

from backend.db import repo
from backend.db.migrate import upgrade
from backend.db.models import HousingBuildRow, HousingFileRow
from backend.db.session import session_factory
from tests.conftest import ROOT
from tests.engine.test_full_linear import design
from worker import housing_store
from worker.engine.failures import RunCancelled
from worker.engine.full.model import build_housing
from worker.engine.housing.cache import cb_cached
from worker.engine.params import from_design
from worker.housing_store import (
    BUILDING,
    fetch,
    housing_cache_file,
    publish,
    shared_housing,
    waiting_for,
)


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'store.db'}"
    else:
        url = request.getfixturevalue("pg_url")
    upgrade(url)
    return url


def _build(d) -> tuple[np.ndarray, dict]:  # type: ignore[no-untyped-def]
    """The engine's own housing step for the design (``build_housing``: cached Craig-Bampton,
    then the interface reduction): its stiffness and whether it came from the cache."""
    part = build_housing(d, from_design(d))
    return part.K, part.info


def test_a_built_housing_is_fetched_by_another_machine(db_url: str, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    d = design(0.1, housing="builtin")
    path_a = _on_machine(tmp_path / "machine_a", d, monkeypatch)
    phases: list[str | None] = []
    with session_factory(db_url)() as s:
        _empty_tables(s)
        with shared_housing(s, d, phases.append):
            assert path_a.exists()  # built (and published) before the engine runs
            assert repo.mark_housing_used(s, path_a.name) is not None
            k_built, info = _build(d)
        assert info["cached"]
        assert phases == [BUILDING, None]  # the run page says so, then computes
        assert s.get(HousingBuildRow, path_a.name) is None  # the build claim ended
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "machine_b"))  # empty
    with session_factory(db_url)() as s:
        with shared_housing(s, d):
            path_b = housing_cache_file(d)
            assert path_b is not None and path_b.exists()  # fetched before the engine runs
            k_fetched, info = _build(d)
        assert info["cached"]  # loaded, not built
    assert np.array_equal(k_fetched, k_built)
    # a later run on machine B (the housing local now) only marks it used
    with session_factory(db_url)() as s:
        row = s.get(HousingFileRow, path_b.name)
        assert row is not None
        row.used_at = dt.datetime.now(dt.UTC) - dt.timedelta(days=1)
        s.commit()
        with shared_housing(s, d):
            assert _build(d)[1]["cached"]
        s.refresh(row)
        used = row.used_at.replace(tzinfo=row.used_at.tzinfo or dt.UTC)  # (SQLite: naive UTC)
        assert used > dt.datetime.now(dt.UTC) - dt.timedelta(hours=1)
    assert path_b.read_bytes() == path_a.read_bytes()
    assert path_b.with_suffix(".json").read_text() == path_a.with_suffix(".json").read_text()


def test_no_housing_to_share_for_quick_rigid_or_imported() -> None:
    assert housing_cache_file(design(0.1, housing="rigid")) is None
    d = design(0.1, housing="builtin")
    d.analysis.fidelity = "quick"  # type: ignore[assignment]
    assert housing_cache_file(d) is None


def test_shared_housings_keep_within_their_budget_by_use(db_url: str,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """Three published housings of 1 MB with room for two: the least recently used goes,
    reading one renews it, the most recent always stays."""
    with session_factory(db_url)() as s:
        s.execute(delete(HousingFileRow))  # (the PostgreSQL database is the module's)
        for k, name in enumerate(("a", "b", "c")):
            assert repo.publish_housing_file(s, name, b"x" * 1_000_000, "{}", "host")
            s.get(HousingFileRow, name).used_at = (  # type: ignore[union-attr]
                dt.datetime.now(dt.UTC) - dt.timedelta(hours=3 - k))
        s.commit()
        assert not repo.publish_housing_file(s, "a", b"y", "{}", "other")  # first one stays
        assert repo.housing_file(s, "a") is not None  # a is now the most recently used
        assert repo.prune_housing_files(s, 2.5e6) == ["b"]
        assert sorted(s.scalars(select(HousingFileRow.name))) == ["a", "c"]
        assert repo.prune_housing_files(s, 10.0) == ["c"]  # the most recent one stays
        assert repo.prune_housing_files(s, 0.0) == []  # 0: keep all
        assert repo.housing_file(s, "a").npz == b"x" * 1_000_000  # type: ignore[union-attr]


def test_a_database_without_the_table_does_not_fail_the_run(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """An older database (not migrated): fetch and publish fail, are logged, and the engine
    builds the housing as before."""
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "cache"))
    d = design(0.1, housing="builtin")
    ran = []
    with session_factory(f"sqlite:///{tmp_path / 'old.db'}")() as s, shared_housing(s, d):
        ran.append(_build(d)[1]["cached"])
    assert ran == [False]
    said = [r.getMessage() for r in caplog.records]
    assert "could not fetch the shared housing" in said
    assert "could not publish the built housing" in said


def _empty_tables(s) -> None:  # type: ignore[no-untyped-def]
    """(The PostgreSQL database is the module's: earlier tests' rows go.)"""
    s.execute(delete(HousingFileRow))
    s.execute(delete(HousingBuildRow))
    s.commit()


def _on_machine(folder: Path, d, monkeypatch: pytest.MonkeyPatch) -> Path:  # type: ignore[no-untyped-def]
    """Act as the machine whose housing cache is ``folder``: the design's cache file there."""
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(folder))
    path = housing_cache_file(d)
    assert path is not None and path.parent == folder
    return path


def _published_by_machine_a(db_url: str, tmp_path: Path,
                            monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """The test design, its housing built and published by "machine A" (cache folder a) on
    an otherwise empty table."""
    d = design(0.1, housing="builtin")
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "a"))
    with session_factory(db_url)() as s:
        _empty_tables(s)
        with shared_housing(s, d):
            _build(d)
    return d


def test_a_machine_that_lost_the_publish_race_adopts_the_published_housing(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two machines built the same housing at once and A published first: B's later runs run
    on A's bits (B's own file, here other bits, is replaced when B tries to publish)."""
    d = _published_by_machine_a(db_url, tmp_path, monkeypatch)
    path_a = housing_cache_file(d)
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "b"))
    path_b = housing_cache_file(d)
    assert path_a is not None and path_b is not None
    other = design(0.1, housing="builtin")  # a valid housing with other bits stands for B's
    other.housing.outer_radius_mm *= 1.1
    _build(other)
    path_other = housing_cache_file(other)
    assert path_other is not None
    path_b.write_bytes(path_other.read_bytes())
    path_b.with_suffix(".json").write_text(path_other.with_suffix(".json").read_text())
    with session_factory(db_url)() as s:
        assert not publish(s, path_b)
    assert path_b.read_bytes() == path_a.read_bytes()


def test_nothing_is_published_without_the_sidecar_or_from_a_damaged_file(
        db_url: str, tmp_path: Path) -> None:
    p = tmp_path / "housing_0123_m30_v4_cholmod.npz"
    p.write_bytes(b"not a zip file")
    with session_factory(db_url)() as s:
        assert not publish(s, p)  # no sidecar
        p.with_suffix(".json").write_text("{}")
        assert not publish(s, p)  # damaged
        assert repo.mark_housing_used(s, p.name) is None


def test_a_fetch_keeps_the_local_cache_within_its_budget(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A machine that only fetches prunes its cache too (the budget is not only a builder's)."""
    d = _published_by_machine_a(db_url, tmp_path, monkeypatch)
    path = housing_cache_file(d)
    assert path is not None
    local = tmp_path / "b"
    local.mkdir()
    old = local / "housing_old_m30_v4_cholmod.npz"
    old.write_bytes(b"x" * 100)
    os.utime(old, (0, 0))
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(local))
    monkeypatch.setenv("RINGWHIRL_HOUSING_CACHE_MB", str(path.stat().st_size / 1e6))  # < both
    with session_factory(db_url)() as s:
        assert fetch(s, local / path.name)
    assert not old.exists() and (local / path.name).exists()


def _machine_b(db_url: str, d, phases: list, should_cancel=None) -> threading.Thread:  # type: ignore[no-untyped-def]
    """A run of ``d`` on "machine B" in a thread: its phases, then whether its housing was in
    its cache when the engine would start (or the exception that ended it)."""
    path = housing_cache_file(d)
    assert path is not None

    def run() -> None:
        try:
            with session_factory(db_url)() as s, shared_housing(s, d, phases.append,
                                                                should_cancel):
                phases.append(("engine starts", path.exists()))
        except Exception as exc:  # noqa: BLE001 - reported to the test
            phases.append(exc)

    t = threading.Thread(target=run)
    t.start()
    return t


def _wait_until(cond, timeout_s: float = 60.0) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while not cond():
        assert time.monotonic() < deadline
        time.sleep(0.05)


def _claimed_by_machine_a(s, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """The test design and its housing's cache file on "machine B" (cache folder b), on
    empty tables where "machine-a:1" holds the housing's build claim (it is building it)."""
    d = design(0.1, housing="builtin")
    path = _on_machine(tmp_path / "b", d, monkeypatch)
    _empty_tables(s)
    assert repo.claim_housing_build(s, path.name, "machine-a:1", 120.0) is None
    return d, path


def test_a_machine_waits_for_another_machines_build(db_url: str, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """Machine A holds the build claim of a housing (it is building it). Machine B wants the
    same housing: it waits, saying for whom, and starts on A's published copy instead of
    building it too. Reference: what B said, what it built (nothing) and the bits it got."""
    built_on_b: list = []
    monkeypatch.setattr(housing_store, "_build", built_on_b.append)
    with session_factory(db_url)() as s:
        d, path_b = _claimed_by_machine_a(s, tmp_path, monkeypatch)
        assert repo.claim_housing_build(s, path_b.name, "machine-c:1", 120.0) == "machine-a:1"
        phases: list = []
        b = _machine_b(db_url, d, phases)
        _wait_until(lambda: waiting_for("machine-a:1") in phases)
        assert b.is_alive()
        geo = housing_store._housing_geometry(d)  # machine A builds it, publishes, ends claim
        assert geo is not None
        cb_cached(*geo, directory=tmp_path / "a")
        path_a = tmp_path / "a" / path_b.name
        assert publish(s, path_a)
        repo.release_housing_build(s, path_b.name, "machine-a:1")
        b.join(timeout=60)
    assert not b.is_alive()
    assert phases[:-2] == [waiting_for("machine-a:1")]  # (once per builder, not per poll)
    assert phases[-2:] == [None, ("engine starts", True)]
    assert built_on_b == []
    assert path_b.read_bytes() == path_a.read_bytes()


def test_a_dead_builders_claim_is_taken_over(db_url: str, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """A claim whose builder stopped renewing it (its machine died) is taken over: the run
    builds the housing itself, publishes it and ends the claim."""
    with session_factory(db_url)() as s:
        d, path = _claimed_by_machine_a(s, tmp_path, monkeypatch)
        s.execute(update(HousingBuildRow).values(
            heartbeat_at=repo.db_now(s) - dt.timedelta(seconds=housing_store.CLAIM_STALE_S + 1)))
        s.commit()
        phases: list = []
        with shared_housing(s, d, phases.append):
            assert path.exists()
        assert phases == [BUILDING, None]
        assert s.get(HousingBuildRow, path.name) is None
        assert repo.mark_housing_used(s, path.name) is not None  # published


def test_a_run_cancelled_while_waiting_stops_and_a_failed_build_ends_its_claim(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with session_factory(db_url)() as s:
        d, path = _claimed_by_machine_a(s, tmp_path, monkeypatch)
        phases: list = []
        _machine_b(db_url, d, phases, should_cancel=lambda: True).join(timeout=60)
        assert phases[0] == waiting_for("machine-a:1")
        assert phases[-2] is None  # (the run page no longer says "waiting")
        assert isinstance(phases[-1], RunCancelled) and not path.exists()
        repo.release_housing_build(s, path.name, "machine-a:1")

        def broken(_d) -> None:  # type: ignore[no-untyped-def]
            raise ValueError("the housing's stiffness matrix is not positive definite")

        monkeypatch.setattr(housing_store, "_build", broken)
        phases = []
        with pytest.raises(ValueError, match="not positive definite"), shared_housing(
                s, d, phases.append):
            pass  # (the engine's own error, raised as the engine would)
        assert s.get(HousingBuildRow, path.name) is None  # others may claim it again
        assert phases == [BUILDING, None]  # (the run page no longer says "building")


def test_a_housing_published_just_before_the_claim_is_fetched_not_built(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Machine A publishes the housing and ends its claim between machine B's look at the
    table and B's claim: B's claim succeeds, and B must then fetch A's copy, not build."""
    d = _published_by_machine_a(db_url, tmp_path, monkeypatch)
    path = _on_machine(tmp_path / "b", d, monkeypatch)
    looks = []

    def late_fetch(session, p):  # type: ignore[no-untyped-def]
        looks.append(p)
        return len(looks) > 1 and fetch(session, p)  # the first look: not yet published

    monkeypatch.setattr(housing_store, "fetch", late_fetch)
    monkeypatch.setattr(housing_store, "_build", lambda _d: pytest.fail("built it again"))
    with session_factory(db_url)() as s:
        with shared_housing(s, d):
            assert path.exists()
        assert len(looks) == 2 and s.get(HousingBuildRow, path.name) is None


def test_a_time_limit_while_preparing_leaves_no_claim_behind(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Celery's soft time limit arriving just after this worker claimed the build (in its
    look for a copy published meanwhile), or during the build itself: the signal reaches the
    task (a run out of time must end), the claim is gone, so that another worker builds the
    housing at once instead of waiting CLAIM_STALE_S, and the session is usable for the
    task's own ending (its ``finish`` commits nothing left over)."""
    from celery.exceptions import SoftTimeLimitExceeded

    d = design(0.1, housing="builtin")
    path = _on_machine(tmp_path / "c", d, monkeypatch)
    looks = []

    def timed_out_on_second_look(session, p):  # type: ignore[no-untyped-def]
        looks.append(p)
        if len(looks) == 2:  # (the first look is before the claim, the second after it)
            raise SoftTimeLimitExceeded()
        return False

    def timed_out_build(_d) -> None:  # type: ignore[no-untyped-def]
        raise SoftTimeLimitExceeded()

    with session_factory(db_url)() as s:
        _empty_tables(s)
        for name, fault in (("fetch", timed_out_on_second_look), ("_build", timed_out_build)):
            phases: list = []
            with monkeypatch.context() as m:
                m.setattr(housing_store, name, fault)
                with pytest.raises(SoftTimeLimitExceeded), shared_housing(s, d, phases.append):
                    pytest.fail("the run went on")
            assert s.get(HousingBuildRow, path.name) is None
            assert phases in ([], [BUILDING, None])  # (the phase cleared if it was said)
        assert len(looks) == 2 and not path.exists()
        s.execute(select(1))  # (the session was rolled back, not left failed)
    with session_factory(db_url)() as s:
        assert s.scalar(select(HousingBuildRow.name)) is None


def test_a_build_running_past_its_limit_stops_renewing_its_claim(
        db_url: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A hung build must not hold the workers waiting for it forever: after MAX_BUILD_S its
    claim is no longer renewed, so it goes stale and another worker takes it over; before
    that, each beat renews it. (MAX_BUILD_S is 30 min; here 0.5 s.)"""
    with session_factory(db_url)() as s:
        _empty_tables(s)
        assert repo.claim_housing_build(s, "slow.npz", "m:1:t", 120) is None
        old = repo.db_now(s) - dt.timedelta(seconds=60)
        s.execute(update(HousingBuildRow).values(heartbeat_at=old))
        s.commit()

        def heartbeat() -> dt.datetime:
            s.expire_all()
            row = s.get(HousingBuildRow, "slow.npz")
            assert row is not None
            return row.heartbeat_at.replace(tzinfo=row.heartbeat_at.tzinfo or dt.UTC)

        monkeypatch.setattr(housing_store, "MAX_BUILD_S", 0.5)
        beat = housing_store._ClaimBeat(s, "slow.npz", "m:1:t")
        assert beat.beat() is True and heartbeat() > old + dt.timedelta(seconds=30)
        s.execute(update(HousingBuildRow).values(heartbeat_at=old))
        s.commit()
        time.sleep(0.6)
        assert beat.beat() is False  # (the side thread stops)
        assert heartbeat() == old
        assert repo.claim_housing_build(s, "slow.npz", "other:2:u", 30) is None  # taken over


def test_a_restarted_process_with_the_same_host_and_pid_is_another_builder(
        db_url: str) -> None:
    """A container restarted after a crash can come back with its old host name and pid: its
    builder id differs in the per-process tag, so it does not take its dead predecessor's
    claim for its own (it waits, or takes the claim over once stale). Reference: the ids of
    two processes, and the claim of an id equal but for the tag."""
    ids = [subprocess.run([sys.executable, "-c", "from worker.housing_store import builder_id;"
                           " print(builder_id())"], capture_output=True, text=True, cwd=ROOT,
                          check=True).stdout.strip() for _ in range(2)]
    host, pid, tag = ids[0].rsplit(":", 2)
    assert host == socket.gethostname() and pid.isdigit() and len(tag) == 6
    assert ids[0].rsplit(":", 1)[1] != ids[1].rsplit(":", 1)[1]
    with session_factory(db_url)() as s:
        _empty_tables(s)
        assert repo.claim_housing_build(s, "r.npz", "h:7:aaaaaa", 120) is None
        assert repo.claim_housing_build(s, "r.npz", "h:7:bbbbbb", 120) == "h:7:aaaaaa"
        assert not repo.beat_housing_build(s, "r.npz", "h:7:bbbbbb")
