"""Bench: a design through the service, as a user sees it (prints figures, asserts nothing).

    .venv/bin/python bench/worker_runup.py [design.json] [--runs N] [--fan-out]
                                           [--concurrency N] [--env KEY=VALUE ...]
                                           [--cold-housing]

Starts its own stack (``backend.devstack``: a Redis on a free port, a Celery worker of the
given concurrency, the API, SQLite, all in a temporary folder; the built-in housing's cache is
copied from ``var/cache/housing`` when there, unless ``--cold-housing``: then the first run
builds it, as on a fresh machine), submits the design N times one after another
(``ringwhirl submit --wait``, serial chain or ``--fan-out``) and prints per run the time from
submission to the finished result as the client sees it (it polls every second) and the
worker's ``wall_time_s``, then
the medians, the machine and the layer and film threads the pool processes report.
Default: examples/demo_turbocharger_full.json, 3 runs, serial, concurrency 2 (the
docker-compose worker). ``--env NUMBA_THREADING_LAYER=workqueue --env
RINGWHIRL_ENGINE_THREADS=1`` gives the workers' setting before the fifteenth session.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _cpu() -> str:
    with open("/proc/cpuinfo") as f:
        names = re.findall(r"model name\s*:\s*(.*)", f.read())
    return f"{names[0] if names else platform.processor()} × {os.cpu_count()}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("design", nargs="?", default=str(ROOT / "examples/demo_turbocharger_full.json"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--fan-out", action="store_true")
    ap.add_argument("--concurrency", type=int, default=2)
    ap.add_argument("--env", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--cold-housing", action="store_true",
                    help="start without the built housings (the first run builds its housing)")
    a = ap.parse_args()
    from backend import devstack

    bad = [kv for kv in a.env if "=" not in kv]
    if bad:
        ap.error(f"--env wants KEY=VALUE, got {bad[0]!r}")
    extra = dict(kv.split("=", 1) for kv in a.env)
    var = Path(tempfile.mkdtemp(prefix="ringwhirl-bench-"))
    housing = ROOT / "var" / "cache" / "housing"
    if housing.is_dir() and not a.cold_housing:
        shutil.copytree(housing, var / "cache" / "housing")
    t0 = time.perf_counter()
    try:
        stack = devstack.start(var, api_port=devstack.free_port(),
                               redis_port=devstack.free_port(), own_redis=True,
                               worker_concurrency=a.concurrency, extra_env=extra)
    except BaseException:
        shutil.rmtree(var, ignore_errors=True)
        raise
    print(f"stack up in {time.perf_counter() - t0:.1f} s (worker concurrency {a.concurrency}"
          f"{', ' + ' '.join(a.env) if a.env else ''}); {'fanned out' if a.fan_out else 'serial'}"
          f" runs of {Path(a.design).name}{', housing not built yet' if a.cold_housing else ''}",
          flush=True)
    seen, worker = [], []
    try:
        for k in range(a.runs):
            load = os.getloadavg()[0]
            t = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "backend.cli", "submit", a.design,
                                "--server", stack.api_url, "--wait",
                                *(["--fan-out"] if a.fan_out else [])],
                               env=stack.env, cwd=ROOT, capture_output=True, text=True)
            dt = time.perf_counter() - t
            lines = p.stdout.strip().splitlines()
            if p.returncode != 0:  # (the run as it ended is the last line, when there is one)
                why = json.loads(lines[-1]).get("error") if len(lines) > 1 else p.stderr[-500:]
                print(f"run {k + 1}: exit {p.returncode}: {why}")
                continue
            run = json.loads(lines[-1])
            seen.append(dt)
            worker.append(run["wall_time_s"])
            print(f"run {k + 1}: {dt:.1f} s submitted → result ({run['status']}), worker wall "
                  f"{run['wall_time_s']:.1f} s, load average {load:.2f}", flush=True)
        log_text = (var / "log" / "worker.log").read_text()
        pool_lines = sorted(set(re.findall(r"Numba threading layer .*", log_text)))
        housing_lines = re.findall(r"housing \S+(?: published|: building|: waiting| fetched).*",
                                   log_text)
    finally:
        stack.stop()
        shutil.rmtree(var, ignore_errors=True)
    if seen:
        print(f"median of {len(seen)}: {statistics.median(seen):.1f} s as seen by the client, "
              f"{statistics.median(worker):.1f} s worker wall")
    print(f"machine: {_cpu()}; pool processes: {'; '.join(pool_lines) or 'no start-up line'}")
    for line in housing_lines:  # (builds, waits and fetches of the shared housing)
        print(f"worker: {line}")


if __name__ == "__main__":
    main()
