"""Compile (or load from the Numba cache) every quick-engine kernel on a tiny problem.

The Celery worker calls :func:`warm_up` at process start so that the first job does not pay
the JIT cost (~15 s CPU cold, ~1–3 s from the on-disk ``__pycache__`` Numba cache).
"""

from __future__ import annotations

import time

_TINY = {
    "name": "warm-up",
    "rotor": {
        "shaft_elements": [{"length_mm": 20.0, "outer_diameter_mm": 8.0},
                           {"length_mm": 30.0, "outer_diameter_mm": 8.0},
                           {"length_mm": 20.0, "outer_diameter_mm": 8.0}],
        "disks": [{"node": 0, "mass_kg": 0.05, "Ip_kgm2": 6e-6, "Id_kgm2": 4e-6,
                   "unbalance_gmm": 0.1},
                  {"node": 3, "mass_kg": 0.1, "Ip_kgm2": 1e-5, "Id_kgm2": 6e-6,
                   "unbalance_gmm": 0.1, "unbalance_phase_deg": 180.0}],
    },
    "bearings": [
        {"name": n, "node": k, "journal_radius_mm": 4.0, "inner_clearance_um": 15.0,
         "ring_inner_radius_mm": 4.015, "ring_outer_radius_mm": 6.5, "outer_clearance_um": 45.0,
         "inner_length_mm": 5.0, "outer_length_mm": 5.0, "ring_mass_g": 3.49,
         "ring_polar_inertia_kgm2": 1.02e-7}
        for n, k in (("a", 1), ("b", 2))
    ],
    "operating": {"mode": "stepped", "speeds_rpm": [50_000.0]},
    "analysis": {"settle_time_s": 0.0005, "record_time_s": 0.001, "max_frequency_Hz": 2000.0},
}


def warm_up() -> float:
    """Run a 1.5 ms one-point quick run-up; returns the wall time (s) incl. imports/JIT."""
    t0 = time.perf_counter()
    from backend.spec.design import Design
    from worker.engine.runup import run_runup

    run_runup(Design.model_validate(_TINY))
    return time.perf_counter() - t0


if __name__ == "__main__":  # pragma: no cover
    print(f"warm_up: {warm_up():.2f} s")
