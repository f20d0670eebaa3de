"""The design spec shared by API, CLI, worker and engine."""

from backend.spec.design import Design, SpecRuleError
from backend.spec.errors import describe_errors, format_errors

__all__ = ["Design", "SpecRuleError", "describe_errors", "format_errors"]
