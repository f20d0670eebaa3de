"""The housing's sparse SPD factorisations (CHOLMOD via cholespy, SuperLU) against a dense
LAPACK solve, and the Craig-Bampton housing built with either."""

from __future__ import annotations

import importlib
import os
import platform
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from worker.engine.housing import HousingGeometry, build_fe, craig_bampton, sparse_spd
from worker.engine.housing.sparse_spd import BLOCK_RHS, solve_columns

cb_module = importlib.import_module("worker.engine.housing.craig_bampton")  # (the package
# exports the function under the module's name)
SOLVERS: list[type] = [sparse_spd._SuperLU]
if sparse_spd.cholespy is not None:
    SOLVERS.append(sparse_spd._Cholmod)


def _laplacian_3d(n: int) -> sp.csc_matrix:
    """7-point 3D Laplacian on n³ nodes plus a small shift: sparse, SPD, badly conditioned."""
    t = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1])
    eye = sp.identity(n)
    a = (
        sp.kron(sp.kron(t, eye), eye)
        + sp.kron(sp.kron(eye, t), eye)
        + sp.kron(sp.kron(eye, eye), t)
    )
    return sp.csc_matrix(a + 1e-3 * sp.identity(n**3))


def test_the_x86_64_linux_install_has_cholmod() -> None:
    """pyproject installs cholespy on x86-64 Linux: the housing build must not silently fall
    back to SuperLU there (~3.5x slower on the default housing, docs/structure.md)."""
    if platform.machine() != "x86_64" or not sys.platform.startswith("linux"):
        pytest.skip("the wheel is only required on x86-64 Linux")
    assert sparse_spd.SOLVER == "cholmod"


def test_engine_version_names_a_superlu_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    """Workers without CHOLMOD build a housing with other last bits: their engine version says
    so (and the registry and the results' engine builds then show a mixed fleet), by the same
    test that picks the solver. Reference: a cholespy that cannot be imported (a None entry
    in sys.modules makes ``import`` raise ImportError); the kernel cache folder keeps the
    sources' hash, since the kernels do not depend on the solver."""
    import worker.engine as engine

    tag = engine._source_tag()
    assert engine.engine_version() == (tag if engine.has_cholmod() else tag + "-superlu")
    monkeypatch.setitem(sys.modules, "cholespy", None)
    engine.has_cholmod.cache_clear()
    try:
        assert engine.has_cholmod() is False
        assert engine.engine_version.__wrapped__() == tag + "-superlu"
    finally:
        engine.has_cholmod.cache_clear()
    assert engine.CACHE_PREFIX + tag in os.environ.get("NUMBA_CACHE_DIR", "")


def test_only_runs_with_an_fe_housing_name_the_sparse_solver(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A quick run and a full run with a rigid or an imported housing (reduced by dense LAPACK)
    build no FE housing, so they compute the same with or without CHOLMOD and record the
    sources' hash alone: a mixed fleet's runs of that kind then read as one build (the study
    page's "different builds" warning stays away). A full run with the built-in FE housing
    records the solver. Reference: a cholespy that cannot be imported."""
    import worker.engine as engine
    from backend.spec import Design
    from tests.conftest import reduced_demo
    from worker.engine.results import builds_of

    tag = engine._source_tag()
    quick = Design.model_validate(reduced_demo(speeds=(20000.0,)))
    full = quick.model_copy(update={"analysis": quick.analysis.model_copy(
        update={"fidelity": "full"})})
    rigid, imported = (full.model_copy(update={"housing": full.housing.model_copy(
        update=h)}) for h in ({"model": "rigid"}, {"model": "npz", "npz_path": "cb.npz"}))
    assert full.housing.model != "rigid"
    monkeypatch.setitem(sys.modules, "cholespy", None)
    engine.has_cholmod.cache_clear()
    engine.engine_version.cache_clear()
    try:
        assert builds_of(quick) == builds_of(rigid) == builds_of(imported) == [tag]
        assert builds_of(full) == [tag + "-superlu"]
    finally:
        engine.has_cholmod.cache_clear()
        engine.engine_version.cache_clear()
    assert builds_of(full) == [engine.engine_version()]


@pytest.mark.parametrize("solver", SOLVERS, ids=lambda s: s.__name__)
def test_factorisation_solves_like_dense_lapack(solver) -> None:  # type: ignore[no-untyped-def]
    a = _laplacian_3d(11)  # 1331 unknowns
    rng = np.random.default_rng(7)
    dense = a.toarray()
    f = solver(a)
    b1 = rng.standard_normal(a.shape[0])
    x1 = f.solve(b1)
    ref1 = np.linalg.solve(dense, b1)
    assert np.abs(x1 - ref1).max() <= 1e-10 * np.abs(ref1).max()
    # a sparse block of right-hand sides wider than one CHOLMOD block, negated (constraint modes)
    k = BLOCK_RHS + 17
    bs = sp.random(a.shape[0], k, density=0.01, random_state=3, format="csc")
    out = np.empty((a.shape[0], k))
    solve_columns(f, bs, out, sign=-1.0)
    ref = -np.linalg.solve(dense, bs.toarray())
    assert np.abs(out - ref).max() <= 1e-10 * np.abs(ref).max()


@pytest.mark.skipif(sparse_spd.cholespy is None, reason="cholespy not installed")
def test_an_indefinite_matrix_is_refused_with_the_reason() -> None:
    with pytest.raises(ValueError, match="not positive definite"):
        sparse_spd._Cholmod(sp.diags([1.0, -1.0, 2.0]).tocsc())


@pytest.mark.skipif(sparse_spd.cholespy is None, reason="cholespy not installed")
def test_craig_bampton_the_same_with_either_solver(monkeypatch: pytest.MonkeyPatch) -> None:
    """The coarse housing reduced with CHOLMOD and with SuperLU: the same model up to rounding
    (the two differ only in the last bits, hence the solver in the cache file name)."""
    fe = build_fe(HousingGeometry.coarse())
    with_cholmod = craig_bampton(fe, n_modes=12)
    monkeypatch.setattr(cb_module, "factor_spd", sparse_spd._SuperLU)
    with_superlu = craig_bampton(fe, n_modes=12)
    for name in ("K", "M", "output_rows"):
        x, y = getattr(with_cholmod, name), getattr(with_superlu, name)
        assert np.abs(x - y).max() <= 1e-9 * np.abs(y).max(), name
    assert np.allclose(with_cholmod.fixed_interface_Hz, with_superlu.fixed_interface_Hz,
                       rtol=1e-10)
    assert (with_cholmod.info["sparse_solver"], with_superlu.info["sparse_solver"]) == (
        "cholmod", "superlu")
