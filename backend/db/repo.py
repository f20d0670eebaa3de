"""Run state transitions, shared by the API and the worker. The database is the source of
truth: a run is claimed atomically (so a duplicate or redelivered message is harmless), progress
and heartbeats live on its row, and results are stored even when a run fails part-way.

Every write a worker makes for a run or a point is fenced by the claim it holds (a
:class:`Lease` / :class:`PointLease`: the attempt number its claim produced, or the assembly
number of a fanned-out run): the UPDATE carries that number in its WHERE clause, so a worker
that was presumed dead and superseded by a later attempt writes nothing; it gets
:class:`Superseded` and stops."""

from __future__ import annotations

import datetime as dt
import hashlib
import io
import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy import ColumnElement, delete, func, or_, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, undefer

from backend.db.models import (
    DesignRow,
    HousingBuildRow,
    HousingFileRow,
    ImportedHousingRow,
    RunPointRow,
    RunResultRow,
    RunRow,
    utc,
    utcnow,
)

TERMINAL = ("succeeded", "failed", "cancelled")
ACTIVE = ("queued", "running", "assembling")
_FETCH = {"synchronize_session": "fetch"}  # in-session rows follow only the rows really updated


class Superseded(Exception):  # noqa: N818 - a state, not an error: the worker stops quietly
    """The lease a worker wrote under is no longer the run's (or point's) current one: a later
    attempt claimed it after its heartbeat went stale, or the run was ended without it."""


@dataclass(frozen=True)
class Lease:
    """A worker's hold on a run: attempt ``number`` of a serial run (``runs.attempts`` after
    its claim), or assembly ``number`` of a fanned-out run (``runs.assembly_attempts``)."""

    run_id: int
    number: int
    assembling: bool = False

    @classmethod
    def of(cls, run: RunRow) -> Lease:
        """The lease a successful :func:`claim` just produced."""
        return cls(run.id, run.attempts)

    def holds(self) -> ColumnElement[bool]:
        """SQL: the run row is still this lease's."""
        if self.assembling:
            return ((RunRow.id == self.run_id) & (RunRow.status == "assembling")
                    & (RunRow.assembly_attempts == self.number))
        return ((RunRow.id == self.run_id) & (RunRow.status == "running")
                & (RunRow.attempts == self.number))


@dataclass(frozen=True)
class PointLease:
    """A worker's hold on one speed point of a fanned-out run (``run_points.attempts``)."""

    run_id: int
    idx: int
    number: int

    @classmethod
    def of(cls, point: RunPointRow) -> PointLease:
        return cls(point.run_id, point.idx, point.attempts)

    def holds(self) -> ColumnElement[bool]:
        return ((RunPointRow.run_id == self.run_id) & (RunPointRow.idx == self.idx)
                & (RunPointRow.status == "running") & (RunPointRow.attempts == self.number))


def _update_held(session: Session, lease: Lease | PointLease, **values: Any) -> bool:
    """One UPDATE of the row ``lease`` holds (the run's, or the point's; not committed);
    whether it still held it."""
    table = RunPointRow if isinstance(lease, PointLease) else RunRow
    res = session.execute(update(table).where(lease.holds()).values(**values)
                          .execution_options(**_FETCH))
    return res.rowcount == 1  # type: ignore[attr-defined]


def _fenced(session: Session, lease: Lease | PointLease, **values: Any) -> None:
    """``_update_held`` (not committed); Superseded, rolled back, if the lease lost its row."""
    if not _update_held(session, lease, **values):
        session.rollback()
        raise Superseded(f"run {lease.run_id}: lease {lease} is no longer current")


def db_now(session: Session) -> dt.datetime:
    """The time by which every claim, heartbeat and staleness test is written and judged: the
    PostgreSQL server's clock (workers on several machines share it, whereas their own clocks
    may differ by more than a stale threshold, which would let a fast clock take a live run or
    build claim over), this machine's clock on SQLite (one machine)."""
    if session.get_bind().dialect.name == "postgresql":
        now = session.scalar(select(func.clock_timestamp()))
        assert isinstance(now, dt.datetime)
        # in UTC: psycopg gives the session's time zone, and Python's arithmetic on a zone with
        # daylight saving is wall-clock arithmetic (an hour off across the change)
        return now.astimezone(dt.UTC)
    return utcnow()


