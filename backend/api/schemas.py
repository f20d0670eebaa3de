"""Response and request bodies of the REST API (the design body is the spec itself)."""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterable
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field
from sqlalchemy import select
from sqlalchemy.orm import object_session, selectinload

from backend.db.models import DesignRow, RunPointRow, RunResultRow, RunRow, utc


class DesignIn(BaseModel):
    name: Annotated[str, Field(min_length=1, max_length=200, pattern=r"^[^\x00]*$")] | None = None
    spec: dict[str, Any]


class DesignOut(BaseModel):
    id: int
    name: str
    created_at: dt.datetime
    spec: dict[str, Any]


class DesignListItem(BaseModel):
    id: int
    name: str
    created_at: dt.datetime
    n_runs: int
    last_run_status: str | None
    key_parameters: dict[str, Any]
    key_results: dict[str, Any] | None  # of the latest succeeded run


def key_parameters(spec: dict[str, Any]) -> dict[str, Any]:
    """Headline design numbers for tables; tolerant of stored specs from older versions."""
    bearings = spec.get("bearings") or []
    disks = (spec.get("rotor") or {}).get("disks") or []
    operating = spec.get("operating") or {}
    speeds = operating.get("speeds_rpm") or [operating.get("start_rpm"), operating.get("end_rpm")]
    speeds = [s for s in speeds if s is not None]
    return {
        "inner_clearance_um": [b.get("inner_clearance_um") for b in bearings],
        "outer_clearance_um": [b.get("outer_clearance_um") for b in bearings],
        "unbalance_gmm": sum(float(d.get("unbalance_gmm", 0.0)) for d in disks),
        "speed_min_rpm": min(speeds) if speeds else None,
        "speed_max_rpm": max(speeds) if speeds else None,
        "fidelity": (spec.get("analysis") or {}).get("fidelity", "quick"),
    }


class RunIn(BaseModel):
    fidelity: Literal["quick", "full"] | None = None
    fan_out: bool = Field(False, description="stepped run-ups only: one task per speed point, "
                          "each started from rest/equilibrium, run by any idle worker")


class Progress(BaseModel):
    fraction: float
    points_done: int
    n_points: int
    current_speed_rpm: float | None
    phase: str | None = Field(None, description="what a running run does besides computing "
                              "speed points: building its housing model, or waiting for "
                              "another worker's build of it; null while it computes them")


def _fan_out_phases(runs: list[RunRow]) -> dict[int, str]:
    """The phase of each running fanned-out run among ``runs``: its first running point's that
    has one, all in one small query (the point rows carry their results, so not loaded)."""
    ids = [r.id for r in runs if r.status == "running" and r.fan_out]
    session = object_session(runs[0]) if ids else None
    if session is None:
        return {}
    phases: dict[int, str] = {}
    for run_id, phase in session.execute(
            select(RunPointRow.run_id, RunPointRow.phase)
            .where(RunPointRow.run_id.in_(ids), RunPointRow.status == "running",
                   RunPointRow.phase.is_not(None))
            .order_by(RunPointRow.run_id, RunPointRow.idx)):
        if phase is not None:
            phases.setdefault(run_id, phase)
    return phases


def _phase(run: RunRow, fan_out_phases: dict[int, str]) -> str | None:
    """A running run's phase: its own, or its first running point's (fan-out)."""
    if run.status != "running":
        return None
    return fan_out_phases.get(run.id) if run.fan_out else run.phase


# what RunOut reads besides the run row, loaded with a list of runs in two more queries
# (not one query per run): the design's name, and the result's small columns
RUN_LIST_LOADS = (selectinload(RunRow.design).load_only(DesignRow.name),
                  selectinload(RunRow.result).load_only(RunResultRow.complete,
                                                        RunResultRow.n_points))


class RunOut(BaseModel):
    id: int
    design_id: int
    design_name: str
    fidelity: str
    status: str
    progress: Progress
    error: str | None
    attempts: int
    worker: str | None
    created_at: dt.datetime
    started_at: dt.datetime | None
    finished_at: dt.datetime | None
    wall_time_s: float | None
    has_results: bool
    results_complete: bool = Field(description="false while a serial run stores the speed "
                                   "points computed so far, and for a failed or cancelled "
                                   "run's partial results")
    results_points: int = Field(description="speed points in the stored result (the points "
                                "stored so far while a serial run goes on: it stores them at "
                                "most every few seconds, so this can lag progress.points_done)")
    key_results: dict[str, Any] | None
    fan_out: bool

    @classmethod
    def list_of(cls, runs: Iterable[RunRow]) -> list[RunOut]:
        """Several runs (their fan-out phases in one query, not one per run)."""
        rows = list(runs)
        phases = _fan_out_phases(rows)
        return [cls.of(r, phases) for r in rows]

    @classmethod
    def of(cls, run: RunRow, fan_out_phases: dict[int, str] | None = None) -> RunOut:
        if fan_out_phases is None:
            fan_out_phases = _fan_out_phases([run])
        return cls(
            id=run.id, design_id=run.design_id, design_name=run.design.name,
            fidelity=run.fidelity, status=run.status,
            progress=Progress(fraction=run.progress_fraction, points_done=run.points_done,
                              n_points=run.n_points, current_speed_rpm=run.current_speed_rpm,
                              phase=_phase(run, fan_out_phases)),
            error=run.error, attempts=run.attempts, worker=run.worker,
            created_at=utc(run.created_at), started_at=utc(run.started_at),
            finished_at=utc(run.finished_at), wall_time_s=run.wall_time_s,
            has_results=run.result is not None,
            results_complete=run.result is not None and bool(run.result.complete),
            results_points=_result_points(run.result),
            key_results=run.key_results,
            fan_out=bool(run.fan_out),
        )


def _result_points(result: RunResultRow | None) -> int:
    """The speed points of a stored result; from its summary where ``n_points`` is 0 (a
    result an older worker stored during a rolling upgrade: it did not write the column)."""
    if result is None:
        return 0
    return result.n_points or len(result.summary.get("speed_points") or [])


def design_out(row: DesignRow) -> DesignOut:
    return DesignOut(id=row.id, name=row.name, created_at=utc(row.created_at), spec=row.spec)
