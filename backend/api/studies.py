"""Parameter studies: one design field swept over values (one stored design and run per value),
and the spectrum at one speed overlaid per value — the seed's unbalance and outer-clearance
studies as a service."""

from __future__ import annotations

import copy
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import APIRouter, HTTPException, status
from pydantic import BaseModel, Field

from backend.api.deps import MAX_ID, SessionDep
from backend.api.schemas import RunOut
from backend.api.validation import rule_error, validate_design
from backend.db import repo
from backend.db.models import RunRow, StudyRow, utc
from backend.dispatch import enqueue_points, enqueue_run

router = APIRouter(prefix="/studies", tags=["studies"])


class StudyIn(BaseModel):
    name: Annotated[str, Field(min_length=1, max_length=120, pattern=r"^[^\x00]*$")] = "study"
    spec: dict[str, Any]
    field: str = Field(..., examples=["bearings.*.outer_clearance_um"],
                       description="dotted path in the spec; `*` sets every list item")
    values: list[float] = Field(..., min_length=2, max_length=12)
    fidelity: Literal["quick", "full"] | None = None
    fan_out: bool = False


def _set(tree: Any, path: list[str], value: float) -> None:
    key, rest = path[0], path[1:]
    if key == "*":
        if not isinstance(tree, list) or not rest:
            raise KeyError(key)
        for item in tree:
            _set(item, rest, value)
        return
    node_key: int | str = int(key) if isinstance(tree, list) else key
    if not rest:
        if isinstance(tree, dict) and key not in tree:
            raise KeyError(key)
        tree[node_key] = value
    else:
        _set(tree[node_key], rest, value)


@router.post("", status_code=status.HTTP_201_CREATED)
def create_study(body: StudyIn, session: SessionDep) -> dict[str, Any]:
    """Validate every variant first (nothing is stored unless all are valid), then store one
    design and submit one run per value."""
    variants = []
    for v in body.values:
        spec = copy.deepcopy(body.spec)
        try:
            _set(spec, body.field.split("."), v)
        except (KeyError, IndexError, ValueError, TypeError) as exc:
            raise rule_error("field", body.field, "must name an existing numeric field of the "
                         "spec (dotted path, `*` for every list item)") from exc
        spec["name"] = f"{body.name}: {body.field} = {v:g}"
        variants.append((v, spec, validate_design(spec, session)))
    run_ids = []
    for _v, spec, design in variants:
        row = repo.add_design(session, spec["name"], spec)
        fidelity = body.fidelity or design.analysis.fidelity
        fan = body.fan_out and design.operating.mode == "stepped"
        run = repo.add_run(session, row, fidelity, design.speed_points_rpm(), fan_out=fan)
        ok = enqueue_points(run.id, list(range(run.n_points))) if fan else enqueue_run(run.id)
        if not ok:
            run.enqueued_at = None
            session.commit()
        run_ids.append(run.id)
    study = StudyRow(name=body.name, field=body.field, values=list(body.values),
                     run_ids=run_ids)
    session.add(study)
    session.commit()
    return _study_out(session, study)


def _study_out(session: SessionDep, study: StudyRow) -> dict[str, Any]:
    runs = [session.get(RunRow, i) for i in study.run_ids]
    return {"id": study.id, "name": study.name, "field": study.field, "values": study.values,
            "created_at": utc(study.created_at),
            "runs": RunOut.list_of(r for r in runs if r is not None)}


@router.get("")
def list_studies(session: SessionDep) -> list[dict[str, Any]]:
    from sqlalchemy import select

    return [{"id": s.id, "name": s.name, "field": s.field, "values": s.values,
             "run_ids": s.run_ids}
            for s in session.scalars(select(StudyRow).order_by(StudyRow.id.desc()))]


@router.get("/{study_id}")
def get_study(study_id: int, session: SessionDep, speed_rpm: float | None = None,
              location: str | None = None) -> dict[str, Any]:
    """The study's runs and, per value, the amplitude spectrum at the speed point nearest
    ``speed_rpm`` (default: the highest) at ``location`` (housing when the runs have one, else
    compressor); the engine builds per value and over the study."""
    study = session.get(StudyRow, study_id) if 0 < study_id <= MAX_ID else None
    if study is None:
        raise HTTPException(404, f"study {study_id} not found")
    out = _study_out(session, study)
    traces, trend, builds = [], [], set()
    for value, run_id in zip(study.values, study.run_ids, strict=True):
        run = session.get(RunRow, run_id)
        if run is None or run.result is None or run.status in repo.ACTIVE:
            continue  # (a running run's points so far would mix "highest" speeds)
        arrays = repo.unpack_arrays(run.result.arrays_npz)
        loc = location or ("housing" if "cascade_housing_mm_s" in arrays else "compressor")
        key = f"cascade_{loc}_mm_s"
        if key not in arrays:
            raise rule_error("location", loc, f"run {run_id} has no {key}")
        speeds = arrays["speeds_rpm"]
        i = int(np.argmin(np.abs(speeds - (speed_rpm or float(speeds.max())))))
        spec = arrays[key][i]
        traces.append({"type": "scatter", "mode": "lines", "x": arrays["frequencies_Hz"].tolist(),
                       "y": spec.tolist(), "name": f"{study.field.rsplit('.', 1)[-1]} = {value:g}"
                       f" ({speeds[i]:.0f} rpm)"})
        f1 = speeds[i] / 60.0
        j = int(np.argmin(np.abs(arrays["frequencies_Hz"] - f1)))
        sub = arrays["frequencies_Hz"] < 0.9 * f1
        run_builds = list(run.result.summary.get("engine_builds") or ["unknown"])
        builds.update(run_builds)
        trend.append({"value": value, "speed_rpm": float(speeds[i]),
                      "amplitude_1x_mm_s": float(spec[max(j - 1, 0):j + 2].max()),
                      "subsync_max_mm_s": float(spec[sub].max()) if sub.any() else None,
                      "engine_builds": run_builds})
    out["spectra"] = {"data": traces, "layout": {
        "title": {"text": f"Spectra per value of {study.field}"},
        "xaxis": {"title": {"text": "frequency (Hz)"}},
        "yaxis": {"title": {"text": "velocity amplitude (mm/s)"}},
        "legend": {"orientation": "h", "y": -0.3}}}
    out["trend"] = trend
    # the engine builds of the runs shown: with more than one, the trend may carry the builds'
    # differences (the whirl's scatter) as well as the parameter's ("unknown": not recorded)
    out["engine_builds"] = sorted(builds)
    return out
