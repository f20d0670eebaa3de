"""A fanned-out full-fidelity run carries the housing's mode table like a serial run: the point
tasks (worker.tasks.run_point, executed in-process on a real SQLite file and the real engine)
store it with each point and the assembler puts it in the run's summary, so the figure
``housing_modes`` is offered. Reference: the serial path, run_runup's summary ``housing``."""

from __future__ import annotations

import numpy as np
import pytest

from backend.db import repo
from backend.db.migrate import upgrade
from backend.db.models import RunRow
from backend.db.session import session_factory
from backend.figures.runup import available
from backend.spec.design import Design
from tests.engine.test_full_linear import design
from worker.engine.runup import run_runup


def test_fanned_out_full_run_has_the_housing_modes(sqlite_url: str) -> None:
    from worker.tasks import run_point

    spec = design(0.1, settle=0.004, record=0.01, housing="builtin").model_dump()
    spec["operating"] = {"mode": "stepped", "speeds_rpm": [40000.0, 60000.0]}
    for b in spec["bearings"]:
        b["outer_clearance_um"] = 30.0
    serial = run_runup(Design.model_validate(spec)).summary()["housing"]
    upgrade(sqlite_url)
    with session_factory(sqlite_url)() as s:
        run_id = repo.add_run(s, repo.add_design(s, "full fan-out", spec), "full",
                              [40000.0, 60000.0], fan_out=True).id
    assert [run_point(run_id, idx) for idx in (0, 1)] == ["point done", "assembled"]
    with session_factory(sqlite_url)() as s:
        run = s.get(RunRow, run_id)
        assert run is not None and run.status == "succeeded", run and run.error
        assert run.result is not None
        summary, arrays = run.result.summary, repo.unpack_arrays(run.result.arrays_npz)
    assert [p["speed_rpm"] for p in summary["speed_points"]] == [40000.0, 60000.0]
    got = summary["housing"]
    # the same reduced housing: built in one call and loaded from the cache in the other, so
    # equal to rounding (the eigen-solve is redone on the loaded Craig-Bampton model); the FE
    # size is only known to the call that built it
    assert got["n_coordinates"] == serial["n_coordinates"]
    for key in ("frequencies_Hz", "damping_ratio"):
        assert np.allclose(got[key], serial[key], rtol=1e-9, atol=0.0)
    assert got["highest_Hz"] == pytest.approx(serial["highest_Hz"], rel=1e-9)
    assert "housing_modes" in available(summary, arrays)