def _wall_time(session: Session, started_col: Any, *where: Any, now: dt.datetime
               ) -> dict[str, float]:
    """{"wall_time_s": now − started} from the row's start time ({} before it started)."""
    started = session.scalar(select(started_col).where(*where))
    if started is None:
        return {}
    return {"wall_time_s": (now - utc(started)).total_seconds()}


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
    now = db_now(session)
    run = RunRow(design_id=design.id, fidelity=fidelity, status="queued", created_at=now,
                 n_points=len(speeds_rpm), enqueued_at=now, fan_out=int(fan_out))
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
    now = db_now(session)
    stale = now - dt.timedelta(seconds=stale_heartbeat_s)
    res = session.execute(
        update(RunRow)
        .where(RunRow.id == run_id)
        .where(or_(RunRow.status == "queued",
                   (RunRow.status == "running") & (RunRow.heartbeat_at < stale)))
        .where(RunRow.cancel_requested == 0)
        .where(RunRow.attempts < max_attempts)
        .values(status="running", attempts=RunRow.attempts + 1, worker=worker,
                started_at=now, heartbeat_at=now, error=None, phase=None)
        .execution_options(**_FETCH)
    )
    session.commit()
    run = session.get(RunRow, run_id, populate_existing=True)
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
                          .values(status=status, error=error, finished_at=db_now(session))
                          .execution_options(**_FETCH))
    session.commit()
    return res.rowcount == 1  # type: ignore[attr-defined]


def heartbeat(session: Session, lease: Lease, points_done: int, n_points: int,
              current_speed_rpm: float | None) -> None:
    """Write progress under ``lease``.

    Raises :class:`Superseded` (nothing written) when the lease is no longer the run's."""
    _fenced(session, lease, points_done=points_done, n_points=n_points,
            progress_fraction=points_done / max(n_points, 1),
            current_speed_rpm=current_speed_rpm, heartbeat_at=db_now(session))
    session.commit()


def set_phase(session: Session, lease: Lease | PointLease, phase: str | None) -> None:
    """Say what the run (or the fanned-out point) does besides computing speed points
    (``phase``: building its housing, waiting for another machine's build), None once it
    computes them; for the run page. Nothing is written once the lease is lost (no error:
    the next fenced write raises). A claim and the end clear it."""
    _update_held(session, lease, phase=phase)
    session.commit()


def cancel_requested(session: Session, lease: Lease) -> bool:
    """Whether a cancel has been requested for the run ``lease`` holds (one fresh read).

    Raises :class:`Superseded` when the lease is no longer the run's."""
    session.commit()  # a fresh snapshot, not the one of the last read
    flag = session.scalar(select(RunRow.cancel_requested).where(lease.holds()))
    if flag is None:
        raise Superseded(f"run {lease.run_id}: {lease} lost while computing")
    return bool(flag)


def still_holds(session: Session, lease: Lease) -> bool:
    """True while ``lease`` is the run's current one (a read; writes are fenced anyway)."""
    session.commit()  # a fresh snapshot, not the one of the last read
    return session.scalar(select(func.count()).select_from(RunRow).where(lease.holds())) == 1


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
                 arrays: dict[str, np.ndarray], complete: bool, lease: Lease | None = None
                 ) -> None:
    """Store (or replace) the run's result. Under ``lease`` (every worker write) the run row is
    updated first, conditionally, in the same transaction: a superseded lease stores nothing
    (:class:`Superseded`), and a takeover waits for this transaction (row lock / SQLite's write
    lock), so a stored result always belongs to the lease current when it was written."""
    blob = pack_arrays(arrays)
    if lease is not None:
        _fenced(session, lease, key_results=key_results(summary), heartbeat_at=db_now(session))
    else:
        run.key_results = key_results(summary)
    n_points = len(summary.get("speed_points") or [])
    existing = session.get(RunResultRow, run.id)
    if existing is None:
        session.add(RunResultRow(run_id=run.id, summary=summary, arrays_npz=blob,
                                 complete=int(complete), n_points=n_points))
    else:
        existing.summary, existing.arrays_npz = summary, blob
        existing.complete, existing.n_points = int(complete), n_points
    session.commit()


