"""A design's uploaded housing (``housing.npz_sha256``) as a file on this machine: copied from
the ``imported_housings`` table into the housing cache folder (``housing_imported_<sha256>.npz``,
so that the cache's size budget prunes it like a built housing, least recently used first) the
first time a worker here needs it, checked against its SHA-256, and named as ``npz_path`` of
the design the engine gets (the engine reads only files)."""

from __future__ import annotations

import contextlib
import hashlib
import os
from pathlib import Path

from sqlalchemy.orm import Session

from backend.db import repo
from backend.spec.design import Design
from worker.engine.failures import EngineFailure


def resolve(session: Session, design: Design) -> Design:
    """The design with its uploaded housing as a local ``npz_path`` (the design itself when it
    names none). :class:`EngineFailure` when the database has no such housing."""
    sha = design.housing.npz_sha256
    if design.analysis.fidelity != "full" or design.housing.model != "npz" or sha is None:
        return design
    path = local_file(session, sha)
    return design.model_copy(update={"housing": design.housing.model_copy(
        update={"npz_path": str(path), "npz_sha256": None})})


def local_file(session: Session, sha256: str) -> Path:
    """This machine's copy of the uploaded housing ``sha256`` (written once, atomically)."""
    from worker.engine.housing.cache import cache_dir, tmp_tag

    path = cache_dir() / f"housing_imported_{sha256}.npz"
    with contextlib.suppress(OSError):  # (not there, or pruned just now)
        if _sha256(path.read_bytes()) == sha256:
            os.utime(path)  # used: the prune keeps the most recently used
            return path
    row = repo.imported_housing(session, sha256)
    if row is None:
        raise EngineFailure(f"housing.npz_sha256 = {sha256}: no uploaded housing with this "
                            "SHA-256 in the database")
    data = row.npz
    if _sha256(data) != sha256:
        raise EngineFailure(f"housing.npz_sha256 = {sha256}: the stored file is damaged "
                            "(its SHA-256 differs); upload it again")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + tmp_tag())  # (unique across processes and machines)
    tmp.write_bytes(data)
    os.replace(tmp, path)
    return path


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()
