"""Hand runs to the broker. Only a task name and a run id travel; the row holds the rest."""

from __future__ import annotations

from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import utcnow
from backend.settings import get_settings

TASK_NAME = "ringwhirl.run_design"
POINT_TASK_NAME = "ringwhirl.run_point"


def enqueue_run(run_id: int) -> None:
    from worker.celery_app import celery_app

    celery_app.send_task(TASK_NAME, args=[run_id], queue="runs")


def enqueue_points(run_id: int, indices: list[int]) -> None:
    """One message per speed point: idle workers on any machine take them."""
    from worker.celery_app import celery_app

    for idx in indices:
        celery_app.send_task(POINT_TASK_NAME, args=[run_id, idx], queue="runs")


def reconcile(session: Session) -> list[int]:
    """Re-enqueue runs that the database says are waiting or orphaned (duplicates are harmless:
    the worker claims a run atomically)."""
    settings = get_settings()
    ids = []
    for run in repo.runs_to_reconcile(session, settings.stale_queued_s,
                                      settings.stale_heartbeat_s):
        run.enqueued_at = utcnow()
        if run.status == "assembling":  # its assembler died: any point task re-assembles
            run.status = "running"
        session.commit()
        if run.fan_out:
            pending = [p.idx for p in repo.stale_points(session, run)]
            enqueue_points(run.id, pending or [run.n_points - 1])
        else:
            enqueue_run(run.id)
        ids.append(run.id)
    return ids
