"""Hand runs to the broker. Only a task name and a run id travel; the row holds the rest."""

from __future__ import annotations

from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import utcnow
from backend.settings import get_settings

TASK_NAME = "ringwhirl.run_design"


def enqueue_run(run_id: int) -> None:
    from worker.celery_app import celery_app

    celery_app.send_task(TASK_NAME, args=[run_id], queue="runs")


def reconcile(session: Session) -> list[int]:
    """Re-enqueue runs that the database says are waiting or orphaned (duplicates are harmless:
    the worker claims a run atomically)."""
    settings = get_settings()
    ids = []
    for run in repo.runs_to_reconcile(session, settings.stale_queued_s,
                                      settings.stale_heartbeat_s):
        run.enqueued_at = utcnow()
        session.commit()
        enqueue_run(run.id)
        ids.append(run.id)
    return ids
