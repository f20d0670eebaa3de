"""Full model: power balance (energy theorem) and ring speed ratio (Petroff torque balance).

References: (1) the energy theorem for the coupled system — drive power + external power −
structural damping − dE/dt = power dissipated in the four films (no reference to how the films
compute their loss); (2) the concentric Petroff torque balance of analytic.md with each film's
Couette torque scaled by 1/√(1 − ε²) (Raimondi–Boyd full-film shear, analytic.md identities):
RSR = 1 / (1 + (μ_o/μ_i)(R_o/R_i)³(L_o/L_i)(c_i/c_o) √(1 − ε_i²)/√(1 − ε_o²)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.engine.test_full_linear import design
from worker.engine.full import record as R  # noqa: N812
from worker.engine.full.films import FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.runup import simulate_speed_point_full


@pytest.fixture(scope="module")
def point():  # type: ignore[no-untyped-def]
    des = design(0.1, settle=0.01, record=0.02)
    m = FullModel.build(des)
    res, _ = simulate_speed_point_full(m, 30000.0, None, FilmSet(m))
    return m, res


def test_power_into_films_equals_friction_power(point) -> None:  # type: ignore[no-untyped-def]
    _, res = point
    r = res.record
    t = r[:, R.C_T]

    def integral(c: int) -> float:
        return float(np.trapezoid(r[:, c], t))

    d_energy = r[-1, R.C_ENERGY] - r[0, R.C_ENERGY]
    mech = integral(R.C_PDRIVE) + integral(R.C_PEXT) - integral(R.C_PDAMP) - d_energy
    friction = integral(R.C_PFILM)
    assert mech == pytest.approx(friction, rel=0.01)
    # and the reported per-bearing power loss is that friction power
    assert sum(res.power_loss_W) == pytest.approx(friction / (t[-1] - t[0]), rel=0.01)


def test_ring_speed_ratio_follows_eccentric_petroff_balance(point) -> None:  # type: ignore[no-untyped-def]
    m, res = point
    for k, b in enumerate(m.inputs.bearings):
        ei, eo = res.eccentricity_inner_mean[k], res.eccentricity_outer_mean[k]
        ratio = ((b.mu_o / b.mu_i) * (b.R_o / b.R_i) ** 3 * (b.L_o / b.L_i) * (b.c_i / b.c_o)
                 * math.sqrt(1 - ei**2) / math.sqrt(1 - eo**2))
        assert res.ring_speed_ratio[k] == pytest.approx(1.0 / (1.0 + ratio), rel=0.03)
