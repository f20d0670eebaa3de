"""Celery tasks: thin adapters between the run rows and the engine."""

from __future__ import annotations

import logging
import socket
import threading
import time
import traceback
from typing import Any

from celery import Task
from celery.exceptions import SoftTimeLimitExceeded
from pydantic import ValidationError
from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import RunPointRow, RunRow
from backend.db.session import session_factory
from backend.settings import get_settings
from backend.spec import Design, format_errors
from worker.celery_app import celery_app
from worker.engine.results import RunupResult
from worker.partial import result_of_points

log = logging.getLogger(__name__)


@celery_app.task(name="ringwhirl.run_design", bind=True)
def run_design(self: Task, run_id: int) -> str:
    """Run one stored run: claim it, run the engine point by point, store what was computed."""
    settings = get_settings()
    with session_factory()() as session:
        run = repo.claim(session, run_id, f"{socket.gethostname()}:{self.request.hostname}",
                         settings.stale_heartbeat_s, settings.max_attempts)
        if run is None:
            return "skipped"
        try:
            design = Design.model_validate(run.design.spec)
        except ValidationError as exc:
            repo.finish(session, run, "failed", "invalid design: " + format_errors(exc))
            return "failed"
        design.analysis.fidelity = run.fidelity  # type: ignore[assignment]
        with _Heartbeat(run.id, None, settings.stale_heartbeat_s / 3.0):
            return _execute(session, run, design)


class _Heartbeat:
    """Touch the run (and point) row from a side thread while a long speed point computes, so
    that a live run never looks orphaned to the reconciler or to another worker."""

    def __init__(self, run_id: int, point_idx: int | None, period_s: float) -> None:
        self.run_id, self.point_idx, self.period_s = run_id, point_idx, max(period_s, 0.5)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True)

    def _beat(self) -> None:
        while not self._stop.wait(self.period_s):
            try:
                with session_factory()() as s:
                    repo.touch(s, self.run_id, self.point_idx)
            except Exception:  # noqa: BLE001 - a missed beat is retried next period
                log.warning("heartbeat of run %s failed", self.run_id, exc_info=True)

    def __enter__(self) -> _Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def _execute(session: Session, run: RunRow, design: Design) -> str:
    from worker.engine.runup import EngineFailure, RunCancelled, run_runup

    completed: list[Any] = []  # owned here, so nothing computed is lost on any failure

    def on_point(index: int, n_points: int, point: Any) -> None:
        completed.append(point)
        if n_points != run.n_points:  # a ramp reports its segments as points
            run.n_points = n_points
        repo.heartbeat(session, run, index + 1, None)

    def should_cancel() -> bool:
        session.refresh(run)
        return bool(run.cancel_requested)

    repo.heartbeat(session, run, 0, design.speed_points_rpm()[0])
    t0 = time.perf_counter()
    try:
        result = run_runup(design, on_point=on_point, should_cancel=should_cancel)
        repo.store_result(session, run, result.summary(), result.arrays(), complete=True)
    except EngineFailure as exc:
        return _end(session, run, design, completed, t0, "failed", exc.reason)
    except RunCancelled:
        return _end(session, run, design, completed, t0, "cancelled", "cancelled by user")
    except NotImplementedError as exc:
        return _end(session, run, design, completed, t0, "failed", f"not available: {exc}")
    except SoftTimeLimitExceeded:
        return _end(session, run, design, completed, t0, "failed",
                    f"time limit of {get_settings().run_time_limit_s} s reached")
    except Exception as exc:  # noqa: BLE001 - any engine bug ends the run, never the worker
        log.exception("run %s crashed", run.id)
        session.rollback()
        return _end(session, run, design, completed, t0, "failed",
                    f"internal error: {exc!r}\n{traceback.format_exc(limit=5)}")
    repo.finish(session, run, "succeeded")
    return "succeeded"


def _end(session: Session, run: RunRow, design: Design, completed: list[Any], t0: float,
         status: str, reason: str) -> str:
    """End a run that did not succeed, keeping the speed points completed before it."""
    try:
        if completed:
            partial = result_of_points(design, completed, time.perf_counter() - t0)
            repo.store_result(session, run, partial.summary(), partial.arrays(),
                              complete=False)
    except Exception:  # noqa: BLE001 - still end the run with its reason
        log.exception("storing the partial result of run %s failed", run.id)
        session.rollback()
    repo.finish(session, run, status, reason)
    return status


