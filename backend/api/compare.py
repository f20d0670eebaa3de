"""Compare runs: the design fields that differ (with units) and overlaid curves."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Query

from backend.api.deps import SessionDep, run_or_404
from backend.api.schemas import RunOut
from backend.compare import spec_differences
from backend.figures import runup as runup_figures

router = APIRouter(tags=["compare"])


@router.get("/compare")
def compare(session: SessionDep, runs: str = Query(..., examples=["1,2"])) -> dict[str, Any]:
    try:
        ids = [int(x) for x in runs.split(",") if x.strip()]
    except ValueError as exc:
        raise HTTPException(422, [{"field": "runs", "value": runs,
                                   "rule": "comma-separated run ids, e.g. 3,4",
                                   "msg": f"runs = {runs!r}: comma-separated run ids"}]) from exc
    if len(ids) < 2:
        raise HTTPException(422, [{"field": "runs", "value": runs, "rule": "give two or more runs",
                                   "msg": f"runs = {runs!r}: give two or more run ids"}])
    rows = [run_or_404(session, i) for i in ids]
    labels = [f"run {r.id}: {r.design.name}" for r in rows]
    summaries = [r.result.summary if r.result is not None else None for r in rows]
    return {
        "runs": RunOut.list_of(rows),
        "differences": spec_differences([r.design.spec for r in rows]),
        # the engine builds that computed each run's points ([] unknown, or no result yet)
        "engine_builds": [list((s or {}).get("engine_builds") or []) for s in summaries],
        "figures": runup_figures.overlay(labels, summaries),
    }