def finish(session: Session, lease: Lease, status: str, error: str | None = None) -> None:
    """End the run under ``lease``; :class:`Superseded` (nothing written) if it lost it."""
    now = db_now(session)
    values: dict[str, Any] = {"status": status, "error": error, "finished_at": now,
                              "phase": None}
    values.update(_wall_time(session, RunRow.started_at, RunRow.id == lease.run_id, now=now))
    if status == "succeeded":
        values["progress_fraction"] = 1.0
    _fenced(session, lease, **values)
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


def touch(session: Session, lease: Lease | PointLease) -> bool:
    """Heartbeat while a long speed point computes (called from a side thread); False (nothing
    written) once the lease has been superseded. A point's beat also keeps its run fresh."""
    now = db_now(session)
    held = _update_held(session, lease, heartbeat_at=now)
    if held and isinstance(lease, PointLease):
        session.execute(update(RunRow)
                        .where(RunRow.id == lease.run_id, RunRow.status == "running")
                        .values(heartbeat_at=now).execution_options(**_FETCH))
    session.commit()
    return held


def runs_to_reconcile(session: Session, stale_queued_s: int, stale_heartbeat_s: int
                      ) -> list[RunRow]:
    """Runs the broker may have lost: never published (``enqueued_at`` NULL), queued for long,
    or running with a stale heartbeat."""
    now = db_now(session)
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
    now = db_now(session)
    stale = now - dt.timedelta(seconds=stale_heartbeat_s)
    res = session.execute(
        update(RunPointRow)
        .where(RunPointRow.run_id == run_id, RunPointRow.idx == idx)
        .where(or_(RunPointRow.status == "queued",
                   (RunPointRow.status == "running") & (RunPointRow.heartbeat_at < stale)))
        .where(RunPointRow.attempts < max_attempts)
        .values(status="running", attempts=RunPointRow.attempts + 1, worker=worker,
                started_at=now, heartbeat_at=now, error=None, phase=None)
        .execution_options(**_FETCH)
    )
    session.execute(
        update(RunRow).where(RunRow.id == run_id, RunRow.status == "queued")
        .values(status="running", started_at=now, heartbeat_at=now, attempts=1, worker=worker)
        .execution_options(**_FETCH)
    )
    session.commit()
    point = session.get(RunPointRow, (run_id, idx), populate_existing=True)
    if res.rowcount != 1:  # type: ignore[attr-defined]
        # out of attempts and nobody on it: end the point so that the run can be assembled
        if (point is not None and point.status not in TERMINAL
                and point.attempts >= max_attempts):
            res = session.execute(
                update(RunPointRow)
                .where(RunPointRow.run_id == run_id, RunPointRow.idx == idx)
                .where(or_(RunPointRow.status == "queued", RunPointRow.heartbeat_at < stale))
                .values(status="failed", finished_at=now,
                        error=f"gave up after {point.attempts} attempts (worker lost)")
                .execution_options(**_FETCH))
            session.commit()
        return None
    return point


