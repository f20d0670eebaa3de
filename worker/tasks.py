"""Celery tasks: thin adapters between the run rows and the engine."""

from __future__ import annotations

import logging
import socket
import time
import traceback

from celery import Task
from pydantic import ValidationError
from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import RunRow
from backend.db.session import session_factory
from backend.settings import get_settings
from backend.spec import Design, format_errors
from worker.celery_app import celery_app
from worker.partial import partial_result

log = logging.getLogger(__name__)


@celery_app.task(name="ringwhirl.run_design", bind=True)
def run_design(self: Task, run_id: int) -> str:
    """Run one stored run: claim it, run the engine point by point, store what was computed."""
    settings = get_settings()
    with session_factory()() as session:
        run = repo.claim(session, run_id, f"{socket.gethostname()}:{self.request.hostname}",
                         settings.stale_heartbeat_s, settings.max_attempts)
        if run is None:
            return "skipped"
        try:
            design = Design.model_validate(run.design.spec)
        except ValidationError as exc:
            repo.finish(session, run, "failed", "invalid design: " + format_errors(exc))
            return "failed"
        design.analysis.fidelity = run.fidelity  # type: ignore[assignment]
        return _execute(session, run, design)


def _execute(session: Session, run: RunRow, design: Design) -> str:
    from worker.engine.runup import EngineFailure, RunCancelled, run_runup

    def on_point(index: int, n_points: int, point: object) -> None:
        next_speed = None
        speeds = design.speed_points_rpm()
        if index + 1 < len(speeds):
            next_speed = speeds[index + 1]
        repo.heartbeat(session, run, index + 1, next_speed)

    def should_cancel() -> bool:
        session.refresh(run)
        return bool(run.cancel_requested)

    repo.heartbeat(session, run, 0, design.speed_points_rpm()[0])
    t0 = time.perf_counter()
    try:
        result = run_runup(design, on_point=on_point, should_cancel=should_cancel)
    except EngineFailure as exc:
        _store_partial(session, run, design, exc, time.perf_counter() - t0)
        repo.finish(session, run, "failed", exc.reason)
        return "failed"
    except RunCancelled as exc:
        _store_partial(session, run, design, exc, time.perf_counter() - t0)
        repo.finish(session, run, "cancelled", "cancelled by user")
        return "cancelled"
    except NotImplementedError as exc:
        repo.finish(session, run, "failed", f"not available: {exc}")
        return "failed"
    except Exception as exc:  # noqa: BLE001 - any engine bug ends the run, never the worker
        log.exception("run %s crashed", run.id)
        repo.finish(session, run, "failed",
                    f"internal error: {exc!r}\n{traceback.format_exc(limit=5)}")
        return "failed"
    repo.store_result(session, run, result.summary(), result.arrays(), complete=True)
    repo.finish(session, run, "succeeded")
    return "succeeded"


def _store_partial(session: Session, run: RunRow, design: Design, exc: BaseException,
                   wall_time_s: float) -> None:
    """Keep the speed points completed before a failure or a cancel."""
    partial = partial_result(design, exc, wall_time_s)
    if partial is not None:
        repo.store_result(session, run, partial.summary(), partial.arrays(), complete=False)
