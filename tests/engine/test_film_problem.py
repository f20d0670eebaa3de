"""``solve_problem`` (the `ringwhirl film solve` contract): fields, validation, gap mode."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from worker.engine.films.problem import ProblemError, solve_problem

JOURNAL = {
    "radius_mm": 10.0, "clearance_um": 10.0, "length_mm": 10.0, "eccentricity_ratio": 0.5,
    "inner_rpm": 3000, "outer_rpm": 0, "viscosity_mPas": 10.0, "cavitation": "jfo",
    "grid": {"n_theta": 48, "n_z": 8},
}  # fmt: skip
JOURNAL_FIELDS = {
    "load_N", "force_radial_N", "force_tangential_N", "attitude_deg", "p_max_MPa", "h_min_um",
    "friction_torque_inner_Nm", "friction_torque_outer_Nm", "power_loss_W", "side_flow_m3_s",
    "cavitated_fraction", "sommerfeld", "iterations", "solve_s",
}  # fmt: skip
GAP_FIELDS = {"load_N", "p_max_MPa", "flux_per_width_m2_s", "cavitated_fraction", "iterations",
              "solve_s"}  # fmt: skip


def test_journal_fields_and_rotation_invariance() -> None:
    """Reference: the field-name contract of issue 2; a plain bearing's answer relative to
    the line of centres cannot depend on the direction of the eccentricity."""
    a = solve_problem(JOURNAL)
    assert a.keys() >= JOURNAL_FIELDS
    json.dumps(a)
    b = solve_problem({**JOURNAL, "position_angle_deg": 123.0})
    for k in ("load_N", "force_radial_N", "attitude_deg", "p_max_MPa", "side_flow_m3_s"):
        assert b[k] == pytest.approx(a[k], rel=1e-9)
    psi = math.radians(123.0)
    # force on the journal = −W_r ê + W_t t̂ in x, y
    fx = -a["force_radial_N"] * math.cos(psi) - a["force_tangential_N"] * math.sin(psi)
    assert b["force_x_N"] == pytest.approx(fx, rel=1e-9)
    assert a["h_min_um"] == pytest.approx(5.0)


@pytest.mark.parametrize(
    "patch,field",
    [
        ({"eccentricity_ratio": 1.0}, "eccentricity_ratio"),
        ({"eccentricity_ratio": 1.2}, "eccentricity_ratio"),
        ({"radius_mm": 0.0}, "radius_mm"),
        ({"length_mm": -3}, "length_mm"),
        ({"clearance_um": float("nan")}, "clearance_um"),
        ({"viscosity_mPas": float("inf")}, "viscosity_mPas"),
        ({"grid": {"n_theta": 5000, "n_z": 8}}, "grid.n_theta"),
        ({"grid": {"n_theta": 64, "n_z": 0}}, "grid.n_z"),
        ({"cavitation": "gumbel"}, "cavitation"),
        ({"inner_rpm": "fast"}, "inner_rpm"),
        ({"supply": "none"}, "supply"),
    ],
)
def test_bad_input_names_field_value_and_rule(patch: dict[str, object], field: str) -> None:
    """Reference: issue 2 — bad input raises ProblemError naming field, value and rule."""
    with pytest.raises(ProblemError) as ei:
        solve_problem({**JOURNAL, **patch})
    assert isinstance(ei.value, ValueError)
    assert ei.value.field == field
    assert str(ei.value).startswith(f"{field} = ")
    assert ": must" in str(ei.value)


def test_grid_cap_message() -> None:
    """Reference: the message format in issue 2."""
    with pytest.raises(ProblemError, match=r"^grid.n_theta = 5000: must be ≤ 1024$"):
        solve_problem({**JOURNAL, "grid": {"n_theta": 5000, "n_z": 8}})


def test_gap_field_couette_and_validation() -> None:
    """Reference: plane Couette flow between parallel plates: p = 0 and q = U h/2 exactly."""
    h = np.full((20, 4), 8.0)
    o = solve_problem(
        {
            "gap_um": h.tolist(), "length_x_mm": 5, "length_z_mm": 2, "u_m_s": 3.0,
            "viscosity_mPas": 5, "cavitation": "jfo", "x_boundary": "periodic",
            "z_boundary": "ambient",
        }
    )  # fmt: skip
    assert o.keys() >= GAP_FIELDS
    assert o["flux_per_width_m2_s"] == pytest.approx(3.0 * 8e-6 / 2, rel=1e-12)
    assert o["load_N"] == pytest.approx(0.0, abs=1e-9)
    bad = {"gap_um": [[1.0, float("nan")], [1.0, 1.0]], "length_x_mm": 1, "length_z_mm": 1,
           "u_m_s": 1, "viscosity_mPas": 1, "cavitation": "jfo"}  # fmt: skip
    with pytest.raises(ProblemError, match="gap_um"):
        solve_problem(bad)
    with pytest.raises(ProblemError, match="z_boundary"):
        solve_problem({**bad, "gap_um": [[1.0], [1.0]], "z_boundary": "open"})


def test_examples_solve() -> None:
    """Reference: the example problem files must stay valid inputs (contract fields)."""
    for f in sorted(Path(__file__).parents[2].joinpath("examples/films").glob("*.json")):
        o = solve_problem(json.loads(f.read_text()))
        assert o["converged"], f
        assert (GAP_FIELDS if "gap_um" in f.read_text() else JOURNAL_FIELDS) <= o.keys()
