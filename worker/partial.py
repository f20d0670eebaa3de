"""What a failed or cancelled run had computed, as a RunupResult (stored, never lost)."""

from __future__ import annotations

from typing import Any

from backend.spec import Design
from worker.engine.results import RunupResult, SpeedPointResult, builds_of


def result_of_points(design: Design, points: list[SpeedPointResult],
                     wall_time_s: float) -> RunupResult:
    """Speed points computed separately (a partial run, a fanned-out point) as a RunupResult."""
    from worker.engine.runup import ENGINE_VERSION, ENGINE_VERSION_FULL

    full = design.analysis.fidelity == "full"
    return RunupResult(fidelity=design.analysis.fidelity,
                       bearings=[b.name for b in design.bearings], points=list(points),
                       wall_time_s=wall_time_s,
                       engine_version=ENGINE_VERSION_FULL if full else ENGINE_VERSION,
                       design_name=design.name, mode=design.operating.mode,
                       engine_builds=builds_of(design))


def partial_result(design: Design, exc: BaseException, wall_time_s: float) -> RunupResult | None:
    """The completed speed points carried by an EngineFailure/RunCancelled, or None."""
    completed = list(getattr(exc, "completed", []) or [])
    return result_of_points(design, completed, wall_time_s) if completed else None


def housing_modes(design: Design) -> dict[str, Any] | None:
    """The reduced housing's mode table of a full-fidelity design (what a serial full run puts
    in its summary as ``housing``); None for fidelity "quick" or a rigid housing. The housing
    comes from the on-disk Craig-Bampton cache that computing a point has just filled."""
    if design.analysis.fidelity != "full" or design.housing.model == "rigid":
        return None
    from worker.engine.full.model import build_housing
    from worker.engine.params import from_design
    from worker.engine.runup import housing_modes_summary

    return housing_modes_summary(build_housing(design, from_design(design)))
