"""Build-or-load the Craig-Bampton housing, cached on disk by a hash of all its inputs; the
cache is kept within ``$RINGWHIRL_HOUSING_CACHE_MB`` by dropping the least recently used."""

from __future__ import annotations

import contextlib
import json
import os
import time
from pathlib import Path

import numpy as np

from worker.engine.housing.craig_bampton import CraigBamptonModel, craig_bampton
from worker.engine.housing.fem import build_fe
from worker.engine.housing.geometry import HousingGeometry
from worker.engine.housing.interface import ReducedHousing, reduce_interface
from worker.engine.housing.io import load_npz, save_npz
from worker.engine.housing.sparse_spd import SOLVER

CODE_VERSION = "4"  # bump when meshing/assembly/reduction changes the result (2: fixed ARPACK
# start vector, so two builds give the same file; 3: the sidecar with the build's sizes, which
# a version-2 cache hit could not report; 4: the file names the sparse solver, whose last bits
# differ: CHOLMOD or SuperLU, ``sparse_spd.SOLVER``)


DEFAULT_BUDGET_MB = 4000.0  # ~110 housings of the default size (36 MB each)
STALE_TMP_S = 3600.0  # a build's temporary file this old is a crashed build's: pruned


def cache_dir() -> Path:
    """``$RINGWHIRL_CACHE_DIR`` or ``var/cache/housing`` under the current directory."""
    env = os.environ.get("RINGWHIRL_CACHE_DIR")
    return Path(env) if env else Path.cwd() / "var" / "cache" / "housing"


def cache_budget_bytes() -> float:
    """``$RINGWHIRL_HOUSING_CACHE_MB`` (default 4000 MB): the size the housing cache is pruned
    to after each build; 0 or less keeps every housing."""
    env = os.environ.get("RINGWHIRL_HOUSING_CACHE_MB", "")
    try:
        mb = float(env) if env.strip() else DEFAULT_BUDGET_MB
    except ValueError as e:
        raise ValueError(f"RINGWHIRL_HOUSING_CACHE_MB = {env!r}: must be a number of MB") from e
    return mb * 1e6


def prune(directory: Path, keep: Path, budget_bytes: float) -> list[Path]:
    """Delete the least recently used housings (``.npz`` and sidecar, by modification time,
    which a cache hit renews) until the folder's housings fit ``budget_bytes``; never
    ``keep`` nor a build being written (temporary files older than STALE_TMP_S are a crashed
    build's and go). Returns the deleted ``.npz`` files. A process that was about to read a deleted
    file builds the housing again (``cb_cached``)."""
    if budget_bytes <= 0:
        return []
    files = []
    for f in directory.glob("housing_*.npz"):
        if ".tmp" in f.name:  # another process's build being written, or a crashed one's
            with contextlib.suppress(FileNotFoundError):
                if time.time() - f.stat().st_mtime > STALE_TMP_S:
                    f.unlink()
            continue
        try:
            st = f.stat()
        except FileNotFoundError:  # pruned by another process meanwhile
            continue
        side = f.with_suffix(".json")
        size = st.st_size + (side.stat().st_size if side.exists() else 0)
        files.append((st.st_mtime, f, size))
    total = sum(size for _, _, size in files)
    deleted = []
    for _, f, size in sorted(files, key=lambda t: t[0]):
        if total <= budget_bytes:
            break
        if f == keep:
            continue
        for part in (f, f.with_suffix(".json")):
            part.unlink(missing_ok=True)
        total -= size
        deleted.append(f)
    return deleted


def cb_cached(
    geo: HousingGeometry, n_modes: int = 30, directory: Path | None = None
) -> tuple[CraigBamptonModel, dict]:
    """Craig-Bampton housing for ``geo``; ``info`` tells whether it came from the cache and the
    build timings (s)."""
    d = directory if directory is not None else cache_dir()
    path = d / f"housing_{geo.key()}_m{n_modes}_v{CODE_VERSION}_{SOLVER}.npz"
    meta = path.with_suffix(".json")  # the build's sizes and fixed-interface frequencies
    t0 = time.perf_counter()
    hit = None
    if path.exists():
        with contextlib.suppress(FileNotFoundError):  # pruned by another process just now
            hit = load_npz(path)
    if hit is not None:
        with contextlib.suppress(FileNotFoundError):
            now = time.time_ns()  # recently used: the last to be pruned (an explicit time:
            os.utime(path, ns=(now, now))  # the file system's "now" is a coarse clock tick)
        _read_meta(meta, hit)
        return hit, {"cached": True, "path": str(path), **_sizes(hit),
                     "t_total_s": time.perf_counter() - t0}
    budget = cache_budget_bytes()  # (a bad setting fails before the build, not after it)
    fe = build_fe(geo)
    t1 = time.perf_counter()
    cb = craig_bampton(fe, n_modes)
    t2 = time.perf_counter()
    _write_atomic(meta, json.dumps({"cb_info": cb.info,
                                    "fixed_interface_Hz": cb.fixed_interface_Hz.tolist()}))
    tmp = path.with_suffix(f".tmp{os.getpid()}.npz")
    save_npz(cb, tmp, compressed=False)  # read by every run and fanned-out point
    os.replace(tmp, path)  # atomic: concurrent workers never read half a file
    pruned = prune(d, path, budget)
    # run on what later runs load (the file's grid is recomputed from the node coordinates,
    # which differs from the built one in the last bits)
    built, cb = cb, load_npz(path)
    cb.fixed_interface_Hz, cb.info = built.fixed_interface_Hz, built.info
    info = {
        "cached": False,
        "path": str(path),
        "t_mesh_assemble_s": t1 - t0,
        "t_reduce_s": t2 - t1,
        "t_total_s": time.perf_counter() - t0,
        "pruned": [p.name for p in pruned],
        **_sizes(cb),
    }
    return cb, info


def _sizes(cb: CraigBamptonModel) -> dict:
    """The FE model's and the reduction's sizes (None where a cache file predates them)."""
    return {"n_fe_dofs": cb.info.get("n_fe_dofs"),
            "n_constrained_dofs": cb.info.get("n_constrained_dofs"), "n_cb": cb.M.shape[0]}


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _read_meta(meta: Path, cb: CraigBamptonModel) -> None:
    """Set a cached housing's build info and fixed-interface frequencies from its sidecar
    (the .npz format does not carry them); left empty without a readable sidecar."""
    try:
        d = json.loads(meta.read_text())
    except (OSError, ValueError):
        return
    cb.fixed_interface_Hz = np.asarray(d.get("fixed_interface_Hz", []), dtype=float)
    cb.info = d.get("cb_info") or {}


def housing(
    geo: HousingGeometry | None = None,
    n_modes: int = 30,
    k_max: int = 4,
    f_cc_max_Hz: float | None = 100e3,
    damping_ratio: float = 0.02,
    directory: Path | None = None,
) -> ReducedHousing:
    """The built-in housing, reduced twice, ready for the transient (cached Craig-Bampton)."""
    geo = geo or HousingGeometry()
    cb, info = cb_cached(geo, n_modes, directory)
    red = reduce_interface(cb, k_max=k_max, f_cc_max_Hz=f_cc_max_Hz, damping_ratio=damping_ratio)
    red.info.update(info)
    red.info["geometry_key"] = geo.key()
    return red
