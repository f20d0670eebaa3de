"""Invalidate Numba's on-disk cache of a kernel when a module it calls into changes.

Numba keys a cached function on its own source file only: a cached ``journal_step`` would keep
running stale code after an edit of ``fv.py`` or ``relaxation.py`` (whose functions and
constants it compiled in). ``guard`` hashes the sources of the listed modules and flushes the
dispatcher's cache index when the hash differs from the one stored beside it.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from types import ModuleType
from typing import Any


def guard(dispatcher: Any, modules: list[ModuleType]) -> None:
    """Flush ``dispatcher``'s disk cache if any of ``modules`` changed since it was stamped."""
    cache = getattr(dispatcher, "_cache", None)
    if cache is None or not hasattr(cache, "flush"):
        return
    h = hashlib.sha256()
    for m in modules:
        f = getattr(m, "__file__", None)
        if f:
            h.update(Path(f).read_bytes())
    digest = h.hexdigest()
    try:
        stamp = Path(cache.cache_path) / f"{dispatcher.py_func.__qualname__}.deps-sha256"
        if stamp.exists() and stamp.read_text() == digest:
            return
        cache.flush()
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # read-only cache location: numba falls back to no caching anyway
        return
