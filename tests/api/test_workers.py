"""The worker registry (``backend.worker_registry``) and ``GET /api/v1/workers`` on the tests'
real Redis: workers announced with a time to live, withdrawn, entries of other versions, the
queue's depth."""

from __future__ import annotations

import json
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
    for key in client.scan_iter(match=reg.PREFIX + "test-*"):
        client.delete(key)


def _mine(api_client) -> dict[str, dict]:  # type: ignore[no-untyped-def]
    body = api_client.get("/api/v1/workers").json()
    return {f"{w['node']}:{w['pid']}": w for w in body["workers"]
            if w["node"].startswith("test-")}


def test_announced_workers_are_listed_with_what_they_run(api_client, r) -> None:  # type: ignore[no-untyped-def]
    reg.announce(r, "test-a@m1", INFO)
    reg.announce(r, "test-a@m1", {**INFO, "pid": 43})  # same node name, another process
    reg.announce(r, "test-b@m2", {**INFO, "host": "m2", "engine_version": "def456"})
    body = api_client.get("/api/v1/workers").json()
    mine = _mine(api_client)
    assert set(mine) == {"test-a@m1:42", "test-a@m1:43", "test-b@m2:42"}
    assert mine["test-a@m1:42"]["threading_layer"] == "tbb"
    assert mine["test-a@m1:42"]["concurrency"] == 2 and not mine["test-a@m1:42"]["stopping"]
    assert time.time() - 5 < mine["test-b@m2:42"]["seen_at"] <= time.time()
    assert {"abc123", "def456"} <= set(body["engine_versions"])
    assert 0 < r.ttl(reg.key_of("test-a@m1", 42)) <= reg.TTL_S  # gone by itself if it dies

    reg.withdraw(r, "test-a@m1", 42)
    assert set(_mine(api_client)) == {"test-a@m1:43", "test-b@m2:42"}


def test_entries_of_other_versions_do_not_break_the_list(api_client, r) -> None:  # type: ignore[no-untyped-def]
    """An entry with fields missing (an older worker) is listed with what it has; one that is
    not a JSON object is skipped; neither is a 500."""
    r.setex(reg.key_of("test-old@m3", 7), 30, '{"node": "test-old@m3", "pid": 7}')
    r.setex(reg.key_of("test-bad@m3", 8), 30, "not json")
    resp = api_client.get("/api/v1/workers")
    assert resp.status_code == 200
    mine = _mine(api_client)
    assert set(mine) == {"test-old@m3:7"}
    assert mine["test-old@m3:7"]["engine_version"] == "unknown"
    assert mine["test-old@m3:7"]["concurrency"] is None
    assert "unknown" in resp.json()["engine_versions"]


def test_queued_counts_the_queue_and_its_priority_lists(r) -> None:  # type: ignore[no-untyped-def]
    """kombu's Redis transport: a list per queue and per priority step (a queue of its own
    here, so that messages of other tests do not count)."""
    q = "test-queue"
    try:
        r.rpush(q, "a", "b")
        r.rpush(q + "\x06\x166", "c")
        assert reg.queued(r, q) == 3
    finally:
        r.delete(q, q + "\x06\x166")


def test_queued_jobs_is_reported(api_client) -> None:  # type: ignore[no-untyped-def]
    assert api_client.get("/api/v1/workers").json()["queued_jobs"] >= 0


def test_an_unreachable_broker_is_a_503_not_a_500(api_client) -> None:  # type: ignore[no-untyped-def]
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("RINGWHIRL_BROKER_URL", "redis://127.0.0.1:1/0")
        get_settings.cache_clear()
        try:
            resp = api_client.get("/api/v1/workers")
        finally:
            get_settings.cache_clear()
    get_settings.cache_clear()
    assert resp.status_code == 503
    assert "broker unavailable" in resp.json()["detail"]


def test_the_announcer_beats_says_stopping_and_withdraws(r) -> None:  # type: ignore[no-untyped-def]
    a = reg.Announcer(get_settings().broker_url, "test-c@m2", INFO).start()
    key = reg.key_of("test-c@m2", 42)

    def entry() -> dict | None:
        raw = r.get(key)
        return None if raw is None else json.loads(raw)

    def wait_for(pred) -> None:  # type: ignore[no-untyped-def]
        deadline = time.monotonic() + 5
        while not pred() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert pred()

    try:
        wait_for(lambda: entry() is not None)
        assert entry()["stopping"] is False  # type: ignore[index]
        a.stopping()  # well before the next 10 s beat
        wait_for(lambda: (entry() or {}).get("stopping") is True)
    finally:
        a.stop()
    assert entry() is None