def end_point(session: Session, lease: PointLease, status: str, error: str | None = None,
              summary: dict[str, Any] | None = None,
              arrays: dict[str, np.ndarray] | None = None) -> None:
    """End a point under ``lease`` (with its result), then update the run's progress.

    Raises :class:`Superseded` (nothing written) when a later attempt holds the point."""
    now = db_now(session)
    values: dict[str, Any] = {"status": status, "error": error, "finished_at": now,
                              "phase": None}
    values.update(_wall_time(session, RunPointRow.started_at, RunPointRow.run_id == lease.run_id,
                             RunPointRow.idx == lease.idx, now=now))
    if summary is not None and arrays is not None:
        values["summary"], values["arrays_npz"] = summary, pack_arrays(arrays)
    _fenced(session, lease, **values)
    session.commit()
    points = session.execute(select(RunPointRow.status, RunPointRow.speed_rpm)
                             .where(RunPointRow.run_id == lease.run_id)
                             .order_by(RunPointRow.idx)).all()
    n_ended = sum(1 for p in points if p.status in TERMINAL)
    running = [p.speed_rpm for p in points if p.status == "running"]
    session.execute(update(RunRow).where(RunRow.id == lease.run_id, RunRow.status == "running")
                    .values(points_done=n_ended, progress_fraction=n_ended / max(len(points), 1),
                            current_speed_rpm=running[0] if running else None,
                            heartbeat_at=db_now(session))
                    .execution_options(**_FETCH))
    session.commit()


def take_assembly(session: Session, run: RunRow) -> Lease | None:
    """The assembly lease, for exactly one caller, once every point of a fanned-out run has
    ended (None for everybody else)."""
    statuses = session.scalars(select(RunPointRow.status).where(RunPointRow.run_id == run.id))
    if any(st not in TERMINAL for st in statuses):
        return None
    number = session.scalar(
        update(RunRow).where(RunRow.id == run.id, RunRow.status == "running")
        .values(status="assembling", assembly_attempts=RunRow.assembly_attempts + 1,
                heartbeat_at=db_now(session))
        .returning(RunRow.assembly_attempts).execution_options(**_FETCH)
    )
    session.commit()
    return None if number is None else Lease(run.id, number, assembling=True)


def reopen_assembly(session: Session, run_id: int, stale_heartbeat_s: int) -> bool:
    """A fanned-out run whose assembler died (stale heartbeat while assembling) goes back to
    running so that a point task takes the assembly anew (with the next assembly number)."""
    stale = db_now(session) - dt.timedelta(seconds=stale_heartbeat_s)
    res = session.execute(update(RunRow)
                          .where(RunRow.id == run_id, RunRow.status == "assembling",
                                 RunRow.heartbeat_at < stale)
                          .values(status="running").execution_options(**_FETCH))
    session.commit()
    return res.rowcount == 1  # type: ignore[attr-defined]


def stale_points(session: Session, run: RunRow) -> list[RunPointRow]:
    """Points of a fanned-out run that have not ended (their messages may be lost)."""
    session.refresh(run)
    return [p for p in run.points if p.status not in TERMINAL]


def housing_file(session: Session, name: str) -> HousingFileRow | None:
    """The shared built housing of that cache file name (its blob loaded), if any worker
    published it; marks it used (``prune_housing_files`` drops the least recently used)."""
    row = session.get(HousingFileRow, name, options=[undefer(HousingFileRow.npz)])
    return _used(session, row)


def mark_housing_used(session: Session, name: str) -> str | None:
    """Mark the shared housing of that name used (without reading its blob); its SHA-256, or
    None if none is published under that name."""
    row = _used(session, session.get(HousingFileRow, name))
    return None if row is None else row.sha256


def _used(session: Session, row: HousingFileRow | None) -> HousingFileRow | None:
    if row is not None:
        row.used_at = db_now(session)
        session.commit()
    return row


def prune_housing_files(session: Session, budget_bytes: float) -> list[str]:
    """Delete the least recently used shared housings until the rest fit ``budget_bytes``
    (≤ 0: keep all); the names deleted. A worker that wanted one builds it again."""
    if budget_bytes <= 0:
        return []
    rows = session.execute(select(HousingFileRow.name, HousingFileRow.size_bytes)
                           .order_by(HousingFileRow.used_at.desc())).all()
    total, drop = 0, []
    for k, (name, size) in enumerate(rows):  # most recently used first
        total += size
        if k > 0 and total > budget_bytes:  # (the most recent one always stays)
            drop.append(name)
    if drop:
        session.execute(delete(HousingFileRow).where(HousingFileRow.name.in_(drop)))
        session.commit()
    return drop


