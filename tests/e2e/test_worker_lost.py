"""Operations: a worker process killed mid-run loses nothing. The message is redelivered
(acks_late + reject_on_worker_lost) or the API's reconciler re-enqueues the run once its
heartbeat is stale; another worker picks it up and finishes it; attempts are counted."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import httpx
import pytest

from backend import devstack
from tests.conftest import reduced_demo, wait_for_run

pytestmark = pytest.mark.e2e


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


@pytest.fixture
def fragile_stack(redis_port: int, tmp_path):  # type: ignore[no-untyped-def]
    stack = devstack.start(
        tmp_path, api_port=devstack.free_port(), redis_port=redis_port,
        database_url=f"sqlite:///{tmp_path / 'ringwhirl.db'}",
        extra_env={"RINGWHIRL_STALE_HEARTBEAT_S": "3", "RINGWHIRL_RECONCILE_PERIOD_S": "1",
                   "RINGWHIRL_BROKER_URL": f"redis://127.0.0.1:{redis_port}/3"})
    yield stack
    stack.stop()


def test_killed_worker_run_is_finished_by_another(fragile_stack) -> None:  # type: ignore[no-untyped-def]
    first_worker = fragile_stack.procs[-2]  # start() spawns [redis?], worker, api
    spec = reduced_demo(speeds=[20000.0 * k for k in range(1, 9)], settle=0.05, record=0.05)
    with httpx.Client(base_url=fragile_stack.api_url, timeout=30) as client:
        d = client.post("/api/v1/designs", json={"spec": spec}).json()
        run_id = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()["id"]
        deadline = time.monotonic() + 120
        while client.get(f"/api/v1/runs/{run_id}").json()["status"] != "running":
            assert time.monotonic() < deadline, "run never started"
            time.sleep(0.1)
        fragile_stack.add_worker("second")
        for child in _children(first_worker.pid):  # the pool process doing the work
            os.kill(child, signal.SIGKILL)
        first_worker.send_signal(signal.SIGTERM)
        run = wait_for_run(client, run_id)
    assert run["status"] == "succeeded", run["error"]
    assert run["attempts"] == 2
    assert run["worker"].startswith(devstack.socket.gethostname() + ":second@")


def test_submission_while_broker_is_down_is_kept_and_run_later(redis_port: int, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Nothing submitted is lost: with the broker down the design and the run are stored
    (HTTP 201/202); when the broker is back the reconciler publishes the run and it completes."""
    port = devstack.free_port()
    stack = devstack.start(
        tmp_path, api_port=devstack.free_port(), redis_port=port, own_redis=True,
        database_url=f"sqlite:///{tmp_path / 'ringwhirl.db'}",
        extra_env={"RINGWHIRL_RECONCILE_PERIOD_S": "1"})
    redis_proc = stack.procs[0]
    try:
        redis_proc.terminate()
        redis_proc.wait(10)
        with httpx.Client(base_url=stack.api_url, timeout=60) as client:
            assert client.get("/health").status_code == 503
            d = client.post("/api/v1/designs", json={"spec": reduced_demo(speeds=(30000.0,))})
            assert d.status_code == 201
            run = client.post(f"/api/v1/designs/{d.json()['id']}/runs", json={})
            assert run.status_code == 202 and run.json()["status"] == "queued"
            stack.procs[0] = subprocess.Popen(
                ["redis-server", "--port", str(port), "--bind", "127.0.0.1", "--save", "",
                 "--appendonly", "no", "--dir", str(tmp_path)],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            body = wait_for_run(client, run.json()["id"], timeout_s=180)
            assert body["status"] == "succeeded", body["error"]
    finally:
        stack.stop()
