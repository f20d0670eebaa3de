"""Request dependencies: a DB session, lookups that 404 with a clear message."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, HTTPException
from sqlalchemy.orm import Session

from backend.db.models import DesignRow, RunRow
from backend.db.session import get_session

SessionDep = Annotated[Session, Depends(get_session)]


def design_or_404(session: Session, design_id: int) -> DesignRow:
    row = session.get(DesignRow, design_id)
    if row is None:
        raise HTTPException(404, f"design {design_id} not found")
    return row


def run_or_404(session: Session, run_id: int) -> RunRow:
    row = session.get(RunRow, run_id)
    if row is None:
        raise HTTPException(404, f"run {run_id} not found")
    return row
