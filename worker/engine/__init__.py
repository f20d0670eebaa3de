"""Ringwhirl engine. Kept import-light: heavy Numba modules load on first use.

Entry points: ``worker.engine.runup.run_runup`` / ``run_speed_point`` (both fidelities;
importing them compiles nothing); ``warm_up()`` fills the kernel cache in a child process and
loads every kernel (call once per worker process).

Importing this package points Numba's disk cache at a folder per engine version:
``$NUMBA_CACHE_DIR/engine-<hash of worker/engine's sources>`` (when NUMBA_CACHE_DIR is not
set, ``var/numba_cache`` of a writable checkout, else ``~/.cache/ringwhirl/numba_cache``).
Numba validates a cached kernel by its own source file only; with kernels calling kernels in
other files, a cache that had seen earlier versions of the sources gave kernels that crashed
when loaded (2026-12-13: a
segmentation fault in ``full_rhs`` after an edit of ``full/kernels.py``, every time it was
loaded; the same sources compiled into an empty folder ran fine). A changed engine therefore
starts an empty folder (compiled once by ``warm_up``'s child process, which then removes all
but the most recent ``warmup.KEEP_VERSIONS`` version folders). Numba's own default, a
``__pycache__`` beside each source, is not used: it is the mixed cache that crashed (seen again
2026-12-13 with a script started without NUMBA_CACHE_DIR after an edit of ``full/kernels.py``).
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

CACHE_PREFIX = "engine-"


@functools.cache
def _source_tag() -> str:
    """sha256 (12 hex) over the engine's Python sources, in path order; once per process."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


@functools.cache
def engine_version() -> str:
    """The engine's version: ``_source_tag()`` of its sources (which names the kernel cache
    folder), once per process (workers report it, ``backend.worker_registry``), with ``-superlu``
    appended where the housing build has no CHOLMOD (``housing.sparse_spd``): its housing
    differs in the last bits, so a run-up on it can differ by per cent in the whirl."""
    tag = _source_tag()
    return tag if has_cholmod() else f"{tag}-superlu"


def engine_build(builds_fe_housing: bool) -> str:
    """The engine build a run records (``RunupResult.engine_builds``): ``engine_version()`` when
    the run builds a finite-element housing, whose last bits depend on the sparse solver; else
    the sources' tag alone (fidelity "quick", a rigid or an imported housing), which computes
    the same with or without CHOLMOD, so a mixed fleet's runs of that kind name one build."""
    return engine_version() if builds_fe_housing else _source_tag()


@functools.cache
def has_cholmod() -> bool:
    """Whether CHOLMOD (the ``cholespy`` wheel) imports here: the housing build's sparse solver
    (``housing.sparse_spd``) and ``engine_version`` both go by this one test."""
    try:
        import cholespy  # noqa: F401
    except ImportError:
        return False
    return True


def _default_cache_base() -> str:
    """``var/numba_cache`` of a writable checkout (``pyproject.toml`` beside ``worker/``), else
    ``$XDG_CACHE_HOME/ringwhirl/numba_cache`` (``~/.cache``: an installed package)."""
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").is_file() and os.access(checkout, os.W_OK):
        return str(checkout / "var" / "numba_cache")
    home = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return str(Path(home) / "ringwhirl" / "numba_cache")


def _version_the_cache() -> None:
    base = os.environ.get("NUMBA_CACHE_DIR", "") or _default_cache_base()
    p = Path(base)
    if p.name.startswith(CACHE_PREFIX):  # inherited from a parent process: its base
        p = p.parent
    d = str(p / f"{CACHE_PREFIX}{_source_tag()}")  # (the kernels do not depend on the solver)
    os.environ["NUMBA_CACHE_DIR"] = d
    if "numba" in sys.modules:  # read at decoration time, so this still applies
        import numba

        numba.config.CACHE_DIR = d  # type: ignore[attr-defined]


_version_the_cache()


def warm_up() -> float:
    """Fill the kernel cache in a child process, then load every kernel; wall time (s)."""
    from worker.engine.warmup import warm_up as _warm_up

    return _warm_up()


__all__ = ["engine_build", "engine_version", "warm_up"]
