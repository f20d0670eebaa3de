"""The worker registry (``backend.worker_registry``) and ``GET /api/v1/workers`` on the tests'
real Redis: workers announced with a time to live, withdrawn, the queue's depth."""

from __future__ import annotations

import time

import pytest

from backend import worker_registry as reg
from backend.settings import get_settings

INFO = {"host": "m1", "pid": 42, "concurrency": 2, "threading_layer": "tbb", "film_threads": 2,
        "fan_out_point_threads": 1, "engine_version": "abc123", "started_at": 1.0}


@pytest.fixture
def r():  # type: ignore[no-untyped-def]
    client = reg.client(get_settings().broker_url)
    yield client
    for node in ("test-a@m1", "test-b@m2"):
        reg.withdraw(client, node)


def test_announced_workers_are_listed_with_what_they_run(api_client, r) -> None:  # type: ignore[no-untyped-def]
    reg.announce(r, "test-a@m1", INFO)
    reg.announce(r, "test-b@m2", {**INFO, "host": "m2", "engine_version": "def456"})
    body = api_client.get("/api/v1/workers").json()
    mine = {w["node"]: w for w in body["workers"] if w["node"].startswith("test-")}
    assert set(mine) == {"test-a@m1", "test-b@m2"}
    assert mine["test-a@m1"]["threading_layer"] == "tbb"
    assert mine["test-a@m1"]["concurrency"] == 2
    assert time.time() - 5 < mine["test-b@m2"]["seen_at"] <= time.time()
    assert {"abc123", "def456"} <= set(body["engine_versions"])
    assert 0 < r.ttl(reg.PREFIX + "test-a@m1") <= reg.TTL_S  # gone by itself if it dies

    reg.withdraw(r, "test-a@m1")
    nodes = {w["node"] for w in api_client.get("/api/v1/workers").json()["workers"]}
    assert "test-a@m1" not in nodes and "test-b@m2" in nodes


def test_queued_jobs_is_the_queue_length(api_client, r) -> None:  # type: ignore[no-untyped-def]
    before = api_client.get("/api/v1/workers").json()["queued_jobs"]
    r.rpush(reg.QUEUE, "test-job-1", "test-job-2")
    try:
        assert api_client.get("/api/v1/workers").json()["queued_jobs"] == before + 2
    finally:
        r.lrem(reg.QUEUE, 0, "test-job-1")
        r.lrem(reg.QUEUE, 0, "test-job-2")


def test_an_unreachable_broker_is_a_503_not_a_500(api_client, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("RINGWHIRL_BROKER_URL", "redis://127.0.0.1:1/0")
    get_settings.cache_clear()
    try:
        resp = api_client.get("/api/v1/workers")
    finally:
        monkeypatch.undo()
        get_settings.cache_clear()
    assert resp.status_code == 503
    assert "broker unavailable" in resp.json()["detail"]


def test_the_announcer_beats_and_withdraws(r) -> None:  # type: ignore[no-untyped-def]
    a = reg.Announcer(get_settings().broker_url, "test-b@m2", INFO).start()
    try:
        deadline = time.monotonic() + 5
        while r.get(reg.PREFIX + "test-b@m2") is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert r.get(reg.PREFIX + "test-b@m2") is not None
    finally:
        a.stop()
    assert r.get(reg.PREFIX + "test-b@m2") is None
