"""Hand runs to the broker. Only a task name and a run id travel; the row holds the rest."""

from __future__ import annotations

import logging

from sqlalchemy.orm import Session

from backend.db import repo
from backend.settings import get_settings

TASK_NAME = "ringwhirl.run_design"
POINT_TASK_NAME = "ringwhirl.run_point"
log = logging.getLogger(__name__)


def _send(task: str, args: list[int]) -> bool:
    """Publish one message; False when the broker is unreachable (the run stays queued in the
    database and the reconciler publishes it later: nothing submitted is lost)."""
    from worker.celery_app import celery_app

    try:
        celery_app.send_task(task, args=args, queue="runs", retry=True,
                             retry_policy={"max_retries": 2, "interval_start": 0.2,
                                           "interval_step": 0.5, "interval_max": 1.0})
    except Exception:  # noqa: BLE001 - kombu raises several kinds of connection errors
        log.exception("broker unreachable: %s%s kept queued in the database", task, args)
        return False
    return True


def enqueue_run(run_id: int) -> bool:
    return _send(TASK_NAME, [run_id])


def enqueue_points(run_id: int, indices: list[int]) -> bool:
    """One message per speed point: idle workers on any machine take them, in queue order —
    the highest indices (the highest speeds of a run-up, which take longest) first, so that
    the last point to finish is a short one."""
    # all() stops at the first failure: the reconciler later publishes every pending point
    return all(_send(POINT_TASK_NAME, [run_id, idx]) for idx in sorted(indices, reverse=True))


def reconcile(session: Session) -> list[int]:
    """Re-enqueue runs that the database says are waiting or orphaned (duplicates are harmless:
    the worker claims a run atomically)."""
    settings = get_settings()
    ids = []
    for run in repo.runs_to_reconcile(session, settings.stale_queued_s,
                                      settings.stale_heartbeat_s):
        if run.status == "assembling":  # its assembler died: any point task re-assembles
            # conditional (the assembler may have ended it since the read); the assembler, if
            # only frozen, holds an older assembly number and can no longer write
            repo.reopen_assembly(session, run.id, settings.stale_heartbeat_s)
        if run.fan_out:
            pending = [p.idx for p in repo.stale_points(session, run)]
            published = enqueue_points(run.id, pending or [run.n_points - 1])
        else:
            published = enqueue_run(run.id)
        if published:
            run.enqueued_at = repo.db_now(session)
            session.commit()
            ids.append(run.id)
    return ids
