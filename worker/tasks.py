"""Celery tasks: thin adapters between the run rows and the engine."""

from __future__ import annotations

import logging
import socket
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from celery import Task
from celery.exceptions import SoftTimeLimitExceeded
from pydantic import ValidationError
from sqlalchemy import select
from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import RunPointRow, RunRow
from backend.db.session import session_factory
from backend.settings import get_settings
from backend.spec import Design, format_errors
from worker import imported_housings
from worker.celery_app import celery_app
from worker.engine.results import RunupResult
from worker.housing_store import shared_housing
from worker.partial import housing_modes, result_of_points
from worker.periodic import Periodic

log = logging.getLogger(__name__)


@celery_app.task(name="ringwhirl.run_design", bind=True)
def run_design(self: Task, run_id: int) -> str:
    """Run one stored run: claim it, run the engine point by point, store what was computed.

    Every write is fenced by the claim's attempt number: once a later attempt has taken the run
    over (this worker was presumed dead), nothing more is written and the task ends quietly."""
    settings = get_settings()
    with session_factory()() as session:
        run = repo.claim(session, run_id, f"{socket.gethostname()}:{self.request.hostname}",
                         settings.stale_heartbeat_s, settings.max_attempts)
        if run is None:
            return "skipped"
        lease = repo.Lease.of(run)
        try:
            try:
                design = Design.model_validate(run.design.spec)
            except ValidationError as exc:
                repo.finish(session, lease, "failed", "invalid design: " + format_errors(exc))
                return "failed"
            design.analysis.fidelity = run.fidelity  # type: ignore[assignment]
            with _Heartbeat(lease, settings.stale_heartbeat_s / 3.0) as beat:
                return _execute(session, run, lease, beat, design)
        except repo.Superseded as exc:
            return _superseded(exc)


def _superseded(exc: repo.Superseded) -> str:
    """A later attempt owns the run (or point): stop without writing, without a failure."""
    log.warning("superseded, stopping without writing: %s", exc)
    return "superseded"


class _Heartbeat(Periodic):
    """Touch the run (and point) row from a side thread while a long speed point computes, so
    that a live run never looks orphaned to the reconciler or to another worker. A beat that
    finds the lease superseded stops beating and sets ``lost`` (the task stops at the next
    speed point)."""

    def __init__(self, lease: repo.Lease | repo.PointLease, period_s: float) -> None:
        super().__init__(max(period_s, 0.5))
        self.lease = lease
        self.lost = threading.Event()

    def beat(self) -> bool:
        try:
            with session_factory()() as s:
                if not repo.touch(s, self.lease):
                    log.warning("heartbeat: %s superseded", self.lease)
                    self.lost.set()
                    return False
        except Exception:  # noqa: BLE001 - a missed beat is retried next period
            log.warning("heartbeat of %s failed", self.lease, exc_info=True)
        return True


SO_FAR_MIN_INTERVAL_S = 5.0  # a serial run's points-so-far store, at most this often


def speed_in_progress(design: Design, done: int, n: int) -> float | None:
    """The speed [rpm] the run computes once ``done`` of its ``n`` points (a ramp: segments)
    are complete: a stepped run-up's next speed point; a ramp's speed where its next segment
    starts (segments of equal duration, linear in time); None when all are done."""
    if done >= n:
        return None
    speeds = design.speed_points_rpm()
    if design.operating.mode == "stepped":
        return speeds[done]
    return speeds[0] + (speeds[-1] - speeds[0]) * done / n


def _store_so_far(session: Session, run: RunRow, lease: repo.Lease, design: Design,
                  completed: list[Any], t0: float) -> None:
    """The speed points completed so far as the run's partial result (``complete`` false;
    replaced by the complete or, on failure or cancel, the final partial result). A failed
    store is logged and the run goes on; a lost lease or the soft time limit stops it. Each
    store rewrites all points so far (~1 MB for the full demo), so after the first point it
    runs at most every ``SO_FAR_MIN_INTERVAL_S`` (quick points and ramp segments are short)."""
    try:
        partial = result_of_points(design, completed, time.perf_counter() - t0)
        repo.store_result(session, run, partial.summary(), partial.arrays(), complete=False,
                          lease=lease)
    except (repo.Superseded, SoftTimeLimitExceeded):
        raise
    except Exception:  # noqa: BLE001 - the run matters more than its interim view
        log.warning("run %s: storing the points so far failed", run.id, exc_info=True)
        session.rollback()


