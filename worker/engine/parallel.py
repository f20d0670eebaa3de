"""A stepped run-up's speed points as independent jobs on local worker processes.

The service fans a run out over Celery workers (``worker.tasks.run_point``); this does the same
on one machine without a broker, for ``ringwhirl run --workers N`` and ``bench/runup.py``:
each point is ``run_speed_point`` (from the static equilibrium at full fidelity, from the
centred state at quick), computed in a spawned process (fresh Numba state, no fork of a
threaded parent), with the cores shared out as film threads (``films.batch``). The highest
speeds are submitted first, since they take longest.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed

from backend.spec.design import Design, SteppedRunup
from worker.engine.results import RunupResult, SpeedPointResult
from worker.engine.runup import EngineFailure
from worker.engine.threading_layer import cores_share


def _child_init(threads: int) -> None:
    """A worker process's film threads: its share of the cores (``films.batch``)."""
    from worker.engine.threading_layer import THREADS_ENV

    os.environ[THREADS_ENV] = str(threads)


def _point(design_json: str, index: int) -> SpeedPointResult:
    from worker.engine.runup import run_speed_point

    return run_speed_point(Design.model_validate_json(design_json), index)


def run_points_parallel(design: Design, workers: int,
                        on_point: Callable[[int, int, SpeedPointResult], None] | None = None
                        ) -> RunupResult:
    """All speed points of a stepped run-up on ``workers`` processes; the result lists them in
    speed order. A failing point raises :class:`EngineFailure` with the reason of the lowest
    failing speed and the points that completed (in order, the failed ones left out)."""
    from worker.engine.warmup import fill_cache
    from worker.partial import housing_modes, result_of_points

    if not isinstance(design.operating, SteppedRunup):
        raise ValueError("run_points_parallel needs a stepped run-up")
    t0 = time.perf_counter()
    fill_cache(full=design.analysis.fidelity == "full")  # the children load every kernel
    n = len(design.speed_points_rpm())
    js = design.model_dump_json()
    done: dict[int, SpeedPointResult] = {}
    failed: dict[int, EngineFailure] = {}
    n_proc = max(1, workers)
    threads = cores_share(n_proc)
    with ProcessPoolExecutor(n_proc, mp_context=mp.get_context("spawn"),
                             initializer=_child_init, initargs=(threads,)) as ex:
        futs = {ex.submit(_point, js, i): i for i in reversed(range(n))}
        for f in as_completed(futs):
            i = futs[f]
            try:
                done[i] = f.result()
            except EngineFailure as exc:
                failed[i] = exc
                continue
            if on_point is not None:
                on_point(i, n, done[i])
    points = [done[i] for i in sorted(done)]
    if failed:
        first = min(failed)
        raise EngineFailure(failed[first].reason, points)
    result = result_of_points(design, points, time.perf_counter() - t0)
    result.housing = housing_modes(design)
    return result
