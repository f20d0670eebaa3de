"""Global rotor matrices: ``M q'' + (C + Omega G) q' + K q = f`` with 4 DOF per node."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from worker.engine.rotor.elements import beam_element, disk_matrices
from worker.engine.rotor.model import RotorModel

FloatArray = NDArray[np.float64]

UX, UY, RX, RY = 0, 1, 2, 3


def dof(node: int, component: int) -> int:
    """Global DOF index of ``component`` (UX, UY, RX, RY) at ``node``."""
    return 4 * node + component


@dataclass(frozen=True)
class RotorMatrices:
    """Dense global matrices of the free rotor (no supports): M (kg), G (per rad/s), K (N/m)."""

    M: FloatArray
    G: FloatArray
    K: FloatArray


def assemble(model: RotorModel) -> RotorMatrices:
    """Assemble shaft elements and disks (supports are added separately, they may depend on
    speed: :func:`support_matrices`)."""
    n = model.n_dof
    M = np.zeros((n, n))
    G = np.zeros((n, n))
    K = np.zeros((n, n))
    mat = model.material
    for i, e in enumerate(model.elements):
        Me, Ge, Ke = beam_element(
            e.length, e.outer_diameter, e.inner_diameter, mat.E, mat.G, mat.density, model.shear
        )
        s = slice(4 * i, 4 * i + 8)
        M[s, s] += Me
        G[s, s] += Ge
        K[s, s] += Ke
    for d in model.disks:
        if not 0 <= d.node < model.n_nodes:
            raise ValueError(f"disk node {d.node} outside 0..{model.n_nodes - 1}")
        Md, Gd = disk_matrices(d.mass, d.Ip, d.Id)
        s = slice(4 * d.node, 4 * d.node + 4)
        M[s, s] += Md
        G[s, s] += Gd
    return RotorMatrices(M=M, G=G, K=K)


def support_matrices(model: RotorModel, omega: float) -> tuple[FloatArray, FloatArray]:
    """Global support stiffness and damping (N/m, N s/m) at spin speed omega (rad/s)."""
    n = model.n_dof
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    for sup in model.supports:
        if not 0 <= sup.node < model.n_nodes:
            raise ValueError(f"support node {sup.node} outside 0..{model.n_nodes - 1}")
        Ks, Cs = sup.matrices(omega)
        s = slice(4 * sup.node, 4 * sup.node + 4)
        K[s, s] += Ks
        C[s, s] += Cs
    return K, C


def unbalance_vectors(model: RotorModel) -> tuple[FloatArray, FloatArray]:
    """Unbalance distribution as two vectors ``(Ucos, Usin)`` (kg m) such that the unbalance
    force at rotor angle phi, speed Omega and acceleration Omega' is

    ``f = (Omega^2 cos(phi) + Omega' sin(phi)) Ucos + (Omega^2 sin(phi) - Omega' cos(phi)) Usin``

    where Ucos holds ``u cos(beta)`` on ux and ``u sin(beta)`` on uy, and Usin holds
    ``-u sin(beta)`` on ux and ``u cos(beta)`` on uy (beta: unbalance phase).
    Derivation: the unbalance mass at r e^{i(phi+beta)} exerts m r (phi'^2 - i phi'') e^{i(...)}.
    """
    n = model.n_dof
    uc = np.zeros(n)
    us = np.zeros(n)
    for d in model.disks:
        if d.unbalance == 0.0:
            continue
        b = d.unbalance_phase
        uc[dof(d.node, UX)] += d.unbalance * np.cos(b)
        uc[dof(d.node, UY)] += d.unbalance * np.sin(b)
        us[dof(d.node, UX)] += -d.unbalance * np.sin(b)
        us[dof(d.node, UY)] += d.unbalance * np.cos(b)
    return uc, us


def unbalance_force(
    uc: FloatArray, us: FloatArray, phi: float, omega: float, omega_dot: float = 0.0
) -> FloatArray:
    """Unbalance force vector (N) at rotor angle phi (rad), speed omega, acceleration omega_dot."""
    c, s = np.cos(phi), np.sin(phi)
    return (omega**2 * c + omega_dot * s) * uc + (omega**2 * s - omega_dot * c) * us
