"""Operations: a worker process killed mid-run loses nothing. The message is redelivered
(acks_late + reject_on_worker_lost) or the API's reconciler re-enqueues the run once its
heartbeat is stale; another worker picks it up and finishes it; attempts are counted. A worker
that was only frozen and wakes after the takeover writes nothing (fenced by attempt number)."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import httpx
import pytest

from backend import devstack
from backend.db.models import RunResultRow, RunRow
from backend.db.session import session_factory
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


def _stored(url: str, run_id: int) -> tuple[tuple, bytes | None, dict | None]:
    """The run row's columns and its result, read from the database file itself."""
    with session_factory(url)() as s:
        run = s.get(RunRow, run_id)
        assert run is not None
        cols = tuple(getattr(run, c.key) for c in RunRow.__table__.columns)
        res = s.get(RunResultRow, run_id)
        return cols, (res.arrays_npz if res else None), (res.summary if res else None)


def _wait_log(path, text: str, timeout_s: float) -> str:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while True:
        log = path.read_text(errors="replace") if path.exists() else ""
        if text in log:
            return log
        assert time.monotonic() < deadline, f"{text!r} not in {path.name}:\n{log[-3000:]}"
        time.sleep(0.2)


def test_frozen_worker_woken_after_takeover_writes_nothing(fragile_stack) -> None:  # type: ignore[no-untyped-def]
    """SIGSTOP the pool process computing a run (its heartbeat goes stale, as if it had died);
    the reconciler re-publishes the run, a second worker claims it as attempt 2 and finishes
    it. Then SIGCONT the first: it finds its attempt superseded, stops and returns quietly
    (no failure, no retry), and the run row and the stored result stay exactly the second
    attempt's."""
    first_worker = fragile_stack.procs[-2]
    db_url = fragile_stack.env["RINGWHIRL_DATABASE_URL"]
    spec = reduced_demo(speeds=[20000.0 * k for k in range(1, 9)], settle=0.05, record=0.05)
    frozen: list[int] = []
    try:
        with httpx.Client(base_url=fragile_stack.api_url, timeout=30) as client:
            d = client.post("/api/v1/designs", json={"spec": spec}).json()
            run_id = client.post(f"/api/v1/designs/{d['id']}/runs", json={}).json()["id"]
            deadline = time.monotonic() + 120
            while client.get(f"/api/v1/runs/{run_id}").json()["progress"]["points_done"] < 1:
                assert time.monotonic() < deadline, "run never made progress"
                time.sleep(0.05)
            frozen = _children(first_worker.pid)  # the pool process doing the work
            for child in frozen:
                os.kill(child, signal.SIGSTOP)
            stopped_at = client.get(f"/api/v1/runs/{run_id}").json()
            assert stopped_at["status"] == "running" and stopped_at["attempts"] == 1
            assert stopped_at["progress"]["points_done"] < 8, "the run ended before the stop"
            fragile_stack.add_worker("second")
            run = wait_for_run(client, run_id)
        assert run["status"] == "succeeded", run["error"]
        assert run["attempts"] == 2
        assert run["worker"].startswith(devstack.socket.gethostname() + ":second@")
        before = _stored(db_url, run_id)
        assert before[2] is not None and len(before[2]["speed_points"]) == 8
        for child in frozen:
            os.kill(child, signal.SIGCONT)
        frozen = []
        log_path = fragile_stack.var_dir / "log" / "worker.log"
        log = _wait_log(log_path, "'superseded'", 120)  # the first task's return value
    finally:
        for child in frozen:
            os.kill(child, signal.SIGCONT)
    assert "superseded, stopping without writing" in log
    assert "Traceback" not in log and "raised unexpected" not in log
    after = _stored(db_url, run_id)
    assert after == before  # nothing the first attempt did after the takeover landed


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
