"""The run-up's public exceptions: a numerical/physical failure and a cancellation, each
carrying the speed points completed before it (picklable, for Celery)."""

from __future__ import annotations

from worker.engine.results import SpeedPointResult


class EngineFailure(RuntimeError):  # noqa: N818 - public name (contract)
    """Numerical/physical failure of a run; ``reason`` says why, ``completed`` what was done."""

    def __init__(self, reason: str, completed: list[SpeedPointResult] | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.completed: list[SpeedPointResult] = list(completed or [])

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:  # picklable with its payload
        return (type(self), (self.reason, self.completed))


class RunCancelled(RuntimeError):  # noqa: N818 - public name (contract)
    """``should_cancel()`` returned True before a speed point or, at full fidelity, inside
    one; ``completed`` holds the points completed before."""

    def __init__(self, completed: list[SpeedPointResult] | None = None) -> None:
        super().__init__(f"run cancelled after {len(completed or [])} speed point(s)")
        self.completed: list[SpeedPointResult] = list(completed or [])

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:
        return (type(self), (self.completed,))


class PointInterrupted(Exception):  # noqa: N818 - internal signal, not an error
    """Raised inside a speed point when its ``interrupt()`` returned True (a cancel requested
    while a long full-fidelity point computes); the run-up turns it into :class:`RunCancelled`
    with the points completed before."""
