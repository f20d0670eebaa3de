"""Sequencing shared by both fidelities: speed points / ramp segments run one after another,
and a ramp split into recording windows."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from worker.engine.failures import EngineFailure, PointInterrupted, RunCancelled
from worker.engine.results import SpeedPointResult

MAX_ORDER = 8  # highest order of the ramps' order-tracked spectra


def chain(jobs: list[tuple[float, float]],
          advance: Callable[[tuple[float, float], Any], tuple[SpeedPointResult, Any]],
          state: Any, on_point: Callable[[int, int, SpeedPointResult], None] | None,
          should_cancel: Callable[[], bool] | None,
          failure: type[Exception] = EngineFailure) -> list[SpeedPointResult]:
    """Speed points / ramp segments one after the other, each continuing the previous state:
    cancellation checked before each, and inside one where ``advance`` passes it on
    (``PointInterrupted``), both as ``RunCancelled``; a ``failure`` (with a ``reason``)
    re-raised as ``EngineFailure`` carrying the points completed so far."""
    done: list[SpeedPointResult] = []
    for i, job in enumerate(jobs):
        if should_cancel is not None and should_cancel():
            raise RunCancelled(done)
        try:
            res, state = advance(job, state)
        except PointInterrupted:
            raise RunCancelled(done) from None
        except failure as exc:
            raise EngineFailure(exc.reason, done) from None  # type: ignore[attr-defined]
        done.append(res)
        if on_point is not None:
            on_point(i, len(jobs), res)
    return done


def ramp_segments(inputs: Any) -> tuple[list[tuple[float, float]], float, int]:
    """A ramp split into windows of ≈ record_time_s: (segment speeds, segment duration,
    revolutions used for the order spectra)."""
    assert inputs.ramp is not None
    rpm0, rpm1, duration = inputs.ramp
    n_seg = max(1, int(round(duration / inputs.analysis.record_time_s)))
    t_seg = duration / n_seg
    n_rev = max(1, int(math.floor(min(rpm0, rpm1) / 60.0 * t_seg)))
    jobs = [(rpm0 + (rpm1 - rpm0) * i / n_seg, rpm0 + (rpm1 - rpm0) * (i + 1) / n_seg)
            for i in range(n_seg)]
    return jobs, t_seg, n_rev
