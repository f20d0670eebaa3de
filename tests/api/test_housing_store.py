"""Built housings shared through the database (worker/housing_store.py) on real SQLite and
PostgreSQL: a housing one worker built is published, a worker with an empty cache folder
(another machine) fetches it instead of building it and runs on the same bits; the shared
housings are kept within their budget by use; a database without the table never fails a run.
"""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import delete, select

from backend.db import repo
from backend.db.migrate import upgrade
from backend.db.models import HousingFileRow
from backend.db.session import session_factory
from tests.engine.test_full_linear import design
from worker.engine.full.model import build_housing
from worker.engine.params import from_design
from worker.housing_store import fetch, housing_cache_file, publish, shared_housing


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'store.db'}"
    else:
        url = request.getfixturevalue("pg_url")
    upgrade(url)
    return url


def _build(d) -> tuple[np.ndarray, dict]:  # type: ignore[no-untyped-def]
    """The engine's own housing step for the design (``build_housing``: cached Craig-Bampton,
    then the interface reduction): its stiffness and whether it came from the cache."""
    part = build_housing(d, from_design(d))
    return part.K, part.info


def test_a_built_housing_is_fetched_by_another_machine(db_url: str, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    d = design(0.1, housing="builtin")
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "machine_a"))
    with session_factory(db_url)() as s:
        with shared_housing(s, d):
            k_built, info = _build(d)
        assert not info["cached"]
        path_a = housing_cache_file(d)
        assert path_a is not None and path_a.parent == tmp_path / "machine_a"
        assert repo.mark_housing_used(s, path_a.name) is not None
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "machine_b"))  # empty
    with session_factory(db_url)() as s:
        with shared_housing(s, d):
            path_b = housing_cache_file(d)
            assert path_b is not None and path_b.exists()  # fetched before the engine runs
            k_fetched, info = _build(d)
        assert info["cached"]  # loaded, not built
    assert np.array_equal(k_fetched, k_built)
    # a later run on machine B (the housing local now) only marks it used
    with session_factory(db_url)() as s:
        row = s.get(HousingFileRow, path_b.name)
        assert row is not None
        row.used_at = dt.datetime.now(dt.UTC) - dt.timedelta(days=1)
        s.commit()
        with shared_housing(s, d):
            assert _build(d)[1]["cached"]
        s.refresh(row)
        used = row.used_at.replace(tzinfo=row.used_at.tzinfo or dt.UTC)  # (SQLite: naive UTC)
        assert used > dt.datetime.now(dt.UTC) - dt.timedelta(hours=1)
    assert path_b.read_bytes() == path_a.read_bytes()
    assert path_b.with_suffix(".json").read_text() == path_a.with_suffix(".json").read_text()


def test_no_housing_to_share_for_quick_rigid_or_imported() -> None:
    assert housing_cache_file(design(0.1, housing="rigid")) is None
    d = design(0.1, housing="builtin")
    d.analysis.fidelity = "quick"  # type: ignore[assignment]
    assert housing_cache_file(d) is None


def test_shared_housings_keep_within_their_budget_by_use(db_url: str,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """Three published housings of 1 MB with room for two: the least recently used goes,
    reading one renews it, the most recent always stays."""
    with session_factory(db_url)() as s:
        s.execute(delete(HousingFileRow))  # (the PostgreSQL database is the module's)
        for k, name in enumerate(("a", "b", "c")):
            assert repo.publish_housing_file(s, name, b"x" * 1_000_000, "{}", "host")
            s.get(HousingFileRow, name).used_at = (  # type: ignore[union-attr]
                dt.datetime.now(dt.UTC) - dt.timedelta(hours=3 - k))
        s.commit()
        assert not repo.publish_housing_file(s, "a", b"y", "{}", "other")  # first one stays
        assert repo.housing_file(s, "a") is not None  # a is now the most recently used
        assert repo.prune_housing_files(s, 2.5e6) == ["b"]
        assert sorted(s.scalars(select(HousingFileRow.name))) == ["a", "c"]
        assert repo.prune_housing_files(s, 10.0) == ["c"]  # the most recent one stays
        assert repo.prune_housing_files(s, 0.0) == []  # 0: keep all
        assert repo.housing_file(s, "a").npz == b"x" * 1_000_000  # type: ignore[union-attr]


def test_a_database_without_the_table_does_not_fail_the_run(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """An older database (not migrated): fetch and publish fail, are logged, and the engine
    builds the housing as before."""
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "cache"))
    d = design(0.1, housing="builtin")
    ran = []
    with session_factory(f"sqlite:///{tmp_path / 'old.db'}")() as s, shared_housing(s, d):
        ran.append(_build(d)[1]["cached"])
    assert ran == [False]
    said = [r.getMessage() for r in caplog.records]
    assert "could not fetch the shared housing" in said
    assert "could not publish the built housing" in said


def _published_by_machine_a(db_url: str, tmp_path: Path,
                            monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """The test design, its housing built and published by "machine A" (cache folder a) on
    an otherwise empty table."""
    d = design(0.1, housing="builtin")
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "a"))
    with session_factory(db_url)() as s:
        s.execute(delete(HousingFileRow))
        s.commit()
        with shared_housing(s, d):
            _build(d)
    return d


def test_a_machine_that_lost_the_publish_race_adopts_the_published_housing(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two machines built the same housing at once and A published first: B's later runs run
    on A's bits (B's own file, here other bits, is replaced when B tries to publish)."""
    d = _published_by_machine_a(db_url, tmp_path, monkeypatch)
    path_a = housing_cache_file(d)
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "b"))
    path_b = housing_cache_file(d)
    assert path_a is not None and path_b is not None
    other = design(0.1, housing="builtin")  # a valid housing with other bits stands for B's
    other.housing.outer_radius_mm *= 1.1
    _build(other)
    path_other = housing_cache_file(other)
    assert path_other is not None
    path_b.write_bytes(path_other.read_bytes())
    path_b.with_suffix(".json").write_text(path_other.with_suffix(".json").read_text())
    with session_factory(db_url)() as s:
        assert not publish(s, path_b)
    assert path_b.read_bytes() == path_a.read_bytes()


def test_nothing_is_published_without_the_sidecar_or_from_a_damaged_file(
        db_url: str, tmp_path: Path) -> None:
    p = tmp_path / "housing_0123_m30_v4_cholmod.npz"
    p.write_bytes(b"not a zip file")
    with session_factory(db_url)() as s:
        assert not publish(s, p)  # no sidecar
        p.with_suffix(".json").write_text("{}")
        assert not publish(s, p)  # damaged
        assert repo.mark_housing_used(s, p.name) is None


def test_a_fetch_keeps_the_local_cache_within_its_budget(
        db_url: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A machine that only fetches prunes its cache too (the budget is not only a builder's)."""
    d = _published_by_machine_a(db_url, tmp_path, monkeypatch)
    path = housing_cache_file(d)
    assert path is not None
    local = tmp_path / "b"
    local.mkdir()
    old = local / "housing_old_m30_v4_cholmod.npz"
    old.write_bytes(b"x" * 100)
    os.utime(old, (0, 0))
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(local))
    monkeypatch.setenv("RINGWHIRL_HOUSING_CACHE_MB", str(path.stat().st_size / 1e6))  # < both
    with session_factory(db_url)() as s:
        assert fetch(s, local / path.name)
    assert not old.exists() and (local / path.name).exists()
