"""A side thread that beats periodically while a long computation runs (heartbeats)."""

from __future__ import annotations

import threading
from typing import Self


class Periodic:
    """Call ``beat()`` every ``period_s`` seconds from a daemon thread while the context is
    open, until ``beat()`` returns False. Subclasses define ``beat``."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def beat(self) -> bool:
        raise NotImplementedError

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            if not self.beat():
                return

    def __enter__(self) -> Self:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