def _execute(session: Session, run: RunRow, lease: repo.Lease, beat: _Heartbeat,
             design: Design) -> str:
    """The engine under ``lease``; raises :class:`repo.Superseded` once it has been lost."""
    from worker.engine.runup import EngineFailure, RunCancelled, run_runup

    completed: list[Any] = []  # owned here, so nothing computed is lost on any failure
    stored_at = [0.0]  # when the points so far were last stored

    def on_point(index: int, n: int, point: Any) -> None:
        completed.append(point)
        # the points so far, for the dashboard and the API as the run goes: stored before the
        # progress that counts them (a reader never sees more points done than stored)
        now = time.perf_counter()
        if index + 1 < n and (index == 0 or now - stored_at[0] >= SO_FAR_MIN_INTERVAL_S):
            _store_so_far(session, run, lease, design, completed, t0)
            stored_at[0] = now
        # n: a ramp reports its segments as points; Superseded stops the run
        repo.heartbeat(session, lease, index + 1, n, speed_in_progress(design, index + 1, n))

    def should_cancel() -> bool:  # raises Superseded (through the engine) once the lease is lost
        if beat.lost.is_set():
            raise repo.Superseded(f"run {run.id}: {lease} lost while computing")
        return repo.cancel_requested(session, lease)

    repo.heartbeat(session, lease, 0, run.n_points, speed_in_progress(design, 0, run.n_points))
    t0 = time.perf_counter()
    try:
        design = imported_housings.resolve(session, design)  # (what follows reads this one)
        with shared_housing(session, design, lambda ph: repo.set_phase(session, lease, ph),
                            should_cancel):
            result = run_runup(design, on_point=on_point, should_cancel=should_cancel)
        repo.store_result(session, run, result.summary(), result.arrays(), complete=True,
                          lease=lease)
    except repo.Superseded:
        raise
    except EngineFailure as exc:
        return _end(session, run, lease, design, completed, t0, "failed", exc.reason)
    except RunCancelled:
        return _end(session, run, lease, design, completed, t0, "cancelled", "cancelled by user")
    except NotImplementedError as exc:
        return _end(session, run, lease, design, completed, t0, "failed", f"not available: {exc}")
    except SoftTimeLimitExceeded:
        return _end(session, run, lease, design, completed, t0, "failed",
                    f"time limit of {get_settings().run_time_limit_s} s reached")
    except Exception as exc:  # noqa: BLE001 - any engine bug ends the run, never the worker
        log.exception("run %s crashed", run.id)
        session.rollback()
        return _end(session, run, lease, design, completed, t0, "failed",
                    f"internal error: {exc!r}\n{traceback.format_exc(limit=5)}")
    repo.finish(session, lease, "succeeded")
    return "succeeded"


def _end(session: Session, run: RunRow, lease: repo.Lease, design: Design, completed: list[Any],
         t0: float, status: str, reason: str) -> str:
    """End a run that did not succeed, keeping the speed points completed before it."""
    try:
        if completed:
            partial = result_of_points(design, completed, time.perf_counter() - t0)
            try:
                partial.housing = housing_modes(design)
            except Exception:  # noqa: BLE001 - the points matter more than the mode table
                log.warning("run %s: no housing mode table", run.id, exc_info=True)
            repo.store_result(session, run, partial.summary(), partial.arrays(),
                              complete=False, lease=lease)
    except repo.Superseded:
        raise
    except Exception:  # noqa: BLE001 - still end the run with its reason
        log.exception("storing the partial result of run %s failed", run.id)
        session.rollback()
    repo.finish(session, lease, status, reason)
    return status


# --------------------------------------------------------------------------- fanned-out points
@celery_app.task(name="ringwhirl.run_point", bind=True)
def run_point(self: Task, run_id: int, idx: int) -> str:
    """One speed point of a fanned-out stepped run-up, started afresh (not from the previous
    point's state); the last point to end assembles the run's result. The point's writes are
    fenced by its attempt number, the assembly's by the run's assembly number."""
    settings = get_settings()
    with session_factory()() as session:
        worker = f"{socket.gethostname()}:{self.request.hostname}"
        point = repo.claim_point(session, run_id, idx, worker, settings.stale_heartbeat_s,
                                 settings.max_attempts)
        run = session.get(RunRow, run_id)
        if run is None:
            return "skipped"
        try:
            if point is not None:
                lease = repo.PointLease.of(point)
                with _Heartbeat(lease, settings.stale_heartbeat_s / 3.0):
                    _compute_point(session, run, point, lease)
            assembly = repo.take_assembly(session, run)
            if assembly is not None:
                with _Heartbeat(assembly, settings.stale_heartbeat_s / 3.0):
                    try:
                        _assemble(session, run, assembly)
                    except repo.Superseded:
                        raise
                    except Exception as exc:  # noqa: BLE001 - the point rows stay; the run ends
                        log.exception("assembling run %s failed", run_id)
                        session.rollback()
                        repo.finish(session, assembly, "failed",
                                    f"assembling the points failed: {exc!r}")
                return "assembled"
        except repo.Superseded as exc:
            return _superseded(exc)
        return "point done" if point is not None else "skipped"


