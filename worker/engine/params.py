"""Design (engineering units, ``backend.spec.design``) → SI dataclasses: the engine's inputs.

Units after conversion: m, kg, s, rad, Pa s, N. Viscosities are isothermal per film,
μ = Oil.viscosity_mPas(film temperature) · 1e-3 (Vogel law, analytic.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from backend.spec.design import Design, RampRunup, SteppedRunup


@dataclass(frozen=True)
class ShaftSI:
    """Shaft elements from the compressor end: lengths, outer/inner diameters (m), density."""

    lengths_m: np.ndarray
    outer_d_m: np.ndarray
    inner_d_m: np.ndarray
    density_kg_m3: float
    node_positions_m: np.ndarray  # n_nodes, node 0 at s = 0


@dataclass(frozen=True)
class DiskSI:
    name: str
    node: int
    s_m: float
    mass_kg: float
    Ip_kgm2: float
    Id_kgm2: float
    unbalance_kgm: float  # 1 g mm = 1e-6 kg m
    phase_rad: float


@dataclass(frozen=True)
class BearingSI:
    """One floating ring bearing; inner film = journal ↔ ring bore, outer = ring ↔ housing."""

    name: str
    node: int
    s_m: float
    R_i: float  # journal radius (inner film radius)
    c_i: float
    L_i: float
    mu_i: float
    R_o: float  # ring outer radius (outer film radius)
    c_o: float
    L_o: float
    mu_o: float
    ring_mass_kg: float
    ring_J_kgm2: float

    def petroff_ring_speed_ratio(self) -> float:
        """RSR = 1 / (1 + (μ_o/μ_i)(R_o/R_i)³(L_o/L_i)(c_i/c_o))  (analytic.md, concentric)."""
        return 1.0 / (1.0 + (self.mu_o / self.mu_i) * (self.R_o / self.R_i) ** 3
                      * (self.L_o / self.L_i) * (self.c_i / self.c_o))


@dataclass(frozen=True)
class AnalysisSI:
    fidelity: str
    settle_time_s: float
    record_time_s: float
    max_frequency_Hz: float
    steps_per_revolution: int
    gravity_m_s2: float
    n_gauss: int = 32


@dataclass(frozen=True)
class EngineInputs:
    name: str
    shaft: ShaftSI
    disks: list[DiskSI]
    bearings: list[BearingSI]
    analysis: AnalysisSI
    mode: str  # "stepped" | "ramp"
    speeds_rpm: list[float] = field(default_factory=list)
    ramp: tuple[float, float, float] | None = None  # (start_rpm, end_rpm, duration_s)


def from_design(design: Design) -> EngineInputs:
    """Convert a validated :class:`Design` to SI engine inputs."""
    r = design.rotor
    lengths = np.array([e.length_mm for e in r.shaft_elements]) * 1e-3
    nodes = np.concatenate([[0.0], np.cumsum(lengths)])
    shaft = ShaftSI(
        lengths_m=lengths,
        outer_d_m=np.array([e.outer_diameter_mm for e in r.shaft_elements]) * 1e-3,
        inner_d_m=np.array([e.inner_diameter_mm for e in r.shaft_elements]) * 1e-3,
        density_kg_m3=r.material.density_kg_m3,
        node_positions_m=nodes,
    )
    disks = [
        DiskSI(d.name, d.node, float(nodes[d.node]), d.mass_kg, d.Ip_kgm2, d.Id_kgm2,
               d.unbalance_gmm * 1e-6, math.radians(d.unbalance_phase_deg))
        for d in r.disks
    ]
    oil = design.oil
    bearings = [
        BearingSI(
            name=b.name, node=b.node, s_m=float(nodes[b.node]),
            R_i=b.journal_radius_mm * 1e-3, c_i=b.inner_clearance_um * 1e-6,
            L_i=b.inner_length_mm * 1e-3,
            mu_i=oil.viscosity_mPas(b.inner_film_temperature_C) * 1e-3,
            R_o=b.ring_outer_radius_mm * 1e-3, c_o=b.outer_clearance_um * 1e-6,
            L_o=b.outer_length_mm * 1e-3,
            mu_o=oil.viscosity_mPas(b.outer_film_temperature_C) * 1e-3,
            ring_mass_kg=b.ring_mass_g * 1e-3, ring_J_kgm2=b.ring_polar_inertia_kgm2,
        )
        for b in design.bearings
    ]
    a = design.analysis
    analysis = AnalysisSI(a.fidelity, a.settle_time_s, a.record_time_s, a.max_frequency_Hz,
                          a.steps_per_revolution, a.gravity_m_s2)
    op = design.operating
    if isinstance(op, SteppedRunup):
        return EngineInputs(design.name, shaft, disks, bearings, analysis, "stepped",
                            speeds_rpm=[float(s) for s in op.speeds_rpm])
    assert isinstance(op, RampRunup)
    return EngineInputs(design.name, shaft, disks, bearings, analysis, "ramp",
                        ramp=(op.start_rpm, op.end_rpm, op.duration_s))
