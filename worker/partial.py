"""What a failed or cancelled run had computed, as a RunupResult (stored, never lost)."""

from __future__ import annotations

from backend.spec import Design
from worker.engine.results import RunupResult


def partial_result(design: Design, exc: BaseException, wall_time_s: float) -> RunupResult | None:
    """The completed speed points carried by an EngineFailure/RunCancelled, or None."""
    completed = list(getattr(exc, "completed", []) or [])
    if not completed:
        return None
    from worker.engine.runup import ENGINE_VERSION

    return RunupResult(fidelity=design.analysis.fidelity,
                       bearings=[b.name for b in design.bearings], points=completed,
                       wall_time_s=wall_time_s, engine_version=ENGINE_VERSION,
                       design_name=design.name, mode=design.operating.mode)
