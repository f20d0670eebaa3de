"""Housing: Craig-Bampton vs the unreduced FE model, bore compliance, import round trip.

All tests share one coarse mesh (module fixture); the default mesh runs only in the bench.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from worker.engine.housing import (
    BoreInterface,
    HousingFormatError,
    HousingGeometry,
    build_fe,
    craig_bampton,
    film_cell_grid,
    load_mtx,
    load_npz,
    reduce_interface,
    save_mtx,
    save_npz,
)
from worker.engine.housing.cache import cb_cached, prune
from worker.engine.housing.craig_bampton import full_modes, full_static

F_INTEREST = 6400.0  # Hz, the seed paper's measurement range
GEO = HousingGeometry.coarse()


@pytest.fixture(scope="module")
def fe():  # type: ignore[no-untyped-def]
    return build_fe(GEO)


@pytest.fixture(scope="module")
def cb(fe):  # type: ignore[no-untyped-def]
    return craig_bampton(fe, n_modes=30)


@pytest.fixture(scope="module")
def full_f(fe):  # type: ignore[no-untyped-def]
    return full_modes(fe, 12)


def _cb_freqs(cb) -> np.ndarray:  # type: ignore[no-untyped-def]
    w2 = sla.eigh(cb.K, cb.M, eigvals_only=True)
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


def _band(full_f: np.ndarray) -> np.ndarray:
    """Modes up to 1.5 x the highest frequency of interest (at least three modes)."""
    n = max(3, int(np.sum(full_f <= 1.5 * F_INTEREST)))
    return np.arange(n)


def test_craig_bampton_matches_unreduced(cb, full_f) -> None:  # type: ignore[no-untyped-def]
    """Craig & Bampton (1968): with all interface DOFs kept and 30 fixed-interface modes, the
    modes up to 1.5 x 6.4 kHz agree with the unreduced FE model within 0.5 %."""
    band = _band(full_f)
    err = _cb_freqs(cb)[band] / full_f[band] - 1
    assert np.all(np.abs(err) < 5e-3), err
    assert np.all(err > -1e-9)  # Rayleigh-Ritz: a reduced model is never softer


def test_second_reduction_matches_unreduced(cb, full_f) -> None:  # type: ignore[no-untyped-def]
    """Fourier interface shapes + characteristic constraint modes (Castanier et al. 2001): the
    same band within 0.5 %, and no MHz modes left."""
    red = reduce_interface(cb, k_max=4, f_cc_max_Hz=100e3)
    band = _band(full_f)
    err = red.frequencies_Hz[band] / full_f[band] - 1
    assert np.all(np.abs(err) < 5e-3), err
    assert red.highest_frequency_Hz < 1e6
    assert red.n < cb.M.shape[0]
    np.testing.assert_allclose(red.M, np.eye(red.n), atol=1e-12)


def _bore_load(geo: HousingGeometry):  # type: ignore[no-untyped-def]
    """A half-cosine film pressure (1 MPa peak) on bore 0: net force along +x."""
    th, z, a = film_cell_grid(geo.bore_radius, geo.land_length, 32, 4)
    return th, z, a, 1e6 * np.maximum(np.cos(th), 0.0)


def test_static_bore_compliance(fe, cb) -> None:  # type: ignore[no-untyped-def]
    """Static bore-centre displacement under a film load: the twice-reduced housing within 2 %
    of the unreduced FE model (Guyan/CB constraint modes make the statics exact before the
    interface truncation)."""
    th, z, a, p = _bore_load(GEO)
    phys = BoreInterface.physical(fe.grid, 0)
    f_b = phys.load(th, z, a) @ p
    assert f_b[0::3].sum() == pytest.approx(np.sum(a * p * np.cos(th)), rel=1e-12)
    x_full = phys.centre() @ full_static(fe, f_b)
    red = reduce_interface(cb, k_max=4, f_cc_max_Hz=100e3)
    b = red.bores[0]
    x_red = b.centre() @ np.linalg.solve(red.K, b.load(th, z, a) @ p)
    assert x_full[0] > 0
    assert x_red[0] == pytest.approx(x_full[0], rel=2e-2)
    assert abs(x_red[1]) < 0.05 * x_full[0]


def test_bore_maps_consistent(cb) -> None:  # type: ignore[no-untyped-def]
    """Rigid translation of the interface: radial field = x cos(theta) + y sin(theta), zero
    deformation; load = radial^T diag(area) (virtual work)."""
    phys = BoreInterface.physical(cb.grid, 1)
    u = np.zeros(cb.n_b)
    u[0::3], u[1::3] = 2e-6, -1e-6
    th = np.linspace(0, 2 * np.pi, 37)
    z = np.linspace(-2e-3, 2e-3, 37)
    np.testing.assert_allclose(
        phys.radial(th, z) @ u, 2e-6 * np.cos(th) - 1e-6 * np.sin(th), atol=1e-18
    )
    np.testing.assert_allclose(phys.deformation(th, z) @ u, 0.0, atol=1e-18)
    np.testing.assert_allclose(phys.centre() @ u, [2e-6, -1e-6])


def test_uncompressed_npz_holds_the_same_bits(cb, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """The cache writes its ``.npz`` uncompressed (faster to read); both forms load to the
    same arrays, bit for bit (lossless storage is the reference)."""
    a = load_npz(save_npz(cb, tmp_path / "c.npz"))
    b = load_npz(save_npz(cb, tmp_path / "u.npz", compressed=False))
    for name in ("M", "K", "output_rows", "output_xyz", "output_direction"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for name in ("theta", "z", "radius"):
        assert np.array_equal(getattr(a.grid, name), getattr(b.grid, name)), name
    assert np.array_equal(b.K, cb.K) and np.array_equal(b.M, cb.M)


@pytest.mark.parametrize("fmt", ["npz-SI", "npz-mm", "mtx"])
def test_import_round_trip(cb, tmp_path: Path, fmt: str) -> None:  # type: ignore[no-untyped-def]
    """Export the built-in housing in the documented format and import it back: the same
    frequencies and the same static and harmonic output response (identity reference)."""
    if fmt == "mtx":
        back = load_mtx(save_mtx(cb, tmp_path / "h"))
    else:
        units = "SI" if fmt == "npz-SI" else "mm-t-s"
        back = load_npz(save_npz(cb, tmp_path / "h.npz", units=units))
    np.testing.assert_allclose(_cb_freqs(back)[:20], _cb_freqs(cb)[:20], rtol=1e-9)
    a, b = reduce_interface(cb), reduce_interface(back)
    np.testing.assert_allclose(b.frequencies_Hz, a.frequencies_Hz, rtol=1e-8)
    th, z, ar, p = _bore_load(GEO)
    for om in (0.0, 2 * np.pi * 3000.0):
        resp = []
        for h in (a, b):
            bo = h.bores[0]
            H = h.K - om**2 * h.M + 1j * om * h.D
            q = np.linalg.solve(H, bo.load(th, z, ar) @ p)
            resp.append(h.output_row @ q)
        assert resp[1] == pytest.approx(resp[0], rel=1e-7)
    np.testing.assert_allclose(back.grid.xyz(), cb.grid.xyz(), atol=1e-12)


def test_import_rejects_bad_file(tmp_path: Path) -> None:
    """The importer names the offending key."""
    p = tmp_path / "bad.npz"
    np.savez(
        p,
        M=np.eye(3),
        K=np.eye(3),
        interface_shape=[1, 1, 2],
        interface_xyz=np.zeros((2, 3)),
        output_rows=np.zeros((1, 8)),
        units="furlongs",
    )
    with pytest.raises(HousingFormatError, match="units"):
        load_npz(p)


def test_cache_hit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Second build of the same geometry is read from RINGWHIRL_CACHE_DIR, not recomputed, and
    reports the same model sizes and fixed-interface frequencies as the build (a cache hit
    used to lose them: the housing summary's n_fe_dofs differed between workers)."""
    monkeypatch.setenv("RINGWHIRL_CACHE_DIR", str(tmp_path / "housing"))  # not there yet
    geo = HousingGeometry.coarse(h_max=20e-3)
    first, i1 = cb_cached(geo, n_modes=6)
    again, i2 = cb_cached(geo, n_modes=6)
    assert not i1["cached"] and i2["cached"]
    assert Path(i2["path"]).parent == tmp_path / "housing"
    np.testing.assert_allclose(again.K, first.K, rtol=1e-12)
    for key in ("n_fe_dofs", "n_constrained_dofs", "n_cb"):
        assert i2[key] == i1[key], key
    assert i1["n_fe_dofs"] > i1["n_cb"] > 0
    assert np.array_equal(again.fixed_interface_Hz, first.fixed_interface_Hz)
    assert first.fixed_interface_Hz.size > 0
    assert again.info["n_fe_dofs"] == first.info["n_fe_dofs"]


