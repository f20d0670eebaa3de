"""Reproducibility across cache states (``worker.engine.warmup``).

A Numba kernel compiled in-process runs different machine code from the same kernel loaded
from the disk cache (the results differ in the last bits, which the run-up's chaotic whirl
amplifies to per cent). ``warm_up`` therefore compiles in a child process and loads here; a
run must then give bitwise the same result on a cold cache as on a warm one.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_RUN = """
import hashlib, json
import numpy as np
from backend.spec.design import Design
import worker.tasks
from worker.engine.runup import run_runup
from worker.engine.warmup import _TINY, _TINY_FULL, compiled_here, warm_up
print("COMPILED_AT_IMPORT", compiled_here())
warm_up()
h = hashlib.sha256()
for tiny in (_TINY, _TINY_FULL):
    d = json.loads(json.dumps(tiny))
    d["analysis"]["record_time_s"] = 0.002
    arrays = run_runup(Design.model_validate(d)).arrays()
    for k in sorted(arrays):
        h.update(k.encode()); h.update(np.ascontiguousarray(arrays[k]).tobytes())
print("HASH", h.hexdigest())
"""


def _run(cache: Path) -> tuple[str, int]:
    """(hash line, kernels compiled by the imports before ``warm_up``)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    env.pop("RINGWHIRL_JIT_CACHE_FILLED", None)
    out = subprocess.run([sys.executable, "-c", _RUN], cwd=ROOT, env=env, capture_output=True,
                         text=True, check=True, timeout=900).stdout.splitlines()
    n_import = next(int(line.split()[1]) for line in out if line.startswith("COMPILED_AT_IMPORT"))
    return next(line for line in out if line.startswith("HASH")), n_import


def test_a_run_on_a_cold_cache_equals_a_run_on_the_warm_cache(tmp_path: Path) -> None:
    """First run: a cache folder without a completed fill (its child empties it and compiles
    everything; a stray file stands for kernels another process compiled there first, which
    poisoned later loads); second run: the filled cache. Both run the tiny quick and
    full-fidelity run-ups (four 64×16 JFO films, 2.4 ms) and hash every result array.
    Importing the entry points (engine, Celery tasks) must compile nothing: a kernel compiled
    then, on the cold cache, is this process's own and not the child's (the quick kernels were,
    until 2026-12-13: their signatures compile them on import)."""
    from worker.engine import CACHE_PREFIX, _source_tag
    from worker.engine.warmup import FILLED_MARK

    folder = tmp_path / "numba" / f"{CACHE_PREFIX}{_source_tag()}"
    (folder / "films_x").mkdir(parents=True)
    stray = folder / "films_x" / "fast.fast_step-1.py311.nbi"
    stray.write_text("compiled by another process")
    cold, n_import = _run(tmp_path / "numba")
    assert n_import == 0
    assert not stray.exists()
    assert (folder / FILLED_MARK).read_text() == "full"
    warm, _ = _run(tmp_path / "numba")
    assert cold == warm


def test_prune_versions_keeps_the_current_and_the_most_recent(tmp_path: Path) -> None:
    """Of five engine-version folders the current one and the two most recent others stay;
    folders that are not engine versions are not touched."""
    import time

    from worker.engine.warmup import prune_versions

    folders = []
    for k in range(5):
        d = tmp_path / f"engine-{k:012d}"
        (d / "films").mkdir(parents=True)
        t = time.time() - 100 * (5 - k)  # engine-…4 the newest
        os.utime(d, (t, t))
        folders.append(d)
    (tmp_path / "other").mkdir()
    current = folders[0]  # the oldest by date, but in use: kept
    removed = prune_versions(str(current), keep=3)
    assert sorted(removed) == folders[1:3]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [current.name, folders[3].name, folders[4].name, "other"])
