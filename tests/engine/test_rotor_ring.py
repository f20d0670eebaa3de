"""Floating ring body against the representative case of frb_parameter_ranges.csv."""

from __future__ import annotations

import numpy as np
import pytest

from worker.engine.ring import FloatingRing


def test_ring_mass_and_inertia_from_geometry() -> None:
    """shared/reference/frb_parameter_ranges.csv, representative_pc_tc: brass ring (rho 8500)
    R_i = 4.015 mm, R_o = 6.5 mm, L = 5 mm -> m_ring = 3.49 g, J_ring = 1.02e-7 kg m^2."""
    r = FloatingRing.from_geometry(4.015e-3, 6.5e-3, 5e-3, 5e-3, density=8500.0)
    assert r.mass == pytest.approx(3.49e-3, rel=2e-3)
    assert r.polar_inertia == pytest.approx(1.02e-7, rel=5e-3)


def test_ring_equations() -> None:
    """Newton for the centre and J dOmega/dt = T_inner - T_outer (analytic.md, ring spin)."""
    r = FloatingRing(3.49e-3, 1.02e-7, 4.015e-3, 6.5e-3, 5e-3, 5e-3)
    d = r.derivative(
        np.array([0.0, 0.0, 1.0, 2.0, 100.0]),
        np.array([1.0, 0.0]),
        np.array([0.0, -2.0]),
        2e-4,
        1e-4,
        gravity=(0.0, -9.81),
    )
    np.testing.assert_allclose(d, [1.0, 2.0, 1.0 / 3.49e-3, -2.0 / 3.49e-3 - 9.81, 1e-4 / 1.02e-7])