def publish_housing_file(session: Session, name: str, npz: bytes, sidecar: str,
                         created_by: str) -> bool:
    """Publish a built housing; False if another worker published it first (the same inputs,
    code and solver: either copy serves)."""
    now = db_now(session)
    session.add(HousingFileRow(name=name, npz=npz, sidecar=sidecar, size_bytes=len(npz),
                               sha256=hashlib.sha256(npz).hexdigest(), created_by=created_by,
                               created_at=now, used_at=now))
    try:
        session.commit()
    except IntegrityError:
        session.rollback()
        return False
    return True


def claim_housing_build(session: Session, name: str, builder: str, stale_s: float
                        ) -> str | None:
    """Claim the build of the housing ``name`` for ``builder``: None when it is now
    ``builder``'s (no claim there, or a claim whose heartbeat is older than ``stale_s``: its
    builder died), else the builder holding it."""
    for _ in range(3):  # (a claim that ends between the insert and the read is claimed again)
        try:
            now = db_now(session)
            session.add(HousingBuildRow(name=name, builder=builder, started_at=now,
                                        heartbeat_at=now))
            session.commit()
            return None
        except IntegrityError:
            session.rollback()
        except BaseException:  # (a time limit: no pending claim left for a later commit)
            session.rollback()
            raise
        now = db_now(session)
        res = session.execute(
            update(HousingBuildRow)
            .where(HousingBuildRow.name == name,
                   HousingBuildRow.heartbeat_at < now - dt.timedelta(seconds=stale_s))
            .values(builder=builder, started_at=now, heartbeat_at=now))
        session.commit()
        if res.rowcount == 1:  # type: ignore[attr-defined]
            return None
        holder = session.scalar(select(HousingBuildRow.builder)
                                .where(HousingBuildRow.name == name))
        if holder is not None:
            return holder
    return "another worker"  # (claims coming and going: the caller asks again later)


def beat_housing_build(session: Session, name: str, builder: str) -> bool:
    """Renew ``builder``'s claim on the build of ``name``; False if it no longer holds it."""
    res = session.execute(update(HousingBuildRow)
                          .where(HousingBuildRow.name == name, HousingBuildRow.builder == builder)
                          .values(heartbeat_at=db_now(session)))
    session.commit()
    return res.rowcount == 1  # type: ignore[attr-defined]


def release_housing_build(session: Session, name: str, builder: str) -> None:
    """End ``builder``'s claim on the build of ``name`` (published, or the build failed)."""
    session.execute(delete(HousingBuildRow)
                    .where(HousingBuildRow.name == name, HousingBuildRow.builder == builder))
    session.commit()


# --------------------------------------------------------------------------- imported housings
def add_imported_housing(session: Session, name: str, npz: bytes, info: dict[str, Any]
                         ) -> tuple[ImportedHousingRow, bool]:
    """Store an uploaded housing under its SHA-256 (the row, and whether it is new: the same
    file uploaded again is the same housing)."""
    sha = hashlib.sha256(npz).hexdigest()
    row = session.get(ImportedHousingRow, sha)
    if row is not None:
        return row, False
    row = ImportedHousingRow(sha256=sha, name=name, npz=npz, size_bytes=len(npz), info=info,
                             created_at=db_now(session))
    session.add(row)
    try:
        session.commit()
    except IntegrityError:  # (the same file uploaded at the same moment)
        session.rollback()
        existing = session.get(ImportedHousingRow, sha)
        assert existing is not None
        return existing, False
    return row, True


def imported_housing(session: Session, sha256: str) -> ImportedHousingRow | None:
    """The uploaded housing of that SHA-256 (its blob loads on access)."""
    return session.get(ImportedHousingRow, sha256)
