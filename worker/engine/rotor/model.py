"""Rotor model dataclasses (SI units throughout)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: A speed-dependent support: ``omega (rad/s) -> (K, C)`` 4x4 arrays on ``[ux, uy, rx, ry]``.
SupportCallable = Callable[[float], tuple[FloatArray, FloatArray]]


@dataclass(frozen=True)
class Material:
    """Isotropic shaft material: E, G (Pa), density (kg/m^3)."""

    E: float
    G: float
    density: float

    @property
    def poisson(self) -> float:
        return self.E / (2.0 * self.G) - 1.0


@dataclass(frozen=True)
class ShaftElement:
    """One Timoshenko element between nodes i and i+1: length, outer/inner diameter (m)."""

    length: float
    outer_diameter: float
    inner_diameter: float = 0.0


@dataclass(frozen=True)
class Disk:
    """Rigid disk at ``node``: mass (kg), polar Ip and diametral Id inertia (kg m^2).

    ``unbalance`` is m*e (kg m) at angle ``unbalance_phase`` (rad) from the rotor x axis at
    rotor angle 0.
    """

    node: int
    mass: float
    Ip: float
    Id: float
    name: str = ""
    unbalance: float = 0.0
    unbalance_phase: float = 0.0


@dataclass(frozen=True)
class LinearSupport:
    """Linear support to ground at ``node``.

    Constant translational coefficients (N/m, N s/m), or ``coefficients``: a callable
    ``omega -> (K4, C4)`` giving 4x4 matrices on the node DOF ``[ux, uy, rx, ry]`` (e.g. film
    coefficients linearized at the floating-ring equilibrium). When the callable is given it
    replaces the constant coefficients.
    """

    node: int
    kxx: float = 0.0
    kyy: float = 0.0
    kxy: float = 0.0
    kyx: float = 0.0
    cxx: float = 0.0
    cyy: float = 0.0
    cxy: float = 0.0
    cyx: float = 0.0
    coefficients: SupportCallable | None = None

    def matrices(self, omega: float) -> tuple[FloatArray, FloatArray]:
        """4x4 (K, C) on ``[ux, uy, rx, ry]`` at spin speed omega (rad/s)."""
        if self.coefficients is not None:
            K, C = self.coefficients(omega)
            return np.asarray(K, dtype=float), np.asarray(C, dtype=float)
        K = np.zeros((4, 4))
        C = np.zeros((4, 4))
        K[:2, :2] = [[self.kxx, self.kxy], [self.kyx, self.kyy]]
        C[:2, :2] = [[self.cxx, self.cxy], [self.cyx, self.cyy]]
        return K, C


@dataclass(frozen=True)
class RotorModel:
    """A rotor: shaft elements in order from the compressor end (node 0 at the left end of the
    first element), disks, linear supports and journal nodes (where the films attach)."""

    elements: tuple[ShaftElement, ...]
    material: Material
    disks: tuple[Disk, ...] = ()
    supports: tuple[LinearSupport, ...] = ()
    journal_nodes: tuple[int, ...] = ()
    shear: bool = True
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def n_nodes(self) -> int:
        return len(self.elements) + 1

    @property
    def n_dof(self) -> int:
        return 4 * self.n_nodes

    @property
    def node_z(self) -> FloatArray:
        """Axial node positions (m), node 0 at z = 0."""
        return np.concatenate([[0.0], np.cumsum([e.length for e in self.elements])])

    def total_mass(self) -> float:
        """Shaft plus disk mass (kg)."""
        m = sum(d.mass for d in self.disks)
        for e in self.elements:
            area = np.pi / 4 * (e.outer_diameter**2 - e.inner_diameter**2)
            m += self.material.density * area * e.length
        return float(m)
