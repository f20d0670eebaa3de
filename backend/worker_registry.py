"""Which Celery workers are online, on any machine, and what they run: a key per worker in the
broker's Redis, refreshed every ``BEAT_S`` and expiring after ``TTL_S`` (a worker that dies
without a clean shutdown drops out by itself); the queue's depth beside it.

Each entry says what an operator needs to see when workers run on several machines: the
host and Celery node name, the pool size, the Numba threading layer and film threads, and the
engine version (the hash of ``worker/engine``'s sources, which also names its kernel cache).
Two machines on different engine versions give different results for the same design, so
the API reports the versions in use (``GET /api/v1/workers``).
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from typing import Any

import redis

PREFIX = "ringwhirl:workers:"
BEAT_S = 10.0
TTL_S = 30
QUEUE = "runs"  # the Celery queue (``celery_app``'s task_default_queue)


def client(url: str) -> redis.Redis:
    return redis.Redis.from_url(url, socket_timeout=2, decode_responses=True)


def announce(r: redis.Redis, node: str, info: dict[str, Any]) -> None:
    """Mark ``node`` online for ``TTL_S`` with ``info`` (and the time of this beat)."""
    r.setex(PREFIX + node, TTL_S, json.dumps({**info, "node": node, "seen_at": time.time()}))


def withdraw(r: redis.Redis, node: str) -> None:
    r.delete(PREFIX + node)


def online(r: redis.Redis) -> list[dict[str, Any]]:
    """The workers whose key has not expired, by node name."""
    keys = sorted(r.scan_iter(match=PREFIX + "*", count=100))
    out = []
    for raw in (r.mget(keys) if keys else []):
        if raw:
            out.append(json.loads(raw))
    return out


def queued(r: redis.Redis, queue: str = QUEUE) -> int:
    """Jobs waiting in the queue (not yet taken by a worker)."""
    return int(r.llen(queue))


class Announcer:
    """A daemon thread that announces a worker every ``BEAT_S`` until ``stop``; a failed beat
    (broker away) is retried at the next one."""

    def __init__(self, url: str, node: str, info: dict[str, Any]) -> None:
        self.url, self.node, self.info = url, node, info
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True, name="announce")

    def _run(self) -> None:
        r = client(self.url)
        while True:
            with contextlib.suppress(redis.RedisError):
                announce(r, self.node, self.info)
            if self._stop.wait(BEAT_S):
                return

    def start(self) -> Announcer:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        with contextlib.suppress(redis.RedisError):
            withdraw(client(self.url), self.node)
