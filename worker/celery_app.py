"""The Celery application: Redis broker, one long CPU task at a time per process, late acks.

The database holds run state; Celery results are not used. The main worker process fills the
on-disk Numba cache in a child process (``worker_init``, ``warmup.fill_cache``); each pool
process then loads every kernel from it (``worker_process_init``), so a job runs the same code,
and gives the same result, whether the cache was cold or warm.
"""

from __future__ import annotations

import os
import socket
import sys
import time

from celery import Celery
from celery.signals import (
    worker_init,
    worker_process_init,
    worker_ready,
    worker_shutdown,
    worker_shutting_down,
)

from backend.settings import get_settings

# Numba's on-disk cache. The threading layer is chosen as the worker starts (``_fill_jit_cache``):
# a fork-safe one under the prefork pool, TBB (not OpenMP) with two film threads per process,
# which fall back to one while other jobs share the cores (``films.batch.ThreadChoice``), or
# workqueue with one (worker.engine.threading_layer).
os.environ.setdefault("NUMBA_CACHE_DIR", str((get_settings().var_dir / "numba_cache").resolve()))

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
def _fill_jit_cache(sender: object = None, **_kwargs: object) -> None:
    """Choose the threading layer (inherited by the pool), then compile the engine's kernels
    into the disk cache once, before the pool starts."""
    from worker.engine import threading_layer
    from worker.engine.warmup import fill_cache

    pool = getattr(sender, "concurrency", None)  # (may still be "auto" here)
    threading_layer.configure_worker(pool if isinstance(pool, int) else None)
    fill_cache()


@worker_process_init.connect
def _warm_jit(**_kwargs: object) -> None:
    """Load the engine's kernels from the disk cache before the first task arrives."""
    from worker.engine import threading_layer
    from worker.engine.warmup import warm_up

    warm_up()  # (on the layer and threads chosen by the main process, inherited)
    layer, threads = threading_layer.in_use()
    print(f"pool process {os.getpid()}: Numba threading layer {layer}, up to {threads} film "
          f"threads (a fanned-out point {threading_layer.fan_out_point_threads()})",
          file=sys.stderr, flush=True)


_announcer: list = []  # the worker registry's beat of this (main) process


@worker_ready.connect
def _announce(sender: object = None, **_kwargs: object) -> None:
    """Announce this worker in the registry (``backend.worker_registry``) until it shuts
    down: what it runs, for ``GET /api/v1/workers``."""
    from backend.worker_registry import Announcer
    from worker.engine import engine_version
    from worker.engine.films.batch import engine_threads
    from worker.engine.threading_layer import LAYER_ENV, fan_out_point_threads

    node = str(getattr(sender, "hostname", "") or f"celery@{socket.gethostname()}")
    pool = getattr(getattr(sender, "controller", None), "concurrency", None)
    info = {"host": socket.gethostname(), "pid": os.getpid(),
            "concurrency": pool if isinstance(pool, int) else None,
            "threading_layer": os.environ.get(LAYER_ENV, ""),
            "film_threads": engine_threads(),
            "fan_out_point_threads": fan_out_point_threads(),
            "engine_version": engine_version(), "started_at": time.time()}
    _announcer.append(Announcer(_settings.broker_url, node, info).start())


@worker_shutting_down.connect
def _stopping(**_kwargs: object) -> None:
    """A warm shutdown began (it waits for running jobs): listed as stopping at once. (A cold
    shutdown sends no signal at all: the entry then expires.)"""
    for a in _announcer:
        a.stopping()


@worker_shutdown.connect
def _withdraw(**_kwargs: object) -> None:
    while _announcer:
        _announcer.pop().stop()