def test_cache_drops_the_least_recently_used_housing(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """With room for about two housings, building a third drops the one used longest ago (a
    hit renews a housing), never the one just built; a dropped housing is built again when
    asked for. Reference: the files left in the folder."""
    d = tmp_path / "housing"
    geos = [HousingGeometry.coarse(h_max=h) for h in (20e-3, 21e-3, 22e-3)]
    _, ia = cb_cached(geos[0], n_modes=6, directory=d)
    one = sum(p.stat().st_size for p in d.iterdir())
    monkeypatch.setenv("RINGWHIRL_HOUSING_CACHE_MB", str(2.5 * one / 1e6))
    _, ib = cb_cached(geos[1], n_modes=6, directory=d)
    assert cb_cached(geos[0], n_modes=6, directory=d)[1]["cached"]  # A used after B
    _, ic = cb_cached(geos[2], n_modes=6, directory=d)
    assert ic["pruned"] == [Path(ib["path"]).name]
    kept = {Path(i["path"]) for i in (ia, ic)}
    assert set(d.iterdir()) == kept | {p.with_suffix(".json") for p in kept}
    again, ib2 = cb_cached(geos[1], n_modes=6, directory=d)  # B again: now A is the oldest
    assert not ib2["cached"] and again.K.shape[0] > 0
    assert ib2["pruned"] == [Path(ia["path"]).name]
    # a budget smaller than one housing keeps the one just built, and another process's
    # build being written (its temporary file)
    writing = d / (Path(ia["path"]).stem + ".tmp4242.npz")
    writing.write_bytes(b"x" * 1000)
    crashed = d / (Path(ia["path"]).stem + ".tmp4243.npz")
    crashed.write_bytes(b"x" * 1000)
    os.utime(crashed, (0, time.time() - 7200))
    orphan = d / "housing_0123_m6_v4_cholmod.json"  # a crashed build's sidecar
    orphan.write_text("{}")
    os.utime(orphan, (0, time.time() - 7200))
    dead_lock = orphan.with_suffix(".lock")  # a killed build's lock file
    dead_lock.write_text("")
    os.utime(dead_lock, (0, time.time() - 7200))
    monkeypatch.setenv("RINGWHIRL_HOUSING_CACHE_MB", "0.001")
    assert cb_cached(geos[2], n_modes=6, directory=d)[1]["cached"]  # hits never prune
    _, ic2 = cb_cached(HousingGeometry.coarse(h_max=23e-3), n_modes=6, directory=d)
    assert sorted(d.glob("*.npz")) == sorted([Path(ic2["path"]), writing])
    assert not orphan.exists() and not crashed.exists() and not dead_lock.exists()
    # a damaged cache file is built again, not a failed run
    Path(ic2["path"]).write_bytes(b"not a zip file")
    rebuilt, info = cb_cached(HousingGeometry.coarse(h_max=23e-3), n_modes=6, directory=d)
    assert not info["cached"] and rebuilt.K.shape[0] > 0
    monkeypatch.setenv("RINGWHIRL_HOUSING_CACHE_MB", "lots")  # refused before building
    with pytest.raises(ValueError, match="RINGWHIRL_HOUSING_CACHE_MB = 'lots'"):
        cb_cached(HousingGeometry.coarse(h_max=24e-3), n_modes=6, directory=d)
    assert len(list(d.glob("*.npz"))) == 2


_BUILD = """
import json, sys, time
from pathlib import Path
import worker.engine.housing.cache as cache
from worker.engine.housing.geometry import HousingGeometry
folder, begun, ready = (Path(a) for a in sys.argv[1:4])
real = cache.craig_bampton
def slow(*a, **k):  # the first's build: says it has begun, waits for the second, then builds
    begun.write_text("building")
    deadline = time.monotonic() + 120
    while not ready.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(1.0)  # (the second is in cb_cached by now)
    return real(*a, **k)
if sys.argv[4] == "first":
    cache.craig_bampton = slow
else:
    ready.write_text("asking")
_, info = cache.cb_cached(HousingGeometry.coarse(h_max=20e-3), n_modes=6, directory=folder)
print(json.dumps({k: info.get(k) for k in ("cached", "waited_for_build_s")}))
"""


def test_a_second_process_waits_for_the_build(tmp_path: Path) -> None:
    """Two processes (two pool processes of a worker) asking for one housing that is not
    cached: the second waits for the first one's build and loads it, instead of building it
    too. Reference: which process built (without the lock both do) and the files left."""
    root = Path(__file__).resolve().parents[2]
    d, begun, ready = tmp_path / "housing", tmp_path / "begun", tmp_path / "ready"
    env = dict(os.environ, PYTHONPATH=str(root))

    def start(role: str) -> subprocess.Popen[str]:
        return subprocess.Popen([sys.executable, "-c", _BUILD, str(d), str(begun), str(ready),
                                 role], env=env, cwd=root, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    first = start("first")
    deadline = time.monotonic() + 120
    while not begun.exists():  # the first holds the lock once its build has begun
        assert first.poll() is None and time.monotonic() < deadline, first.communicate()
        time.sleep(0.05)
    second = start("second")
    outs = [p.communicate(timeout=300) for p in (first, second)]
    assert [p.returncode for p in (first, second)] == [0, 0], outs
    a, b = (json.loads(out.strip().splitlines()[-1]) for out, _ in outs)
    assert a["cached"] is False and b["cached"] is True
    assert b["waited_for_build_s"] > 0.5
    assert sorted(f.suffix for f in d.iterdir()) == [".json", ".npz"]  # the lock file gone


_HOLD = """
import sys, time
from pathlib import Path
from worker.engine.housing.cache import build_lock
path, name, events, fail = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3]), sys.argv[4]
(events / f"{name}.asking").write_text("")
try:
    with build_lock(path):  # a build, until the test says it ends
        (events / f"{name}.in").write_text("")
        while not (events / f"{name}.release").exists():
            time.sleep(0.02)
        if fail == "fail":
            raise RuntimeError("build failed")
except RuntimeError:
    pass
"""


class _Holders:
    """Processes that each take ``build_lock`` of one housing and hold it until released
    (subprocesses: forking the test process, which runs threads, can hang the child)."""

    def __init__(self, path: Path, events: Path) -> None:
        self.path, self.events = path, events
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        events.mkdir()

    def start(self, name: str, fail: bool = False) -> None:
        root = Path(__file__).resolve().parents[2]
        self.procs[name] = subprocess.Popen(
            [sys.executable, "-c", _HOLD, str(self.path), name, str(self.events),
             "fail" if fail else "ok"], env=dict(os.environ, PYTHONPATH=str(root)), cwd=root)
        self.wait_for(f"{name}.asking")

    def wait_for(self, marker: str) -> None:
        deadline = time.monotonic() + 120
        while not (self.events / marker).exists():
            assert time.monotonic() < deadline, f"no {marker}"
            time.sleep(0.02)

    def holds(self, name: str) -> bool:
        return (self.events / f"{name}.in").exists()

    def release(self, name: str) -> None:
        (self.events / f"{name}.release").write_text("")
        assert self.procs[name].wait(timeout=60) == 0


def test_build_lock_has_one_holder_also_after_a_failed_build(tmp_path: Path) -> None:
    """A's build fails while B waits for the lock; C asks after A has deleted its lock file
    and B holds the lock: C must wait for B (B got A's deleted file's lock, C would get a new
    file's at once). Reference: who holds the lock at each step."""
    h = _Holders(tmp_path / "housing_x.npz", tmp_path / "events")
    h.start("A", fail=True)
    h.wait_for("A.in")
    h.start("B")
    time.sleep(0.5)
    assert not h.holds("B")  # waiting on A's file
    h.release("A")  # fails, deletes its lock file, lets go
    h.wait_for("B.in")
    h.start("C")
    time.sleep(0.5)
    assert not h.holds("C"), "C took the lock while B held it"
    h.release("B")
    h.wait_for("C.in")
    h.release("C")
    assert not h.path.with_suffix(".lock").exists()


def test_prune_never_deletes_a_lock_in_use(tmp_path: Path) -> None:
    """A build that has held its lock for over an hour (a hung or very slow build): another
    build's prune leaves its lock file, so nobody else can take the lock meanwhile; an old
    lock file nobody holds (a killed build's) goes. Reference: the files left."""
    h = _Holders(tmp_path / "housing_a.npz", tmp_path / "events")
    h.start("A")
    h.wait_for("A.in")
    dead = tmp_path / "housing_b.lock"
    dead.write_text("")
    for f in (h.path.with_suffix(".lock"), dead):
        os.utime(f, (0, time.time() - 7200))
    prune(tmp_path, tmp_path / "housing_c.npz", 1.0)
    assert h.path.with_suffix(".lock").exists() and not dead.exists()
    h.release("A")
    assert not h.path.with_suffix(".lock").exists()  # (deleted by its holder)


def test_a_hung_build_holds_the_lock_only_up_to_its_wait_limit(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A holds the build lock and never lets go (a hung build): B waits LOCK_WAIT_S (30 min;
    here 0.5 s), then goes on without the lock and builds itself, so a hung process cannot
    stop a machine's runs. Reference: B's wait and that A still holds the lock."""
    import worker.engine.housing.cache as cache

    h = _Holders(tmp_path / "housing_h.npz", tmp_path / "events")
    h.start("A")
    h.wait_for("A.in")
    monkeypatch.setattr(cache, "LOCK_WAIT_S", 0.5)
    seen: list[tuple[float, bool]] = []

    def b() -> None:
        with cache.build_lock(h.path) as waited:
            seen.append((waited, h.holds("A")))

    thread = threading.Thread(target=b, daemon=True)  # (a wait without limit fails, not hangs)
    thread.start()
    thread.join(timeout=30)
    assert not thread.is_alive() and len(seen) == 1
    waited, a_holds = seen[0]
    assert 0.5 <= waited < 5.0 and a_holds
    assert h.path.with_suffix(".lock").exists()  # (A's: B deletes only a lock it held)
    h.release("A")


def test_build_is_reproducible(tmp_path: Path) -> None:
    """Two builds of one geometry give the same numbers, and a build runs on exactly what a
    later cache hit loads. Reference: bitwise equality. Fails with ARPACK's random start vector
    (degenerate mode pairs of the axisymmetric housing come out rotated, other M, K) and
    without the reload (the file's grid is recomputed from node coordinates)."""
    geo = HousingGeometry.coarse(h_max=20e-3)
    a, _ = cb_cached(geo, n_modes=6, directory=tmp_path / "a")
    b, _ = cb_cached(geo, n_modes=6, directory=tmp_path / "b")
    again, info = cb_cached(geo, n_modes=6, directory=tmp_path / "a")
    assert info["cached"]
    for x, y in ((a, b), (a, again)):
        for name in ("M", "K", "output_rows"):
            assert np.array_equal(getattr(x, name), getattr(y, name)), name
        assert np.array_equal(x.grid.theta, y.grid.theta)
        assert np.array_equal(x.grid.radius, y.grid.radius)


_REDUCE_AND_HASH = """
import hashlib, sys
from pathlib import Path
import numpy as np
from worker.engine.housing.cache import housing
from worker.engine.housing.geometry import HousingGeometry
geo = HousingGeometry.coarse(n_axial=3, n_theta=24, h_bore=3.0e-3)  # large enough to thread
red = housing(geo, directory=Path(sys.argv[1]))
h = hashlib.sha256()
parts = [red] + list(red.bores)
for part in parts:
    for _, v in sorted(vars(part).items()):
        if isinstance(v, np.ndarray):
            h.update(np.ascontiguousarray(v).tobytes())
print(h.hexdigest())
"""


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs 2 cores for 2 BLAS threads")
def test_reduction_independent_of_blas_threads(tmp_path: Path) -> None:
    """Build and reduction give the same bits with 1 and 2 OpenBLAS threads (two processes,
    each building its own cache): workers with other core counts agree. Reference: bitwise
    equality; with BLAS threads left free the hashes differ."""
    root = Path(__file__).resolve().parents[2]
    hashes = []
    for n in ("1", "2"):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=n, OMP_NUM_THREADS=n,
                   PYTHONPATH=str(root))
        done = subprocess.run([sys.executable, "-c", _REDUCE_AND_HASH, str(tmp_path / n)],
                              env=env, capture_output=True, text=True, check=True, cwd=root)
        hashes.append(done.stdout.strip().splitlines()[-1])
    assert hashes[0] == hashes[1]


def test_housing_mode_table_figure(cb) -> None:  # type: ignore[no-untyped-def]
    """The housing mode table is a valid Plotly figure (plotly's validator as reference)."""
    import json

    import plotly.graph_objects as go

    from worker.engine.structure_figures import housing_mode_table

    fig = housing_mode_table(reduce_interface(cb), max_frequency_Hz=20e3)
    json.dumps(fig)
    go.Figure(fig)
    assert fig["data"][0]["cells"]["values"][0][-1] == "highest"
