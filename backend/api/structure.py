"""A design's rotor on its own: Campbell diagram and mode shapes (``GET /designs/{id}/structure``;
the analysis is in ``backend.figures.structure``)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException

from backend.api.deps import SessionDep, design_or_404
from backend.figures.structure import structure_report

router = APIRouter(prefix="/designs", tags=["structure"])


@router.get("/{design_id}/structure")
def design_structure(design_id: int, session: SessionDep, n_speeds: int = 11,
                     n_modes: int = 8) -> dict[str, Any]:
    from worker.engine.rotor.spec import RotorSpecError

    row = design_or_404(session, design_id)
    if not 2 <= n_speeds <= 41 or not 1 <= n_modes <= 20:
        raise HTTPException(422, [{"field": "n_speeds", "value": n_speeds,
                                   "rule": "2 ≤ n_speeds ≤ 41 and 1 ≤ n_modes ≤ 20",
                                   "msg": "n_speeds/n_modes out of range"}])
    try:
        return structure_report(row.spec, n_speeds, n_modes)
    except RotorSpecError as exc:
        raise HTTPException(422, [{"field": exc.field, "value": exc.value, "rule": exc.rule,
                                   "msg": str(exc)}]) from exc
