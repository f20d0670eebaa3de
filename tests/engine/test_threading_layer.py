"""The worker's Numba threading layer (``worker.engine.threading_layer``): TBB, fork-safe under
the prefork pool, where its wheel is installed (x86_64 Linux), else workqueue; checked in fresh
interpreters, since the layer is fixed once a process has started it."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# a parallel kernel in the parent, a fork, the same kernel in the child: what a fork-safe layer
# survives (the worker's main process runs no parallel code before the pool forks today; the
# layer keeps a pool process working if it ever does)
FORK_AFTER_PARALLEL = textwrap.dedent("""
    import os, sys
    {setup}
    import numba
    from numba import njit, prange

    @njit(parallel=True)
    def total(n):
        s = 0.0
        for i in prange(n):
            s += i
        return s

    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    assert total(1000) == 499500.0
    pid = os.fork()
    if pid == 0:
        os._exit(0 if total(1000) == 499500.0 else 3)
    _, status = os.waitpid(pid, 0)
    from worker.engine.films.batch import engine_threads
    print(numba.threading_layer(), engine_threads(),
          os.waitstatus_to_exitcode(status))
""")


def _run(setup: str, **env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items()
             if k not in {"NUMBA_THREADING_LAYER", "RINGWHIRL_ENGINE_THREADS", "LD_LIBRARY_PATH"}}
    return subprocess.run([sys.executable, "-c", FORK_AFTER_PARALLEL.format(setup=setup)],
                          env={**clean, **env}, cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


TBB_WHEEL = pytest.mark.skipif(platform.machine() != "x86_64" or sys.platform != "linux",
                               reason="the tbb wheel (a dependency on x86_64 Linux only)")
CONFIGURE = "from worker.engine import threading_layer; threading_layer.configure_worker()"
# what a machine without the wheel sees: no TBB library, Numba's TBB pool not importable
NO_TBB = ("import sys; sys.modules['numba.np.ufunc.tbbpool'] = None; "
          "from worker.engine import threading_layer; "
          "threading_layer._tbb_candidates = lambda: []; threading_layer.configure_worker()")


@TBB_WHEEL
def test_worker_processes_get_tbb_with_two_film_threads_and_survive_a_fork() -> None:
    """The reference is the fork itself: a child forked after a parallel region must run
    parallel code again (GNU OpenMP cannot, see the next test)."""
    p = _run(CONFIGURE)
    assert p.returncode == 0, p.stderr[-2000:]
    layer, threads, child = p.stdout.split()
    assert layer == "tbb"
    assert int(threads) == min(2, os.cpu_count() or 1)
    assert child == "0"


def test_gnu_openmp_is_what_the_fork_check_catches() -> None:
    """The same script on Numba's OpenMP layer (GNU libgomp): the forked child must not run
    parallel code; Numba stops it. So the test above can fail."""
    p = _run("", NUMBA_THREADING_LAYER="omp")
    if "No threading layer could be loaded" in p.stderr:
        pytest.skip("no OpenMP runtime here")
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.split()[0] == "omp"
    assert p.stdout.split()[2] != "0"


def test_a_layer_the_operator_set_is_kept() -> None:
    p = _run(CONFIGURE, NUMBA_THREADING_LAYER="workqueue")
    assert p.returncode == 0, p.stderr[-2000:]
    layer, threads, child = p.stdout.split()
    assert (layer, threads, child) == ("workqueue", "1", "0")


def test_without_tbb_workers_fall_back_to_workqueue_on_one_thread() -> None:
    p = _run(NO_TBB)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.split() == ["workqueue", "1", "0"]


def test_an_operator_tbb_that_cannot_load_falls_back_with_a_warning() -> None:
    """Not a run failing later with "No threading layer could be loaded"."""
    p = _run(NO_TBB, NUMBA_THREADING_LAYER="TBB")
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.split() == ["workqueue", "1", "0"]
    assert "cannot be loaded" in p.stderr


@TBB_WHEEL
def test_the_cache_fill_child_starts_tbb_from_the_workers_environment() -> None:
    """The fill child is a new interpreter (``python -m worker.engine.warmup --fill``) that
    gets the layer by environment only; ``prepare_child`` (its first call) loads TBB."""
    script = ("from worker.engine import threading_layer; threading_layer.configure_worker(); "
              "import os, subprocess, sys; print(subprocess.run([sys.executable, '-c', "
              "'from worker.engine import threading_layer; threading_layer.prepare_child(); "
              "from numba.np.ufunc import parallel; parallel._launch_threads(); "
              "import numba; print(numba.threading_layer())'], env=os.environ, "
              "capture_output=True, text=True).stdout.strip())")
    clean = {k: v for k, v in os.environ.items()
             if k not in {"NUMBA_THREADING_LAYER", "RINGWHIRL_ENGINE_THREADS", "LD_LIBRARY_PATH"}}
    p = subprocess.run([sys.executable, "-c", script], env=clean, cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip() == "tbb"


def test_a_fanned_out_point_gets_its_share_of_the_cores(monkeypatch: pytest.MonkeyPatch) -> None:
    from worker.engine import threading_layer as tl

    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    monkeypatch.setenv(tl.THREADS_ENV, "2")
    for pool, threads in (("1", 2), ("2", 2), ("4", 1), ("8", 1), ("", 2), ("auto", 2)):
        monkeypatch.setenv(tl.POOL_ENV, pool)
        assert tl.fan_out_point_threads() == threads, pool
    monkeypatch.setenv(tl.THREADS_ENV, "1")
    monkeypatch.setenv(tl.POOL_ENV, "1")
    assert tl.fan_out_point_threads() == 1
    with tl.film_threads(3):
        assert os.environ[tl.THREADS_ENV] == "3"
    assert os.environ[tl.THREADS_ENV] == "1"
