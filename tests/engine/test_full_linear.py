"""Full model vs a linear unbalance response from film coefficients linearized at equilibrium.

Reference (independent of the transient): the static equilibrium's films linearized by
``FilmSolver.stiffness_damping`` (steady film with squeeze, central differences) — inner and
outer film in series through the ring mass — assembled with the same structural matrices into
[−Ω²M + iΩ(C + Σ EᵀC_f E) + (K + Σ EᵀK_f E)] U = Ω²(u_c − i u_s), the classic linear
unbalance response (Lund & Orcutt 1967). At low speed and small unbalance the nonlinear
transient's 1X velocity must agree within 5 %.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from backend.spec.design import Design
from worker.engine.full.films import FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.runup import simulate_speed_point_full, static_equilibrium

ROOT = Path(__file__).resolve().parents[2]


def design(unb_gmm: float = 0.01, *, spr: int = 32, settle: float = 0.03, record: float = 0.02,
           housing: str = "rigid", grid: tuple[int, int] = (32, 8), **full: object) -> Design:
    d = json.loads((ROOT / "examples" / "demo_turbocharger.json").read_text())
    for disk in d["rotor"]["disks"]:
        if disk.get("unbalance_gmm"):
            disk["unbalance_gmm"] = unb_gmm
    g = {"n_theta": grid[0], "n_z": grid[1]}
    d["analysis"].update(fidelity="full", settle_time_s=settle, record_time_s=record,
                         full={"inner_grid": g, "outer_grid": g, "steps_per_revolution": spr,
                               **full})
    d["housing"] = {"model": housing, "mesh": "coarse"}
    d["operating"] = {"mode": "stepped", "speeds_rpm": [30000]}
    return Design.model_validate(d)


def linearized_matrices(model: FullModel, films: FilmSet, y_eq: np.ndarray,
                        rpm: float) -> tuple[np.ndarray, np.ndarray]:
    """(K + Σ EᵀK_f E, D + ΩG + Σ EᵀC_f E) with the films linearized at the equilibrium."""
    om = rpm * math.pi / 30.0
    n_d = model.n_d
    u = y_eq[:n_d]
    Kt = model.K.astype(complex)
    Ct = (model.D + om * model.G).astype(complex)
    for k in range(2):
        omr = y_eq[2 * n_d + k]
        for f, E, (oi, oo) in ((2 * k, model.E_inner[k], (om, omr)),
                               (2 * k + 1, model.E_outer[k], (omr, 0.0))):
            e = E @ u
            kw: dict[str, Any] = {}
            if f % 2 == 1 and model.housing is not None:
                hp, q = model.housing, u[model.n_r:model.n_r + model.n_h]
                kw["extra_gap"] = (hp.deformation_basis[k] @ (hp.deformation_coords[k] @ q)
                                   ).reshape(films.solvers[f].grid.n_theta, -1)
            kc = films.solvers[f].stiffness_damping(e[0], e[1], oi, oo, films.mu[f], **kw)
            Kt += E.T @ kc.K @ E
            Ct += E.T @ kc.C @ E
    return Kt, Ct


def linear_response(model: FullModel, films: FilmSet, y_eq: np.ndarray, rpm: float) -> float:
    """Max over x, y of the compressor-end 1X velocity amplitude (mm/s) of the linear model."""
    om = rpm * math.pi / 30.0
    Kt, Ct = linearized_matrices(model, films, y_eq, rpm)
    A = -om**2 * np.diag(model.mass) + 1j * om * Ct + Kt
    F = om**2 * (model.unb_cos - 1j * model.unb_sin)
    U = np.linalg.solve(A, F)
    X = model.end_rows[0] @ U[:model.n_r]
    return float(np.max(np.abs(1j * om * X))) * 1e3


@pytest.mark.parametrize("housing", ["rigid"])
def test_low_speed_1x_matches_linear_unbalance_response(housing: str) -> None:
    des = design(0.01, housing=housing, journal_tilt=False)  # the reference has no tilt terms
    model = FullModel.build(des)
    films = FilmSet(model)
    rpm = 30000.0
    st = static_equilibrium(model, films, rpm)
    ref = linear_response(model, films, st.y, rpm)
    res, _ = simulate_speed_point_full(model, rpm, st, films)
    got = res.rotor_velocity_1x_mm_s["compressor"]
    print("1X transient", got, "linear", ref, res.peaks[:4])
    assert got == pytest.approx(ref, rel=0.05)
