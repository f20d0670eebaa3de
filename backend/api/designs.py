"""Designs: create (validated, stored verbatim), list, get, the demo, and submitting runs."""

from __future__ import annotations

import json

from fastapi import APIRouter, HTTPException, status
from sqlalchemy import select
from sqlalchemy.orm import selectinload

from backend.api.deps import (
    LIST_LIMIT_DEFAULT,
    MAX_ID,
    BeforeQuery,
    LimitQuery,
    SessionDep,
    design_or_404,
)
from backend.api.schemas import (
    DesignIn,
    DesignListItem,
    DesignOut,
    RunIn,
    RunOut,
    design_out,
    key_parameters,
)
from backend.api.validation import validate_design
from backend.db import repo
from backend.db.models import DesignRow, RunRow, utc
from backend.dispatch import enqueue_points, enqueue_run
from backend.examples import demo_design_path

router = APIRouter(prefix="/designs", tags=["designs"])


@router.get("/demo")
def demo_design() -> dict:
    """The demo turbocharger (examples/demo_turbocharger.json)."""
    return json.loads(demo_design_path().read_text())


@router.post("", status_code=status.HTTP_201_CREATED)
def create_design(body: DesignIn, session: SessionDep) -> DesignOut:
    design = validate_design(body.spec, session)
    row = repo.add_design(session, body.name or design.name, body.spec)
    return design_out(row)


@router.get("")
def list_designs(session: SessionDep, limit: LimitQuery = LIST_LIMIT_DEFAULT,
                 before_id: BeforeQuery = None) -> list[DesignListItem]:
    """The newest designs with their run counts; a page shorter than ``limit`` is the last."""
    q = (select(DesignRow).options(  # (their runs in one more query)
        selectinload(DesignRow.runs).load_only(RunRow.status, RunRow.key_results))
        .order_by(DesignRow.id.desc()).limit(limit))
    if before_id is not None:
        q = q.where(DesignRow.id < min(before_id, MAX_ID))
    rows = session.scalars(q).all()
    items = []
    for r in rows:
        done = [run for run in r.runs if run.status == "succeeded"]
        items.append(DesignListItem(
            id=r.id, name=r.name, created_at=utc(r.created_at), n_runs=len(r.runs),
            last_run_status=r.runs[-1].status if r.runs else None,
            key_parameters=key_parameters(r.spec),
            key_results=done[-1].key_results if done else None))
    return items


@router.get("/{design_id}")
def get_design(design_id: int, session: SessionDep) -> DesignOut:
    return design_out(design_or_404(session, design_id))


@router.post("/{design_id}/runs", status_code=status.HTTP_202_ACCEPTED)
def submit_run(design_id: int, session: SessionDep, body: RunIn | None = None) -> RunOut:
    row = design_or_404(session, design_id)
    design = validate_design(row.spec, session)
    fidelity = (body.fidelity if body else None) or design.analysis.fidelity
    fan_out = bool(body and body.fan_out)
    if fan_out and design.operating.mode != "stepped":
        raise HTTPException(422, [{"field": "fan_out", "value": True,
                                   "rule": "needs a stepped run-up (operating.mode = 'stepped')",
                                   "msg": "fan_out = True: needs a stepped run-up"}])
    run = repo.add_run(session, row, fidelity, design.speed_points_rpm(), fan_out=fan_out)
    published = (enqueue_points(run.id, list(range(run.n_points))) if fan_out
                 else enqueue_run(run.id))
    if not published:  # broker down: the reconciler publishes it when the broker is back
        run.enqueued_at = None
        session.commit()
    return RunOut.of(run)
