"""Craig-Bampton reduction (Craig & Bampton, AIAA J. 6 (1968) 1313) of the constrained housing.

Reduced coordinates ``[u_m; eta]``: the physical interface DOFs followed by ``n_modes``
mass-normalized fixed-interface modes. Constraint modes ``Psi = -K_oo^-1 K_om`` (dense n_o x n_m,
~450 MB for the default housing) come from one sparse factorization of K_oo (``sparse_spd``),
reused as the shift-invert operator of the fixed-interface eigenproblem.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from worker.engine.housing.blas import ONE_BLAS_THREAD
from worker.engine.housing.fem import HousingFE, InterfaceGrid
from worker.engine.housing.sparse_spd import factor_spd, solve_columns

FloatArray = NDArray[np.float64]


@dataclass
class CraigBamptonModel:
    """A reduced housing in Craig-Bampton form (SI): the documented exchange format.

    ``M, K`` (and optional ``D``) are (n_b + n_q) square with the first ``n_b = 3 n_nodes``
    coordinates the interface nodes' Cartesian displacements (m). ``output_rows`` (n_out, n)
    recover displacements (m) along ``output_direction`` at ``output_xyz``.
    """

    M: FloatArray
    K: FloatArray
    grid: InterfaceGrid
    output_rows: FloatArray
    output_xyz: FloatArray
    output_direction: FloatArray
    D: FloatArray | None = None
    fixed_interface_Hz: FloatArray = field(default_factory=lambda: np.zeros(0))
    info: dict = field(default_factory=dict)

    @property
    def n_b(self) -> int:
        return 3 * self.grid.n_nodes


ARPACK_SEED = 20261213  # start vector and restart vectors of ``eigsh`` (SciPy's ``rng``)


def arpack_start(n: int) -> FloatArray:
    """A fixed generic start vector for ARPACK. Without one ARPACK starts from a random vector,
    so each build picked other vectors inside the housing's degenerate (axisymmetric) mode
    pairs — physically the same model in other coordinates, but not the same numbers, and the
    weakly chaotic run-up grew that to per cent between two workers' builds (2026-12-13). A
    seeded random vector (not a symmetric one, which could miss a symmetry class of modes); the
    restart vectors ARPACK may draw come from ``rng=ARPACK_SEED`` as well."""
    return np.random.default_rng(ARPACK_SEED).standard_normal(n)


@ONE_BLAS_THREAD
def craig_bampton(fe: HousingFE, n_modes: int = 30, block: int = 96) -> CraigBamptonModel:
    """Reduce ``fe`` to interface DOFs + ``n_modes`` fixed-interface modes (one factorisation
    of K_oo, ``sparse_spd``)."""
    n_o = fe.n - fe.n_m
    K, M = fe.K, fe.M
    o, m = slice(0, n_o), slice(n_o, fe.n)
    Koo = K[o, o].tocsc()
    Kom = K[o, m].tocsc()
    Moo = M[o, o].tocsc()
    Mom = M[o, m].tocsc()
    t0 = time.perf_counter()
    lu = factor_spd(Koo)
    t1 = time.perf_counter()
    op = spla.LinearOperator(Koo.shape, matvec=lu.solve, dtype=float)
    w2, phi = spla.eigsh(Koo, k=n_modes, M=Moo, sigma=0.0, OPinv=op, which="LM",
                         v0=arpack_start(Koo.shape[0]), rng=ARPACK_SEED)
    order = np.argsort(w2)
    w2, phi = w2[order], phi[:, order]
    phi /= np.sqrt(np.einsum("ij,ij->j", phi, Moo @ phi))  # mass-normalize
    t2 = time.perf_counter()
    nb = fe.n_m
    psi = np.empty((n_o, nb))
    solve_columns(lu, Kom, psi, sign=-1.0)
    t3 = time.perf_counter()
    Kbb = K[m, m].toarray() + Kom.T @ psi
    Mbb = M[m, m].toarray() + Mom.T @ psi
    Mqb = np.empty((n_modes, nb))
    for a in range(0, nb, block):  # G = M_om + M_oo Psi in column blocks (memory)
        cols = slice(a, min(a + block, nb))
        G = Mom[:, cols].toarray() + Moo @ psi[:, cols]
        Mbb[:, cols] += psi.T @ G
        Mqb[:, cols] = phi.T @ G
    out_o = fe.output_row[:, o]
    out_rows_b = fe.output_row[:, m].toarray() + out_o @ psi
    del psi
    t4 = time.perf_counter()
    timings = {
        "t_factor_s": t1 - t0,
        "t_eig_s": t2 - t1,
        "t_constraint_modes_s": t3 - t2,
        "t_project_s": t4 - t3,
        "sparse_solver": lu.name,
    }
    Kbb = 0.5 * (Kbb + Kbb.T)
    Mbb = 0.5 * (Mbb + Mbb.T)
    n = nb + n_modes
    Kr = np.zeros((n, n))
    Mr = np.zeros((n, n))
    Kr[:nb, :nb] = Kbb
    Kr[nb:, nb:] = np.diag(w2)
    Mr[:nb, :nb] = Mbb
    Mr[nb:, nb:] = np.eye(n_modes)
    Mr[nb:, :nb] = Mqb
    Mr[:nb, nb:] = Mqb.T
    out = np.hstack([out_rows_b, np.asarray(out_o @ phi)])
    return CraigBamptonModel(
        M=Mr,
        K=Kr,
        grid=fe.grid,
        output_rows=out,
        output_xyz=fe.output_xyz,
        output_direction=fe.output_direction,
        fixed_interface_Hz=np.sqrt(np.maximum(w2, 0)) / (2 * np.pi),
        info={"n_fe_dofs": fe.n_fe_dofs, "n_constrained_dofs": fe.n, "n_modes": n_modes, **timings},
    )


def full_modes(fe: HousingFE, n: int) -> FloatArray:
    """Lowest n natural frequencies (Hz) of the unreduced constrained FE model (interface free)."""
    Kc = fe.K.tocsc()
    lu = factor_spd(Kc)
    op = spla.LinearOperator(Kc.shape, matvec=lu.solve, dtype=float)
    w2 = spla.eigsh(
        Kc, k=n, M=fe.M.tocsc(), sigma=0.0, OPinv=op, which="LM", return_eigenvectors=False,
        v0=arpack_start(Kc.shape[0]), rng=ARPACK_SEED,
    )
    return np.sort(np.sqrt(np.maximum(w2, 0))) / (2 * np.pi)


def full_static(fe: HousingFE, f_interface: FloatArray) -> FloatArray:
    """Interface displacements (m) of the unreduced model under interface loads (N)."""
    f = np.zeros(fe.n)
    f[fe.n - fe.n_m :] = f_interface
    u = factor_spd(fe.K).solve(f)
    return np.asarray(u[fe.n - fe.n_m :])
