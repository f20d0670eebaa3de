"""Exchange format of a reduced housing (Craig-Bampton form) -- ``.npz`` or MatrixMarket.

``.npz`` keys (``docs/structure.md`` has the full description):

- ``format`` = ``"ringwhirl-housing-cb/1"``; ``units`` = ``"SI"`` (m, kg, s, N) or
  ``"mm-t-s"`` (mm, tonne, s, N: the Nastran/Abaqus habit; K in N/mm, M in t);
- ``M``, ``K`` and optional ``D`` (n, n): the first ``3 n_nodes`` coordinates are the interface
  nodes' Cartesian displacements (x, y, z per node), the rest generalized (modal) coordinates;
- ``interface_shape`` (3,) int = (n_bores, n_axial, n_theta); nodes ordered bore, axial layer,
  theta (fastest, increasing from +x towards +y); the bore axis is the z axis (x = y = 0);
- ``interface_xyz``, ``interface_normals`` (n_nodes, 3): positions and unit radial normals
  pointing from the bore axis into the housing;
- ``output_rows`` (n_out, n): displacement along ``output_direction`` (n_out, 3) at
  ``output_xyz`` (n_out, 3); velocity is the same row times the coordinate velocities.

MatrixMarket: a directory with ``M.mtx``, ``K.mtx`` (optional ``D.mtx``) and ``housing.json``
holding the other keys as lists.
"""

from __future__ import annotations

import io
import json
import zipfile
import zlib
from pathlib import Path

import numpy as np
import scipy.io
from numpy.typing import NDArray

from worker.engine.housing.craig_bampton import CraigBamptonModel
from worker.engine.housing.fem import InterfaceGrid

FORMAT = "ringwhirl-housing-cb/1"
_LENGTH = {"SI": 1.0, "mm-t-s": 1e-3}  # metres per file length unit
# both unit systems use N for force; energies in the file are in (force x length) units


class HousingFormatError(ValueError):
    """An imported reduced housing does not follow the documented format."""


def _scaling(units: str, n_b: int, n: int) -> tuple[NDArray[np.float64], float]:
    """Coordinate scale s (q_file = s q_SI) and energy factor (E_SI = e E_file)."""
    if units not in _LENGTH:
        raise HousingFormatError(f"units = {units!r}: must be one of {sorted(_LENGTH)}")
    L = _LENGTH[units]
    s = np.ones(n)
    s[:n_b] = 1.0 / L
    return s, L  # N*mm = 1e-3 J


def _fields(cb: CraigBamptonModel, units: str) -> dict:
    n = cb.M.shape[0]
    s, e = _scaling(units, cb.n_b, n)
    # q_file = s q_SI and E_SI = e E_file  ->  A_file = (A_SI / e) / (s s^T)
    out = {
        "format": FORMAT,
        "units": units,
        "M": cb.M / e / np.outer(s, s),
        "K": cb.K / e / np.outer(s, s),
        "interface_shape": np.array(cb.grid.shape),
        "interface_xyz": cb.grid.xyz() / _LENGTH[units],
        "interface_normals": cb.grid.normals(),
        "output_rows": cb.output_rows / s[None, :] / _LENGTH[units],
        "output_xyz": np.atleast_2d(cb.output_xyz) / _LENGTH[units],
        "output_direction": np.atleast_2d(cb.output_direction),
    }
    if cb.D is not None:
        out["D"] = cb.D / e / np.outer(s, s)
    return out


def _from_fields(d: dict) -> CraigBamptonModel:
    for key in ("M", "K", "interface_shape", "interface_xyz", "output_rows"):
        if key not in d:
            raise HousingFormatError(f"{key}: missing")
    units = str(d.get("units", "SI"))
    if units not in _LENGTH:
        raise HousingFormatError(f"units = {units!r}: must be one of {sorted(_LENGTH)}")
    L = _LENGTH[units]
    M, K = np.asarray(d["M"], float), np.asarray(d["K"], float)
    n = M.shape[0]
    if M.shape != (n, n) or K.shape != (n, n):
        raise HousingFormatError(f"M, K shapes {M.shape}, {K.shape}: must be equal and square")
    nb_, na, nt = (int(v) for v in np.asarray(d["interface_shape"]).ravel())
    xyz = np.asarray(d["interface_xyz"], float)
    n_nodes = nb_ * na * nt
    if xyz.shape != (n_nodes, 3) or 3 * n_nodes > n:
        raise HousingFormatError(
            f"interface_xyz shape {xyz.shape}: must be ({n_nodes}, 3) and 3 n_nodes <= {n}"
        )
    s, e = _scaling(units, 3 * n_nodes, n)
    xyz = xyz * L
    g = xyz.reshape(nb_, na, nt, 3)
    theta = np.mod(np.arctan2(g[0, 0, :, 1], g[0, 0, :, 0]), 2 * np.pi)
    radius = np.hypot(g[..., 0], g[..., 1]).mean(axis=(1, 2))
    z = g[..., 2].mean(axis=2)
    grid = InterfaceGrid(theta=theta, z=z, radius=radius)
    if not np.allclose(grid.xyz(), xyz, atol=1e-6 * radius.max()):
        raise HousingFormatError("interface_xyz: nodes must lie on the documented (theta, z) grid")
    rows = np.atleast_2d(np.asarray(d["output_rows"], float))
    D = np.asarray(d["D"], float) * e * np.outer(s, s) if d.get("D") is not None else None
    return CraigBamptonModel(
        M=M * e * np.outer(s, s),
        K=K * e * np.outer(s, s),
        D=D,
        grid=grid,
        output_rows=rows * s[None, :] * L,
        output_xyz=np.atleast_2d(np.asarray(d.get("output_xyz", np.zeros((1, 3))), float))[0] * L,
        output_direction=np.atleast_2d(np.asarray(d.get("output_direction", [[0, 1, 0]])))[
            0
        ].astype(float),
        info={"source": "import", "units": units},
    )


