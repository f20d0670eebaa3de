"""Workers: which Celery workers are online (on any machine), what they run, the queue depth."""

from __future__ import annotations

from typing import Any

import redis
from fastapi import APIRouter, HTTPException
from pydantic import BaseModel, Field

from backend import worker_registry
from backend.settings import get_settings

router = APIRouter(prefix="/workers", tags=["workers"])


class WorkerOut(BaseModel):
    node: str = Field(description="Celery node name (name@host)")
    host: str
    pid: int
    concurrency: int | None = Field(description="pool processes (jobs at once)")
    threading_layer: str = Field(description="Numba's threading layer of the pool")
    film_threads: int = Field(description="film threads of a serial run (up to)")
    fan_out_point_threads: int = Field(description="film threads of a fanned-out point")
    engine_version: str = Field(description="hash of the engine's sources: workers on "
                                "different versions give different results for one design")
    started_at: float = Field(description="Unix time")
    seen_at: float = Field(description="Unix time of the last announcement (every 10 s)")


class WorkersOut(BaseModel):
    workers: list[WorkerOut]
    queued_jobs: int = Field(description="jobs waiting for a worker (runs and fanned-out "
                             "points)")
    engine_versions: list[str] = Field(description="distinct engine versions online")


@router.get("")
def list_workers() -> WorkersOut:
    try:
        r = worker_registry.client(get_settings().broker_url)
        found: list[dict[str, Any]] = worker_registry.online(r)
        depth = worker_registry.queued(r)
    except redis.RedisError as exc:
        raise HTTPException(503, f"broker unavailable: {exc}") from exc
    workers = [WorkerOut.model_validate(w) for w in found]
    return WorkersOut(workers=workers, queued_jobs=depth,
                      engine_versions=sorted({w.engine_version for w in workers}))
