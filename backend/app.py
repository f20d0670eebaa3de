"""The FastAPI application factory: REST API under /api/v1, health, the dashboard at /."""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import AsyncIterator
from pathlib import Path

from fastapi import APIRouter, FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

from backend.api import (
    compare,
    designs,
    health,
    housings,
    metrics,
    runs,
    structure,
    studies,
    workers,
)
from backend.db.migrate import upgrade
from backend.db.session import session_factory
from backend.dispatch import reconcile
from backend.settings import Settings, get_settings

FRONTEND_DIR = Path(__file__).resolve().parents[1] / "frontend"
log = logging.getLogger(__name__)


async def _reconcile_forever(period_s: float) -> None:
    while True:
        await asyncio.sleep(period_s)
        try:
            with session_factory()() as session:
                ids = await asyncio.to_thread(reconcile, session)
            if ids:
                log.warning("re-enqueued runs %s", ids)
        except Exception:  # noqa: BLE001 - the reconciler must never take the API down
            log.exception("reconcile failed")


async def _request_errors(_request: Request, exc: RequestValidationError) -> JSONResponse:
    """Bad request bodies, paths and queries get the same {field, value, rule} items as specs."""
    items = []
    for err in exc.errors():
        loc = [str(p) for p in err.get("loc", ()) if p not in ("body", "path", "query")]
        if err.get("type") == "json_invalid":
            loc = ["<body>"]
        field = ".".join(loc) or "<body>"
        value = err.get("input")
        if isinstance(value, dict | list):
            value = f"<{type(value).__name__}>"
        items.append({"field": field, "value": value, "rule": err.get("msg", ""),
                      "msg": f"{field} = {value!r}: {err.get('msg', '')}"})
    return JSONResponse({"detail": jsonable_encoder(items)}, status_code=422)


def create_app(settings: Settings | None = None, *, migrate: bool = True) -> FastAPI:
    settings = settings or get_settings()

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        if migrate:
            upgrade(settings.resolved_database_url())
        task = asyncio.create_task(_reconcile_forever(settings.reconcile_period_s))
        yield
        task.cancel()

    app = FastAPI(exception_handlers={RequestValidationError: _request_errors},
                  title="Ringwhirl", version="0.1.0", lifespan=lifespan,
                  description="Turbocharger rotordynamics on floating ring bearings: designs, "
                  "run-ups, results and figures.")
    api = APIRouter(prefix="/api/v1")
    for module in (designs, structure, runs, compare, studies, workers, housings):
        api.include_router(module.router)
    app.include_router(api)
    app.include_router(health.router)
    app.include_router(metrics.router)

    if FRONTEND_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=FRONTEND_DIR), name="static")

    @app.get("/", include_in_schema=False)
    def dashboard() -> FileResponse:
        return FileResponse(FRONTEND_DIR / "index.html")

    return app
