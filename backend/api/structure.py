"""A design's rotor on its own: Campbell diagram and mode shapes (``GET /designs/{id}/structure``;
the analysis is in ``backend.figures.structure``)."""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Any

from fastapi import APIRouter, HTTPException

from backend.api.deps import SessionDep, design_or_404
from backend.figures.structure import structure_report

router = APIRouter(prefix="/designs", tags=["structure"])


@lru_cache(maxsize=64)
def _cached_report(spec_json: str, n_speeds: int, n_modes: int) -> dict[str, Any]:
    """Stored designs never change, so each analysis (seconds with the films) runs once per
    API process."""
    return structure_report(json.loads(spec_json), n_speeds, n_modes)


@router.get("/{design_id}/structure")
def design_structure(design_id: int, session: SessionDep, n_speeds: int = 11,
                     n_modes: int = 8) -> dict[str, Any]:
    from worker.engine.rotor.spec import RotorSpecError

    row = design_or_404(session, design_id)
    for field, value, lo, hi in (("n_speeds", n_speeds, 2, 41), ("n_modes", n_modes, 1, 20)):
        if not lo <= value <= hi:
            raise HTTPException(422, [{"field": field, "value": value,
                                       "rule": f"must be from {lo} to {hi}",
                                       "msg": f"{field} = {value}: must be from {lo} to {hi}"}])
    try:
        return _cached_report(json.dumps(row.spec, sort_keys=True), n_speeds, n_modes)
    except RotorSpecError as exc:
        raise HTTPException(422, [{"field": exc.field, "value": exc.value, "rule": exc.rule,
                                   "msg": str(exc)}]) from exc
