"""Numba's threading layer and film threads of Celery worker processes.

The film batch (``films/batch.py``) runs a ``prange(2)`` over two film threads. Under Celery's
prefork pool the layer should be fork-safe: GNU OpenMP cannot run parallel code in a process
forked after a parallel region. The worker's main process runs none (it compiles in a child,
``warmup.fill_cache``), so OpenMP would work today; a fork-safe layer keeps it so if that ever
changes. Of the two fork-safe layers TBB keeps most of the threads' gain and ``workqueue``
loses it (its futex hand-off per parallel region costs what the second thread saves).
Measured on the 10-point short demo (``bench/runup.py --settle 0.01 --record 0.01``, 2-vCPU
Xeon, 2026-12-14): films 5.7–5.9 s on TBB with two threads, 5.2–5.4 s on OpenMP, 8.2 s on
workqueue with two, 8.4 s on one thread; two runs side by side 11.3 s each on TBB with two
threads against 10.8–11.0 s on one (``ThreadChoice`` falls back to one while threads lose).

PyPI's ``tbb`` wheel puts ``libtbb.so.12`` into ``<prefix>/lib``, which the dynamic loader does
not search inside a virtualenv, so it is loaded by path (RTLD_GLOBAL) before Numba looks for
it: by ``choose`` in the worker (inherited by the forked pool) and by ``prepare_child`` in the
kernel-cache fill's child process.

A fanned-out point gets the cores shared out among the node's pool processes
(``fan_out_point_threads``): the fan-out's other points fill them.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator
from pathlib import Path

LAYER_ENV = "NUMBA_THREADING_LAYER"
THREADS_ENV = "RINGWHIRL_ENGINE_THREADS"  # film threads of a run (``films.batch.engine_threads``)
POOL_ENV = "RINGWHIRL_POOL_PROCESSES"  # the worker's pool size, for its pool processes
TBB_SONAME = "libtbb.so.12"
TBB_LAYERS = ("tbb", "safe")  # Numba's names that need TBB


def _tbb_candidates() -> list[Path]:
    """Where a pip-installed TBB library may lie: ``lib`` of this environment and its base."""
    prefixes = dict.fromkeys([sys.prefix, sys.base_prefix, sys.exec_prefix])
    return [Path(p) / "lib" / TBB_SONAME for p in prefixes]


def _load_tbb_by_path() -> None:
    """Load the first TBB library found (RTLD_GLOBAL: Numba's TBB pool then links to it)."""
    for lib in _tbb_candidates():
        if lib.is_file():
            with contextlib.suppress(OSError):
                ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
                return


def tbb_usable() -> bool:
    """True when Numba can use its TBB layer here (the library loaded by path if needed)."""
    _load_tbb_by_path()
    try:
        from numba.np.ufunc import parallel, tbbpool  # type: ignore[attr-defined]  # noqa: F401

        check = getattr(parallel, "_check_tbb_version_compatible", None)
        if check is not None:
            check()
    except Exception:  # ImportError, or Numba's own version check (a warning or an error)
        return False
    return True


def choose() -> str:
    """The layer for this process and its children: $NUMBA_THREADING_LAYER if set (but TBB
    that cannot be loaded here falls back to workqueue, with a warning, rather than failing
    every full-fidelity run), else "tbb" where it can be used, else "workqueue". Call before
    the first parallel kernel runs or loads (that starts the layer). Returns the layer."""
    asked = os.environ.get(LAYER_ENV, "").strip().lower()
    if asked and asked not in TBB_LAYERS:
        layer = asked
    elif tbb_usable():
        layer = asked or "tbb"
    else:
        if asked:
            print(f"{LAYER_ENV}={asked}: Numba's TBB layer cannot be loaded here (pip install "
                  "tbb); using workqueue", file=sys.stderr)
        layer = "workqueue"
    os.environ[LAYER_ENV] = layer
    import numba  # (numba.config read the environment when it was imported)

    numba.config.THREADING_LAYER = layer  # type: ignore[attr-defined]
    return layer


def configure_worker(pool_processes: int | None = None) -> str:
    """``choose`` the layer and record the pool size; off TBB, one film thread (a value of
    $RINGWHIRL_ENGINE_THREADS already set is kept; on TBB the engine's default applies, up to
    two, which ``ThreadChoice`` measures). Returns the layer."""
    layer = choose()
    if layer not in TBB_LAYERS:
        os.environ.setdefault(THREADS_ENV, "1")
    if pool_processes:
        os.environ[POOL_ENV] = str(pool_processes)
    return layer


def prepare_child() -> None:
    """In a child process started with the worker's environment (the cache fill): load TBB by
    path if the layer asks for it."""
    if os.environ.get(LAYER_ENV, "").strip().lower() in TBB_LAYERS:
        _load_tbb_by_path()


def _whole(name: str) -> int | None:
    """$name if it is a whole number ≥ 1, else None."""
    raw = os.environ.get(name, "").strip()
    return int(raw) if raw.isdecimal() and int(raw) > 0 else None


def requested_threads() -> int | None:
    """$RINGWHIRL_ENGINE_THREADS if it is a whole number ≥ 1, else None."""
    return _whole(THREADS_ENV)


def cores_share(n_proc: int) -> int:
    """Film threads of each of ``n_proc`` processes that run at once: the cores shared out,
    capped by $RINGWHIRL_ENGINE_THREADS if set (the local fan-out, a worker's fanned-out
    points)."""
    share = max(1, (os.cpu_count() or 1) // max(1, n_proc))
    asked = requested_threads()
    return share if asked is None else min(share, asked)


def fan_out_point_threads() -> int:
    """Film threads for one fanned-out point: the node's cores shared by its pool processes
    (``cores_share``). Measured through a concurrency-2 worker on 2 vCPUs (full demo fanned
    out): 25.9 s on one thread per point, 27.0–28.8 s on two."""
    return cores_share(_whole(POOL_ENV) or 1)


@contextlib.contextmanager
def film_threads(n: int) -> Iterator[None]:
    """$RINGWHIRL_ENGINE_THREADS = n within the block (read when a run's films are set up)."""
    before = os.environ.get(THREADS_ENV)
    os.environ[THREADS_ENV] = str(n)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(THREADS_ENV, None)
        else:
            os.environ[THREADS_ENV] = before


def in_use() -> tuple[str, int]:
    """(the layer Numba started, or "not started"; the film threads a run would use)."""
    import numba

    from .films.batch import engine_threads

    layer = "not started"
    with contextlib.suppress(ValueError):
        layer = str(numba.threading_layer())
    return layer, engine_threads()
