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
"""

from __future__ import annotations

import hashlib
import logging
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from celery.exceptions import SoftTimeLimitExceeded
from sqlalchemy.orm import Session

from backend.db import repo
from backend.db.models import HousingFileRow
from backend.spec.design import Design

log = logging.getLogger(__name__)


def housing_cache_file(design: Design) -> Path | None:
    """The cache file of the design's built-in housing; None for fidelity "quick", a rigid
    housing or an imported one (an ``.npz`` the user gave)."""
    if design.analysis.fidelity != "full" or design.housing.model != "builtin":
        return None
    from worker.engine.full.model import housing_geometry
    from worker.engine.housing.cache import cache_path
    from worker.engine.params import from_design

    return cache_path(housing_geometry(design, from_design(design)), design.housing.n_modes)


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


@contextmanager
def shared_housing(session: Session, design: Design) -> Iterator[None]:
    """Around a run of ``design``: its housing fetched before; after, also when the run fails,
    published if this run built it, else marked used. Errors are logged, not raised."""
    path = None
    built_here = False  # (only a housing this run builds is published: the others are either
    # fetched or were published by the run that built them, and reading 36 MB per run to
    # check would be wasted; they are only marked used)
    try:
        path = housing_cache_file(design)
        if path is not None and fetch(session, path):
            log.info("housing %s fetched from the database", path.name)
        built_here = path is not None and not path.exists()
    except SoftTimeLimitExceeded:
        raise
    except Exception:  # noqa: BLE001 - the engine builds it instead
        session.rollback()
        log.warning("could not fetch the shared housing", exc_info=True)
    try:
        yield
    finally:  # (a run that fails after the build still publishes the housing)
        try:
            if built_here and path is not None and publish(session, path):
                log.info("housing %s published to the database", path.name)
            elif path is not None and not built_here:
                repo.mark_housing_used(session, path.name)
        except SoftTimeLimitExceeded:
            raise
        except Exception:  # noqa: BLE001 - the run's result is what matters
            session.rollback()
            log.warning("could not publish the built housing", exc_info=True)