def _compute_point(session: Session, run: RunRow, point: RunPointRow,
                   lease: repo.PointLease) -> None:
    from worker.engine.runup import EngineFailure, RunCancelled

    try:
        design = Design.model_validate(run.design.spec)
    except ValidationError as exc:
        repo.end_point(session, lease, "failed", "invalid design: " + format_errors(exc))
        return

    def should_cancel() -> bool:  # before the point and as a full-fidelity one computes
        session.commit()  # a fresh snapshot, not the one of the last read
        session.refresh(run)
        return bool(run.cancel_requested) or run.status in repo.TERMINAL

    if should_cancel():
        repo.end_point(session, lease, "cancelled", "cancelled by user")
        return
    design.analysis.fidelity = run.fidelity  # type: ignore[assignment]
    try:
        design = imported_housings.resolve(session, design)
        with shared_housing(session, design, lambda ph: repo.set_phase(session, lease, ph),
                            should_cancel):
            result = _single_point(design, point.idx, should_cancel)
    except RunCancelled:
        repo.end_point(session, lease, "cancelled", "cancelled by user")
    except EngineFailure as exc:
        repo.end_point(session, lease, "failed", f"{point.speed_rpm:.0f} rpm: {exc.reason}")
    except Exception as exc:  # noqa: BLE001 - a bug fails the point, not the worker
        log.exception("run %s point %s crashed", run.id, point.idx)
        repo.end_point(session, lease, "failed", f"internal error: {exc!r}")
    else:
        repo.end_point(session, lease, "succeeded", None, result.summary(), result.arrays())


def _single_point(design: Design, idx: int,
                  should_cancel: Callable[[], bool] | None = None) -> RunupResult:
    """The engine on one speed point of the design, from the static equilibrium (full) or the
    centred state with the rings at the Petroff ratio (quick); a full-fidelity point carries
    the housing's mode table like a serial run's result."""
    from worker.engine.runup import run_speed_point
    from worker.engine.threading_layer import fan_out_point_threads, film_threads

    t0 = time.perf_counter()
    with film_threads(fan_out_point_threads()):  # (the fan-out's other points share the node)
        point = run_speed_point(design, idx, start="equilibrium", should_cancel=should_cancel)
    result = result_of_points(design, [point], time.perf_counter() - t0)
    result.housing = housing_modes(design)
    return result


def _merged_builds(pieces: list[RunupResult]) -> list[str]:
    """The engine builds of a fanned-out run's points; "unknown" for a point stored by a worker
    that did not record its build (an older engine, e.g. during a rolling upgrade)."""
    builds = {b for p in pieces for b in p.engine_builds}
    if any(not p.engine_builds for p in pieces):
        builds.add("unknown")
    return sorted(builds)


def _assemble(session: Session, run: RunRow, lease: repo.Lease) -> None:
    """Merge the stored points (in speed order) into the run's result and end the run."""
    points = list(session.scalars(select(RunPointRow).where(RunPointRow.run_id == run.id)
                                  .order_by(RunPointRow.idx)
                                  .execution_options(populate_existing=True)))
    done = [p for p in points if p.status == "succeeded" and p.summary is not None]
    pieces = [RunupResult.from_arrays(p.summary, repo.unpack_arrays(p.arrays_npz))
              for p in done if p.summary is not None and p.arrays_npz is not None]
    if pieces:
        merged = RunupResult(
            fidelity=pieces[0].fidelity, bearings=pieces[0].bearings,
            points=[pt for piece in pieces for pt in piece.points],
            wall_time_s=sum(p.wall_time_s or 0.0 for p in done),
            engine_version=pieces[0].engine_version, design_name=pieces[0].design_name,
            mode="stepped", housing=next((p.housing for p in pieces if p.housing), None),
            engine_builds=_merged_builds(pieces))
        repo.store_result(session, run, merged.summary(), merged.arrays(),
                          complete=len(done) == len(points), lease=lease)
    failed = [p for p in points if p.status == "failed"]
    session.refresh(run)
    if run.cancel_requested or any(p.status == "cancelled" for p in points):
        repo.finish(session, lease, "cancelled", "cancelled by user")
    elif failed:
        repo.finish(session, lease, "failed", "; ".join(p.error or "failed" for p in failed))
    else:
        repo.finish(session, lease, "succeeded")
