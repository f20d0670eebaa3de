"""The worker's Numba threading layer (``worker.threading_layer``): TBB, fork-safe under the
prefork pool, where its wheel is installed (x86_64); checked in fresh interpreters, since the
layer is fixed once a process has started it."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# a parallel kernel in the parent, a fork, the same kernel in the child: what Celery's prefork
# pool does when a pool process is replaced after the parent ran (or compiled) parallel code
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

    numba.set_num_threads(2)
    assert total(1000) == 499500.0
    pid = os.fork()
    if pid == 0:
        os._exit(0 if total(1000) == 499500.0 else 3)
    _, status = os.waitpid(pid, 0)
    print(numba.threading_layer(), os.environ.get("RINGWHIRL_ENGINE_THREADS"),
          os.waitstatus_to_exitcode(status))
""")


def _run(setup: str, **env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items()
             if k not in {"NUMBA_THREADING_LAYER", "RINGWHIRL_ENGINE_THREADS", "LD_LIBRARY_PATH"}}
    return subprocess.run([sys.executable, "-c", FORK_AFTER_PARALLEL.format(setup=setup)],
                          env={**clean, **env}, cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.skipif(platform.machine() != "x86_64" or sys.platform != "linux",
                    reason="the tbb wheel (a dependency on x86_64 only)")
def test_worker_processes_get_tbb_with_two_film_threads_and_survive_a_fork() -> None:
    """The reference is the fork itself: a child forked after a parallel region must run
    parallel code again (GNU OpenMP cannot, see the next test)."""
    p = _run("from worker import threading_layer; threading_layer.configure_worker()")
    assert p.returncode == 0, p.stderr[-2000:]
    layer, threads, child = p.stdout.split()
    assert layer == "tbb"
    assert threads == str(min(2, os.cpu_count() or 1))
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
    p = _run("from worker import threading_layer; threading_layer.configure_worker()",
             NUMBA_THREADING_LAYER="workqueue")
    assert p.returncode == 0, p.stderr[-2000:]
    layer, threads, child = p.stdout.split()
    assert (layer, threads, child) == ("workqueue", "1", "0")
