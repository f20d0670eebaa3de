"""Turn pydantic validation errors into flat {field, value, rule} items for 422s and exit-2s."""

from __future__ import annotations

import math
from typing import Any

from pydantic import ValidationError

from backend.spec.design import SpecRuleError


def _short(value: Any) -> Any:
    """Keep error payloads small and JSON-safe: sub-trees become their type name, NaN a string."""
    if isinstance(value, dict | list):
        return f"<{type(value).__name__}>"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def describe_errors(exc: ValidationError, prefix: tuple[str | int, ...] = ()) -> list[dict]:
    """One item per broken rule: ``field`` (dotted path), ``value``, ``rule``, ``msg``."""
    items = []
    for err in exc.errors():
        loc = [str(p) for p in (*prefix, *err["loc"])]
        # Discriminated unions add the tag to the path (operating.stepped.speeds_rpm): drop it.
        loc = [p for p in loc if p not in ("stepped", "ramp")] or loc
        cause = (err.get("ctx") or {}).get("error")
        if isinstance(cause, SpecRuleError):
            field = ".".join([*loc, cause.field])
            value, rule = _short(cause.value), cause.rule
        else:
            field = ".".join(loc) or "<root>"
            value, rule = _short(err.get("input")), err["msg"]
        items.append({"field": field, "value": value, "rule": rule,
                      "msg": f"{field} = {value!r}: {rule}"})
    return items


def format_errors(exc: ValidationError) -> str:
    """Human-readable lines for the CLI."""
    return "\n".join(item["msg"] for item in describe_errors(exc))
