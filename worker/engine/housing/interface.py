"""Second interface reduction and the bore maps the films use.

The Craig-Bampton interface DOFs (3 per bore node) carry local bore patterns with MHz
frequencies. They are replaced by Fourier shapes per axial layer -- ``cos k theta`` /
``sin k theta`` for k = 0..k_max of the radial, tangential and axial displacement -- and then by
characteristic constraint modes of that interface (Castanier, Tan & Pierre, AIAA J. 39 (2001)
1182) below ``f_cc_max``. Finally the reduced model is diagonalized: coordinates are modal,
``M = I``, ``K = diag(omega^2)``, ``D = diag(2 zeta omega)``.

Bore maps (all linear in the housing coordinates q, SI):
- ``centre``: (2, n) bore-centre displacement = mean of the interface nodes' ux, uy;
- ``radial(theta, z)``: (n_points, n) radial bore displacement (outward, into the housing) at
  film points: Cartesian nodal displacements interpolated bilinearly in (theta, z) -- the same
  interpolation that ties the FE bore surface to the interface nodes -- projected on the
  point's radial direction;
- ``deformation(theta, z)``: radial minus the rigid bore translation (x_c cos + y_c sin);
- ``load(theta, z, area)``: (n, n_points) = radial^T diag(area): generalized forces from film
  pressures (Pa) pushing the bore outward (virtual work, consistent with ``radial``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from worker.engine.housing.blas import ONE_BLAS_THREAD
from worker.engine.housing.craig_bampton import CraigBamptonModel
from worker.engine.housing.fem import InterfaceGrid, bilinear_weights

FloatArray = NDArray[np.float64]


def fourier_shapes(grid: InterfaceGrid, k_max: int) -> FloatArray:
    """(n_b, n_f) orthonormal interface shapes: per bore, layer, k, cos/sin, (r, t, z)."""
    nb, na, nt = grid.shape
    k_max = min(k_max, (nt - 1) // 2)
    th = grid.theta
    er = np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)
    et = np.stack([-np.sin(th), np.cos(th), 0 * th], axis=1)
    ez = np.stack([0 * th, 0 * th, 1 + 0 * th], axis=1)
    trig = [np.ones(nt)]
    for k in range(1, k_max + 1):
        trig += [np.cos(k * th), np.sin(k * th)]
    cols = []
    n_b = 3 * grid.n_nodes
    for b in range(nb):
        for a in range(na):
            base = 3 * (b * na + a) * nt
            for f in trig:
                for e in (er, et, ez):
                    v = np.zeros(n_b)
                    v[base : base + 3 * nt] = (f[:, None] * e).ravel()
                    cols.append(v / np.linalg.norm(v))
    return np.stack(cols, axis=1)


@dataclass(frozen=True)
class BoreInterface:
    """Maps between housing coordinates q (n) and one bore's film quantities (see module doc).

    ``nodes`` (3 n_axial n_theta, n): Cartesian displacements of this bore's interface nodes;
    ``z_centre`` (m, housing frame): land centre; film points use z relative to it.
    """

    grid: InterfaceGrid
    bore: int
    nodes: FloatArray
    z_centre: float
    radius: float

    @classmethod
    def physical(cls, grid: InterfaceGrid, bore: int) -> BoreInterface:
        """Maps on the physical interface DOFs (3 n_nodes) of all bores, e.g. of a
        :class:`CraigBamptonModel` or the unreduced FE model."""
        _, na, nt = grid.shape
        n_b = 3 * grid.n_nodes
        rows = np.arange(3 * bore * na * nt, 3 * (bore + 1) * na * nt)
        nodes = np.zeros((len(rows), n_b))
        nodes[np.arange(len(rows)), rows] = 1.0
        return cls(
            grid=grid,
            bore=bore,
            nodes=nodes,
            z_centre=float(grid.z[bore].mean()),
            radius=float(grid.radius[bore]),
        )

    def centre(self) -> FloatArray:
        """(2, n): bore-centre displacement (m) = mean nodal (ux, uy)."""
        return np.stack([self.nodes[0::3].mean(axis=0), self.nodes[1::3].mean(axis=0)])

    def radial(self, theta: FloatArray, z: FloatArray) -> FloatArray:
        """(n_points, n): radial displacement (m, outward) at (theta (rad), z (m, from centre)).

        The Cartesian nodal displacements are interpolated bilinearly (as in the FE tie), then
        projected on the point's own radial direction, so a rigid bore translation (x, y) gives
        exactly ``x cos(theta) + y sin(theta)`` and the load map conserves the net force.
        """
        _, na, nt = self.grid.shape
        th = np.asarray(theta, dtype=float)
        W = bilinear_weights(self.grid, self.bore, th, np.asarray(z) + self.z_centre)
        lo = self.bore * na * nt
        W = W[:, lo : lo + na * nt]
        return np.asarray(
            np.cos(th)[:, None] * (W @ self.nodes[0::3])
            + np.sin(th)[:, None] * (W @ self.nodes[1::3])
        )

    def deformation(self, theta: FloatArray, z: FloatArray) -> FloatArray:
        """(n_points, n): radial displacement without the rigid translation of the bore."""
        th = np.asarray(theta, dtype=float)
        cs = np.stack([np.cos(th), np.sin(th)], axis=1)
        return self.radial(th, z) - cs @ self.centre()

    def load(self, theta: FloatArray, z: FloatArray, area: FloatArray | float) -> FloatArray:
        """(n, n_points): generalized force per unit pressure (Pa) acting on ``area`` (m^2)."""
        a = np.broadcast_to(np.asarray(area, dtype=float), np.shape(theta))
        return self.radial(theta, z).T * a[None, :]


def film_cell_grid(
    radius: float, length: float, n_theta: int, n_z: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Cell-centred film grid (flattened, theta fastest): theta, z (from land centre), area."""
    th = (np.arange(n_theta) + 0.5) * 2 * np.pi / n_theta
    z = (np.arange(n_z) + 0.5) * length / n_z - 0.5 * length
    T, Z = np.meshgrid(th, z)
    area = radius * (2 * np.pi / n_theta) * (length / n_z)
    return T.ravel(), Z.ravel(), np.full(T.size, area)


