"""Bring up the embedded stack on one machine: Redis (if none listens), a Celery worker and the
API, for ``make run`` and for the end-to-end tests. Processes are real; their logs and pid files
live under ``var/``."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def listening(host: str, port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex((host, port)) == 0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(predicate: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.2)
    raise TimeoutError(f"{what} did not come up within {timeout_s:.0f} s")


def worker_answers(broker_url: str, worker: subprocess.Popen,
                   timeout_s: float) -> None:
    """Wait until the Celery worker process ``worker`` answers on ``broker_url`` (its
    ``inspect().stats()`` reply, matched by the process id, so another worker on the same
    broker does not count): a worker's first start compiles the engine's kernels into the disk
    cache before it takes tasks (1–3 min on 2 cores), and a run submitted before that waits in
    the queue. Raises RuntimeError if ``worker`` exits meanwhile, TimeoutError after
    ``timeout_s``."""
    from celery import Celery

    app = Celery("ringwhirl-devstack", broker=broker_url)
    try:
        def answered() -> bool:
            if worker.poll() is not None:
                raise RuntimeError(f"the worker exited with code {worker.returncode} before "
                                   "it was ready (see var/log/worker.log)")
            try:
                replies = app.control.inspect(timeout=1.0).stats() or {}
            except Exception:  # broker not reachable (kombu OperationalError, redis errors)
                return False
            return any(r.get("pid") == worker.pid for r in replies.values())

        wait_for(answered, timeout_s, "the worker")
    finally:
        app.close()


def http_ok(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=2) as r:
            return bool(r.status == 200)
    except OSError:
        return False


@dataclass
class Stack:
    """A running set of processes; ``stop()`` ends those this stack started."""

    var_dir: Path
    api_url: str
    broker_url: str
    env: dict[str, str]
    procs: list[subprocess.Popen] = field(default_factory=list)

    def add_worker(self, name: str, concurrency: int = 1) -> subprocess.Popen:
        """Start one more worker process (as another machine would) against the same stack."""
        proc = _spawn([sys.executable, "-m", "backend.cli", "worker", "--concurrency",
                       str(concurrency), "--hostname", f"{name}@%h"], self.env,
                      self.var_dir / "log" / f"{name}.log")
        self.procs.append(proc)
        return proc

    def stop(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in reversed(self.procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def _spawn(cmd: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    log.parent.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=log.open("ab"),
                            stderr=subprocess.STDOUT, start_new_session=True)


def start(var_dir: Path, api_port: int = 8000, redis_port: int = 6379,
          database_url: str = "", own_redis: bool = False, worker_concurrency: int = 1,
          extra_env: dict[str, str] | None = None,
          worker_ready_timeout_s: float = 1200.0) -> Stack:
    """Start (or reuse) Redis, then a worker and the API; wait until /health says ok and the
    worker answers a ping (after its first-start kernel compilation, ``worker_answers``)."""
    var_dir = var_dir.resolve()
    var_dir.mkdir(parents=True, exist_ok=True)
    procs: list[subprocess.Popen] = []
    if own_redis or not listening("127.0.0.1", redis_port):
        server = shutil.which("redis-server")
        if server is None:
            raise RuntimeError("no Redis listening and no redis-server installed "
                               "(apt-get install redis-server)")
        procs.append(_spawn([server, "--port", str(redis_port), "--bind", "127.0.0.1",
                             "--save", "", "--appendonly", "no", "--dir", str(var_dir)],
                            dict(os.environ), var_dir / "log" / "redis.log"))
        wait_for(lambda: listening("127.0.0.1", redis_port), 15, "redis-server")
    broker_url = f"redis://127.0.0.1:{redis_port}/0"
    env = dict(os.environ, RINGWHIRL_VAR_DIR=str(var_dir), RINGWHIRL_BROKER_URL=broker_url,
               NUMBA_CACHE_DIR=os.environ.get("NUMBA_CACHE_DIR",
                                              str(ROOT / "var" / "numba_cache")),
               PYTHONUNBUFFERED="1")
    if database_url:
        env["RINGWHIRL_DATABASE_URL"] = database_url
    env.update(extra_env or {})
    exe = [sys.executable, "-m", "backend.cli"]
    subprocess.run([*exe, "db", "upgrade"], env=env, cwd=ROOT, check=True)
    worker = _spawn([*exe, "worker", "--concurrency", str(worker_concurrency)], env,
                    var_dir / "log" / "worker.log")
    procs.append(worker)
    procs.append(_spawn([*exe, "serve", "--port", str(api_port)], env,
                        var_dir / "log" / "api.log"))
    api_url = f"http://127.0.0.1:{api_port}"
    stack = Stack(var_dir, api_url, env["RINGWHIRL_BROKER_URL"], env, procs)
    try:
        wait_for(lambda: http_ok(api_url + "/health"), 60, "the API")
        worker_answers(env["RINGWHIRL_BROKER_URL"], worker, worker_ready_timeout_s)
    except BaseException:  # (also Ctrl-C: the processes run in sessions of their own)
        stack.stop()
        raise
    (var_dir / "stack.json").write_text(json.dumps(
        {"pids": [p.pid for p in procs], "api_url": api_url}))
    return stack


def stop_recorded(var_dir: Path) -> None:
    """Stop what a previous ``up`` started (from var/stack.json)."""
    info = var_dir / "stack.json"
    if not info.exists():
        print("nothing recorded as running")
        return
    for pid in json.loads(info.read_text())["pids"]:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(pid, signal.SIGTERM)
    info.unlink()
    print("stopped")


def main() -> int:
    p = argparse.ArgumentParser(prog="python -m backend.devstack")
    p.add_argument("action", choices=["up", "down"])
    p.add_argument("--var-dir", default="var")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--demo", action="store_true", help="submit the demo and wait for it")
    a = p.parse_args()
    var_dir = Path(a.var_dir)
    if a.action == "down":
        stop_recorded(var_dir)
        return 0
    if listening("127.0.0.1", a.port):
        print(f"port {a.port} is taken: run `make stop` first (or another server is there)")
        return 1
    t0 = time.perf_counter()
    print("starting Redis (if none listens), a worker and the API; a worker's first start "
          "compiles the engine's kernels (1–3 min on 2 cores) ...", flush=True)
    stack = start(var_dir, api_port=a.port)
    print(f"Ringwhirl is up: API {stack.api_url}/docs, worker and Redis running "
          f"(logs in {var_dir}/log; stop with `make stop`).", flush=True)
    if a.demo:
        out = subprocess.run(
            [sys.executable, "-m", "backend.cli", "submit", str(ROOT / "examples" /
             "demo_turbocharger.json"), "--server", stack.api_url, "--wait"],
            env=stack.env, cwd=ROOT, capture_output=True, text=True)
        sys.stderr.write(out.stderr[-2000:])
        lines = out.stdout.strip().splitlines()
        first = json.loads(lines[0]) if lines else {}
        last = json.loads(lines[-1]) if lines else {}
        print(f"Demo run {first.get('run_id')}: {last.get('status')} "
              f"(engine wall time {last.get('wall_time_s')} s; "
              f"{time.perf_counter() - t0:.0f} s since start)")
        if last.get("error"):
            print("error:", last["error"])
        print(f"Dashboard: {first.get('dashboard', stack.api_url + '/')}")
        return 0 if last.get("status") == "succeeded" else 1
    print(f"Dashboard: {stack.api_url}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
