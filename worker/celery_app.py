"""The Celery application: Redis broker, one long CPU task at a time per process, late acks.

The database holds run state; Celery results are not used. The main worker process fills the
on-disk Numba cache in a child process (``worker_init``, ``warmup.fill_cache``); each pool
process then loads every kernel from it (``worker_process_init``), so a job runs the same code,
and gives the same result, whether the cache was cold or warm.
"""

from __future__ import annotations

import os

from celery import Celery
from celery.signals import worker_init, worker_process_init

from backend.settings import get_settings

# Numba: on-disk cache, and no OpenMP threading layer under the prefork pool.
os.environ.setdefault("NUMBA_CACHE_DIR", str((get_settings().var_dir / "numba_cache").resolve()))
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
# one film thread per worker process (the pool already runs one process per core); a node
# that runs fewer processes than cores can raise it (worker.engine.films.batch)
os.environ.setdefault("RINGWHIRL_ENGINE_THREADS", "1")

_settings = get_settings()

celery_app = Celery("ringwhirl", broker=_settings.broker_url, include=["worker.tasks"])
celery_app.conf.update(
    task_acks_late=True,
    task_reject_on_worker_lost=True,
    worker_prefetch_multiplier=1,
    task_ignore_result=True,
    task_time_limit=_settings.run_time_limit_s,
    task_soft_time_limit=_settings.run_time_limit_s - 60,
    broker_transport_options={"visibility_timeout": _settings.run_time_limit_s + 3600},
    broker_connection_retry_on_startup=True,
    task_default_queue="runs",
    worker_hijack_root_logger=False,
)


@worker_init.connect
def _fill_jit_cache(**_kwargs: object) -> None:
    """Compile the engine's kernels into the disk cache once, before the pool starts."""
    from worker.engine.warmup import fill_cache

    fill_cache()


@worker_process_init.connect
def _warm_jit(**_kwargs: object) -> None:
    """Load the engine's kernels from the disk cache before the first task arrives."""
    from worker.engine.warmup import warm_up

    warm_up()
