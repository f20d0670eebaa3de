"""Request dependencies: a DB session, lookups that 404 with a clear message."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, HTTPException, Query
from sqlalchemy.orm import Session

from backend.db.models import DesignRow, RunRow
from backend.db.session import get_session

SessionDep = Annotated[Session, Depends(get_session)]


MAX_ID = 2**63 - 1  # a database integer; larger ids cannot exist (and overflow the driver)

# lists: the newest ``limit`` rows, older ones page by page with ``before_id``
LIST_LIMIT_DEFAULT, LIST_LIMIT_MAX = 500, 5000
LimitQuery = Annotated[int, Query(ge=1, le=LIST_LIMIT_MAX, description="at most this many, "
                                  "newest first")]
BeforeQuery = Annotated[int | None, Query(ge=1, description="only ids below this one (the "
                                          "last id of the previous page)")]


def design_or_404(session: Session, design_id: int) -> DesignRow:
    row = session.get(DesignRow, design_id) if 0 < design_id <= MAX_ID else None
    if row is None:
        raise HTTPException(404, f"design {design_id} not found")
    return row


def run_or_404(session: Session, run_id: int) -> RunRow:
    row = session.get(RunRow, run_id) if 0 < run_id <= MAX_ID else None
    if row is None:
        raise HTTPException(404, f"run {run_id} not found")
    return row
