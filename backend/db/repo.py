"""Run state transitions, shared by the API and the worker. The database is the source of
truth: a run is claimed atomically (so a duplicate or redelivered message is harmless), progress
and heartbeats live on its row, and results are stored even when a run fails part-way."""

from __future__ import annotations

import datetime as dt
import hashlib
import io
import json
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from sqlalchemy import or_, select, update
from sqlalchemy.orm import Session

from backend.db.models import DesignRow, RunPointRow, RunResultRow, RunRow, utcnow

TERMINAL = ("succeeded", "failed", "cancelled")
ACTIVE = ("queued", "running", "assembling")


def spec_sha256(spec: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


def add_design(session: Session, name: str, spec: dict[str, Any]) -> DesignRow:
    row = DesignRow(name=name, spec=spec, spec_sha256=spec_sha256(spec))
    session.add(row)
    session.commit()
    return row


def add_run(session: Session, design: DesignRow, fidelity: str, speeds_rpm: list[float],
            fan_out: bool = False) -> RunRow:
    """A queued run; with ``fan_out`` one queued point row per speed."""
    run = RunRow(design_id=design.id, fidelity=fidelity, status="queued",
                 n_points=len(speeds_rpm), enqueued_at=utcnow(), fan_out=int(fan_out))
    if fan_out:
        run.points = [RunPointRow(idx=i, speed_rpm=s, status="queued", attempts=0)
                      for i, s in enumerate(speeds_rpm)]
    session.add(run)
    session.commit()
    return run


def claim(session: Session, run_id: int, worker: str, stale_heartbeat_s: int,
          max_attempts: int) -> RunRow | None:
    """Mark a run running if it is queued, or running with a stale heartbeat (its worker died).

    Returns None when another worker has it, it has ended, or it ran out of attempts (then it is
    marked failed with that reason)."""
    now = utcnow()
    stale = now - dt.timedelta(seconds=stale_heartbeat_s)
    res = session.execute(
        update(RunRow)
        .where(RunRow.id == run_id)
        .where(or_(RunRow.status == "queued",
                   (RunRow.status == "running") & (RunRow.heartbeat_at < stale)))
        .where(RunRow.cancel_requested == 0)
        .where(RunRow.attempts < max_attempts)
        .values(status="running", attempts=RunRow.attempts + 1, worker=worker,
                started_at=now, heartbeat_at=now, error=None)
    )
    session.commit()
    run = session.get(RunRow, run_id)
    if run is None:
        return None
    if res.rowcount != 1:  # type: ignore[attr-defined]
        # Nobody is working on it (queued, or running with a stale heartbeat) and it cannot be
        # taken: end it, conditionally, so a live worker's run is never touched.
        orphan = or_(RunRow.status == "queued",
                     (RunRow.status == "running") & (RunRow.heartbeat_at < stale))
        if run.cancel_requested:
            _end_if(session, run_id, orphan, "cancelled", "cancelled before it ran")
        elif run.attempts >= max_attempts:
            _end_if(session, run_id, orphan, "failed",
                    f"gave up after {run.attempts} attempts (worker lost each time)")
        return None
    return run


def _end_if(session: Session, run_id: int, condition: Any, status: str, error: str) -> bool:
    """End a run only while ``condition`` holds (an atomic UPDATE, safe against a live worker)."""
    res = session.execute(update(RunRow).where(RunRow.id == run_id).where(condition)
                          .values(status=status, error=error, finished_at=utcnow()))
    session.commit()
    return res.rowcount == 1  # type: ignore[attr-defined]


def heartbeat(session: Session, run: RunRow, points_done: int, current_speed_rpm: float | None
              ) -> bool:
    """Write progress; return True when a cancel has been requested."""
    session.refresh(run)
    run.points_done = points_done
    run.progress_fraction = points_done / max(run.n_points, 1)
    run.current_speed_rpm = current_speed_rpm
    run.heartbeat_at = utcnow()
    session.commit()
    return bool(run.cancel_requested)


def pack_arrays(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]  # numpy stub: **kwds
    return buf.getvalue()


def unpack_arrays(blob: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(blob), allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def key_results(summary: dict[str, Any]) -> dict[str, Any]:
    """Headline numbers of a run for tables: extremes over the speed points."""
    pts = summary.get("speed_points") or []
    if not pts:
        return {}

    def extreme(fn: Callable[[Iterable[float]], float], key: str) -> float:
        return float(fn(v for p in pts for v in p[key]))

    rotor_1x = [v for p in pts for v in (p.get("rotor_velocity_1x_mm_s") or {}).values()]
    housing_1x = [p["housing_velocity_1x_mm_s"] for p in pts
                  if p.get("housing_velocity_1x_mm_s") is not None]
    return {
        "speed_max_rpm": max(p["speed_rpm"] for p in pts),
        "peak_pressure_inner_max_MPa": extreme(max, "peak_pressure_inner_MPa"),
        "peak_pressure_outer_max_MPa": extreme(max, "peak_pressure_outer_MPa"),
        "ring_speed_ratio_min": extreme(min, "ring_speed_ratio"),
        "ring_speed_ratio_max": extreme(max, "ring_speed_ratio"),
        "h_min_inner_um": extreme(min, "h_min_inner_um"),
        "rotor_velocity_1x_max_mm_s": max(rotor_1x) if rotor_1x else None,
        "housing_velocity_1x_max_mm_s": max(housing_1x) if housing_1x else None,
    }


def store_result(session: Session, run: RunRow, summary: dict[str, Any],
                 arrays: dict[str, np.ndarray], complete: bool) -> None:
    run.key_results = key_results(summary)
    blob = pack_arrays(arrays)
    existing = session.get(RunResultRow, run.id)
    if existing is None:
        session.add(RunResultRow(run_id=run.id, summary=summary, arrays_npz=blob,
                                 complete=int(complete)))
    else:
        existing.summary, existing.arrays_npz, existing.complete = summary, blob, int(complete)
    session.commit()


def finish(session: Session, run: RunRow, status: str, error: str | None = None) -> None:
    run.status = status
    run.error = error
    run.finished_at = utcnow()
    if run.started_at is not None:
        start = run.started_at if run.started_at.tzinfo else run.started_at.replace(tzinfo=dt.UTC)
        run.wall_time_s = (run.finished_at - start).total_seconds()
    if status == "succeeded":
        run.progress_fraction = 1.0
    session.commit()


def request_cancel(session: Session, run: RunRow) -> RunRow:
    """Flag the cancel; a run nobody has claimed yet ends at once (atomically: a worker that
    claims it in between sees the flag between speed points instead)."""
    session.execute(update(RunRow).where(RunRow.id == run.id)
                    .where(RunRow.status.not_in(TERMINAL)).values(cancel_requested=1))
    session.commit()
    _end_if(session, run.id, RunRow.status == "queued", "cancelled", "cancelled before it ran")
    session.refresh(run)
    return run


def touch(session: Session, run_id: int, point_idx: int | None = None) -> None:
    """Heartbeat while a long speed point computes (called from a side thread)."""
    now = utcnow()
    session.execute(update(RunRow).where(RunRow.id == run_id, RunRow.status == "running")
                    .values(heartbeat_at=now))
    if point_idx is not None:
        session.execute(update(RunPointRow)
                        .where(RunPointRow.run_id == run_id, RunPointRow.idx == point_idx,
                               RunPointRow.status == "running")
                        .values(heartbeat_at=now))
    session.commit()


def runs_to_reconcile(session: Session, stale_queued_s: int, stale_heartbeat_s: int
                      ) -> list[RunRow]:
    """Runs the broker may have lost: never published (``enqueued_at`` NULL), queued for long,
    or running with a stale heartbeat."""
    now = utcnow()
    q = select(RunRow).where(or_(
        (RunRow.status == "queued")
        & (RunRow.enqueued_at.is_(None)
           | (RunRow.enqueued_at < now - dt.timedelta(seconds=stale_queued_s))),
        RunRow.status.in_(("running", "assembling"))
        & (RunRow.heartbeat_at < now - dt.timedelta(seconds=stale_heartbeat_s)),
    ))
    return list(session.scalars(q))


# --------------------------------------------------------------------------- fanned-out points
def claim_point(session: Session, run_id: int, idx: int, worker: str, stale_heartbeat_s: int,
                max_attempts: int) -> RunPointRow | None:
    """Claim one speed point of a fanned-out run (atomic, like :func:`claim`); the run itself
    becomes running with the first claimed point."""
    now = utcnow()
    stale = now - dt.timedelta(seconds=stale_heartbeat_s)
    res = session.execute(
        update(RunPointRow)
        .where(RunPointRow.run_id == run_id, RunPointRow.idx == idx)
        .where(or_(RunPointRow.status == "queued",
                   (RunPointRow.status == "running") & (RunPointRow.heartbeat_at < stale)))
        .where(RunPointRow.attempts < max_attempts)
        .values(status="running", attempts=RunPointRow.attempts + 1, worker=worker,
                started_at=now, heartbeat_at=now, error=None)
    )
    session.execute(
        update(RunRow).where(RunRow.id == run_id, RunRow.status == "queued")
        .values(status="running", started_at=now, heartbeat_at=now, attempts=1, worker=worker)
    )
    session.commit()
    point = session.get(RunPointRow, (run_id, idx))
    if res.rowcount != 1:  # type: ignore[attr-defined]
        # out of attempts and nobody on it: end the point so that the run can be assembled
        if (point is not None and point.status not in TERMINAL
                and point.attempts >= max_attempts):
            res = session.execute(
                update(RunPointRow)
                .where(RunPointRow.run_id == run_id, RunPointRow.idx == idx)
                .where(or_(RunPointRow.status == "queued", RunPointRow.heartbeat_at < stale))
                .values(status="failed", finished_at=now,
                        error=f"gave up after {point.attempts} attempts (worker lost)"))
            session.commit()
        return None
    return point


def end_point(session: Session, point: RunPointRow, status: str, error: str | None = None,
              summary: dict[str, Any] | None = None,
              arrays: dict[str, np.ndarray] | None = None) -> None:
    point.status, point.error = status, error
    point.finished_at = utcnow()
    if point.started_at is not None:
        start = point.started_at if point.started_at.tzinfo else point.started_at.replace(
            tzinfo=dt.UTC)
        point.wall_time_s = (point.finished_at - start).total_seconds()
    if summary is not None and arrays is not None:
        point.summary, point.arrays_npz = summary, pack_arrays(arrays)
    session.commit()
    run = point.run
    session.refresh(run)
    ended = [p for p in run.points if p.status in TERMINAL]
    run.points_done = len(ended)
    run.progress_fraction = len(ended) / max(run.n_points, 1)
    running = [p.speed_rpm for p in run.points if p.status == "running"]
    run.current_speed_rpm = running[0] if running else None
    run.heartbeat_at = utcnow()
    session.commit()


def take_assembly(session: Session, run: RunRow) -> bool:
    """True for exactly one caller once every point of a fanned-out run has ended."""
    session.refresh(run)
    if any(p.status not in TERMINAL for p in run.points):
        return False
    res = session.execute(
        update(RunRow).where(RunRow.id == run.id, RunRow.status == "running")
        .values(status="assembling")
    )
    session.commit()
    return res.rowcount == 1  # type: ignore[attr-defined]


def stale_points(session: Session, run: RunRow) -> list[RunPointRow]:
    """Points of a fanned-out run that have not ended (their messages may be lost)."""
    session.refresh(run)
    return [p for p in run.points if p.status not in TERMINAL]
