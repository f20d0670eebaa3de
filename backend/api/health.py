"""Health: the database answers a query and the broker answers a ping."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from sqlalchemy import text

from backend.db.session import session_factory
from backend.settings import get_settings

router = APIRouter(tags=["health"])


@router.get("/health")
def health() -> JSONResponse:
    checks = {"database": "ok", "broker": "ok"}
    try:
        with session_factory()() as session:
            session.execute(text("SELECT 1"))
    except Exception as exc:  # noqa: BLE001 - report, don't raise
        checks["database"] = f"error: {exc.__class__.__name__}: {exc}"
    try:
        import redis

        redis.Redis.from_url(get_settings().broker_url, socket_timeout=2).ping()
    except Exception as exc:  # noqa: BLE001
        checks["broker"] = f"error: {exc.__class__.__name__}: {exc}"
    ok = all(v == "ok" for v in checks.values())
    return JSONResponse({"status": "ok" if ok else "degraded", **checks},
                        status_code=200 if ok else 503)
