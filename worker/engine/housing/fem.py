"""Finite-element housing model (scikit-fem): stiffness, mass, clamp and bore-interface MPC.

DOFs after constraints: ``q = [u_o; u_m]`` -- ``u_o`` the free FE DOFs, ``u_m`` the interface
nodes' Cartesian displacements (node-major, x/y/z). The FE DOFs on each bearing land of the bore
are slaves, interpolated bilinearly in (theta, z) from the interface nodes (an RBE3-like
interpolation constraint: the same interpolation maps film pressures to interface loads). The
flange bottom face is clamped (rigid multipoint constraint to the fixed engine = zero DOFs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from worker.engine.housing.geometry import HousingGeometry
from worker.engine.housing.mesh import TetMesh, mesh_housing

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class InterfaceGrid:
    """Interface nodes of all bores: shape (n_bores, n_axial, n_theta), theta fastest.

    ``theta`` (n_theta,) rad from +x towards +y; ``z`` (n_bores, n_axial) absolute housing z (m);
    ``radius`` (n_bores,) bore radius (m). Node n has Cartesian DOFs 3n, 3n+1, 3n+2.
    """

    theta: FloatArray
    z: FloatArray
    radius: FloatArray

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.z.shape[0], self.z.shape[1], self.theta.shape[0])

    @property
    def n_nodes(self) -> int:
        b, a, t = self.shape
        return b * a * t

    def xyz(self) -> FloatArray:
        """(n_nodes, 3) node coordinates (m)."""
        b, a, t = self.shape
        out = np.empty((b, a, t, 3))
        for i in range(b):
            out[i, :, :, 0] = self.radius[i] * np.cos(self.theta)[None, :]
            out[i, :, :, 1] = self.radius[i] * np.sin(self.theta)[None, :]
            out[i, :, :, 2] = self.z[i][:, None]
        return out.reshape(-1, 3)

    def normals(self) -> FloatArray:
        """(n_nodes, 3) unit radial directions, pointing from the bore axis into the housing."""
        b, a, t = self.shape
        n = np.zeros((b, a, t, 3))
        n[..., 0] = np.cos(self.theta)
        n[..., 1] = np.sin(self.theta)
        return n.reshape(-1, 3)


def interface_grid(geo: HousingGeometry) -> InterfaceGrid:
    theta = 2 * np.pi * np.arange(geo.n_theta) / geo.n_theta
    half = 0.5 * geo.land_length
    z = np.array([zc + np.linspace(-half, half, geo.n_axial) for zc in geo.bearing_z])
    return InterfaceGrid(theta=theta, z=z, radius=np.full(len(geo.bearing_z), geo.bore_radius))


def bilinear_weights(
    grid: InterfaceGrid, bore: int, theta: FloatArray, z: FloatArray
) -> sp.csr_matrix:
    """Sparse (n_points, n_nodes) weights interpolating nodal values of ``bore`` at points
    (theta, z): periodic linear in theta, linear in z (clamped to the land)."""
    nb, na, nt = grid.shape
    th = np.mod(np.asarray(theta, dtype=float), 2 * np.pi)
    s = th / (2 * np.pi) * nt
    j0 = np.floor(s).astype(int) % nt
    ft = s - np.floor(s)
    j1 = (j0 + 1) % nt
    zl = grid.z[bore]
    if na > 1:
        u = np.clip((np.asarray(z, dtype=float) - zl[0]) / (zl[1] - zl[0]), 0.0, na - 1.0)
        k0 = np.minimum(np.floor(u).astype(int), na - 2)
        fz = u - k0
    else:
        k0 = np.zeros(len(th), dtype=int)
        fz = np.zeros(len(th))
    base = bore * na * nt
    rows = np.repeat(np.arange(len(th)), 4)
    cols, vals = [], []
    for dk, wz in ((0, 1 - fz), (1, fz)):
        kk = np.minimum(k0 + dk, na - 1)
        for jj, wt in ((j0, 1 - ft), (j1, ft)):
            cols.append(base + kk * nt + jj)
            vals.append(wz * wt)
    c = np.stack(cols, axis=1).ravel()
    v = np.stack(vals, axis=1).ravel()
    return sp.csr_matrix((v, (rows, c)), shape=(len(th), grid.n_nodes))


@dataclass
class HousingFE:
    """Constrained FE housing: ``K, M`` sparse on ``q = [u_o; u_m]``; ``n_m`` interface DOFs.

    ``output_row`` (sparse 1 x n) gives the displacement along the output direction at the
    mesh node nearest to the requested output point (``output_xyz``).
    """

    K: sp.csr_matrix
    M: sp.csr_matrix
    n_m: int
    grid: InterfaceGrid
    output_row: sp.csr_matrix
    output_xyz: FloatArray
    output_direction: FloatArray
    n_fe_dofs: int
    n_slaves: int

    @property
    def n(self) -> int:
        return self.K.shape[0]


def _assemble(mesh: TetMesh, geo: HousingGeometry):
    import skfem
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    m = skfem.MeshTet(mesh.points, mesh.tets)
    el = skfem.ElementTetP2() if geo.order == 2 else skfem.ElementTetP1()
    basis = skfem.Basis(m, skfem.ElementVector(el), intorder=2 * geo.order)
    lam, mu = lame_parameters(geo.E, geo.poisson)
    K = skfem.asm(linear_elasticity(lam, mu), basis)
    rho = geo.density

    @skfem.BilinearForm
    def mass(u, v, w):
        return rho * dot(u, v)

    M = skfem.asm(mass, basis)
    locs = basis.doflocs  # (3, N)
    comp = np.empty(basis.N, dtype=int)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        if basis.edge_dofs.size:
            comp[basis.edge_dofs[c]] = c
    # DOFs on the bore surface: all DOFs of boundary facets whose vertices lie on the bore
    # (P2 edge midpoints of the faceted bore sit slightly inside the true cylinder)
    bf = m.boundary_facets()
    fv = m.p[:, m.facets[:, bf]]  # (3, 3 vertices, n)
    rv = np.hypot(fv[0], fv[1])
    on = np.all(np.abs(rv - geo.bore_radius) < 1e-6 + 1e-4 * geo.bore_radius, axis=0)
    bore_dofs = np.unique(basis.get_dofs(facets=bf[on]).flatten())
    return K.tocsr(), M.tocsr(), locs, comp, bore_dofs


def build_fe(geo: HousingGeometry, mesh: TetMesh | None = None) -> HousingFE:
    """Mesh (unless given), assemble, clamp the flange face and tie the lands to the interface."""
    mesh = mesh if mesh is not None else mesh_housing(geo)
    K, M, locs, comp, bore_dofs = _assemble(mesh, geo)
    N = K.shape[0]
    grid = interface_grid(geo)
    x, y, z = locs
    tol = 1e-3 * geo.bore_radius
    y_bot = -(geo.outer_radius + geo.flange_depth)
    clamped = np.abs(y - y_bot) < 1e-6 * geo.outer_radius
    on_bore = np.zeros(N, dtype=bool)
    on_bore[bore_dofs] = True
    slave_bore = np.full(N, -1)
    half = 0.5 * geo.land_length
    for b, zc in enumerate(geo.bearing_z):
        slave_bore[on_bore & (np.abs(z - zc) <= half + tol)] = b
    slave = slave_bore >= 0
    free = ~slave & ~clamped
    n_o = int(free.sum())
    n_m = 3 * grid.n_nodes
    # T: u_full = T q, q = [u_o; u_m]
    rows = [np.flatnonzero(free)]
    cols = [np.arange(n_o)]
    vals = [np.ones(n_o)]
    for b in range(grid.shape[0]):
        idx = np.flatnonzero(slave_bore == b)
        th = np.arctan2(y[idx], x[idx])
        W = bilinear_weights(grid, b, th, z[idx]).tocoo()
        rows.append(idx[W.row])
        cols.append(n_o + 3 * W.col + comp[idx[W.row]])
        vals.append(W.data)
    T = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N, n_o + n_m)
    )
    Kc = (T.T @ K @ T).tocsr()
    Mc = (T.T @ M @ T).tocsr()
    # every interface node must be seen by enough slave DOFs, otherwise Kc is singular
    tied = np.asarray(abs(T[:, n_o:]).sum(axis=0)).ravel()
    per_bore = np.bincount(slave_bore[slave], minlength=grid.shape[0])
    if np.any(tied == 0) or np.any(per_bore < n_m / grid.shape[0]):
        raise ValueError(
            "bore mesh is coarser than the interface grid: reduce h_bore or n_theta/n_axial"
        )
    # output: nearest free FE node (vertex) on the mesh, displacement along the direction
    p = np.asarray(geo.output_point)
    d = np.asarray(geo.output_direction, dtype=float)
    d = d / np.linalg.norm(d)
    cand = np.flatnonzero(free & (comp == 0))
    k = cand[np.argmin(np.linalg.norm(locs[:, cand].T - p, axis=1))]
    same = np.flatnonzero(np.all(np.isclose(locs.T, locs[:, k]), axis=1) & free)
    out = np.zeros(N)
    for dof_ in same:
        out[dof_] = d[comp[dof_]]
    row = sp.csr_matrix(out[None, :] @ T)
    return HousingFE(
        K=Kc,
        M=Mc,
        n_m=n_m,
        grid=grid,
        output_row=row,
        output_xyz=locs[:, k].copy(),
        output_direction=d,
        n_fe_dofs=N,
        n_slaves=int(slave.sum()),
    )
