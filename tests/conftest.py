"""Shared fixtures. Everything is real: a redis-server of the tests' own on a free port, SQLite
files in tmp dirs, PostgreSQL on 127.0.0.1:5432, Celery worker and API as separate processes."""

from __future__ import annotations

import copy
import json
import os
import shutil
import subprocess
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from backend import devstack

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "examples" / "demo_turbocharger.json"


def demo_spec() -> dict:
    return json.loads(DEMO.read_text())


def reduced_demo(speeds=(20000.0, 100000.0, 200000.0), settle=0.02, record=0.02) -> dict:
    """The demo with fewer speed points and shorter windows, for tests."""
    spec = copy.deepcopy(demo_spec())
    spec["name"] = "reduced demo"
    spec["operating"]["speeds_rpm"] = list(speeds)
    spec["analysis"]["settle_time_s"] = settle
    spec["analysis"]["record_time_s"] = record
    return spec


def wait_for_run(client, run_id: int, timeout_s: float = 240) -> dict:  # type: ignore[no-untyped-def]
    """Poll GET /runs/{id} (an httpx client on the API) until the run has ended."""
    import time

    from backend.db.repo import ACTIVE

    deadline = time.monotonic() + timeout_s
    while True:
        run = client.get(f"/api/v1/runs/{run_id}").json()
        if run["status"] not in ACTIVE:
            return run
        if time.monotonic() > deadline:
            raise AssertionError(f"run {run_id} still {run['status']} after {timeout_s} s: {run}")
        time.sleep(0.3)


@pytest.fixture(scope="session")
def redis_port(tmp_path_factory: pytest.TempPathFactory) -> Iterator[int]:
    """A redis-server of our own (real, not the machine's shared one)."""
    exe = shutil.which("redis-server")
    if exe is None:
        pytest.fail("redis-server is not installed (make test installs it)")
    port = devstack.free_port()
    d = tmp_path_factory.mktemp("redis")
    proc = subprocess.Popen([exe, "--port", str(port), "--bind", "127.0.0.1", "--save", "",
                             "--appendonly", "no", "--dir", str(d)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    devstack.wait_for(lambda: devstack.listening("127.0.0.1", port), 15, "redis-server")
    yield port
    proc.terminate()
    proc.wait(10)


@pytest.fixture(scope="session", autouse=True)
def _test_env(redis_port: int, tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Point settings at the tests' own broker and a throwaway var dir."""
    from backend.settings import get_settings

    var = tmp_path_factory.mktemp("var")
    old = {k: os.environ.get(k) for k in ("RINGWHIRL_BROKER_URL", "RINGWHIRL_VAR_DIR")}
    os.environ["RINGWHIRL_BROKER_URL"] = f"redis://127.0.0.1:{redis_port}/0"
    os.environ["RINGWHIRL_VAR_DIR"] = str(var)
    os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / "var" / "numba_cache"))
    get_settings.cache_clear()
    yield
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    get_settings.cache_clear()


@pytest.fixture
def sqlite_url(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    from backend.settings import get_settings

    url = f"sqlite:///{tmp_path / 'ringwhirl.db'}"
    monkeypatch.setenv("RINGWHIRL_DATABASE_URL", url)
    get_settings.cache_clear()
    return url


PG_ADMIN_URL = os.environ.get("RINGWHIRL_TEST_POSTGRES_URL",
                              "postgresql+psycopg://postgres@127.0.0.1:5432/test")


@pytest.fixture(scope="module")
def pg_url() -> Iterator[str]:
    """A fresh PostgreSQL database (dropped afterwards) on RINGWHIRL_TEST_POSTGRES_URL's server."""
    from sqlalchemy import create_engine, text

    name = f"ringwhirl_test_{uuid.uuid4().hex[:8]}"
    admin = create_engine(PG_ADMIN_URL, isolation_level="AUTOCOMMIT")
    try:
        with admin.connect() as c:
            c.execute(text(f'CREATE DATABASE "{name}"'))
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"PostgreSQL at {PG_ADMIN_URL} is not usable ({exc}); make test starts it")
    url = PG_ADMIN_URL.rsplit("/", 1)[0] + f"/{name}"
    yield url
    with admin.connect() as c:
        c.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


@pytest.fixture
def api_client(sqlite_url: str) -> Iterator:
    from fastapi.testclient import TestClient

    from backend.app import create_app

    with TestClient(create_app()) as client:
        yield client


@pytest.fixture(scope="session")
def live_stack(redis_port: int, tmp_path_factory: pytest.TempPathFactory) -> Iterator:
    """A real API server + a real Celery worker process on a real SQLite file and Redis."""
    var = tmp_path_factory.mktemp("stack")
    # its own Redis database (2): the API tests publish to database 0 with no worker there,
    # and count the queue (test_api_sqlite), which this session-long worker must not consume
    stack = devstack.start(var, api_port=devstack.free_port(), redis_port=redis_port,
                           database_url=f"sqlite:///{var / 'ringwhirl.db'}",
                           extra_env={"RINGWHIRL_BROKER_URL":
                                      f"redis://127.0.0.1:{redis_port}/2"})
    yield stack
    stack.stop()
    for name in ("worker.log", "api.log"):
        log = var / "log" / name
        if log.exists():
            print(f"--- {name} (tail) ---\n" + log.read_text()[-3000:])
