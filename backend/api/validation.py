"""422 responses in one shape: {"detail": [{"field", "value", "rule", "msg"}]}."""

from __future__ import annotations

from typing import Any

from fastapi import HTTPException
from pydantic import ValidationError

from backend.spec import Design, describe_errors


def validate_design(spec: dict[str, Any]) -> Design:
    try:
        return Design.model_validate(spec)
    except ValidationError as exc:
        raise HTTPException(422, describe_errors(exc)) from exc
