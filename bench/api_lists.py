"""Bench: the dashboard's list requests on a database that has grown (prints figures, asserts
nothing).

    .venv/bin/python bench/api_lists.py [--designs N] [--runs-per-design M] [--postgres URL]
                                        [--repeats K]

Fills a fresh database (an SQLite file in a temporary folder, or a fresh database on the
PostgreSQL server of ``--postgres``, dropped afterwards) with N designs (the demo spec) of M
ended runs each (with key results, no result blobs), then times in-process through the API
(Starlette's TestClient; no network): ``GET /api/v1/designs`` (the home page), ``GET
/api/v1/runs`` (the home page's runs) and ``GET /api/v1/runs?design_id=`` (a design's page),
median of K, with the response size. Default 500 designs × 4 runs, SQLite.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _fill(url: str, n_designs: int, runs_per_design: int) -> int:
    """The designs and their ended runs, in bulk; the last design's id."""
    from sqlalchemy import insert

    from backend.db.migrate import upgrade
    from backend.db.models import DesignRow, RunRow, utcnow
    from backend.db.repo import spec_sha256
    from backend.db.session import session_factory

    upgrade(url)
    spec = json.loads((ROOT / "examples" / "demo_turbocharger.json").read_text())
    key = {"speed_max_rpm": 200000.0, "peak_pressure_inner_max_MPa": 2.5,
           "peak_pressure_outer_max_MPa": 6.2, "ring_speed_ratio_min": 0.18,
           "ring_speed_ratio_max": 0.32, "h_min_inner_um": 3.1,
           "rotor_velocity_1x_max_mm_s": 30.0, "housing_velocity_1x_max_mm_s": 1.7}
    now = utcnow()
    with session_factory(url)() as s:
        for i in range(n_designs):
            d = {**spec, "name": f"design {i}"}
            design_id = s.scalar(insert(DesignRow).returning(DesignRow.id).values(
                name=d["name"], spec=d, spec_sha256=spec_sha256(d), created_at=now))
            s.execute(insert(RunRow), [
                {"design_id": design_id, "fidelity": "quick", "status": "succeeded",
                 "progress_fraction": 1.0, "points_done": 10, "n_points": 10, "attempts": 1,
                 "created_at": now, "started_at": now, "finished_at": now, "wall_time_s": 3.0,
                 "key_results": key} for _ in range(runs_per_design)])
        s.commit()
        return int(design_id)


def _time(client, path: str, repeats: int) -> tuple[float, int]:  # type: ignore[no-untyped-def]
    times, size = [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        resp = client.get(path)
        times.append(time.perf_counter() - t0)
        assert resp.status_code == 200, resp.text
        size = len(resp.content)
    return statistics.median(times), size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--designs", type=int, default=500)
    ap.add_argument("--runs-per-design", type=int, default=4)
    ap.add_argument("--postgres", default="", help="admin URL of a PostgreSQL server")
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()

    from sqlalchemy import create_engine, text

    tmp = tempfile.mkdtemp(prefix="ringwhirl-lists-")
    name = ""
    if a.postgres:
        name = f"ringwhirl_bench_{uuid.uuid4().hex[:8]}"
        admin = create_engine(a.postgres, isolation_level="AUTOCOMMIT")
        with admin.connect() as c:
            c.execute(text(f'CREATE DATABASE "{name}"'))
        url = a.postgres.rsplit("/", 1)[0] + f"/{name}"
    else:
        url = f"sqlite:///{tmp}/bench.db"
    os.environ["RINGWHIRL_DATABASE_URL"] = url
    os.environ["RINGWHIRL_VAR_DIR"] = tmp
    try:
        t0 = time.perf_counter()
        last = _fill(url, a.designs, a.runs_per_design)
        print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs; "
              f"{'PostgreSQL' if a.postgres else 'SQLite'}; {a.designs} designs × "
              f"{a.runs_per_design} runs filled in {time.perf_counter() - t0:.1f} s")
        from fastapi.testclient import TestClient

        from backend.app import create_app

        with TestClient(create_app()) as client:
            for path in ("/api/v1/designs", "/api/v1/runs", f"/api/v1/runs?design_id={last}"):
                median, size = _time(client, path, a.repeats)
                print(f"  GET {path:<32} {median * 1e3:9.1f} ms median of {a.repeats}, "
                      f"{size / 1e3:9.1f} kB")
    finally:
        if name:
            with admin.connect() as c:
                c.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


if __name__ == "__main__":
    main()
