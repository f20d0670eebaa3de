"""Built housings shared through the database, so that a worker on another machine loads the
housing one machine built instead of building it again (~45 s for the standard housing), and
the machines run on the same housing bits, which builds on machines with other BLAS kernels
need not give (machines without CHOLMOD have their own files: the name holds the solver).

The engine keeps its own on-disk cache (``worker.engine.housing.cache``); this adapter only
fills it from the ``housing_files`` table before a run (``fetch``) and, after it, publishes a
file the run built (``publish``) or marks the housing used (the table's pruning order).
Machines that built one housing at the same time keep their own copy for that run; the ones
that lost the publish race then take the published copy for their later runs. The cache
file's name holds every input, the code version and the sparse solver, so it is the key.
Failures here never fail a run (but Celery's soft time limit passes): the engine then builds
as before.

One build per housing across the fleet: before a run, a worker that finds the housing neither
in its cache nor in the table claims its build (``housing_builds``), builds it, publishes it
and releases the claim; the workers on other machines that want it meanwhile wait for the
published copy (the run page says so) instead of building it too (~45 s and 1.3 GB each for
the standard housing). A claim whose builder stopped beating for ``CLAIM_STALE_S`` is taken
over. (On one machine the engine's own lock on the cache file does the same.)
"""

from __future__ import annotations

import hashlib
import logging
import os
import socket
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from celery.exceptions import SoftTimeLimitExceeded
from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import HousingFileRow
from backend.spec.design import Design
from worker.periodic import Periodic

log = logging.getLogger(__name__)

CLAIM_STALE_S = 120.0  # a build claim not renewed for this long is a dead builder's: taken over
CLAIM_BEAT_S = 10.0  # the builder renews its claim this often
POLL_S = 2.0  # a waiting worker looks for the published housing this often
MAX_BUILD_S = 1800.0  # a build still going after this long stops renewing its claim (hung)
# this process as a builder: host, pid and a tag, since a restarted container can come back
# with the same host name and pid and must not take its dead predecessor's claim for its own
_TAG = uuid.uuid4().hex[:6]
BUILDING = "building the housing model (first run of this housing geometry: about a minute)"


def waiting_for(builder: str) -> str:
    """The phase of a run waiting for another worker's build of its housing."""
    return f"waiting for {builder} to build the housing model (first run of this geometry)"


def _housing_geometry(design: Design) -> tuple[Any, int] | None:
    """(geometry, n_modes) of the design's built-in housing; None for fidelity "quick", a
    rigid housing or an imported one (an ``.npz`` the user gave)."""
    if design.analysis.fidelity != "full" or design.housing.model != "builtin":
        return None
    from worker.engine.full.model import housing_geometry
    from worker.engine.params import from_design

    return housing_geometry(design, from_design(design)), design.housing.n_modes


def housing_cache_file(design: Design) -> Path | None:
    """The cache file of the design's built-in housing (None: see ``_housing_geometry``)."""
    from worker.engine.housing.cache import cache_path

    geo = _housing_geometry(design)
    return None if geo is None else cache_path(*geo)


def _build(design: Design) -> None:
    """Build the design's housing into this machine's cache (where the engine finds it)."""
    from worker.engine.housing.cache import cb_cached

    geo = _housing_geometry(design)
    assert geo is not None
    cb_cached(*geo)


def fetch(session: Session, path: Path) -> bool:
    """Write the published housing of ``path``'s name into the local cache if it is not there
    (then keep the local cache within its budget); True if it was fetched."""
    if path.exists():
        return False
    row = repo.housing_file(session, path.name)
    if row is None:
        return False
    from worker.engine.housing.cache import cache_budget_bytes, prune

    _install(row, path)
    session.expunge(row)  # (the blob is not kept in the session)
    prune(path.parent, path, cache_budget_bytes())
    return True


def _install(row: HousingFileRow, path: Path) -> None:
    """The published housing into the local cache: sidecar first, so that no reader sees the
    housing without it."""
    from worker.engine.housing.cache import publish_atomic

    publish_atomic(path.with_suffix(".json"), row.sidecar.encode())
    publish_atomic(path, row.npz)


def publish(session: Session, path: Path) -> bool:
    """Publish the local cache file ``path`` (a readable housing with its sidecar) unless it is
    published already; True if this call published it. When another machine published the
    same housing first with other bits (both built it at once), the local file is replaced by
    the published one, so that later runs here run on the same bits as everywhere."""
    from worker.engine.housing.cache import read_cached

    side = path.with_suffix(".json")
    try:
        npz = path.read_bytes()
        sidecar = side.read_text()
    except FileNotFoundError:  # not built here, or pruned meanwhile
        return False
    published = repo.mark_housing_used(session, path.name)
    if published is not None:
        if published != hashlib.sha256(npz).hexdigest():
            row = repo.housing_file(session, path.name)
            if row is not None:
                _install(row, path)
                session.expunge(row)
                log.info("housing %s: the published copy replaces this machine's", path.name)
        return False
    if read_cached(path) is None:  # a damaged file is not shared
        return False
    done = repo.publish_housing_file(session, path.name, npz, sidecar, socket.gethostname())
    if done:
        for name in repo.prune_housing_files(session, shared_budget_bytes()):
            log.info("housing %s dropped from the database (RINGWHIRL_SHARED_HOUSINGS_MB)", name)
    return done


def shared_budget_bytes() -> float:
    """``$RINGWHIRL_SHARED_HOUSINGS_MB`` (default 4000 MB): the size the housings shared
    through the database are pruned to after each publish (least recently used first)."""
    from worker.engine.housing.cache import budget_from_env

    return budget_from_env("RINGWHIRL_SHARED_HOUSINGS_MB")


