"""Timoshenko beam and rigid-disk matrices for a rotor with 4 lateral DOF per node.

Node DOF order (SI): ``[ux, uy, rx, ry]`` -- translations along x and y (m) and right-handed
small rotations about x and y (rad); the shaft axis is z and the spin Omega is about +z.
With this convention ``ry = dux/dz`` and ``rx = -duy/dz`` for an Euler-Bernoulli beam.

Equation of motion: ``M q'' + (C + Omega G) q' + K q = f`` with ``G`` skew-symmetric.
For a disk ``G[rx, ry] = +Ip`` and ``G[ry, rx] = -Ip`` (from dH/dt = M with
H = Ip Omega n + Id (rx', ry'), n = (ry, -rx, 1)), so forward whirl stiffens with speed.

Beam matrices: Nelson & McVaugh (1976) / Friswell, Penny, Garvey, Lees, *Dynamics of Rotating
Machines* (CUP 2010), section 5.4, with the shear parameter Phi = 12 E I / (kappa G A L^2).
Shear coefficient: Hutchinson (2001) for solid and hollow circular sections.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

# Map from the planar [u1, s1, u2, s2] (s = slope du/dz) to the node DOF [ux, uy, rx, ry] of
# the two nodes (8 DOF): xz plane uses (ux, ry), yz plane uses (uy, -rx).
_XZ_IDX = np.array([0, 3, 4, 7])
_XZ_SGN = np.array([1.0, 1.0, 1.0, 1.0])
_YZ_IDX = np.array([1, 2, 5, 6])
_YZ_SGN = np.array([1.0, -1.0, 1.0, -1.0])


def shear_coefficient(outer_diameter: float, inner_diameter: float, poisson: float) -> float:
    """Timoshenko shear coefficient kappa of a (hollow) circular section.

    Hutchinson, J. Appl. Mech. 68 (2001) 87-92, eq. for a hollow circle; for a solid circle
    it reduces to ``6 (1 + nu)^2 / (7 + 12 nu + 4 nu^2)``.
    """
    nu = poisson
    m = inner_diameter / outer_diameter if outer_diameter > 0 else 0.0
    if m <= 0.0:
        return 6.0 * (1.0 + nu) ** 2 / (7.0 + 12.0 * nu + 4.0 * nu**2)
    m2 = m * m
    num = 6.0 * (m2 + 1.0) ** 2 * (1.0 + nu) ** 2
    den = (7.0 + 12.0 * nu + 4.0 * nu**2) * (1.0 + m2) ** 2 + 4.0 * m2 * (
        5.0 + 6.0 * nu + 2.0 * nu**2
    )
    return num / den


def section_properties(outer_diameter: float, inner_diameter: float) -> tuple[float, float]:
    """Area A (m^2) and diametral second moment I (m^4) of an annulus."""
    ro, ri = 0.5 * outer_diameter, 0.5 * inner_diameter
    area = np.pi * (ro**2 - ri**2)
    inertia = np.pi * (ro**4 - ri**4) / 4.0
    return float(area), float(inertia)


def planar_timoshenko(
    length: float, E: float, G: float, rho: float, area: float, inertia: float, kappa: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Planar Timoshenko element in ``[u1, s1, u2, s2]``: stiffness, translational and rotary mass.

    Friswell et al. (2010) eqs. 5.83-5.86 (interdependent interpolation). Set ``kappa = inf``
    for the Euler-Bernoulli limit. Returns ``(K, Mt, Mr)`` (N/m, kg, kg).
    """
    L = length
    phi = 0.0 if not np.isfinite(kappa) else 12.0 * E * inertia / (kappa * G * area * L**2)
    k = E * inertia / ((1.0 + phi) * L**3)
    K = k * np.array(
        [
            [12.0, 6 * L, -12.0, 6 * L],
            [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
            [-12.0, -6 * L, 12.0, -6 * L],
            [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2],
        ]
    )
    p2 = phi * phi
    m1 = 13 / 35 + 7 * phi / 10 + p2 / 3
    m2 = 11 / 210 + 11 * phi / 120 + p2 / 24
    m3 = 9 / 70 + 3 * phi / 10 + p2 / 6
    m4 = 13 / 420 + 3 * phi / 40 + p2 / 24
    m5 = 1 / 105 + phi / 60 + p2 / 120
    m6 = 1 / 140 + phi / 60 + p2 / 120
    Mt = (rho * area * L / (1 + phi) ** 2) * np.array(
        [
            [m1, m2 * L, m3, -m4 * L],
            [m2 * L, m5 * L**2, m4 * L, -m6 * L**2],
            [m3, m4 * L, m1, -m2 * L],
            [-m4 * L, -m6 * L**2, -m2 * L, m5 * L**2],
        ]
    )
    m7 = 6 / 5
    m8 = 1 / 10 - phi / 2
    m9 = 2 / 15 + phi / 6 + p2 / 3
    m10 = 1 / 30 + phi / 6 - p2 / 6
    Mr = (rho * inertia / (L * (1 + phi) ** 2)) * np.array(
        [
            [m7, m8 * L, -m7, m8 * L],
            [m8 * L, m9 * L**2, -m8 * L, -m10 * L**2],
            [-m7, -m8 * L, m7, -m8 * L],
            [m8 * L, -m10 * L**2, -m8 * L, m9 * L**2],
        ]
    )
    return K, Mt, Mr


def _to_node_dofs(xz: FloatArray, yz: FloatArray, xy: FloatArray | None = None) -> FloatArray:
    """Scatter planar 4x4 blocks (xz, yz and an xz-row/yz-column coupling) into 8x8."""
    out = np.zeros((8, 8))
    sx = np.outer(_XZ_SGN, _XZ_SGN)
    sy = np.outer(_YZ_SGN, _YZ_SGN)
    out[np.ix_(_XZ_IDX, _XZ_IDX)] += sx * xz
    out[np.ix_(_YZ_IDX, _YZ_IDX)] += sy * yz
    if xy is not None:
        sxy = np.outer(_XZ_SGN, _YZ_SGN)
        out[np.ix_(_XZ_IDX, _YZ_IDX)] += sxy * xy
        out[np.ix_(_YZ_IDX, _XZ_IDX)] -= sxy.T * xy.T
    return out


def beam_element(
    length: float,
    outer_diameter: float,
    inner_diameter: float,
    E: float,
    G: float,
    rho: float,
    shear: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """8x8 ``(M, G, K)`` of a spinning Timoshenko shaft element in ``[ux, uy, rx, ry]`` x 2.

    ``G`` is the gyroscopic matrix per unit spin speed (multiply by Omega, rad/s): twice the
    rotary inertia matrix, skew-coupling the two planes (Friswell et al. 2010, eq. 5.87).
    ``shear=False`` gives the Rayleigh beam (rotary inertia, no shear deformation).
    """
    area, inertia = section_properties(outer_diameter, inner_diameter)
    nu = E / (2.0 * G) - 1.0
    kappa = shear_coefficient(outer_diameter, inner_diameter, nu) if shear else np.inf
    Kp, Mt, Mr = planar_timoshenko(length, E, G, rho, area, inertia, kappa)
    M = _to_node_dofs(Mt + Mr, Mt + Mr)
    K = _to_node_dofs(Kp, Kp)
    # Gyroscopic: equation for the xz slope gets +Ip*Omega*(slope_yz)', equation for the yz slope
    # gets -Ip*Omega*(slope_xz)'; the distributed polar inertia is 2 rho I (circular section).
    Gm = _to_node_dofs(np.zeros((4, 4)), np.zeros((4, 4)), xy=2.0 * Mr)
    return M, Gm, K


def disk_matrices(mass: float, Ip: float, Id: float) -> tuple[FloatArray, FloatArray]:
    """4x4 ``(M, G)`` of a rigid disk at a node (kg, kg m^2), G per unit spin (rad/s)."""
    M = np.diag([mass, mass, Id, Id])
    Gm = np.zeros((4, 4))
    Gm[2, 3] = Ip
    Gm[3, 2] = -Ip
    return M, Gm
