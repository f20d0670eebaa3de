"""BLAS/LAPACK on one thread for the housing reductions (reproducible last bits).

The dense eigen-decompositions and products of the reductions gave other last bits with 1 and 2
OpenBLAS threads (2026-12-13), and the weakly chaotic run-up grows such bits to per cent: workers
with other core counts disagreed on the same design. On one thread the reduction is the same on
every machine with the same BLAS kernels; it takes a second or so either way (the Craig-Bampton
build's time is in the sparse factorisation, ``sparse_spd``, single-threaded anyway).
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits

ONE_BLAS_THREAD = threadpool_limits.wrap(limits=1, user_api="blas")
