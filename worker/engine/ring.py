"""Floating ring: a rigid ring between the inner and the outer film, shared with the films.

Coordinates (SI): centre translations ``x, y`` (m) in the housing/rotor frame and spin
``omega_R`` (rad/s, about +z, same sense as the rotor). Equations (kinematics in
``shared/reference/analytic.md``):

    m x'' = F_x,inner + F_x,outer + m g_x      m y'' = F_y,inner + F_y,outer + m g_y
    J omega_R' = T_inner - T_outer            (inner film drives, outer film brakes)

where ``F_*,inner`` is the inner-film force on the ring (equal and opposite to the force on the
journal), ``F_*,outer`` the outer-film force on the ring (opposite to the force on the bore),
``T_inner`` the inner-film torque on the ring and ``T_outer`` the torque the ring exerts on the
outer film (both positive in the sense of rotation).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FloatingRing:
    """Ring mass (kg), polar inertia J (kg m^2) and radii/lengths (m) for the two films."""

    mass: float
    polar_inertia: float
    inner_radius: float
    outer_radius: float
    inner_length: float
    outer_length: float

    #: state layout of one ring: x, y, vx, vy, omega_R
    N_STATE = 5

    @classmethod
    def from_geometry(
        cls,
        inner_radius: float,
        outer_radius: float,
        inner_length: float,
        outer_length: float,
        density: float = 8500.0,
    ) -> FloatingRing:
        """A plain cylindrical ring of one length (the longer film): m = rho pi (Ro^2 - Ri^2) L,
        J = m (Ro^2 + Ri^2) / 2. Brass by default (frb_parameter_ranges.csv, rho = 8500)."""
        L = max(inner_length, outer_length)
        m = density * np.pi * (outer_radius**2 - inner_radius**2) * L
        J = 0.5 * m * (outer_radius**2 + inner_radius**2)
        return cls(float(m), float(J), inner_radius, outer_radius, inner_length, outer_length)

    @classmethod
    def from_bearing_spec(cls, b: Mapping) -> FloatingRing:
        """From a design ``bearings[i]`` dict (engineering units: mm, g, kg m^2)."""
        ri, ro = b["ring_inner_radius_mm"] * 1e-3, b["ring_outer_radius_mm"] * 1e-3
        li, lo = b["inner_length_mm"] * 1e-3, b["outer_length_mm"] * 1e-3
        if b.get("ring_mass_g") is not None and b.get("ring_polar_inertia_kgm2") is not None:
            return cls(b["ring_mass_g"] * 1e-3, b["ring_polar_inertia_kgm2"], ri, ro, li, lo)
        return cls.from_geometry(ri, ro, li, lo)

    def mass_matrix(self) -> FloatArray:
        """diag(m, m, J) on (x, y, omega_R)."""
        return np.diag([self.mass, self.mass, self.polar_inertia])

    def derivative(
        self,
        state: FloatArray,
        force_inner: FloatArray,
        force_outer: FloatArray,
        torque_inner: float,
        torque_outer: float,
        gravity: FloatArray | tuple[float, float] = (0.0, 0.0),
    ) -> FloatArray:
        """d/dt of ``[x, y, vx, vy, omega_R]`` for the forces/torques on the ring (N, N m)."""
        ax = (force_inner[0] + force_outer[0]) / self.mass + gravity[0]
        ay = (force_inner[1] + force_outer[1]) / self.mass + gravity[1]
        wdot = (torque_inner - torque_outer) / self.polar_inertia
        return np.array([state[2], state[3], ax, ay, wdot])
