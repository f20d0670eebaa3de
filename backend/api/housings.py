"""Imported housings: a user's reduced housing model (the documented Craig-Bampton ``.npz``,
docs/structure.md) uploaded once and named by designs through its SHA-256
(``housing.model = "npz"``, ``housing.npz_sha256``), so that every worker, on any machine,
runs on the same file. A path on the server (``npz_path``) is not accepted through the API:
it would read a file of the worker's machine, which other machines do not have."""

from __future__ import annotations

import datetime as dt
import threading
from typing import Any

from fastapi import APIRouter, HTTPException, Query, Request, Response, status
from pydantic import BaseModel, Field
from sqlalchemy import select
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from backend.api.deps import SessionDep
from backend.api.validation import rule_error
from backend.db import repo
from backend.db.models import ImportedHousingRow, utc

router = APIRouter(prefix="/housings", tags=["housings"])

MAX_UPLOAD_BYTES = 256_000_000  # the .npz as sent
MAX_UNPACKED_BYTES = 500_000_000  # its arrays, as their headers state them
_CHECKS = threading.BoundedSemaphore(2)  # uploads checked at once (each ~2-3x its arrays)


class ImportedHousingOut(BaseModel):
    sha256: str = Field(description="name it in a design as housing.npz_sha256")
    name: str
    size_bytes: int
    info: dict[str, Any] = Field(description="what the upload's check read: coordinates, "
                                 "interface grid (bores, axial layers, θ), output points")
    created_at: dt.datetime


def _out(row: ImportedHousingRow) -> ImportedHousingOut:
    return ImportedHousingOut(sha256=row.sha256, name=row.name, size_bytes=row.size_bytes,
                              info=row.info, created_at=utc(row.created_at))


@router.post("", status_code=status.HTTP_201_CREATED,
             openapi_extra={"requestBody": {"required": True, "content": {
                 "application/octet-stream": {"schema": {"type": "string",
                                                         "format": "binary"}}}}},
             responses={200: {"description": "the same file was uploaded before"}})
async def upload_housing(request: Request, response: Response, session: SessionDep,
                         name: str = Query("", max_length=200, pattern=r"^[^\x00]*$")
                         ) -> ImportedHousingOut:
    """Upload a reduced housing (the raw ``.npz`` as the body); 201 with its SHA-256, or 200
    with the stored one when the same file was uploaded before. A file the run-up cannot use
    (the format, finite symmetric positive definite M and K, two bores, an output row) is a
    422 saying why. The check and the store run off the event loop, two at a time."""
    data = bytearray()
    async for chunk in request.stream():
        data += chunk
        if len(data) > MAX_UPLOAD_BYTES:
            limit = f"{MAX_UPLOAD_BYTES / 1e6:.0f} MB"
            raise rule_error("<body>", f"<more than {limit}>", f"an upload is at most {limit}")
    row, created = await run_in_threadpool(_check_and_store, session, name, bytes(data))
    if not created:
        response.status_code = status.HTTP_200_OK
    return _out(row)


def _check_and_store(session: Session, name: str, data: bytes
                     ) -> tuple[ImportedHousingRow, bool]:
    from worker.engine.housing.io import HousingFormatError, load_npz_bytes

    with _CHECKS:
        try:
            cb = load_npz_bytes(data, MAX_UNPACKED_BYTES)
        except HousingFormatError as exc:
            raise rule_error("<body>", f"<{len(data)} bytes>", "not a reduced housing the run-up "
                             f"can use (the .npz format of docs/structure.md): {exc}") from exc
        info = {"n_coordinates": int(cb.M.shape[0]), "interface_shape": list(cb.grid.shape),
                "n_outputs": int(cb.output_rows.shape[0]), "damping_matrix": cb.D is not None}
        del cb
        return repo.add_imported_housing(session, name, data, info)


@router.get("")
def list_housings(session: SessionDep) -> list[ImportedHousingOut]:
    rows = session.scalars(select(ImportedHousingRow).order_by(ImportedHousingRow.created_at
                                                               .desc()))
    return [_out(r) for r in rows]


@router.get("/{sha256}")
def get_housing(sha256: str, session: SessionDep) -> ImportedHousingOut:
    row = repo.imported_housing(session, sha256)
    if row is None:
        raise HTTPException(404, f"no imported housing {sha256}")
    return _out(row)
