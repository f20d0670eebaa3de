"""Rigid-body properties of the rotor from shaft elements (cylinders) and disks.

Cylinder of length ℓ, outer/inner diameters D, d, density ρ:
    m = ρ π (D² − d²) ℓ / 4,  I_p = m (D² + d²) / 8,  I_d(own centre) = m ((D² + d²)/16 + ℓ²/12)
Disks add (m, I_p, I_d) at their node. I_d about the rotor CG by the parallel-axis theorem.

Equations of the rigid rotor (DOFs x_g, y_g, slopes a = dx/ds, b = dy/ds; spin Ω about +s,
x(s) = x_g + (s − s_g) a), from dH/dt = M about the CG with H ≈ (−I_d ḃ + I_p Ω a,
I_d ȧ + I_p Ω b, I_p Ω):
    m ẍ_g = ΣF_x,  m ÿ_g = ΣF_y
    I_d ä + I_p Ω ḃ = Σ (s_i − s_g) F_x,i ;  I_d b̈ − I_p Ω ȧ = Σ (s_i − s_g) F_y,i
Free forward whirl a + i b ∝ e^{iωt} on tilt stiffness k: I_d ω² − I_p Ω ω = k, so the forward
frequency rises with Ω (gyroscopic stiffening) — checked in tests/engine/test_quick_model.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from worker.engine.params import DiskSI, ShaftSI


@dataclass(frozen=True)
class RigidRotor:
    mass_kg: float
    s_g_m: float  # CG position from node 0
    Id_kgm2: float  # diametral inertia about the CG
    Ip_kgm2: float


def rigid_rotor(shaft: ShaftSI, disks: list[DiskSI]) -> RigidRotor:
    """Mass, CG, diametral and polar inertia of shaft + disks."""
    rho = shaft.density_kg_m3
    D, d, ell = shaft.outer_d_m, shaft.inner_d_m, shaft.lengths_m
    m_e = rho * np.pi * (D**2 - d**2) * ell / 4.0
    s_e = shaft.node_positions_m[:-1] + 0.5 * ell
    ip_e = m_e * (D**2 + d**2) / 8.0
    id_e = m_e * ((D**2 + d**2) / 16.0 + ell**2 / 12.0)
    masses = list(m_e) + [k.mass_kg for k in disks]
    pos = list(s_e) + [k.s_m for k in disks]
    ids = list(id_e) + [k.Id_kgm2 for k in disks]
    ips = list(ip_e) + [k.Ip_kgm2 for k in disks]
    m = float(np.sum(masses))
    s_g = float(np.dot(masses, pos) / m)
    Id = float(np.sum(ids) + np.dot(masses, (np.asarray(pos) - s_g) ** 2))
    return RigidRotor(m, s_g, Id, float(np.sum(ips)))
