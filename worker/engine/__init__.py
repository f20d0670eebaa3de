"""Ringwhirl engine. Kept import-light: heavy Numba modules load on first use.

Quick fidelity entry points: ``worker.engine.runup.run_runup`` / ``simulate_speed_point``;
``warm_up()`` compiles/loads all quick kernels (call once per worker process).
"""

from __future__ import annotations


def warm_up() -> float:
    """Compile/load all quick-engine kernels on a tiny problem; returns the wall time (s)."""
    from worker.engine.warmup import warm_up as _warm_up

    return _warm_up()


__all__ = ["warm_up"]
