"""Linear analyses of a design for the dashboard and the report: the rotor's Campbell diagram
and mode shapes (its linear supports, or free-free), and — for a design with bearings — the
rotor + rings on the four films linearized at the static equilibrium
(``worker.engine.full.linearized``), whose unstable modes are the oil whirls."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

def film_campbell(spec: dict[str, Any], speeds: np.ndarray) -> dict[str, Any] | None:
    """Campbell diagram with the floating-ring films linearized at equilibrium (coarse 32×8
    films); None (logged) when the equilibrium cannot be found, e.g. a film in contact."""
    from pydantic import ValidationError

    from backend.figures.campbell import campbell_from_modes
    from backend.spec import Design
    from worker.engine.full.linearized import film_supported_modes

    try:
        d = dict(spec)
        d["analysis"] = {**spec.get("analysis", {}), "full": {
            **(spec.get("analysis", {}).get("full") or {}),
            "inner_grid": {"n_theta": 32, "n_z": 8}, "outer_grid": {"n_theta": 32, "n_z": 8}}}
        modes = film_supported_modes(Design.model_validate(d), list(speeds), n_modes=10)
    except (ValidationError, ValueError, RuntimeError) as exc:
        log.warning("film-supported Campbell unavailable: %s", exc)
        return None
    return campbell_from_modes([float(s) for s in speeds], modes,
                               "Campbell diagram on the floating-ring films (linearized)")

def structure_report(spec: dict[str, Any], n_speeds: int = 11, n_modes: int = 8
                     ) -> dict[str, Any]:
    """Figures and 1X critical speeds from 0 to 1.2 × the design's top speed. Raises
    ``RotorSpecError`` for a bad rotor section."""
    from worker.engine.linear import campbell
    from worker.engine.rotor.spec import rotor_model_from_spec
    from worker.engine.structure_figures import campbell_figure, mode_shape_figure

    model = rotor_model_from_spec(spec["rotor"])
    speeds = list(spec.get("operating", {}).get("speeds_rpm") or [2e5])
    top = max(float(max(speeds)), 1.0) * 1.2
    grid = np.linspace(0.0, top, n_speeds)
    with_supports = bool(model.supports)
    res = campbell(model, grid, n_modes=n_modes, include_supports=with_supports)
    figures = {"campbell": campbell_figure(res),
               "mode_shapes": mode_shape_figure(res, speed_index=0)}
    for fig in figures.values():  # legends below the axes (the dashboard sizes the margin)
        fig["layout"]["legend"] = {"orientation": "h", "y": -0.3}
    film_modes = film_campbell(spec, grid[1:])
    if film_modes is not None:
        figures["campbell_floating_rings"] = film_modes
    return {
        "supports": "linear" if with_supports else "none (free-free)",
        # crossings below 1 % of the range are the free-free rotor's rigid-body remnants
        "critical_speeds_rpm": [c.speed_rpm for c in res.critical_speeds
                                if c.speed_rpm > 0.01 * top],
        "figures": figures,
    }
