"""Bad designs are refused with the field, the value and the rule (HTTP 422, CLI exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import demo_spec


def _mutate(path: str, value):  # type: ignore[no-untyped-def]
    spec = demo_spec()
    node = spec
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is _DELETE:
        del node[last]
    elif last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return spec


_DELETE = object()

CASES = [
    ("bearings.0.inner_clearance_um", -5.0, "greater than 0"),
    ("bearings.1.outer_clearance_um", 500.0, "clearance/radius"),
    ("bearings.0.ring_inner_radius_mm", 4.3, "journal_radius_mm + inner_clearance_um"),
    ("bearings.0.ring_outer_radius_mm", 4.0, "ring_inner_radius_mm"),
    ("operating.speeds_rpm.3", 450000.0, "less than or equal to 400000"),
    ("operating.speeds_rpm.0", -100.0, "greater than 0"),
    ("analysis.grid.n_theta", 4096, "less than or equal to 256"),
    ("analysis.record_time_s", 0.9, "simulated time"),
    ("rotor.disks.0.node", 42, "must be a shaft node"),
    ("rotor.shaft_elements.2.inner_diameter_mm", 9.0, "outer_diameter_mm"),
    ("analysis.fidelity", "medium", "'quick' or 'full'"),
    ("bearings.0.clearence_um", 15.0, "Extra inputs are not permitted"),
]


@pytest.mark.parametrize(("field", "value", "rule"), CASES)
def test_api_422_names_field_value_rule(api_client, field, value, rule) -> None:  # type: ignore[no-untyped-def]
    r = api_client.post("/api/v1/designs", json={"spec": _mutate(field, value)})
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    hit = [d for d in detail if d["field"] == field]
    assert hit, f"no error names {field}: {detail}"
    assert rule in hit[0]["rule"]
    assert hit[0]["value"] == value


def test_nan_is_refused(api_client) -> None:  # type: ignore[no-untyped-def]
    body = json.dumps({"spec": _mutate("bearings.0.journal_radius_mm", 1.0)}).replace(
        '"journal_radius_mm": 1.0', '"journal_radius_mm": NaN')
    r = api_client.post("/api/v1/designs", content=body,
                        headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert "bearings.0.journal_radius_mm" in r.text or "json" in r.text.lower()


def test_missing_section_named(api_client) -> None:  # type: ignore[no-untyped-def]
    r = api_client.post("/api/v1/designs", json={"spec": _mutate("operating", _DELETE)})
    assert r.status_code == 422
    assert any(d["field"] == "operating" for d in r.json()["detail"])


def test_cli_exit_2_names_field(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_mutate("bearings.0.inner_clearance_um", 0.0)))
    p = subprocess.run([sys.executable, "-m", "backend.cli", "run", str(bad), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True)
    assert p.returncode == 2
    assert "bearings.0.inner_clearance_um = 0.0" in p.stderr
    assert "Traceback" not in p.stderr


def test_cli_exit_2_on_broken_json(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "broken.json"
    bad.write_text("{not json")
    p = subprocess.run([sys.executable, "-m", "backend.cli", "run", str(bad), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True)
    assert p.returncode == 2
    assert "not valid JSON" in p.stderr


def test_every_example_design_is_valid() -> None:
    """The shipped examples (demo, full demo, foundation demo, the seed's studies) validate."""
    from pathlib import Path

    from backend.spec.design import Design

    root = Path(__file__).resolve().parents[2] / "examples"
    files = [f for f in sorted(root.glob("*.json")) + sorted((root / "studies").glob("*.json"))
             if f.name != "rotor_only.json"]  # a rotor for `ringwhirl rotor modes`, no design
    assert {"demo_turbocharger.json", "demo_turbocharger_full.json",
            "demo_turbocharger_full_foundation.json"} <= {f.name for f in files}
    for f in files:
        d = Design.model_validate_json(f.read_text())
        assert d.name, f
    fnd = Design.model_validate_json(
        (root / "demo_turbocharger_full_foundation.json").read_text()).foundation
    assert fnd is not None and fnd.engine_rpm(84000) == 1500.0  # the seed's operating point


def test_max_settle_below_the_settle_is_refused(api_client) -> None:  # type: ignore[no-untyped-def]
    """A settle-until-steady limit shorter than the minimum settle names the nested field."""
    spec = demo_spec()
    spec["analysis"]["full"] = {"max_settle_time_s": 0.01}
    r = api_client.post("/api/v1/designs", json={"spec": spec})
    assert r.status_code == 422, r.text
    hit = [d for d in r.json()["detail"] if d["field"] == "analysis.full.max_settle_time_s"]
    assert hit, r.json()["detail"]
    assert hit[0]["value"] == 0.01
    assert "settle_time_s = 0.05" in hit[0]["rule"]
