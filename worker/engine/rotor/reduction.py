"""Modal reduction of the rotor for the coupled transient.

Craig-Bampton with the journal translations as the interface: static (constraint) modes for a
unit displacement of each journal DOF (for two journals these span the rigid-body motion of the
free rotor exactly) plus the journal-fixed modes below ``f_cut_Hz``. The basis is then
diagonalized at rest, so ``M = I`` and ``K = diag(omega^2)`` (rigid-body entries 0), while
``G`` (per rad/s of spin) stays full. Modes of the retained range are reported.

Equation for the modal coordinates eta (SI): ``M eta'' + (D + Omega G) eta' + K eta = f`` with
``f = B_j^T F_journals + unbalance + gravity``; journal displacements ``x_j = R_j eta``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from worker.engine.rotor.assembly import (
    UX,
    UY,
    assemble,
    dof,
    support_matrices,
    unbalance_force,
    unbalance_vectors,
)
from worker.engine.rotor.model import RotorModel

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ReducedRotor:
    """Reduced rotor in modal coordinates eta (n), SI.

    ``M, G, K, D`` (n, n) dense; ``Phi`` (n_dof, n) maps eta to the full DOF vector
    ``[ux, uy, rx, ry]`` per node. ``journal_rows`` (2 n_j, n): journal ux, uy (journal order
    ``journal_nodes``); the same rows give velocities from eta'. Film forces on the journals
    ``F`` (2 n_j) enter as ``journal_rows.T @ F``. ``disk_rows[name]`` (4, n): displacements and
    tilts at each disk (wheel). ``weight_xy`` (2, n): modal weight per unit g along x, y.
    ``frequencies_Hz``: the basis modes at rest (0 for rigid body).
    """

    M: FloatArray
    G: FloatArray
    K: FloatArray
    D: FloatArray
    Phi: FloatArray
    journal_nodes: tuple[int, ...]
    journal_rows: FloatArray
    disk_rows: dict[str, FloatArray]
    unbalance_cos: FloatArray
    unbalance_sin: FloatArray
    weight_xy: FloatArray
    frequencies_Hz: FloatArray
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def retained_max_Hz(self) -> float:
        return float(self.frequencies_Hz.max())

    def unbalance_force(self, phi: float, omega: float, omega_dot: float = 0.0) -> FloatArray:
        """Modal unbalance force at rotor angle phi (rad), speed omega, accel. omega_dot."""
        return unbalance_force(self.unbalance_cos, self.unbalance_sin, phi, omega, omega_dot)

    def journal_load(self, F: FloatArray) -> FloatArray:
        """Modal force from journal forces F = [Fx_0, Fy_0, Fx_1, Fy_1, ...] (N)."""
        return self.journal_rows.T @ F

    def gravity_force(
        self, g: float = 9.81, direction: tuple[float, float] = (0.0, -1.0)
    ) -> FloatArray:
        """Modal weight force (consistent mass) for gravity g (m/s^2) along ``direction``."""
        return g * (direction[0] * self.weight_xy[0] + direction[1] * self.weight_xy[1])


def reduce_rotor(
    model: RotorModel,
    f_cut_Hz: float = 25e3,
    journal_nodes: tuple[int, ...] | None = None,
    include_supports: bool = False,
    damping_ratio: float = 0.0,
) -> ReducedRotor:
    """Reduce ``model`` (free rotor unless ``include_supports``; supports at rest speed).

    ``damping_ratio`` adds modal (material) damping 2 zeta omega to the flexible modes.
    """
    jn = tuple(journal_nodes if journal_nodes is not None else model.journal_nodes)
    mats = assemble(model)
    M, K = mats.M, mats.K.copy()
    Dfull = np.zeros_like(M)
    if include_supports:
        Ks, Cs = support_matrices(model, 0.0)
        K, Dfull = K + Ks, Cs
    n = model.n_dof
    b = np.array([dof(j, c) for j in jn for c in (UX, UY)], dtype=int)
    o = np.setdiff1d(np.arange(n), b)
    T_parts = []
    n_fixed = 0
    if len(b):
        Koo, Kob = K[np.ix_(o, o)], K[np.ix_(o, b)]
        psi = np.zeros((n, len(b)))
        psi[b, np.arange(len(b))] = 1.0
        psi[o] = -np.linalg.solve(Koo, Kob)
        w2, phi_o = sla.eigh(Koo, M[np.ix_(o, o)])
        keep = np.sqrt(np.maximum(w2, 0)) / (2 * np.pi) <= f_cut_Hz
        phi = np.zeros((n, int(keep.sum())))
        phi[o] = phi_o[:, keep]
        n_fixed = phi.shape[1]
        T_parts = [psi, phi]
    else:
        w2, phi = sla.eigh(K, M)
        keep = np.sqrt(np.maximum(w2, 0)) / (2 * np.pi) <= f_cut_Hz
        T_parts = [phi[:, keep]]
    T = np.hstack(T_parts)
    Mr, Kr = T.T @ M @ T, T.T @ K @ T
    w2, V = sla.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
    w2 = np.where(w2 < 1e-9 * max(w2.max(), 1.0), 0.0, w2)
    Phi = T @ V
    w = np.sqrt(w2)
    D = Phi.T @ Dfull @ Phi + np.diag(2 * damping_ratio * w)
    uc, us = unbalance_vectors(model)
    ex, ey = np.zeros(n), np.zeros(n)
    ex[0::4], ey[1::4] = 1.0, 1.0  # rigid unit translations
    rows = Phi[b] if len(b) else np.zeros((0, Phi.shape[1]))
    disks = {}
    for i, d in enumerate(model.disks):
        name = d.name or f"disk{i}"
        disks[name] = Phi[4 * d.node : 4 * d.node + 4]
    return ReducedRotor(
        M=np.eye(len(w)),
        G=Phi.T @ mats.G @ Phi,
        K=np.diag(w2),
        D=D,
        Phi=Phi,
        journal_nodes=jn,
        journal_rows=rows,
        disk_rows=disks,
        unbalance_cos=Phi.T @ uc,
        unbalance_sin=Phi.T @ us,
        weight_xy=np.stack([Phi.T @ (M @ ex), Phi.T @ (M @ ey)]),
        frequencies_Hz=w / (2 * np.pi),
        info={
            "n_full": n,
            "n_fixed_modes": n_fixed,
            "n_static": len(b),
            "f_cut_Hz": f_cut_Hz,
            "include_supports": include_supports,
        },
    )
