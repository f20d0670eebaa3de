"""Run-up driver: speed point after speed point, each integrated past its transient and recorded.

Public API (the service depends on it):
    run_runup(design, *, on_point=None, should_cancel=None) -> RunupResult
    run_speed_point(design, index) -> SpeedPointResult      (one point alone, for the fan-out)
    EngineFailure(reason, completed), RunCancelled(completed)

Fidelity "quick" lives in :mod:`worker.engine.quick.runup` (its time grid and BDF2 loop),
"full" in :mod:`worker.engine.full.runup`. Both are imported when a run starts, not here: the
quick kernels compile when their module is imported, and a process should load them from the
disk cache that ``warm_up`` fills first (a kernel compiled in-process differs from the cached
one in the last bits).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from backend.spec.design import Design, SteppedRunup
from worker.engine.failures import EngineFailure, PointInterrupted, RunCancelled
from worker.engine.points import chain, ramp_segments
from worker.engine.results import (
    ENGINE_VERSION,
    ENGINE_VERSION_FULL,
    RunupResult,
    SpeedPointResult,
    builds_of,
)

__all__ = ["ENGINE_VERSION", "ENGINE_VERSION_FULL", "EngineFailure", "RunCancelled",
           "housing_modes_summary", "run_runup", "run_speed_point"]


def run_runup(design: Design, *,
              on_point: Callable[[int, int, SpeedPointResult], None] | None = None,
              should_cancel: Callable[[], bool] | None = None) -> RunupResult:
    """Run the design's run-up with its fidelity; see the module docstring.

    Fidelity "full" runs :mod:`worker.engine.full` (stepped: each point continues from the
    previous one, the first from the static equilibrium; ramp: consecutive segments). Raises
    :class:`RunCancelled` when ``should_cancel()`` is true between points,
    :class:`EngineFailure` on failure.
    """
    t0 = time.perf_counter()
    if design.analysis.fidelity == "full":
        return _run_full(design, t0, on_point, should_cancel)
    from worker.engine.quick.runup import run_quick

    return run_quick(design, t0, on_point, should_cancel)


def _full_model(design: Design) -> tuple[Any, Any]:
    from worker.engine.full.films import FilmSet
    from worker.engine.full.model import FullModel

    model = FullModel.build(design)
    return model, FilmSet(model)


def run_speed_point(design: Design, index: int, start: str = "equilibrium",
                    should_cancel: Callable[[], bool] | None = None) -> SpeedPointResult:
    """Speed point ``index`` of a stepped run-up on its own (fan-out to several workers).

    fidelity "full": starts from the static equilibrium at that speed (``start`` must be
    "equilibrium"), asking ``should_cancel()`` as it goes (:class:`RunCancelled`, nothing
    completed); fidelity "quick": from the centred state with the rings at the Petroff
    ratio. Raises :class:`EngineFailure` (``completed`` empty) on failure.
    """
    speeds = design.speed_points_rpm()
    if not isinstance(design.operating, SteppedRunup):
        raise ValueError("run_speed_point needs a stepped run-up")
    if not 0 <= index < len(speeds):
        raise IndexError(f"speed point {index} of {len(speeds)}")
    if start != "equilibrium":
        raise ValueError(f"start = {start!r}: only 'equilibrium' is supported")
    if design.analysis.fidelity == "quick":
        from worker.engine.quick.runup import run_quick_point

        return run_quick_point(design, speeds[index])
    from worker.engine.full.runup import FullFailure, simulate_speed_point_full

    model, films = _full_model(design)
    try:
        res, _ = simulate_speed_point_full(model, speeds[index], "equilibrium", films,
                                           interrupt=should_cancel)
    except FullFailure as exc:
        raise EngineFailure(exc.reason, []) from None
    except PointInterrupted:
        raise RunCancelled([]) from None
    return res


def _run_full(design: Design, t0: float,
              on_point: Callable[[int, int, SpeedPointResult], None] | None,
              should_cancel: Callable[[], bool] | None) -> RunupResult:
    from worker.engine.full.runup import (
        FullFailure,
        settle_from_equilibrium,
        simulate_ramp_segment_full,
        simulate_speed_point_full,
    )

    model, films = _full_model(design)
    inputs = model.inputs
    if inputs.mode == "ramp":
        jobs, t_seg, n_rev = ramp_segments(inputs)

        def advance(job: tuple[float, float], state: Any) -> tuple[SpeedPointResult, Any]:
            settle_s = None
            if state is None and inputs.analysis.settle_time_s > 0.0:
                settle_s, state = settle_from_equilibrium(model, films, job[0], should_cancel)
            res, end = simulate_ramp_segment_full(model, job[0], job[1], t_seg, state, films,
                                                  n_rev_orders=n_rev, interrupt=should_cancel)
            if settle_s is not None:  # the first segment reports the start's settle
                res.stats["settle_time_s"] = settle_s
            return res, end
    else:
        jobs = [(s, s) for s in inputs.speeds_rpm]

        def advance(job: tuple[float, float], state: Any) -> tuple[SpeedPointResult, Any]:
            return simulate_speed_point_full(model, job[0], state, films,
                                             interrupt=should_cancel)

    done = chain(jobs, advance, None, on_point, should_cancel, FullFailure)
    return RunupResult(fidelity="full", bearings=model.bearing_names, points=done,
                       wall_time_s=time.perf_counter() - t0, engine_version=ENGINE_VERSION_FULL,
                       design_name=design.name, mode=inputs.mode,
                       housing=housing_modes_summary(model.housing),
                       engine_builds=builds_of(design))


def housing_modes_summary(h: Any) -> dict[str, Any] | None:
    """The reduced housing's modal data for the summary (None for a rigid housing)."""
    if h is None:
        return None
    f = np.asarray(h.frequencies_Hz, dtype=float)
    zeta = np.diag(h.D) / (2.0 * np.maximum(2.0 * np.pi * f, 1e-30))
    return {"frequencies_Hz": f.tolist(), "damping_ratio": zeta.tolist(),
            "highest_Hz": float(f.max()), "n_coordinates": int(f.size),
            "n_fe_dofs": h.info.get("n_fe_dofs")}
