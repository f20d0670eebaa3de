"""Load every engine kernel from the Numba disk cache, filling the cache in a child process.

The Celery worker calls :func:`warm_up` at process start so that the first job does not pay
the JIT cost (~15 s CPU cold for the quick kernels, ~60–80 s with the full-fidelity ones; ~1–3
s from the disk cache ``NUMBA_CACHE_DIR``); ``ringwhirl run`` and the benches call it too. The
cache folder is per engine version (``worker/engine/__init__.py``); after a fill, all but the
KEEP_VERSIONS most recent version folders are removed.

Why a child process: a kernel compiled in this process runs different machine code from the
same kernel loaded from the disk cache (measured with Numba 0.68: the film solve of a fresh
compile and of a cache load differ in the last bits; in the chaotic whirl of a run-up that grows
to ~2 % in 1X at 180–200 krpm), and which code a fresh compile gives depends on what the
process compiled before. Code loaded from the cache is the same whichever process wrote it. So
:func:`fill_cache` compiles in a child (``python -m worker.engine.warmup --fill``) and this
process only loads: a run gives the same result on a cold or a warm cache, in the CLI, a fan-out
child or a worker. If the child fails (no writable cache), this process compiles as before.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

FILLED_ENV = "RINGWHIRL_JIT_CACHE_FILLED"  # "<kind>:<cache dir>" once filled (inherited)
FILL_TIMEOUT_S = 1800.0  # a cold fill takes ~1–2 min on 2 cores
ROOT = Path(__file__).resolve().parents[2]
KEEP_VERSIONS = 3  # engine-version cache folders kept (the current one included)
FILLED_MARK = ".filled"  # in a cache folder: the kind ("full" / "quick") of its completed fill

_TINY: dict[str, Any] = {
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


# the same rotor on the full model: rigid housing (the kernels' argument types are those of a
# modal housing), a few steps of one point
_TINY_FULL = copy.deepcopy(_TINY)
_TINY_FULL["name"] = "warm-up (full)"
_TINY_FULL["housing"] = {"model": "rigid"}
_TINY_FULL["analysis"].update(fidelity="full", settle_time_s=0.0002, record_time_s=0.0004)


def run_tiny(full: bool = True) -> None:
    """The tiny quick run-up (and full, if ``full``, on one film thread and on two: the
    Jacobian's serial and threaded variants are separate kernels, and a process may use
    either whatever its own setting: a worker's fanned-out points run on one): compiles or
    loads every kernel."""
    from backend.spec.design import Design
    from worker.engine.runup import run_runup
    from worker.engine.threading_layer import film_threads

    run_runup(Design.model_validate(_TINY))
    if not full:
        return
    for n in (1, 2):  # (2 is capped at Numba's pool: one core has no threaded variant to run)
        with film_threads(n):
            run_runup(Design.model_validate(_TINY_FULL))
    # kernels that only a modal housing calls (the tiny design's housing is rigid), on arrays
    # of the types the full model passes (C-contiguous float64)
    import numpy as np

    from worker.engine.full.kernels import bore_deformation

    bore_deformation(np.zeros((2, 6)), np.zeros((2, 3)), np.zeros(3), np.zeros((3, 2)))


def cache_dir() -> str:
    """The Numba disk cache in use (``NUMBA_CACHE_DIR``; Numba's default beside the sources)."""
    import numba

    return str(getattr(numba.config, "CACHE_DIR", "") or "")


def fill_cache(full: bool = True) -> bool:
    """Compile every kernel into the disk cache in a child process (nothing to do when a fill
    of this kind completed in the folder: ``FILLED_MARK``); False if the child failed or timed
    out. Done once per cache directory and process tree: ``FILLED_ENV`` (inherited by child
    processes) records the kind and directory filled — or that filling it failed, so that pool
    processes do not all retry.

    A fill starts from an empty folder, under a file lock (two workers starting at once wait
    for each other): kernels that another process compiled there first (a film solve, a test
    file run alone) and full-model kernels compiled on top of them loaded fine in the filling
    process but crashed every later process that loaded them (reproduced 2026-12-13: pytest of
    ``test_film_batch.py`` alone, then two fills — the second segfaulted in ``full_rhs``)."""
    cache = cache_dir()
    mark = os.environ.get(FILLED_ENV, "")
    kinds = ("full",) if full else ("full", "quick")
    if mark in {f"{k}:{cache}" for k in kinds}:
        return True
    if mark == f"failed:{cache}":
        return False
    ok, why = _fill_locked(cache, full, kinds)
    if not ok:
        print(f"warm_up: filling the kernel cache {cache!r} in a child process failed ({why}); "
              "kernels compile in this process", file=sys.stderr)
        os.environ[FILLED_ENV] = f"failed:{cache}"
        return False
    os.environ[FILLED_ENV] = f"{'full' if full else 'quick'}:{cache}"
    prune_versions(cache)
    return True


def _fill_locked(cache: str, full: bool, kinds: tuple[str, ...]) -> tuple[bool, str]:
    """The fill of :func:`fill_cache` under ``cache``'s lock file: (ok, why not)."""
    import fcntl
    import shutil

    folder = Path(cache) if cache else None
    if folder is None:  # Numba's default cache beside the sources: no folder of our own
        return _run_fill_child(cache, full)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".fill.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        marker = folder / FILLED_MARK
        done = marker.read_text().strip() if marker.exists() else ""
        if done in kinds:
            return True, ""
        for p in folder.iterdir():  # a partial or foreign cache: start empty
            if p.name != ".fill.lock":
                shutil.rmtree(p) if p.is_dir() else p.unlink()
        ok, why = _run_fill_child(cache, full)
        if ok:
            marker.write_text("full" if full else "quick")
        return ok, why


def _run_fill_child(cache: str, full: bool) -> tuple[bool, str]:
    """``python -m worker.engine.warmup --fill`` with this process's cache: (ok, stderr)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache) if cache else dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH", "")) if p)
    cmd = [sys.executable, "-m", "worker.engine.warmup", "--fill"] + ([] if full else ["--quick"])
    try:
        done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                              check=False, timeout=FILL_TIMEOUT_S)
        return done.returncode == 0, done.stderr.strip()[-300:] or f"exit {done.returncode}"
    except subprocess.TimeoutExpired:
        return False, f"no result within {FILL_TIMEOUT_S:.0f} s"


def prune_versions(cache: str, keep: int | None = None) -> list[Path]:
    """Remove the older engine-version folders beside ``cache`` (all but the ``keep`` most
    recently modified, ``cache`` itself always kept); returns the removed folders. A process of
    an older engine that still runs only recompiles what it had not loaded yet."""
    import shutil

    from worker.engine import CACHE_PREFIX

    here = Path(cache)
    if not cache or not here.name.startswith(CACHE_PREFIX):
        return []
    keep = KEEP_VERSIONS if keep is None else keep
    others = sorted((p for p in here.parent.glob(CACHE_PREFIX + "*") if p.is_dir() and p != here),
                    key=lambda p: p.stat().st_mtime, reverse=True)
    removed = others[max(keep - 1, 0):]
    for p in removed:
        shutil.rmtree(p, ignore_errors=True)
    return removed


def compiled_here() -> int:
    """How many engine kernels this process compiled itself instead of loading them from the
    disk cache (Numba's per-dispatcher cache misses)."""
    import gc

    from numba.core.registry import CPUDispatcher

    return sum(sum(o.stats.cache_misses.values()) for o in gc.get_objects()
               if isinstance(o, CPUDispatcher)
               and getattr(o.py_func, "__module__", "").startswith("worker.engine"))


def warm_up(full: bool = True) -> float:
    """Fill the disk cache in a child process (:func:`fill_cache`), then load every kernel
    here by the tiny run-ups; warns when kernels had to be compiled here after all (cache not
    writable); returns the wall time (s) incl. imports."""
    t0 = time.perf_counter()
    fill_cache(full)
    run_tiny(full)
    n = compiled_here()
    if n:
        print(f"warm_up: {n} kernels were compiled in this process, not loaded from the cache "
              f"{cache_dir()!r}: results may differ in the last bits from cache-loaded runs",
              file=sys.stderr)
    return time.perf_counter() - t0


if __name__ == "__main__":  # pragma: no cover - the child of ``fill_cache``, or by hand
    if "--fill" in sys.argv:
        from worker.engine.threading_layer import prepare_child

        prepare_child()
        run_tiny(full="--quick" not in sys.argv)
    else:
        print(f"warm_up: {warm_up():.2f} s")
