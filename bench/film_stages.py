"""Fixed costs of one fast-path film solve, stage by stage (64×16 JFO by default).

Each stage of ``fast.fast_step`` that does not depend on the sweep count is timed alone in a
compiled loop (no Python or dispatch in the figure) on a warm transient state of the film
bench's orbit (``bench/films.py``: R = 4 mm, c = 15 µm, 100 krpm, rotating feeds): the
slot-by-slot coefficients (``assembly.assemble_packed``), their float32 copy, the extra gap's
repacking and the accepted levels' gathering (once per step in the run-up, not per solve),
pack/unpack of the packed state, the loads (``packed_loads.packed_outputs``), and a whole
``fast_step`` re-solved from its own converged solution (the few sweeps that takes included).
Prints the median of repeats (µs) and the machine.

    .venv/bin/python bench/film_stages.py [--grid 64x16] [--repeats 9]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.films import (  # noqa: E402
    MU,
    OMEGA_J,
    OMEGA_R,
    STEPS_PER_REV,
    cpu_model,
    make_solver,
    orbit,
)
from worker.engine.films import assembly, fast, packed_loads  # noqa: E402


@njit
def _stage(which: int, n: int, a: tuple, extra: np.ndarray, st0: np.ndarray) -> None:
    (P, bc, trig, zz, _x, feeds, fixed, pfix, flist, stall, inputs, c8, qp, accw, cp, logf,
     out, w32) = a
    nx = stall.shape[1]
    nz = stall.shape[2] - 2
    c8f = w32[:c8.size].reshape(c8.shape)
    ns = inputs.shape[1]
    for _ in range(n):
        if which == 0:
            assembly.assemble_packed(P, bc, inputs, c8, nx, nz)
        elif which == 1:
            assembly.single_copy(c8, c8f, ns)
        elif which == 2:
            assembly.packed_extra(extra, inputs)
        elif which == 3:
            assembly.gather_levels(stall[1], stall[2], inputs)
        elif which == 4:
            fast.pack(stall[0], qp, nx, nz)
            fast.unpack(qp, stall[0], nx, nz)
        elif which == 5:
            packed_loads.packed_outputs(P, bc, inputs, c8, qp, stall[0], flist,
                                        int(P[fast.P_NFIX]), cp, logf, out)
        else:
            stall[0][:] = st0
            fast.fast_step(*a)


STAGES = ("coefficients (assemble_packed)", "float32 copy (single_copy)",
          "extra gap repack (packed_extra, per step)", "levels' θ (gather_levels, per accept)",
          "pack + unpack", "loads (packed_outputs)", "whole fast_step at its solution")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="64x16")
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    nx, nz = (int(v) for v in args.grid.lower().split("x"))
    dt = 2 * math.pi / OMEGA_J / STEPS_PER_REV
    s = make_solver(nx, nz, "jfo", 1e-7)
    for ex, ey, dex, dey, rot in orbit(120, 0.6, 0.2):
        s.solve(ex, ey, dex, dey, OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
        s.accept()
    s.solve(ex, ey, dex, dey, OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
    a = s.kernel_args()
    extra = 1e-7 * np.cos(2 * s.theta)[:, None] * np.ones(nz)
    st0 = a[9][0].copy()
    print(f"machine: {cpu_model()} ({os.cpu_count()} cpus); grid {nx}x{nz}, JFO, "
          f"load average {os.getloadavg()[0]:.2f}")
    fast.fast_step(*a)
    sweeps = int(a[16][fast.ITERS])
    for k, name in enumerate(STAGES):
        _stage(k, 3, a, extra, st0)
        n = 2000
        ts = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            _stage(k, n, a, extra, st0)
            ts.append((time.perf_counter() - t0) / n * 1e6)
        if k == 2:  # the film has no extra gap: its planes back to zero
            assembly.clear_extra(a[10])
        extra_txt = f" ({sweeps} sweeps)" if k == len(STAGES) - 1 else ""
        print(f"  {name:44s} {statistics.median(ts):7.2f} µs (min {min(ts):.2f}){extra_txt}")


if __name__ == "__main__":
    main()
