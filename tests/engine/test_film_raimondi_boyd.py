"""Finite journal bearing vs Raimondi & Boyd (1958), Reynolds (Swift–Stieber) condition."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from worker.engine.films.problem import solve_problem

REF = Path("/work/shared/reference/raimondi_boyd_1958.csv")
ROWS = [r for r in csv.DictReader(REF.open()) if float(r["eps"]) <= 0.9]

R_MM, C_UM, N_RPS, MU = 10.0, 10.0, 50.0, 10.0


def _solve(ld: float, eps: float, cavitation: str = "reynolds") -> dict[str, float]:
    return solve_problem(
        {
            "radius_mm": R_MM,
            "clearance_um": C_UM,
            "length_mm": 2.0 * R_MM * ld,
            "eccentricity_ratio": eps,
            "position_angle_deg": 37.0,
            "inner_rpm": N_RPS * 60.0,
            "outer_rpm": 0.0,
            "viscosity_mPas": MU,
            "cavitation": cavitation,
            "grid": {"n_theta": 96, "n_z": 24},
            "solver": {"tol": 1e-9},
        }
    )


@pytest.mark.parametrize("row", ROWS, ids=lambda r: f"LD{r['ld']}-eps{r['eps']}")
def test_raimondi_boyd_table(row: dict[str, str]) -> None:
    """Reference: Raimondi & Boyd, ASLE Trans. 1 (1958) 159–209, via
    reference/raimondi_boyd_1958.csv (L/D = 1 and 1/2, film from h_max at p = 0).
    S and φ within 2 %; (R/c)f and Q/(RcNL) within 3 %; Qs/Q within 0.01;
    P/p_max within 7 % (the table is grid sensitive there, README)."""
    ld, eps = float(row["ld"]), float(row["eps"])
    o = _solve(ld, eps)
    assert o["converged"]
    R, c, L = R_MM * 1e-3, C_UM * 1e-6, 2 * R_MM * ld * 1e-3
    assert o["sommerfeld"] == pytest.approx(float(row["S"]), rel=0.02)
    assert o["attitude_deg"] == pytest.approx(float(row["phi_deg"]), rel=0.02)
    assert o["friction_variable"] == pytest.approx(float(row["friction_var"]), rel=0.03)
    q = o["inlet_flow_m3_s"] / (R * c * N_RPS * L)
    assert q == pytest.approx(float(row["flow_var"]), rel=0.03)
    assert o["side_flow_m3_s"] / o["inlet_flow_m3_s"] == pytest.approx(
        float(row["side_flow_ratio"]), abs=0.01
    )
    p_mean = o["load_N"] / (L * 2 * R)
    assert p_mean / (o["p_max_MPa"] * 1e6) == pytest.approx(float(row["pmax_ratio"]), rel=0.07)
    # basic geometry of the answer
    assert o["h_min_um"] == pytest.approx(C_UM * (1 - eps), rel=1e-9)
    assert math.hypot(o["force_radial_N"], o["force_tangential_N"]) == pytest.approx(o["load_N"])


@pytest.mark.parametrize("ld,eps", [(1.0, 0.6), (0.5, 0.8), (1.0, 0.2)])
def test_jfo_with_supply_at_hmax_matches_reynolds(ld: float, eps: float) -> None:
    """Reference: Raimondi & Boyd (1958) table (csv) — with the film fed at h_max the
    mass-conserving JFO (Elrod–Adams) rupture obeys the Reynolds condition and nothing
    reforms before the feed line, so JFO must reproduce the Reynolds-condition answer
    (and hence the table within the same 2 %)."""
    row = next(r for r in ROWS if float(r["ld"]) == ld and float(r["eps"]) == eps)
    j = _solve(ld, eps, "jfo")
    r = _solve(ld, eps, "reynolds")
    assert j["sommerfeld"] == pytest.approx(float(row["S"]), rel=0.02)
    assert j["attitude_deg"] == pytest.approx(float(row["phi_deg"]), rel=0.02)
    assert j["load_N"] == pytest.approx(r["load_N"], rel=2e-3)
    assert j["attitude_deg"] == pytest.approx(r["attitude_deg"], abs=0.2)
    # mass conservation in the steady JFO film: fed flow = side leakage
    assert j["feed_inflow_m3_s"] == pytest.approx(j["side_flow_m3_s"], rel=1e-6)
