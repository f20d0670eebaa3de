"""Engine side of ``ringwhirl rotor modes DESIGN.json [--speeds-rpm ...] [--supports linear]``."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from worker.engine.linear import campbell
from worker.engine.rotor.spec import RotorSpecError, rotor_model_from_spec

DEFAULT_SPEEDS_RPM = (0.0, 100_000.0, 200_000.0)
SUPPORT_CHOICES = ("linear", "none")


def rotor_modes(
    design: Mapping,
    speeds_rpm: Sequence[float] = DEFAULT_SPEEDS_RPM,
    supports: str = "linear",
    n_modes: int = 8,
) -> dict:
    """Damped modes per speed as ``{speeds_rpm, modes: [[{frequency_Hz, whirl, log_dec}]]}``.

    A design holding only a ``rotor`` section is valid. ``supports="linear"`` uses the rotor's
    linear supports (at least one is required); ``"none"`` analyses the free-free rotor
    (rigid-body modes dropped). Raises :class:`RotorSpecError` (a ValueError) on bad input.
    """
    if not isinstance(design, Mapping) or "rotor" not in design:
        raise RotorSpecError("rotor", None, "is required")
    if supports not in SUPPORT_CHOICES:
        raise RotorSpecError("supports", supports, f"must be one of {', '.join(SUPPORT_CHOICES)}")
    speeds = []
    for i, s in enumerate(speeds_rpm):
        if isinstance(s, bool) or not isinstance(s, int | float) or not math.isfinite(s) or s < 0:
            raise RotorSpecError(f"speeds_rpm.{i}", s, "must be a finite number >= 0")
        speeds.append(float(s))
    if not speeds:
        raise RotorSpecError("speeds_rpm", [], "must hold at least one speed")
    model = rotor_model_from_spec(design["rotor"])
    if supports == "linear" and not model.supports:
        raise RotorSpecError(
            "rotor.supports", [], "must list at least one support for --supports linear"
        )
    res = campbell(
        model, speeds, n_modes=n_modes, include_supports=supports == "linear", find_critical=False
    )
    return {
        "speeds_rpm": speeds,
        "modes": [
            [{"frequency_Hz": m.frequency_Hz, "whirl": m.whirl, "log_dec": m.log_dec} for m in ms]
            for ms in res.modes
        ],
    }
