"""Workers: which Celery workers are online (on any machine), what they run, the queue depth."""

from __future__ import annotations

import logging
from typing import Any

import redis
from fastapi import APIRouter, HTTPException
from pydantic import BaseModel, Field, ValidationError

from backend import worker_registry
from backend.settings import get_settings

router = APIRouter(prefix="/workers", tags=["workers"])
log = logging.getLogger(__name__)
UNKNOWN = "unknown"


class WorkerOut(BaseModel):
    """One worker process as it announced itself; fields an older or newer worker did not
    write are null or "unknown"."""

    node: str = Field(description="Celery node name (name@host)")
    host: str = UNKNOWN
    pid: int | None = None
    concurrency: int | None = Field(None, description="pool processes (jobs at once)")
    threading_layer: str = Field(UNKNOWN, description="Numba's threading layer of the pool")
    film_threads: int | None = Field(None, description="film threads of a serial run (up to)")
    fan_out_point_threads: int | None = Field(None, description="film threads of a fanned-out "
                                              "point")
    engine_version: str = Field(UNKNOWN, description="hash of the engine's sources: workers on "
                                "different versions may give different results for one design")
    stopping: bool = Field(False, description="shutting down: finishes its running jobs, "
                           "takes no new ones")
    started_at: float | None = Field(None, description="Unix time")
    seen_at: float | None = Field(None, description="Unix time of the last announcement "
                                  f"(every {worker_registry.BEAT_S:.0f} s)")


class WorkersOut(BaseModel):
    workers: list[WorkerOut]
    queued_jobs: int = Field(description="jobs waiting for a worker (runs and fanned-out "
                             "points)")
    engine_versions: list[str] = Field(description="distinct engine versions online")


def _valid(entries: list[dict[str, Any]]) -> list[WorkerOut]:
    out = []
    for e in entries:
        try:
            out.append(WorkerOut.model_validate(e))
        except ValidationError as exc:
            log.warning("worker registry: entry %r skipped: %s", e.get("node"), exc)
    return out


@router.get("")
def list_workers() -> WorkersOut:
    try:
        r = worker_registry.client(get_settings().broker_url)
        found = worker_registry.online(r)
        depth = worker_registry.queued(r)
    except (redis.RedisError, ValueError, TypeError) as exc:
        raise HTTPException(503, f"broker unavailable: {exc}") from exc
    workers = _valid(found)
    return WorkersOut(workers=workers, queued_jobs=depth,
                      engine_versions=sorted({w.engine_version for w in workers}))
