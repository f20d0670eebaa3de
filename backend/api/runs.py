"""Runs: status with progress, cancel, results (summary, arrays as CSV/JSON) and figures."""

from __future__ import annotations

import io
from typing import Any

import numpy as np
from fastapi import APIRouter, HTTPException
from fastapi.responses import PlainTextResponse
from sqlalchemy import select

from backend.api.deps import (
    LIST_LIMIT_DEFAULT,
    MAX_ID,
    BeforeQuery,
    LimitQuery,
    SessionDep,
    run_or_404,
)
from backend.api.schemas import RUN_LIST_LOADS, RunOut
from backend.db import repo
from backend.db.models import RunRow
from backend.figures import runup as runup_figures

router = APIRouter(prefix="/runs", tags=["runs"])


@router.get("")
def list_runs(session: SessionDep, design_id: int | None = None,
              limit: LimitQuery = LIST_LIMIT_DEFAULT,
              before_id: BeforeQuery = None) -> list[RunOut]:
    """The newest runs (of one design); a page shorter than ``limit`` is the last."""
    q = select(RunRow).options(*RUN_LIST_LOADS).order_by(RunRow.id.desc()).limit(limit)
    if design_id is not None:
        if not 0 < design_id <= MAX_ID:
            return []
        q = q.where(RunRow.design_id == design_id)
    if before_id is not None:
        q = q.where(RunRow.id < min(before_id, MAX_ID))
    return RunOut.list_of(session.scalars(q))


@router.get("/{run_id}")
def get_run(run_id: int, session: SessionDep) -> RunOut:
    return RunOut.of(run_or_404(session, run_id))


@router.post("/{run_id}/cancel")
def cancel_run(run_id: int, session: SessionDep) -> RunOut:
    """Cooperative cancel: the worker stops after the speed point it is computing."""
    run = repo.request_cancel(session, run_or_404(session, run_id))
    return RunOut.of(run)


def _result(session: SessionDep, run_id: int) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    run = run_or_404(session, run_id)
    if run.result is None:
        raise HTTPException(404, f"run {run_id} has no results yet (status {run.status})")
    return run.result.summary, repo.unpack_arrays(run.result.arrays_npz)


@router.get("/{run_id}/summary")
def run_summary(run_id: int, session: SessionDep) -> dict[str, Any]:
    summary, _ = _result(session, run_id)
    return summary


@router.get("/{run_id}/arrays")
def run_array_names(run_id: int, session: SessionDep) -> dict[str, list[str]]:
    _, arrays = _result(session, run_id)
    return {"names": sorted(arrays)}


def _array(session: SessionDep, run_id: int, name: str) -> np.ndarray:
    _, arrays = _result(session, run_id)
    if name not in arrays:
        raise HTTPException(404, f"run {run_id} has no array {name!r}; see /arrays")
    return arrays[name]


@router.get("/{run_id}/arrays/{name}.json")
def run_array_json(run_id: int, name: str, session: SessionDep) -> dict[str, Any]:
    arr = _array(session, run_id, name)
    return {"name": name, "shape": list(arr.shape), "data": arr.tolist()}


@router.get("/{run_id}/arrays/{name}.csv", response_class=PlainTextResponse)
def run_array_csv(run_id: int, name: str, session: SessionDep) -> PlainTextResponse:
    arr = _array(session, run_id, name)
    buf = io.StringIO()
    np.savetxt(buf, arr.reshape(arr.shape[0], -1) if arr.ndim > 1 else arr[:, None],
               delimiter=",", fmt="%.9g", header=f"{name} shape={list(arr.shape)}")
    return PlainTextResponse(buf.getvalue(), media_type="text/csv",
                             headers={"Content-Disposition": f"attachment; filename={name}.csv"})


@router.get("/{run_id}/figures")
def run_figure_names(run_id: int, session: SessionDep) -> dict[str, list[str]]:
    summary, arrays = _result(session, run_id)
    return {"names": runup_figures.available(summary, arrays)}


@router.get("/{run_id}/figures/{name}")
def run_figure(run_id: int, name: str, session: SessionDep) -> dict[str, Any]:
    summary, arrays = _result(session, run_id)
    if name not in runup_figures.available(summary, arrays):
        raise HTTPException(404, f"run {run_id} has no figure {name!r}; see /figures")
    return runup_figures.build(name, summary, arrays)
