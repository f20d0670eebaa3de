"""``GET /metrics`` (backend/metrics.py) on a real SQLite file and the tests' real Redis (a
database of its own, so no other test's workers or messages count): every number is checked
against what the test put into the stores itself, and a broker that does not answer leaves
the scrape working, saying so."""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families
from sqlalchemy import update

from backend import worker_registry
from backend.db import repo
from backend.db.models import HousingBuildRow, RunRow
from backend.db.session import session_factory
from backend.settings import get_settings
from tests.conftest import reduced_demo

METRICS_DB = 9  # the tests' Redis database for this module


def _samples(client: TestClient) -> dict[tuple[str, tuple[tuple[str, str], ...]], float]:
    resp = client.get("/metrics")
    assert resp.status_code == 200
    assert resp.headers["content-type"].startswith("text/plain")
    return {(s.name, tuple(sorted(s.labels.items()))): s.value
            for fam in text_string_to_metric_families(resp.text) for s in fam.samples}


def _client(monkeypatch: pytest.MonkeyPatch, broker_url: str) -> Iterator[TestClient]:
    from backend.app import create_app

    monkeypatch.setenv("RINGWHIRL_BROKER_URL", broker_url)
    get_settings.cache_clear()
    with TestClient(create_app()) as client:
        yield client
    get_settings.cache_clear()


@pytest.fixture
def metrics_client(sqlite_url: str, redis_port: int,
                   monkeypatch: pytest.MonkeyPatch) -> Iterator[TestClient]:
    url = f"redis://127.0.0.1:{redis_port}/{METRICS_DB}"
    worker_registry.client(url).flushdb()
    yield from _client(monkeypatch, url)
    worker_registry.client(url).flushdb()


def test_metrics_count_what_the_stores_hold(metrics_client: TestClient, sqlite_url: str,
                                            redis_port: int) -> None:
    """Runs by status and fidelity (zeros included), the oldest queued run's age, ended runs'
    wall time, fanned-out points, housing builds in progress, the queue's depth and the
    workers online by engine version: each equal to what the test wrote."""
    with session_factory(sqlite_url)() as s:
        design = repo.add_design(s, "m", reduced_demo())
        queued = [repo.add_run(s, design, "quick", [2e4]) for _ in range(2)]
        s.execute(update(RunRow).where(RunRow.id == queued[0].id).values(
            created_at=repo.utcnow() - dt.timedelta(seconds=300)))
        running = repo.add_run(s, design, "full", [2e4])
        assert repo.claim(s, running.id, "w1", 300, 3) is not None
        walls = {}
        for status in ("succeeded", "failed"):
            run = repo.add_run(s, design, "quick", [2e4])
            claimed = repo.claim(s, run.id, "w1", 300, 3)
            assert claimed is not None
            repo.finish(s, repo.Lease.of(claimed), status, None if status == "succeeded"
                        else "film rupture")
            s.refresh(claimed)
            walls[status] = claimed.wall_time_s
        fan = repo.add_run(s, design, "quick", [2e4, 4e4, 6e4], fan_out=True)
        assert repo.claim_point(s, fan.id, 0, "w2", 300, 3) is not None
        s.add(HousingBuildRow(name="h.npz", builder="m1:1:abc"))
        s.commit()
    r = worker_registry.client(f"redis://127.0.0.1:{redis_port}/{METRICS_DB}")
    for pid, version, pool in ((1, "aaa", 2), (2, "aaa", 2), (3, "bbb-superlu", 4)):
        worker_registry.announce(r, f"w@m{pid}", {"pid": pid, "engine_version": version,
                                                  "concurrency": pool})
    worker_registry.announce(r, "w@m9", {"pid": 9, "engine_version": "aaa", "concurrency": 8,
                                         "stopping": True})  # shutting down: not counted
    for _ in range(5):
        r.lpush(worker_registry.QUEUE, "{}")

    got = _samples(metrics_client)

    def runs(status: str, fidelity: str) -> float:
        return got[("ringwhirl_runs", (("fidelity", fidelity), ("status", status)))]

    assert got[("ringwhirl_database_up", ())] == 1 and got[("ringwhirl_broker_up", ())] == 1
    assert runs("queued", "quick") == 2
    assert runs("running", "quick") == 1  # the fanned-out run, running with its first point
    assert runs("running", "full") == 1
    assert runs("succeeded", "quick") == 1 and runs("failed", "quick") == 1
    assert runs("cancelled", "full") == 0 and runs("assembling", "quick") == 0
    assert 300 <= got[("ringwhirl_oldest_queued_run_age_seconds", ())] < 360
    for status in ("succeeded", "failed"):
        key = (("fidelity", "quick"), ("status", status))
        assert got[("ringwhirl_run_wall_seconds_count", key)] == 1
        assert got[("ringwhirl_run_wall_seconds_sum", key)] == pytest.approx(walls[status])
    assert got[("ringwhirl_run_points", (("status", "running"),))] == 1
    assert got[("ringwhirl_run_points", (("status", "queued"),))] == 2
    assert got[("ringwhirl_housing_builds_in_progress", ())] == 1
    assert got[("ringwhirl_shared_housings", ())] == 0
    assert got[("ringwhirl_queued_jobs", ())] == 5
    assert got[("ringwhirl_workers_online", ())] == 3
    assert got[("ringwhirl_workers_online_by_engine", (("engine_version", "aaa"),))] == 2
    assert got[("ringwhirl_workers_online_by_engine",
                (("engine_version", "bbb-superlu"),))] == 1
    assert got[("ringwhirl_worker_pool_processes", ())] == 8


def test_with_no_worker_online_the_count_says_zero(metrics_client: TestClient) -> None:
    """The alert "no worker online" needs a series that says 0, not one that is absent."""
    got = _samples(metrics_client)
    assert got[("ringwhirl_broker_up", ())] == 1
    assert got[("ringwhirl_workers_online", ())] == 0
    assert got[("ringwhirl_worker_pool_processes", ())] == 0


def test_a_broker_that_does_not_answer_leaves_the_scrape_working(
        sqlite_url: str, monkeypatch: pytest.MonkeyPatch) -> None:
    from backend import devstack

    dead = f"redis://127.0.0.1:{devstack.free_port()}/0"  # nothing listens there
    for client in _client(monkeypatch, dead):
        got = _samples(client)
        assert got[("ringwhirl_broker_up", ())] == 0
        assert not any(name == "ringwhirl_queued_jobs" for name, _ in got)
        assert got[("ringwhirl_database_up", ())] == 1
        assert got[("ringwhirl_runs", (("fidelity", "quick"), ("status", "queued")))] == 0
