"""Numba's threading layer for the film threads of worker processes.

The film batch (``films/batch.py``) runs a ``prange(2)`` over two film threads. Under Celery's
prefork pool the layer must be fork-safe, so OpenMP (libgomp) is out. Of the two fork-safe
layers, TBB keeps most of the threads' gain and ``workqueue`` loses it (its futex hand-off per
parallel region costs what the second thread saves). Measured on the 10-point short demo
(``bench/runup.py --settle 0.01 --record 0.01``, 2-vCPU Xeon, 2026-12-14): films 5.7–5.9 s on
TBB with two threads, 5.2–5.4 s on OpenMP, 8.2 s on workqueue, 8.4 s on one thread. Two such
runs side by side took 11.3 s each on TBB with two threads and 10.8–11.0 s on one thread,
because ``ThreadChoice`` falls back to one thread while threads lose.

PyPI's ``tbb`` wheel puts ``libtbb.so.12`` into ``<prefix>/lib``, which the dynamic loader
does not search inside a virtualenv. So ``choose()`` loads it by path (RTLD_GLOBAL) before
Numba looks for it.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

LAYER_ENV = "NUMBA_THREADING_LAYER"
TBB_SONAME = "libtbb.so.12"


def _tbb_candidates() -> list[Path]:
    """Where a pip-installed TBB library may lie: <prefix>/lib of this environment and its
    base installation."""
    prefixes = dict.fromkeys([sys.prefix, sys.base_prefix, sys.exec_prefix])
    return [Path(p) / "lib" / TBB_SONAME for p in prefixes]


def _load_tbb_by_path() -> None:
    """Load the first TBB library found under the environment's ``lib`` (RTLD_GLOBAL, so
    Numba's TBB pool links against it) and put that folder on $LD_LIBRARY_PATH for child
    processes (the kernel-cache fill runs in one)."""
    for lib in _tbb_candidates():
        if not lib.is_file():
            continue
        try:
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
        except OSError:
            continue
        paths = [p for p in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
        if str(lib.parent) not in paths:
            os.environ["LD_LIBRARY_PATH"] = os.pathsep.join([str(lib.parent), *paths])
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
    """The layer for this process and its children: $NUMBA_THREADING_LAYER if set, else "tbb"
    where it can be used, else "workqueue" (where one film thread pays better, see
    ``worker_threads``). Call before the first parallel kernel runs or compiles (compiling
    one starts the layer). Returns the layer."""
    usable = tbb_usable()
    layer = os.environ.get(LAYER_ENV, "").strip() or ("tbb" if usable else "workqueue")
    os.environ[LAYER_ENV] = layer
    import numba  # (numba.config read the environment when it was imported)

    numba.config.THREADING_LAYER = layer  # type: ignore[attr-defined]
    return layer


def worker_threads(layer: str) -> str:
    """Default $RINGWHIRL_ENGINE_THREADS of a worker process on ``layer``: up to two film
    threads on TBB (``ThreadChoice`` measures whether they pay), one otherwise."""
    return str(min(2, os.cpu_count() or 1)) if layer == "tbb" else "1"


def configure_worker() -> str:
    """``choose`` the layer and default $RINGWHIRL_ENGINE_THREADS by it (a value already set is
    kept); returns the layer."""
    layer = choose()
    os.environ.setdefault("RINGWHIRL_ENGINE_THREADS", worker_threads(layer))
    return layer
