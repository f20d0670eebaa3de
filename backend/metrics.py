"""The service's state as Prometheus metrics, computed when scraped from the database and the
broker's Redis: every API replica serves the same numbers, and nothing is lost on a restart
(no counters live in a process). Served by ``GET /metrics`` (``backend.api.metrics``).

What an operator alerts on: runs waiting too long (``ringwhirl_oldest_queued_run_age_seconds``
with ``ringwhirl_workers_online`` 0), failures (``ringwhirl_runs{status="failed"}`` rising), a
mixed fleet (more than one ``engine_version`` in ``ringwhirl_workers_online_by_engine``), a
housing build that does not end, and either store being down (``ringwhirl_database_up``,
``ringwhirl_broker_up``). Each scrape scans the runs and points tables once (grouped counts):
cheap at a team's scale; scrape every 30 s or so, not every second.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable, Iterator
from typing import Any

from prometheus_client.core import GaugeMetricFamily, Metric, SummaryMetricFamily
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from backend import worker_registry
from backend.db import repo
from backend.db.models import HousingBuildRow, HousingFileRow, RunPointRow, RunRow, utc

log = logging.getLogger(__name__)

FIDELITIES = ("quick", "full")
STATUSES = (*repo.ACTIVE, *repo.TERMINAL)


def database_metrics(session: Session) -> list[Metric]:
    """Runs by status and fidelity (every pair, zeros included, so a rate or an alert never
    lacks its series), fanned-out points by status, the oldest queued run's age (s, by the
    database's clock), the wall time of ended runs (count and sum, s), housing builds in
    progress and the housings shared through the database."""
    runs = GaugeMetricFamily("ringwhirl_runs", "Runs in the database by status and fidelity",
                             labels=["status", "fidelity"])
    counts = {(s, f): n for s, f, n in session.execute(
        select(RunRow.status, RunRow.fidelity, func.count()).group_by(RunRow.status,
                                                                      RunRow.fidelity))}
    for status in STATUSES:
        for fidelity in FIDELITIES:
            runs.add_metric([status, fidelity], counts.get((status, fidelity), 0))

    points = GaugeMetricFamily("ringwhirl_run_points",
                               "Speed points of fanned-out runs by status", labels=["status"])
    by_status = {st: n for st, n in session.execute(select(RunPointRow.status, func.count())
                                                      .group_by(RunPointRow.status))}
    for status in (*repo.TERMINAL, "queued", "running"):
        points.add_metric([status], by_status.get(status, 0))

    oldest = session.scalar(select(func.min(RunRow.created_at)).where(RunRow.status == "queued"))
    age = GaugeMetricFamily("ringwhirl_oldest_queued_run_age_seconds",
                            "Age of the oldest run no worker has started (0: none queued)")
    age.add_metric([], 0.0 if oldest is None else max(
        0.0, (repo.db_now(session) - utc(oldest)).total_seconds()))

    wall = SummaryMetricFamily("ringwhirl_run_wall_seconds",
                               "Wall time of ended runs, from start to end",
                               labels=["fidelity", "status"])
    for fidelity, status, n, total in session.execute(
            select(RunRow.fidelity, RunRow.status, func.count(), func.sum(RunRow.wall_time_s))
            .where(RunRow.status.in_(repo.TERMINAL), RunRow.wall_time_s.is_not(None))
            .group_by(RunRow.fidelity, RunRow.status)):
        wall.add_metric([fidelity, status], count_value=n, sum_value=float(total or 0.0))

    builds = GaugeMetricFamily("ringwhirl_housing_builds_in_progress",
                               "Housing models being built under a fleet-wide build claim")
    builds.add_metric([], session.scalar(select(func.count()).select_from(HousingBuildRow)) or 0)
    n_shared, size = session.execute(select(func.count(), func.sum(HousingFileRow.size_bytes))
                                     ).one()
    shared = GaugeMetricFamily("ringwhirl_shared_housings",
                               "Built housing models shared through the database")
    shared.add_metric([], n_shared or 0)
    shared_bytes = GaugeMetricFamily("ringwhirl_shared_housings_bytes",
                                     "Size of the shared housing models (RINGWHIRL_SHARED_"
                                     "HOUSINGS_MB bounds it)")
    shared_bytes.add_metric([], float(size or 0))
    return [runs, points, age, wall, builds, shared, shared_bytes]


def broker_metrics(url: str) -> list[Metric]:
    """Jobs waiting in the queue, and the worker processes online (not shutting down) by
    engine version with their pool processes: the registry's view (``worker_registry``)."""
    r = worker_registry.client(url)
    entries = [e for e in worker_registry.online(r) if not e.get("stopping")]
    queued = GaugeMetricFamily("ringwhirl_queued_jobs",
                               "Jobs (runs and fanned-out points) waiting for a worker")
    queued.add_metric([], worker_registry.queued(r))
    online = GaugeMetricFamily("ringwhirl_workers_online",
                               "Worker processes online (0: none, the alert's series)")
    online.add_metric([], len(entries))
    by_version = GaugeMetricFamily("ringwhirl_workers_online_by_engine",
                                   "Worker processes online by engine version (more than one "
                                   "version: results may differ by machine)",
                                   labels=["engine_version"])
    versions = Counter(str(e.get("engine_version") or "unknown") for e in entries)
    for v, n in sorted(versions.items()):
        by_version.add_metric([v], n)
    pool = GaugeMetricFamily("ringwhirl_worker_pool_processes",
                             "Pool processes (jobs at once) of the workers online")
    pool.add_metric([], sum(int(e.get("concurrency") or 0) for e in entries))
    return [queued, online, by_version, pool]


def collect(session_factory: Callable[[], Session], broker_url: str) -> Iterator[Metric]:
    """Every family; ``ringwhirl_database_up`` / ``ringwhirl_broker_up`` say 0 (and that
    store's families are left out) when it does not answer, so the scrape itself succeeds."""
    yield from _guarded("database", lambda: _with_session(session_factory, database_metrics))
    yield from _guarded("broker", lambda: broker_metrics(broker_url))


def _guarded(store: str, families: Callable[[], list[Metric]]) -> Iterator[Metric]:
    up = GaugeMetricFamily(f"ringwhirl_{store}_up", f"Whether the {store} answered this scrape")
    try:
        got = families()
    except Exception as exc:  # noqa: BLE001 - a scrape reports a store that is down
        log.warning("metrics: the %s did not answer: %s: %s", store, type(exc).__name__, exc)
        got = []
    up.add_metric([], 1 if got else 0)
    yield up
    yield from got


def _with_session(factory: Callable[[], Session], fn: Callable[[Session], Any]) -> Any:
    with factory() as session:
        return fn(session)