# --------------------------------------------------------------------------- fanned-out points
@celery_app.task(name="ringwhirl.run_point", bind=True)
def run_point(self: Task, run_id: int, idx: int) -> str:
    """One speed point of a fanned-out stepped run-up, started afresh (not from the previous
    point's state); the last point to end assembles the run's result."""
    settings = get_settings()
    with session_factory()() as session:
        worker = f"{socket.gethostname()}:{self.request.hostname}"
        point = repo.claim_point(session, run_id, idx, worker, settings.stale_heartbeat_s,
                                 settings.max_attempts)
        run = session.get(RunRow, run_id)
        if run is None:
            return "skipped"
        if point is not None:
            with _Heartbeat(run_id, idx, settings.stale_heartbeat_s / 3.0):
                _compute_point(session, run, point)
        if repo.take_assembly(session, run):
            try:
                _assemble(session, run)
            except Exception as exc:  # noqa: BLE001 - the point rows stay; the run ends
                log.exception("assembling run %s failed", run_id)
                session.rollback()
                repo.finish(session, run, "failed", f"assembling the points failed: {exc!r}")
            return "assembled"
        return "point done" if point is not None else "skipped"


def _compute_point(session: Session, run: RunRow, point: RunPointRow) -> None:
    from worker.engine.runup import EngineFailure

    try:
        design = Design.model_validate(run.design.spec)
    except ValidationError as exc:
        repo.end_point(session, point, "failed", "invalid design: " + format_errors(exc))
        return
    session.refresh(run)
    if run.cancel_requested or run.status in repo.TERMINAL:
        repo.end_point(session, point, "cancelled", "cancelled by user")
        return
    design.analysis.fidelity = run.fidelity  # type: ignore[assignment]
    try:
        result = _single_point(design, point.idx)
    except EngineFailure as exc:
        repo.end_point(session, point, "failed", f"{point.speed_rpm:.0f} rpm: {exc.reason}")
    except Exception as exc:  # noqa: BLE001 - a bug fails the point, not the worker
        log.exception("run %s point %s crashed", run.id, point.idx)
        repo.end_point(session, point, "failed", f"internal error: {exc!r}")
    else:
        repo.end_point(session, point, "succeeded", None, result.summary(), result.arrays())


def _single_point(design: Design, idx: int) -> RunupResult:
    """The engine on one speed point of the design, from the static equilibrium (full) or the
    centred state with the rings at the Petroff ratio (quick)."""
    from worker.engine.runup import run_speed_point

    t0 = time.perf_counter()
    point = run_speed_point(design, idx, start="equilibrium")
    return result_of_points(design, [point], time.perf_counter() - t0)


def _assemble(session: Session, run: RunRow) -> None:
    """Merge the stored points (in speed order) into the run's result and end the run."""
    points = sorted(run.points, key=lambda p: p.idx)
    done = [p for p in points if p.status == "succeeded" and p.summary is not None]
    pieces = [RunupResult.from_arrays(p.summary, repo.unpack_arrays(p.arrays_npz))
              for p in done if p.summary is not None and p.arrays_npz is not None]
    if pieces:
        merged = RunupResult(
            fidelity=pieces[0].fidelity, bearings=pieces[0].bearings,
            points=[pt for piece in pieces for pt in piece.points],
            wall_time_s=sum(p.wall_time_s or 0.0 for p in done),
            engine_version=pieces[0].engine_version, design_name=pieces[0].design_name,
            mode="stepped")
        repo.store_result(session, run, merged.summary(), merged.arrays(),
                          complete=len(done) == len(points))
    failed = [p for p in points if p.status == "failed"]
    if run.cancel_requested or any(p.status == "cancelled" for p in points):
        repo.finish(session, run, "cancelled", "cancelled by user")
    elif failed:
        repo.finish(session, run, "failed", "; ".join(p.error or "failed" for p in failed))
    else:
        repo.finish(session, run, "succeeded")
