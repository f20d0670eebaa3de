"""Which Celery workers are online, on any machine, and what they run: a key per worker process
in the broker's Redis, refreshed every ``BEAT_S`` and expiring after ``TTL_S``; the queue's
depth beside it.

Each entry says what an operator needs to see when workers run on several machines: the host
and Celery node name, the pool size, the Numba threading layer and film threads, and the
engine version (the hash of ``worker/engine``'s sources, which also names its kernel cache:
workers on different versions may give different results for the same design). A worker
that is shutting down (warm: it finishes its running jobs first) says so at once
(``stopping``) and deletes its entry when it has stopped; one that dies, or stops cold
(Celery sends no shutdown signal then), drops out when its entry expires.

The registry talks to Redis by redis-py's reading of the broker URL (``redis://``,
``rediss://`` with redis-py's options; not kombu's sentinel or socket forms).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import threading
import time
from typing import Any

import redis

log = logging.getLogger(__name__)

PREFIX = "ringwhirl:workers:"
BEAT_S = 10.0
TTL_S = 30
QUEUE = "runs"  # the Celery queue (``celery_app``'s task_default_queue)
# kombu's Redis transport keeps messages of priority steps 3, 6, 9 in lists of their own
PRIORITY_SUFFIXES = ("", "\x06\x163", "\x06\x166", "\x06\x169")


def client(url: str) -> redis.Redis:
    """A client for the broker URL (ValueError/TypeError for a URL redis-py cannot use)."""
    return redis.Redis.from_url(url, socket_timeout=2, socket_connect_timeout=2,
                                decode_responses=True)


def key_of(node: str, pid: int) -> str:
    """One key per worker process: two workers of the same node name (on one host, without
    ``--hostname``) do not overwrite each other."""
    return f"{PREFIX}{node}:{pid}"


def announce(r: redis.Redis, node: str, info: dict[str, Any]) -> None:
    """Mark ``node``'s process ``info["pid"]`` online for ``TTL_S`` (with the beat's time)."""
    r.setex(key_of(node, int(info["pid"])), TTL_S,
            json.dumps({**info, "node": node, "seen_at": time.time()}))


def withdraw(r: redis.Redis, node: str, pid: int) -> None:
    r.delete(key_of(node, pid))


def online(r: redis.Redis) -> list[dict[str, Any]]:
    """The entries that have not expired (SCAN may repeat a key: each read once); an entry
    that is not a JSON object is skipped and logged."""
    keys = sorted(set(r.scan_iter(match=PREFIX + "*", count=100)))
    out = []
    for key, raw in zip(keys, r.mget(keys) if keys else [], strict=True):
        if raw is None:  # (expired between SCAN and MGET)
            continue
        try:
            entry = json.loads(raw)
        except ValueError:
            entry = None
        if isinstance(entry, dict):
            out.append(entry)
        else:
            log.warning("worker registry: %s is not a JSON object, skipped", key)
    return out


def queued(r: redis.Redis, queue: str = QUEUE) -> int:
    """Jobs waiting in the queue, over its priority lists (not yet taken by a worker)."""
    with r.pipeline(transaction=False) as p:
        for suffix in PRIORITY_SUFFIXES:
            p.llen(queue + suffix)
        return int(sum(p.execute()))


class Announcer:
    """A daemon thread that announces this worker process every ``BEAT_S`` (at once after
    ``stopping``) until ``stop``, which deletes the entry; a failed beat is retried at the next
    one and logged once."""

    def __init__(self, url: str, node: str, info: dict[str, Any]) -> None:
        self.url, self.node = url, node
        self.info = {**info, "pid": int(info.get("pid") or os.getpid()), "stopping": False}
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._lock = threading.Lock()  # a beat and the final delete do not interleave
        self._thread = threading.Thread(target=self._run, daemon=True, name="announce")

    def _run(self) -> None:
        warned = False
        r: redis.Redis | None = None
        while not self._stop.is_set():
            try:
                with self._lock:
                    if not self._stop.is_set():
                        r = r or client(self.url)
                        announce(r, self.node, self.info)
            except Exception as exc:  # noqa: BLE001 - the worker matters more than its listing
                if not warned:
                    log.warning("worker registry: cannot announce %s: %s", self.node, exc)
                    warned = True
            self._wake.wait(BEAT_S)
            self._wake.clear()

    def start(self) -> Announcer:
        self._thread.start()
        return self

    def stopping(self) -> None:
        """A warm shutdown began: listed as stopping (no new jobs) until ``stop``."""
        self.info["stopping"] = True
        self._wake.set()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        with self._lock, contextlib.suppress(Exception):
            withdraw(client(self.url), self.node, self.info["pid"])
        self._thread.join(timeout=5)
