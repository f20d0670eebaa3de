"""Migrations and the API on a real PostgreSQL (a fresh database per test session)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from sqlalchemy import create_engine, text

from tests.conftest import reduced_demo

pytestmark = pytest.mark.postgres


@pytest.fixture
def pg_client(pg_url: str, monkeypatch: pytest.MonkeyPatch) -> Iterator:
    from fastapi.testclient import TestClient

    from backend.app import create_app
    from backend.settings import get_settings

    monkeypatch.setenv("RINGWHIRL_DATABASE_URL", pg_url)
    get_settings.cache_clear()
    with TestClient(create_app()) as client:
        yield client
    get_settings.cache_clear()


def test_migrations_create_the_tables(pg_client, pg_url: str) -> None:  # type: ignore[no-untyped-def]
    eng = create_engine(pg_url)
    with eng.connect() as c:
        tables = set(c.execute(text(
            "select table_name from information_schema.tables where table_schema='public'"
        )).scalars())
        version = c.execute(text("select version_num from alembic_version")).scalar_one()
        result_columns = set(c.execute(text(
            "select column_name from information_schema.columns "
            "where table_name='run_results'")).scalars())
    eng.dispose()
    assert {"designs", "runs", "run_results", "run_points", "housing_files",
            "housing_builds", "imported_housings", "alembic_version"} <= tables
    assert version == "0009" and "n_points" in result_columns


def test_design_and_run_rows_on_postgres(pg_client) -> None:  # type: ignore[no-untyped-def]
    spec = reduced_demo()
    d = pg_client.post("/api/v1/designs", json={"spec": spec})
    assert d.status_code == 201
    assert pg_client.get(f"/api/v1/designs/{d.json()['id']}").json()["spec"] == spec
    run = pg_client.post(f"/api/v1/designs/{d.json()['id']}/runs", json={}).json()
    assert run["status"] == "queued" and run["progress"]["n_points"] == 3
    assert pg_client.get("/health").json()["database"] == "ok"


def test_result_blob_round_trip(pg_url: str) -> None:
    """Arrays stored as an .npz blob (bytea) come back bit-identical."""
    import numpy as np

    from backend.db import repo
    from backend.db.migrate import upgrade
    from backend.db.session import session_factory

    upgrade(pg_url)
    with session_factory(pg_url)() as s:
        design = repo.add_design(s, "blob", reduced_demo())
        run = repo.add_run(s, design, "quick", [2e4, 1e5, 2e5])
        arrays = {"a": np.linspace(0, 1, 7), "b": np.arange(12.0).reshape(3, 4)}
        repo.store_result(s, run, {"speed_points": []}, arrays, complete=False)
    with session_factory(pg_url)() as s:
        back = repo.unpack_arrays(s.get(type(run), run.id).result.arrays_npz)
    assert set(back) == {"a", "b"}
    assert np.array_equal(back["b"], arrays["b"])