class _ClaimBeat(Periodic):
    """Renew a build claim from a side thread (its own session on the run's database) while
    the housing builds; for at most MAX_BUILD_S, so that a hung build does not hold the
    workers waiting for it forever (they take the claim over CLAIM_STALE_S later)."""

    def __init__(self, session: Session, name: str, builder: str) -> None:
        super().__init__(CLAIM_BEAT_S)
        self.bind, self.name, self.builder = session.get_bind(), name, builder
        self.t0 = time.monotonic()

    def beat(self) -> bool:
        if time.monotonic() - self.t0 > MAX_BUILD_S:
            log.warning("housing %s: still building after %.0f s; no longer renewing the claim",
                        self.name, MAX_BUILD_S)
            return False
        try:
            with Session(self.bind) as s:
                if not repo.beat_housing_build(s, self.name, self.builder):
                    log.warning("housing %s: build claim taken over by another worker",
                                self.name)
                    return False
        except Exception:  # noqa: BLE001 - a missed beat is retried next period
            log.warning("could not renew the build claim of %s", self.name, exc_info=True)
        return True


def builder_id() -> str:
    """This process as the holder of a build claim."""
    return f"{socket.gethostname()}:{os.getpid()}:{_TAG}"


def _claim_or_fetch(session: Session, path: Path, builder: str,
                    on_phase: Callable[[str | None], None],
                    should_cancel: Callable[[], bool] | None) -> bool:
    """Wait until the housing of ``path`` is in the local cache (fetched when another worker
    published it) or this worker holds its build claim (True: it builds it). While another
    worker builds it: ``on_phase(waiting_for(builder))`` and :class:`RunCancelled` if
    ``should_cancel()`` says so."""
    from worker.engine.failures import RunCancelled

    waiting = ""
    while True:
        if path.exists():
            return False
        if fetch(session, path):
            log.info("housing %s fetched from the database", path.name)
            return False
        holder = repo.claim_housing_build(session, path.name, builder, CLAIM_STALE_S)
        if holder is None:
            try:
                published = fetch(session, path)  # between the look above and the claim?
            except BaseException:
                _logged(session, "release the build claim", repo.release_housing_build,
                        session, path.name, builder)
                raise
            if published:
                repo.release_housing_build(session, path.name, builder)
                return False
            log.info("housing %s: building it (build claimed by %s)", path.name, builder)
            return True
        if holder != waiting:  # (the phase written once per builder, not per poll)
            log.info("housing %s: waiting for %s's build", path.name, holder)
            waiting = holder
            _logged(session, "say the run's phase", on_phase, waiting_for(holder))
        if should_cancel is not None and should_cancel():
            raise RunCancelled()  # (before any speed point)
        time.sleep(POLL_S)


def _quiet(_phase: str | None) -> None:
    pass


def _prepare(session: Session, design: Design, say: Callable[[str | None], None],
             should_cancel: Callable[[], bool] | None) -> tuple[Path | None, bool]:
    """Before a run: the design's housing into the local cache, fetched, waited for, or built
    under the fleet's build claim and published. (Its cache file, or None when it has no
    built-in housing; whether this run built it.)"""
    from worker.engine.failures import RunCancelled

    path, claimed, builder = None, False, builder_id()
    try:
        path = housing_cache_file(design)
        claimed = path is not None and _claim_or_fetch(session, path, builder, say,
                                                       should_cancel)
    except (SoftTimeLimitExceeded, RunCancelled, repo.Superseded):
        session.rollback()
        raise
    except Exception:  # noqa: BLE001 - the engine builds it instead
        session.rollback()
        log.warning("could not fetch the shared housing", exc_info=True)
    if claimed and path is not None:
        try:
            _logged(session, "say the run's phase", say, BUILDING)
            with _ClaimBeat(session, path.name, builder):
                _build(design)
            if _logged(session, "publish the built housing", publish, session, path):
                log.info("housing %s published to the database", path.name)
        finally:
            _logged(session, "release the build claim", repo.release_housing_build, session,
                    path.name, builder)
    return path, claimed


@contextmanager
def shared_housing(session: Session, design: Design,
                   on_phase: Callable[[str | None], None] = _quiet,
                   should_cancel: Callable[[], bool] | None = None) -> Iterator[None]:
    """Around a run of ``design``: its housing prepared (``_prepare``; ``on_phase`` says
    what that does, and None once the run computes); after the run it is marked used (or
    published, if the engine had to build it because the database failed before). Database
    errors are logged, not raised; an error of the build itself is the engine's and is
    raised."""
    said: list[str | None] = []

    def say(phase: str | None) -> None:
        said.append(phase)
        on_phase(phase)

    try:
        path, claimed = _prepare(session, design, say, should_cancel)
    finally:  # (also when the build failed, the run was cancelled while waiting, ...)
        if said:
            _logged(session, "clear the run's phase", on_phase, None)
    built_by_engine = path is not None and not path.exists()  # (the database failed above)
    try:
        yield
    finally:  # (a run that fails after the engine's build still publishes the housing)
        if built_by_engine and path is not None:
            _logged(session, "publish the built housing", publish, session, path)
        elif path is not None and not claimed:
            _logged(session, "mark the housing used", repo.mark_housing_used, session,
                    path.name)


def _logged(session: Session, doing: str, fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)``; an error is logged and rolled back (None: the run matters more), but
    Celery's soft time limit and a lost lease pass."""
    try:
        return fn(*args)
    except (SoftTimeLimitExceeded, repo.Superseded):
        raise
    except Exception:  # noqa: BLE001
        session.rollback()
        log.warning("could not %s", doing, exc_info=True)
        return None
