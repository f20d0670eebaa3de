"""422 responses in one shape: {"detail": [{"field", "value", "rule", "msg"}]}."""

from __future__ import annotations

from typing import Any

from fastapi import HTTPException
from pydantic import ValidationError
from sqlalchemy.orm import Session

from backend.db import repo
from backend.spec import Design, describe_errors


def validate_design(spec: dict[str, Any], session: Session) -> Design:
    """The spec as a Design, and usable by the service: 422 naming the field otherwise."""
    try:
        design = Design.model_validate(spec)
    except ValidationError as exc:
        raise HTTPException(422, describe_errors(exc)) from exc
    _served_housing(design, session)
    return design


def _served_housing(design: Design, session: Session) -> None:
    """An imported housing must be one uploaded to the service: a path would name a file on
    the worker's machine (not on the others, nor the user's to read)."""
    h = design.housing
    if h.model != "npz":
        return
    if h.npz_path is not None:
        raise rule_error("housing.npz_path", h.npz_path, "a path on the server is not accepted "
                    "through the API: upload the .npz (POST /api/v1/housings, or `ringwhirl "
                    "submit`, which does it) and give its housing.npz_sha256")
    if h.npz_sha256 is not None and repo.imported_housing(session, h.npz_sha256) is None:
        raise rule_error("housing.npz_sha256", h.npz_sha256, "no housing with this SHA-256 was "
                    "uploaded (POST /api/v1/housings)")


def rule_error(field: str, value: object, rule: str) -> HTTPException:
    """A 422 for one field that breaks one rule."""
    return HTTPException(422, [{"field": field, "value": value, "rule": rule,
                                "msg": f"{field} = {value!r}: {rule}"}])
