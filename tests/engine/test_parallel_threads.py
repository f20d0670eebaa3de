"""Film threads of the local fan-out's worker processes (``engine.parallel``)."""

from __future__ import annotations

import os

import pytest

from worker.engine.films.batch import THREADS_ENV
from worker.engine.parallel import _child_threads


def test_cores_are_shared_out(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(THREADS_ENV, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    assert _child_threads(1) == 4
    assert _child_threads(2) == 2
    assert _child_threads(8) == 1


def test_user_setting_caps_the_share(monkeypatch: pytest.MonkeyPatch) -> None:
    """A $RINGWHIRL_ENGINE_THREADS the user set is an upper bound, not overwritten."""
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    monkeypatch.setenv(THREADS_ENV, "1")
    assert _child_threads(1) == 1
    monkeypatch.setenv(THREADS_ENV, "8")
    assert _child_threads(2) == 2
    monkeypatch.setenv(THREADS_ENV, "junk")
    assert _child_threads(2) == 2