@dataclass(frozen=True)
class ReducedHousing:
    """Housing for the coupled transient, in modal coordinates q (n), SI.

    ``M`` = I, ``K`` = diag(omega^2), ``D`` = diag(2 zeta omega) (dense n x n);
    ``bores``: :class:`BoreInterface` per bearing; ``output_row`` (n,): displacement (m) along
    ``output_direction`` at ``output_xyz``, so the surface normal velocity is ``output_row @ q'``.
    """

    M: FloatArray
    K: FloatArray
    D: FloatArray
    frequencies_Hz: FloatArray
    bores: tuple[BoreInterface, ...]
    output_row: FloatArray
    output_xyz: FloatArray
    output_direction: FloatArray
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def highest_frequency_Hz(self) -> float:
        return float(self.frequencies_Hz.max())


@ONE_BLAS_THREAD
def reduce_interface(
    cb: CraigBamptonModel,
    k_max: int = 4,
    f_cc_max_Hz: float | None = 100e3,
    damping_ratio: float = 0.02,
) -> ReducedHousing:
    """Fourier-shape + characteristic-constraint reduction of ``cb``, then diagonalization.

    ``k_max=None``-like behaviour: pass ``k_max >= n_theta`` to keep every harmonic;
    ``f_cc_max_Hz=None`` keeps every characteristic constraint mode.
    """
    nb = cb.n_b
    nq = cb.M.shape[0] - nb
    W = fourier_shapes(cb.grid, k_max)
    Mff = W.T @ cb.M[:nb, :nb] @ W
    Kff = W.T @ cb.K[:nb, :nb] @ W
    w2, xi = sla.eigh(Kff, Mff)
    f_cc = np.sqrt(np.maximum(w2, 0)) / (2 * np.pi)
    keep = f_cc <= f_cc_max_Hz if f_cc_max_Hz is not None else np.ones(len(w2), bool)
    Wb = W @ xi[:, keep]
    T = sla.block_diag(Wb, np.eye(nq))
    M2 = T.T @ cb.M @ T
    K2 = T.T @ cb.K @ T
    w2, Phi = sla.eigh(0.5 * (K2 + K2.T), 0.5 * (M2 + M2.T))
    w = np.sqrt(np.maximum(w2, 0.0))
    T = T @ Phi
    n = len(w)
    D = np.diag(2 * damping_ratio * w)
    if cb.D is not None:
        D = D + T.T @ cb.D @ T
    nodes = T[:nb]
    nbore, na, nt = cb.grid.shape
    bores = []
    for b in range(nbore):
        rows = slice(3 * b * na * nt, 3 * (b + 1) * na * nt)
        bores.append(
            BoreInterface(
                grid=cb.grid,
                bore=b,
                nodes=nodes[rows],
                z_centre=float(cb.grid.z[b].mean()),
                radius=float(cb.grid.radius[b]),
            )
        )
    info = dict(cb.info)
    info.update(
        n_cb=cb.M.shape[0],
        n_interface_dofs=nb,
        n_fourier=W.shape[1],
        n_cc_kept=int(keep.sum()),
        n_reduced=n,
        k_max=k_max,
        f_cc_max_Hz=f_cc_max_Hz,
        highest_frequency_Hz=float(w.max() / (2 * np.pi)),
        damping_ratio=damping_ratio,
    )
    return ReducedHousing(
        M=np.eye(n),
        K=np.diag(w2.clip(min=0.0)),
        D=D,
        frequencies_Hz=w / (2 * np.pi),
        bores=tuple(bores),
        output_row=(cb.output_rows @ T)[0],
        output_xyz=np.asarray(cb.output_xyz),
        output_direction=np.asarray(cb.output_direction),
        info=info,
    )
