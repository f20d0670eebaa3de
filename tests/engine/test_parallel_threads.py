"""Film threads of processes that run at once: the local fan-out's (``engine.parallel``) and a
worker's fanned-out points (``threading_layer.cores_share``)."""

from __future__ import annotations

import os

import pytest

from worker.engine.threading_layer import THREADS_ENV, cores_share


def test_cores_are_shared_out(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(THREADS_ENV, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    assert cores_share(1) == 4
    assert cores_share(2) == 2
    assert cores_share(8) == 1


def test_user_setting_caps_the_share(monkeypatch: pytest.MonkeyPatch) -> None:
    """A $RINGWHIRL_ENGINE_THREADS the user set is an upper bound, not overwritten."""
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    monkeypatch.setenv(THREADS_ENV, "1")
    assert cores_share(1) == 1
    monkeypatch.setenv(THREADS_ENV, "8")
    assert cores_share(2) == 2
    monkeypatch.setenv(THREADS_ENV, "junk")
    assert cores_share(2) == 2
