"""Tetrahedral mesh of the parametric housing with gmsh (OpenCASCADE kernel, offline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from worker.engine.housing.geometry import HousingGeometry


@dataclass(frozen=True)
class TetMesh:
    """Linear tetrahedra: points (3, n_points) in m, tets (4, n_tets) point indices."""

    points: NDArray[np.float64]
    tets: NDArray[np.int64]


def mesh_housing(geo: HousingGeometry) -> TetMesh:
    """Mesh the housing: tube + foot fused, bore cut, size field refining towards the bore."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("housing")
        occ = gmsh.model.occ
        R, L = geo.outer_radius, geo.length
        tube = occ.addCylinder(0, 0, 0, 0, 0, L, R)
        z0 = 0.5 * (L - geo.flange_length)
        y_bot = -(R + geo.flange_depth)
        foot = occ.addBox(
            -0.5 * geo.flange_width,
            y_bot,
            z0,
            geo.flange_width,
            geo.flange_depth + 0.6 * R,
            geo.flange_length,
        )
        body, _ = occ.fuse([(3, tube)], [(3, foot)])
        bore = occ.addCylinder(0, 0, -1e-3, 0, 0, L + 2e-3, geo.bore_radius)
        occ.cut(body, [(3, bore)])
        occ.synchronize()
        rb = geo.bore_radius
        bore_surfs = []
        for dim, tag in gmsh.model.getEntities(2):
            x0, y0, _, x1, y1, _ = gmsh.model.getBoundingBox(dim, tag)
            if max(abs(x0), abs(x1), abs(y0), abs(y1)) < rb * 1.01:
                bore_surfs.append(tag)
        f = gmsh.model.mesh.field
        fd = f.add("Distance")
        f.setNumbers(fd, "SurfacesList", bore_surfs)
        f.setNumber(fd, "Sampling", 200)
        ft = f.add("Threshold")
        f.setNumber(ft, "InField", fd)
        f.setNumber(ft, "SizeMin", geo.h_bore)
        f.setNumber(ft, "SizeMax", geo.h_max)
        f.setNumber(ft, "DistMin", 0.5 * geo.h_bore)
        f.setNumber(ft, "DistMax", max(3.0 * geo.h_bore, 0.5 * (R - rb)))
        f.setAsBackgroundMesh(ft)
        for opt in ("MeshSizeExtendFromBoundary", "MeshSizeFromPoints", "MeshSizeFromCurvature"):
            gmsh.option.setNumber(f"Mesh.{opt}", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", geo.h_max)
        gmsh.model.mesh.generate(3)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        etags, enodes = gmsh.model.mesh.getElementsByType(4)
    finally:
        gmsh.finalize()
    pts = coords.reshape(-1, 3)
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    tets = index[enodes.astype(np.int64)].reshape(-1, 4)
    used = np.unique(tets)
    remap = np.full(len(pts), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return TetMesh(points=pts[used].T.copy(), tets=remap[tets].T.copy())
