"""Rotor spec conversion, validation messages and the `rotor modes` JSON contract."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest

from worker.engine.rotor.cli_modes import rotor_modes
from worker.engine.rotor.spec import RotorSpecError, rotor_model_from_spec

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rotor_only.json"


def _design() -> dict:
    return json.loads(EXAMPLE.read_text())


def test_units_converted_to_si() -> None:
    """Mass of the example rotor by hand (rho pi/4 (D^2 - d^2) L summed, plus the disks)."""
    rotor = _design()["rotor"]
    model = rotor_model_from_spec(rotor)
    rho = rotor["material"]["density_kg_m3"]
    shaft = 0.0
    for e in rotor["shaft_elements"]:
        do, di = e["outer_diameter_mm"] * 1e-3, e.get("inner_diameter_mm", 0.0) * 1e-3
        shaft += rho * math.pi / 4 * (do**2 - di**2) * e["length_mm"] * 1e-3
    disks = sum(d["mass_kg"] for d in rotor["disks"])
    assert model.total_mass() == pytest.approx(shaft + disks, rel=1e-12)
    E, nu = rotor["material"]["E_GPa"] * 1e9, rotor["material"]["poisson"]
    assert pytest.approx(E / (2 * (1 + nu))) == model.material.G
    assert model.journal_nodes == (2, 6)
    assert model.disks[0].unbalance == pytest.approx(0.1e-6)  # 0.1 g mm = 1e-7 kg m


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (
            ("shaft_elements", 0, "length_mm"),
            -3,
            "rotor.shaft_elements.0.length_mm = -3: Input should be greater than 0",
        ),
        (
            ("shaft_elements", 1, "inner_diameter_mm"),
            9.0,
            "rotor.shaft_elements.1.inner_diameter_mm = 9.0: must be < outer_diameter_mm (8.0)",
        ),
        (("disks", 2, "node"), 12, "rotor.disks.2.node = 12: must be a shaft node 0..8"),
        (
            ("material", "density_kg_m3"),
            0,
            "rotor.material.density_kg_m3 = 0: Input should be greater than 0",
        ),
        (
            ("supports", 0, "cxx_Ns_m"),
            -1.0,
            "rotor.supports.0.cxx_Ns_m = -1.0: Input should be greater than or equal to 0",
        ),
    ],
)
def test_error_messages(path: tuple, value: object, message: str) -> None:
    """The contract in issue 3: str(RotorSpecError) reads 'rotor.<field> = <value>: <rule>'; the
    rules are the shared spec model's (backend/spec/design.py), as the API's 422s give them."""
    design = _design()
    node = design["rotor"]
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value
    with pytest.raises(RotorSpecError) as exc:
        rotor_modes(design, [0.0])
    assert str(exc.value) == message
    assert isinstance(exc.value, ValueError)


def test_rotor_modes_json_contract() -> None:
    """Issue 3, item 5: {speeds_rpm, modes: [[{frequency_Hz, whirl, log_dec}]]}; JSON-able;
    at speed, gyroscopic splitting makes the forward partner of each pair the higher one."""
    design = {"rotor": _design()["rotor"]}  # a rotor-only design is valid
    out = rotor_modes(design, [0, 100_000, 200_000])
    json.dumps(out)
    assert set(out) == {"speeds_rpm", "modes"}
    assert out["speeds_rpm"] == [0.0, 100_000.0, 200_000.0]
    assert len(out["modes"]) == 3
    for ms in out["modes"]:
        assert ms and all(set(m) == {"frequency_Hz", "whirl", "log_dec"} for m in ms)
        assert all(m["whirl"] in ("forward", "backward") for m in ms)
        f = [m["frequency_Hz"] for m in ms]
        assert f == sorted(f) and f[0] > 0
    at_speed = out["modes"][2]
    assert at_speed[0]["whirl"] == "backward" and at_speed[1]["whirl"] == "forward"


def test_supports_none_and_missing() -> None:
    """Free-free analysis drops rigid-body modes; 'linear' without supports is an error."""
    design = {"rotor": copy.deepcopy(_design()["rotor"])}
    free = rotor_modes(design, [0.0], supports="none")
    assert free["modes"][0][0]["frequency_Hz"] > 100.0
    del design["rotor"]["supports"]
    with pytest.raises(RotorSpecError, match="rotor.supports"):
        rotor_modes(design, [0.0])
    with pytest.raises(RotorSpecError, match="speeds_rpm.0 = -5"):
        rotor_modes(design, [-5.0], supports="none")
