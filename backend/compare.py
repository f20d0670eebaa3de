"""Differences between design specs, field by field, with the unit from the field name."""

from __future__ import annotations

from typing import Any

_MISSING = object()
UNIT_SUFFIXES = ("um", "mm", "rpm", "mPas", "C", "bar", "g", "kg", "kgm2", "gmm", "deg", "GPa",
                 "kg_m3", "N_m", "Ns_m", "s", "Hz", "m_s2", "kPa", "MPa")


def _flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, dict):
        out: dict[str, Any] = {}
        for k, v in tree.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if isinstance(tree, list) and any(isinstance(v, dict | list) for v in tree):
        out = {}
        for i, v in enumerate(tree):
            out.update(_flatten(v, f"{prefix}.{i}"))
        return out
    return {prefix: tree}


def unit_of(field: str) -> str:
    """Unit from a field name's suffix: ``outer_clearance_um`` → ``um``."""
    last = field.rsplit(".", 1)[-1]
    for suffix in sorted(UNIT_SUFFIXES, key=len, reverse=True):
        if last.endswith("_" + suffix):
            return suffix
    return ""


def spec_differences(specs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Only the fields whose values are not all equal; a field absent from a spec is None."""
    flat = [_flatten(s) for s in specs]
    fields = sorted(set().union(*flat))
    diffs = []
    for field in fields:
        values = [f.get(field, _MISSING) for f in flat]
        if all(v == values[0] for v in values):
            continue
        diffs.append({"field": field, "unit": unit_of(field),
                      "values": [None if v is _MISSING else v for v in values]})
    return diffs
