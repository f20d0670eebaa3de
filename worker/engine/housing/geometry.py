"""Parametric bearing-housing description (SI) and the interface/output layout."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class HousingGeometry:
    """A simplified turbocharger bearing housing: a thick tube along z (0..length) with a
    through bore, a mounting foot (the flange) under it whose bottom face is clamped to the
    engine, and two bearing lands in the bore where the outer films act.

    Lengths in m, E in Pa, density kg/m^3. Defaults: cast iron, 13.09 mm bore (ring outer
    radius 6.5 mm + 45 um outer clearance, frb_parameter_ranges.csv), bearings 36 mm apart.
    """

    bore_radius: float = 6.545e-3
    outer_radius: float = 20.0e-3
    length: float = 60.0e-3
    flange_width: float = 30.0e-3
    flange_depth: float = 25.0e-3  # pedestal height below the tube's outer radius
    flange_length: float = 30.0e-3  # axial extent, centred on the housing
    bearing_z: tuple[float, float] = (12.0e-3, 48.0e-3)  # land centres (housing frame)
    land_length: float = 5.0e-3
    E: float = 120e9
    poisson: float = 0.26
    density: float = 7200.0
    # mesh
    h_bore: float = 1.7e-3  # element size at the bore (P2 nodes at ~h/2)
    h_max: float = 8.0e-3
    order: int = 2  # 1: 4-node, 2: 10-node tetrahedra
    # interface (per bore) and output
    n_axial: int = 5
    n_theta: int = 48
    output_point: tuple[float, float, float] = (0.0, 20.0e-3, 12.0e-3)
    output_direction: tuple[float, float, float] = (0.0, 1.0, 0.0)

    def key(self) -> str:
        """Stable hash of every input (cache key)."""
        blob = json.dumps(asdict(self), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:20]

    @classmethod
    def coarse(cls, **kw: float) -> HousingGeometry:
        """A coarse variant for tests (a few thousand DOF, 2 x 8 interface nodes per bore)."""
        base = {"h_bore": 4.0e-3, "h_max": 14.0e-3, "n_axial": 2, "n_theta": 8}
        base.update(kw)
        return cls(**base)  # type: ignore[arg-type]
