"""Build-or-load the Craig-Bampton housing, cached on disk by a hash of all its inputs; the
cache is kept within ``$RINGWHIRL_HOUSING_CACHE_MB`` by dropping the least recently used."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import time
import uuid
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from worker.engine.housing.craig_bampton import CraigBamptonModel, craig_bampton
from worker.engine.housing.fem import build_fe
from worker.engine.housing.geometry import HousingGeometry
from worker.engine.housing.interface import ReducedHousing, reduce_interface
from worker.engine.housing.io import load_npz, save_npz
from worker.engine.housing.sparse_spd import SOLVER

try:
    import fcntl
except ImportError:  # Windows: no build lock, each process builds (as before)
    fcntl = None  # type: ignore[assignment]

CODE_VERSION = "4"  # bump when meshing/assembly/reduction changes the result (2: fixed ARPACK
# start vector, so two builds give the same file; 3: the sidecar with the build's sizes, which
# a version-2 cache hit could not report; 4: the file names the sparse solver, whose last bits
# differ: CHOLMOD or SuperLU, ``sparse_spd.SOLVER``)


DEFAULT_BUDGET_MB = 4000.0  # ~110 housings of the default size (36 MB each)
STALE_TMP_S = 3600.0  # a build's temporary file this old is a crashed build's: pruned
LOCK_WAIT_S = 1800.0  # a process waits this long for another's build of a housing, then builds
LOCK_POLL_S = 0.1  # how often a waiting process tries the build lock


def cache_dir() -> Path:
    """``$RINGWHIRL_CACHE_DIR`` or ``var/cache/housing`` under the current directory."""
    env = os.environ.get("RINGWHIRL_CACHE_DIR")
    return Path(env) if env else Path.cwd() / "var" / "cache" / "housing"


def budget_from_env(name: str) -> float:
    """The size budget in environment variable ``name`` (MB; default DEFAULT_BUDGET_MB)."""
    env = os.environ.get(name, "")
    try:
        mb = float(env) if env.strip() else DEFAULT_BUDGET_MB
    except ValueError as e:
        raise ValueError(f"{name} = {env!r}: must be a number of MB") from e
    return mb * 1e6


def cache_budget_bytes() -> float:
    """``$RINGWHIRL_HOUSING_CACHE_MB`` (default 4000 MB): the size the housing cache is pruned
    to after each build; 0 or less keeps every housing."""
    return budget_from_env("RINGWHIRL_HOUSING_CACHE_MB")


def _drop_if_older(f: Path, age_s: float) -> None:
    """Delete f if it was last modified more than age_s ago (by this machine's clock)."""
    with contextlib.suppress(FileNotFoundError):
        if time.time() - f.stat().st_mtime > age_s:
            f.unlink()


def _drop_unheld_lock(f: Path, age_s: float) -> None:
    """Delete the lock file ``f`` if it is older than age_s and nobody holds its lock (a
    killed build's): taken without waiting first, so that a lock held by a build, however
    long it runs, is never deleted under it."""
    if fcntl is None:
        return
    try:
        if time.time() - f.stat().st_mtime <= age_s:
            return
        fd = os.open(f, os.O_RDWR)
    except OSError:
        return
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        if _is_file_at(fd, f):
            f.unlink()
    except OSError:  # held by a build, or gone
        pass
    finally:
        os.close(fd)


def _is_file_at(fd: int, path: Path) -> bool:
    """Whether the open file ``fd`` is the one at ``path`` now (not deleted or replaced)."""
    try:
        held, there = os.fstat(fd), os.stat(path)
    except FileNotFoundError:
        return False
    return (held.st_ino, held.st_dev) == (there.st_ino, there.st_dev)


def prune(directory: Path, keep: Path, budget_bytes: float) -> list[Path]:
    """Delete the least recently used housings (``.npz`` and sidecar, by modification time,
    which a cache hit renews) until the folder's housings fit ``budget_bytes``; never
    ``keep`` nor a build being written (temporary files, and sidecars without their housing,
    older than STALE_TMP_S are a crashed build's and go). Returns the deleted ``.npz`` files.
    A process that was about to read a deleted file builds the housing again (``cb_cached``);
    a build reads its own file before publishing it."""
    if budget_bytes <= 0:
        return []
    files = []
    for f in directory.glob("housing_*"):
        if f.suffix == ".lock":  # a build's lock: deleted only when nobody holds it
            if f != keep.with_suffix(".lock"):  # (this process's own lock: never)
                _drop_unheld_lock(f, STALE_TMP_S)
            continue
        if ".tmp" in f.name or (f.suffix == ".json" and not f.with_suffix(".npz").exists()):
            # a file being written or its sidecar written first; stale: a crashed build's
            _drop_if_older(f, STALE_TMP_S)
            continue
        if f.suffix != ".npz":
            continue
        try:
            st = f.stat()
        except FileNotFoundError:  # pruned by another process meanwhile
            continue
        size = st.st_size
        with contextlib.suppress(FileNotFoundError):
            size += f.with_suffix(".json").stat().st_size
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


def cache_path(geo: HousingGeometry, n_modes: int = 30, directory: Path | None = None) -> Path:
    """The cache file of ``geo``'s Craig-Bampton housing (sidecar: the same name, ``.json``)."""
    d = directory if directory is not None else cache_dir()
    return d / f"housing_{geo.key()}_m{n_modes}_v{CODE_VERSION}_{SOLVER}.npz"


def publish_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers never see a partial file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(tmp_tag() + path.suffix)
    tmp.write_bytes(data)
    os.replace(tmp, path)


def cb_cached(
    geo: HousingGeometry, n_modes: int = 30, directory: Path | None = None
) -> tuple[CraigBamptonModel, dict]:
    """Craig-Bampton housing for ``geo``; ``info`` tells whether it came from the cache and the
    build timings (s)."""
    path = cache_path(geo, n_modes, directory)
    t0 = time.perf_counter()
    hit = read_cached(path)
    waited = 0.0
    if hit is None:
        budget = cache_budget_bytes()  # (a bad setting fails before the build, not after it)
        with build_lock(path) as waited:
            hit = read_cached(path)  # built by the process that held the lock
            if hit is None:
                return _build(geo, n_modes, path, budget, t0)
    _mark_used(path)
    _read_meta(path.with_suffix(".json"), hit)
    return hit, {"cached": True, "path": str(path), **_sizes(hit),
                 "waited_for_build_s": waited, "t_total_s": time.perf_counter() - t0}


@contextlib.contextmanager
def build_lock(path: Path) -> Iterator[float]:
    """Hold an exclusive lock on ``path``'s ``.lock`` file (POSIX record lock) while its
    housing is built, so that the processes of a machine, and of machines sharing the cache
    folder on a file system with POSIX locks, wait for one build (~45 s, 1.3 GB for the
    standard housing) instead of each building it. Yields the seconds waited for the lock.
    Where the file cannot be locked the caller builds anyway, as without the lock. The lock
    file is deleted by its holder when done (a waiter then re-checks the cache)."""
    t0 = time.perf_counter()
    lock = path.with_suffix(".lock")
    fd = _acquire(lock)
    try:
        yield time.perf_counter() - t0
    finally:
        if fd is not None:
            with contextlib.suppress(OSError):
                if _is_file_at(fd, lock):  # (only its own lock file)
                    lock.unlink()
            os.close(fd)  # (releases the lock)


def _acquire(lock: Path) -> int | None:
    """A descriptor holding the exclusive lock of the file now at ``lock``; None where files
    cannot be locked, or after LOCK_WAIT_S of waiting (a hung build: then the caller builds
    too). A lock got on a file its holder deleted meanwhile (done, or failed) is not the
    lock: the new file's is taken instead, so two processes never both hold it."""
    if fcntl is None:
        return None
    deadline = time.monotonic() + LOCK_WAIT_S
    while True:
        try:
            lock.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError:
            return None
        try:
            got = _wait_for_lock(fd, deadline)
            if got and _is_file_at(fd, lock):
                return fd
        except OSError:  # no locks on this file system
            os.close(fd)
            return None
        except BaseException:  # (e.g. Celery's soft time limit while waiting)
            os.close(fd)
            raise
        os.close(fd)  # (deleted by its holder meanwhile: lock the next one)
        if not got:  # waited LOCK_WAIT_S for a hung build
            return None


def _wait_for_lock(fd: int, deadline: float) -> bool:
    """Take the exclusive lock of ``fd``, polling (so that a wait ends at ``deadline``);
    False at the deadline. Other errors (no locks here) raise OSError."""
    while True:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except OSError as e:
            if e.errno not in (errno.EACCES, errno.EAGAIN):
                raise
        if time.monotonic() >= deadline:
            return False
        time.sleep(LOCK_POLL_S)


def _build(geo: HousingGeometry, n_modes: int, path: Path, budget: float, t0: float
           ) -> tuple[CraigBamptonModel, dict]:
    """Build, cache and reload the Craig-Bampton housing (``cb_cached`` without a hit)."""
    meta = path.with_suffix(".json")  # the build's sizes and fixed-interface frequencies
    t_start = time.perf_counter()  # (t0: when the caller asked, before any wait for the lock)
    fe = build_fe(geo)
    t1 = time.perf_counter()
    cb = craig_bampton(fe, n_modes)
    t2 = time.perf_counter()
    publish_atomic(meta, json.dumps({"cb_info": cb.info,
                                     "fixed_interface_Hz": cb.fixed_interface_Hz.tolist()}
                                    ).encode())
    tmp = path.with_suffix(f"{tmp_tag()}.npz")
    save_npz(cb, tmp, compressed=False)  # read by every run and fanned-out point
    # run on what later runs load (the file's grid is recomputed from the node coordinates,
    # which differs from the built one in the last bits), read before it is published: once
    # published, another process's prune may delete it
    built, cb = cb, load_npz(tmp)
    cb.fixed_interface_Hz, cb.info = built.fixed_interface_Hz, built.info
    os.replace(tmp, path)  # atomic: concurrent workers never read half a file
    pruned = prune(path.parent, path, budget)
    info = {
        "cached": False,
        "path": str(path),
        "t_mesh_assemble_s": t1 - t_start,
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


def tmp_tag() -> str:
    """Suffix of a file being written: unique across processes and machines (containers on
    several hosts sharing the cache folder can have the same pid)."""
    return f".tmp{uuid.uuid4().hex[:12]}"


def read_cached(path: Path) -> CraigBamptonModel | None:
    """The cached housing at ``path``, or None when it is not there or cannot be read: pruned
    by another process just now (FileNotFoundError; ESTALE on a network file system) or a
    damaged file. The caller then builds it again."""
    if not path.exists():
        return None
    try:
        return load_npz(path)
    except (OSError, ValueError, zipfile.BadZipFile):
        return None


def _mark_used(path: Path) -> None:
    """Renew a cached housing's modification time, the prune's recency. An explicit time (the
    file system's "now" is a coarse clock tick, which tied with the last write), which only
    the owner may set; else "now" (anyone who may write); else left as it is (a read-only
    cache, or one pruned meanwhile)."""
    now = time.time_ns()
    try:
        os.utime(path, ns=(now, now))
    except PermissionError:
        with contextlib.suppress(OSError):
            os.utime(path)
    except OSError:
        pass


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
