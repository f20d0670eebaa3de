"""Oil films: finite-volume Reynolds with mass-conserving cavitation (see ``solver``).

Exports are lazy so that importing a sibling module (e.g. ``short_bearing``) stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "FilmSolver": "solver",
    "FilmResult": "solver",
    "FilmGeometry": "solver",
    "FilmGrid": "solver",
    "Feed": "solver",
    "Supply": "solver",
    "StiffnessDamping": "solver",
    "solve_gap_field": "gap_field",
    "GapFieldResult": "gap_field",
    "solve_problem": "problem",
    "ProblemError": "problem",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