def save_npz(cb: CraigBamptonModel, path: str | Path, units: str = "SI",
             compressed: bool = True) -> Path:
    """Write ``cb`` in the documented ``.npz`` format (``units`` 'SI' or 'mm-t-s');
    ``compressed`` False stores the arrays as they are (``numpy.savez``: float matrices hardly
    compress, and reading the standard housing's 1470² M and K then takes ~0.04 s instead of
    ~0.29 s; ``load_npz`` reads both)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    (np.savez_compressed if compressed else np.savez)(path, **_fields(cb, units))
    return path


def load_npz(path: str | Path) -> CraigBamptonModel:
    """Read a reduced housing written by :func:`save_npz` or by another tool (SI inside)."""
    with np.load(Path(path), allow_pickle=False) as z:
        d = {k: z[k] for k in z.files}
    return _from_npz_fields(d)


def load_npz_bytes(data: bytes, max_unpacked_bytes: int) -> CraigBamptonModel:
    """:func:`load_npz` of a file's bytes (an upload), refusing before anything is unpacked a
    file that is not an ``.npz``, holds other than numeric arrays, or whose arrays (as their
    headers state them) would take more than ``max_unpacked_bytes``; then checked for the
    engine (:func:`check_for_engine`). Every refusal is a :class:`HousingFormatError`."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            unpacked = sum(_array_bytes(archive, info) for info in archive.infolist())
            if unpacked > max_unpacked_bytes:
                raise HousingFormatError(f"its arrays take {unpacked / 1e6:.0f} MB: at most "
                                         f"{max_unpacked_bytes / 1e6:.0f} MB")
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
        cb = _from_npz_fields(d)
    except HousingFormatError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError) as e:
        raise HousingFormatError(f"not a readable .npz (zip) file: {e}") from e
    except (ValueError, TypeError, IndexError, KeyError, OverflowError, MemoryError,
            OSError) as e:  # (what numpy and the field reading raise on odd content)
        raise HousingFormatError(f"cannot be read as the documented arrays: "
                                 f"{type(e).__name__}: {e}") from e
    check_for_engine(cb)
    return cb


def _array_bytes(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> int:
    """The size of the ``.npy`` member's array from its header (nothing else is read)."""
    if not info.filename.endswith(".npy"):
        raise HousingFormatError(f"{info.filename}: an .npz holds only .npy arrays")
    with archive.open(info) as f:
        version = np.lib.format.read_magic(f)
        read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                else np.lib.format.read_array_header_2_0)
        shape, _fortran, dtype = read(f)
    if dtype.hasobject:
        raise HousingFormatError(f"{info.filename}: object arrays are not accepted")
    return int(np.prod(shape, dtype=object)) * dtype.itemsize


def check_for_engine(cb: CraigBamptonModel) -> None:
    """What the run-up needs of a reduced housing, beyond the format: finite M, K (D), both
    symmetric and positive definite (a housing clamped at its mount; Cholesky), two bores (the
    engine's two bearings) and at least one output row."""
    n_bores = cb.grid.shape[0]
    if n_bores != 2:
        raise HousingFormatError(f"interface_shape: {n_bores} bores; the run-up needs 2 "
                                 "(one per floating ring bearing)")
    if cb.output_rows.shape[0] < 1:
        raise HousingFormatError("output_rows: at least one output row is needed")
    for name, a in (("M", cb.M), ("K", cb.K), ("D", cb.D)):
        if a is None:
            continue
        if not np.all(np.isfinite(a)):
            raise HousingFormatError(f"{name}: holds NaN or infinite entries")
        if not np.allclose(a, a.T, rtol=1e-8, atol=1e-12 * np.abs(a).max()):
            raise HousingFormatError(f"{name}: must be symmetric")
        if name != "D":
            try:
                np.linalg.cholesky(a)
            except np.linalg.LinAlgError as e:
                raise HousingFormatError(f"{name}: must be positive definite (a housing "
                                         "clamped at its mount)") from e
    if not np.all(np.isfinite(cb.output_rows)):
        raise HousingFormatError("output_rows: holds NaN or infinite entries")


def _from_npz_fields(d: dict) -> CraigBamptonModel:
    d["units"] = str(d.get("units", "SI"))
    if "format" in d and str(d["format"]) != FORMAT:
        raise HousingFormatError(f"format = {d['format']}: expected {FORMAT}")
    return _from_fields(d)


def save_mtx(cb: CraigBamptonModel, folder: str | Path, units: str = "SI") -> Path:
    """Write ``M.mtx``, ``K.mtx`` (``D.mtx``) and ``housing.json`` into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    f = _fields(cb, units)
    for key in ("M", "K", "D"):
        if key in f:
            scipy.io.mmwrite(folder / f"{key}.mtx", f.pop(key), precision=17)
    meta = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in f.items()}
    (folder / "housing.json").write_text(json.dumps(meta))
    return folder


def load_mtx(folder: str | Path) -> CraigBamptonModel:
    """Read the MatrixMarket variant written by :func:`save_mtx`."""
    folder = Path(folder)
    d: dict = json.loads((folder / "housing.json").read_text())
    for key in ("M", "K", "D"):
        p = folder / f"{key}.mtx"
        if p.exists():
            a = scipy.io.mmread(p)
            d[key] = a.toarray() if hasattr(a, "toarray") else np.asarray(a)
    return _from_fields(d)
