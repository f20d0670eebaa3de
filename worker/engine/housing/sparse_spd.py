"""Sparse symmetric positive definite factorisation for the housing reductions.

CHOLMOD's sparse Cholesky (Chen, Davis, Hager & Rajamanickam, ACM TOMS 35 (2008) 22; it picks
supernodal or simplicial itself) through the ``cholespy`` wheel, which bundles CHOLMOD with
the reference BLAS (single-threaded: the same last bits on every x86-64 machine), where it is
installed (``worker.engine.has_cholmod``); else SuperLU in symmetric mode. CHOLMOD solves many
right-hand sides at once with dense block kernels: the default housing's 1440 constraint modes
take ~5× less time than SuperLU's one-at-a-time solves (docs/structure.md). The two give
results that differ in the last bits, so the housing cache names the solver (``SOLVER``).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from worker.engine import has_cholmod

if has_cholmod():
    import cholespy
else:  # pragma: no cover - platforms without the wheel
    cholespy = None

FloatArray = NDArray[np.float64]

SOLVER = "cholmod" if cholespy is not None else "superlu"
BLOCK_RHS = 240  # right-hand sides per CHOLMOD solve (memory: ~4 × n × BLOCK_RHS × 8 B, the
# right-hand side, cholespy's column-major copy, CHOLMOD's result and ours: ~300 MB for the
# default housing)


class SpdFactor(Protocol):
    name: str  # "cholmod" or "superlu"

    def solve(self, b: FloatArray) -> FloatArray:
        """A⁻¹ b for b of shape (n,) or (n, k)."""
        ...


class _Cholmod:
    """A = L Lᵀ by CHOLMOD (cholespy); the matrix is given in full (both triangles)."""

    name = "cholmod"

    def __init__(self, A: sp.spmatrix) -> None:
        c = sp.coo_matrix(A)
        assert cholespy is not None
        try:
            self._solver = cholespy.CholeskySolverD(
                c.shape[0],
                np.ascontiguousarray(c.row, dtype=np.int32),
                np.ascontiguousarray(c.col, dtype=np.int32),
                np.ascontiguousarray(c.data, dtype=np.float64),
                cholespy.MatrixType.COO,
            )
        except ValueError as e:  # CHOLMOD: "Matrix is not positive definite!"
            raise ValueError(
                "the housing's stiffness matrix is not positive definite (a housing that is not "
                f"held, or a degenerate mesh): {e}"
            ) from e

    def solve(self, b: FloatArray) -> FloatArray:
        rhs = np.ascontiguousarray(b, dtype=np.float64)
        x = np.empty_like(rhs)
        self._solver.solve(rhs, x)
        return x


class _SuperLU:
    """SuperLU in symmetric mode: no pivoting, minimum degree on Aᵀ + A (about 4× faster than
    the default COLAMD with partial pivoting); several right-hand sides are solved one at a
    time (~2× faster than its multi-RHS solve here)."""

    name = "superlu"

    def __init__(self, A: sp.spmatrix) -> None:
        self._lu = spla.splu(
            sp.csc_matrix(A),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )

    def solve(self, b: FloatArray) -> FloatArray:
        if b.ndim == 1:
            return np.asarray(self._lu.solve(b))
        x = np.empty(b.shape)
        for j in range(b.shape[1]):
            x[:, j] = self._lu.solve(np.ascontiguousarray(b[:, j]))
        return x


def factor_spd(A: sp.spmatrix) -> SpdFactor:
    """Factorise the symmetric positive definite A with ``SOLVER``."""
    return _Cholmod(A) if cholespy is not None else _SuperLU(A)


def solve_columns(factor: SpdFactor, B: sp.spmatrix, out: FloatArray, sign: float = 1.0) -> None:
    """out ← sign · A⁻¹ B for a sparse B (n × k), in blocks of BLOCK_RHS columns."""
    for a in range(0, B.shape[1], BLOCK_RHS):
        cols = slice(a, min(a + BLOCK_RHS, B.shape[1]))
        out[:, cols] = factor.solve(B[:, cols].toarray())
        if sign != 1.0:
            out[:, cols] *= sign
