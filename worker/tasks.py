"""Celery tasks: thin adapters between the run rows and the engine."""

from __future__ import annotations

import logging
import socket
import time
import traceback

from celery import Task
from pydantic import ValidationError
from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import RunPointRow, RunRow
from backend.db.session import session_factory
from backend.settings import get_settings
from backend.spec import Design, format_errors
from worker.celery_app import celery_app
from worker.engine.results import RunupResult
from worker.partial import partial_result, result_of_points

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
        return _execute(session, run, design)


def _execute(session: Session, run: RunRow, design: Design) -> str:
    from worker.engine.runup import EngineFailure, RunCancelled, run_runup

    def on_point(index: int, n_points: int, point: object) -> None:
        next_speed = None
        speeds = design.speed_points_rpm()
        if index + 1 < len(speeds):
            next_speed = speeds[index + 1]
        repo.heartbeat(session, run, index + 1, next_speed)

    def should_cancel() -> bool:
        session.refresh(run)
        return bool(run.cancel_requested)

    repo.heartbeat(session, run, 0, design.speed_points_rpm()[0])
    t0 = time.perf_counter()
    try:
        result = run_runup(design, on_point=on_point, should_cancel=should_cancel)
    except EngineFailure as exc:
        _store_partial(session, run, design, exc, time.perf_counter() - t0)
        repo.finish(session, run, "failed", exc.reason)
        return "failed"
    except RunCancelled as exc:
        _store_partial(session, run, design, exc, time.perf_counter() - t0)
        repo.finish(session, run, "cancelled", "cancelled by user")
        return "cancelled"
    except NotImplementedError as exc:
        repo.finish(session, run, "failed", f"not available: {exc}")
        return "failed"
    except Exception as exc:  # noqa: BLE001 - any engine bug ends the run, never the worker
        log.exception("run %s crashed", run.id)
        repo.finish(session, run, "failed",
                    f"internal error: {exc!r}\n{traceback.format_exc(limit=5)}")
        return "failed"
    repo.store_result(session, run, result.summary(), result.arrays(), complete=True)
    repo.finish(session, run, "succeeded")
    return "succeeded"


def _store_partial(session: Session, run: RunRow, design: Design, exc: BaseException,
                   wall_time_s: float) -> None:
    """Keep the speed points completed before a failure or a cancel."""
    partial = partial_result(design, exc, wall_time_s)
    if partial is not None:
        repo.store_result(session, run, partial.summary(), partial.arrays(), complete=False)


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
            _compute_point(session, run, point)
        if repo.take_assembly(session, run):
            _assemble(session, run)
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
