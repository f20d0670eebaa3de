"""The run and design lists on a real SQLite file: newest first, page by page (``limit``,
``before_id``), a bad page size is a 422 naming the field, and a list costs a fixed number of
SQL statements whatever its length (not one or two per run: 2000 runs on PostgreSQL took
1.4 s that way, ``bench/api_lists.py``)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from sqlalchemy import event
from sqlalchemy.engine import Engine

from backend.db import repo
from backend.db.session import session_factory
from tests.conftest import reduced_demo


def _fill(url: str, n_designs: int, runs_each: int) -> list[int]:
    """Designs with ended runs, half of them with a stored result; the run ids, oldest first."""
    ids = []
    with session_factory(url)() as s:
        for i in range(n_designs):
            design = repo.add_design(s, f"d{i}", reduced_demo())
            for k in range(runs_each):
                run = repo.add_run(s, design, "quick", [2e4])
                if k % 2 == 0:
                    point = {"speed_rpm": 2e4, "peak_pressure_inner_MPa": [1.0, 1.1],
                             "peak_pressure_outer_MPa": [0.5, 0.6], "ring_speed_ratio": [0.3, 0.3],
                             "h_min_inner_um": [4.0, 4.1]}
                    summary = {"speed_points": [point] * (k + 1)}
                    repo.store_result(s, run, summary, {}, complete=True)
                ids.append(run.id)
    return ids


@contextmanager
def _statements() -> Iterator[list[str]]:
    seen: list[str] = []

    def count(_conn, _cursor, statement, *_args) -> None:  # type: ignore[no-untyped-def]
        seen.append(statement)

    event.listen(Engine, "before_cursor_execute", count)
    try:
        yield seen
    finally:
        event.remove(Engine, "before_cursor_execute", count)


def test_lists_page_newest_first(api_client, sqlite_url: str) -> None:  # type: ignore[no-untyped-def]
    run_ids = _fill(sqlite_url, 3, 3)
    pages, before = [], None
    while True:
        q = "/api/v1/runs?limit=4" + (f"&before_id={before}" if before else "")
        page = [r["id"] for r in api_client.get(q).json()]
        pages.append(page)
        if len(page) < 4:
            break
        before = page[-1]
    assert pages == [run_ids[::-1][i:i + 4] for i in (0, 4, 8)]  # 4, 4, 1
    first = api_client.get("/api/v1/runs?limit=2").json()
    assert [r["results_points"] for r in first] == [3, 0]  # (stored: 3 points; none)
    designs = api_client.get("/api/v1/designs?limit=2").json()
    assert [d["name"] for d in designs] == ["d2", "d1"]
    older = api_client.get(f"/api/v1/designs?limit=2&before_id={designs[-1]['id']}").json()
    assert [d["name"] for d in older] == ["d0"] and older[0]["n_runs"] == 3
    for path in ("/api/v1/runs", "/api/v1/designs"):
        bad = api_client.get(f"{path}?limit=0")
        assert bad.status_code == 422
        assert bad.json()["detail"][0]["field"] == "limit"
        assert api_client.get(f"{path}?limit=5001").status_code == 422


def _running_fan_outs(url: str, n: int) -> None:
    """``n`` fanned-out runs, each with a running point that says its phase."""
    with session_factory(url)() as s:
        design = repo.add_design(s, "fan", reduced_demo())
        for k in range(n):
            run = repo.add_run(s, design, "full", [2e4, 4e4], fan_out=True)
            point = repo.claim_point(s, run.id, 1, "w", 300, 3)
            assert point is not None
            repo.set_phase(s, repo.PointLease.of(point), f"building {k}")
            s.commit()


def test_a_list_costs_the_same_statements_however_long(api_client, sqlite_url: str) -> None:  # type: ignore[no-untyped-def]
    """Ended runs with and without results, and running fanned-out runs (whose phase comes
    from their points). Reference: the statements for a list of 2 designs × 2 runs and one
    running fan-out, against 12 × 4 and 5."""
    counts = []
    for n_designs, runs_each, fan_outs in ((2, 2, 1), (10, 2, 4)):
        _fill(sqlite_url, n_designs, runs_each)
        _running_fan_outs(sqlite_url, fan_outs)
        for path in ("/api/v1/runs", "/api/v1/designs"):
            with _statements() as seen:
                assert api_client.get(path).status_code == 200
            counts.append((path, len(seen)))
    assert counts[:2] == counts[2:], counts
    assert all(n <= 4 for _, n in counts), counts
    phases = [r["progress"]["phase"] for r in api_client.get("/api/v1/runs").json()
              if r["fan_out"]]
    assert phases == [f"building {k}" for k in (3, 2, 1, 0, 0)]  # (newest first)


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def fresh_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'old.db'}"
    return str(request.getfixturevalue("pg_url"))


def test_the_migration_counts_the_points_of_results_stored_before_it(fresh_url: str) -> None:
    """Migration 0008 fills ``run_results.n_points`` from each stored summary (the run lists'
    ``results_points``), in SQL on both databases. Reference: the summaries' own point counts
    (0 where there is no list of points)."""
    from alembic import command
    from sqlalchemy import create_engine, text

    from backend.db.migrate import alembic_config, upgrade

    command.upgrade(alembic_config(fresh_url), "0007")
    summaries = {1: {"speed_points": [{}] * 3}, 2: {"speed_points": []}, 3: {},
                 4: {"speed_points": None}, 5: {"speed_points": [{"speed_rpm": 2e4}]}}
    engine = create_engine(fresh_url)
    with engine.begin() as c:
        c.execute(text("INSERT INTO designs (id, name, spec, spec_sha256, created_at) "
                       "VALUES (1, 'd', '{}', 'x', :t)"), {"t": "2026-01-01"})
        for run_id, summary in summaries.items():
            c.execute(text("INSERT INTO runs (id, design_id, fidelity, status, progress_fraction,"
                           " points_done, n_points, cancel_requested, attempts, created_at, "
                           "fan_out, assembly_attempts) VALUES (:i, 1, 'quick', 'succeeded', 1,"
                           " 0, 0, 0, 1, :t, 0, 0)"), {"i": run_id, "t": "2026-01-01"})
            c.execute(text("INSERT INTO run_results (run_id, summary, arrays_npz, complete) "
                           "VALUES (:i, :s, :b, 1)"),
                      {"i": run_id, "s": json.dumps(summary), "b": b"\x00"})
    upgrade(fresh_url)
    with engine.connect() as c:
        got = {i: n for i, n in c.execute(text("SELECT run_id, n_points FROM run_results"))}
    engine.dispose()
    assert got == {1: 3, 2: 0, 3: 0, 4: 0, 5: 1}
