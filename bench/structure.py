"""Structure bench: default housing build + reductions (first and cached), rotor modal analysis.

Run: ``.venv/bin/python bench/structure.py [--quick] [--check-full]``. Prints figures, asserts
nothing. ``--check-full`` also solves the unreduced housing eigenproblem for comparison.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from worker.engine.housing import HousingGeometry, housing
from worker.engine.housing.cache import cb_cached
from worker.engine.linear import RPM, SystemAtSpeed, damped_modes
from worker.engine.rotor.reduction import reduce_rotor
from worker.engine.rotor.spec import rotor_model_from_spec

ROOT = Path(__file__).resolve().parents[1]


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def bench_rotor(repeats: int) -> None:
    design = json.loads((ROOT / "examples" / "rotor_only.json").read_text())
    model = rotor_model_from_spec(design["rotor"])
    sys_ = SystemAtSpeed(model)
    t = median_time(lambda: damped_modes(*sys_(100_000 * RPM), n_modes=8), repeats)
    print(
        f"rotor: {model.n_nodes} nodes, {model.n_dof} DOF; damped modes per speed "
        f"(median of {repeats}): {t * 1e3:.2f} ms"
    )
    t0 = time.perf_counter()
    red = reduce_rotor(model, f_cut_Hz=20e3)
    print(
        f"rotor reduction: {red.n} coords ({red.info['n_fixed_modes']} journal-fixed modes "
        f"+ {red.info['n_static']} static), retained up to {red.retained_max_Hz:.0f} Hz "
        f"(cut-off {red.info['f_cut_Hz']:.0f} Hz), {1e3 * (time.perf_counter() - t0):.1f} ms"
    )


def bench_housing(check_full: bool) -> None:
    geo = HousingGeometry()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        t0 = time.perf_counter()
        h1 = housing(geo, directory=d)
        t_first = time.perf_counter() - t0
        t_cached = median_time(lambda: housing(geo, directory=d), 3)
        h2 = housing(geo, directory=d)
        t_load = median_time(lambda: cb_cached(geo, directory=d), 3)
        i = h1.info
        print(
            f"housing (default): FE DOFs {i['n_fe_dofs']} (after clamp + bore tie "
            f"{i['n_constrained_dofs']}) -> Craig-Bampton {i['n_cb']} "
            f"({i['n_interface_dofs']} interface + {i['n_modes']} modes) -> "
            f"{i['n_reduced']} after the interface reduction "
            f"(k_max {i['k_max']}, {i['n_cc_kept']} characteristic constraint modes)"
        )
        print(
            f"  first build {t_first:.1f} s (mesh+assembly+tie {i['t_mesh_assemble_s']:.1f} s, "
            f"Craig-Bampton {i['t_reduce_s']:.1f} s: factor {i['t_factor_s']:.1f} s, "
            f"fixed-interface modes {i['t_eig_s']:.1f} s, constraint modes "
            f"{i['t_constraint_modes_s']:.1f} s, projection {i['t_project_s']:.1f} s; "
            f"sparse solver {i.get('sparse_solver', 'superlu')})"
        )
        print(
            f"  cached (median of 3): {t_cached:.2f} s total, of which reading the npz "
            f"{t_load:.2f} s (cached={h2.info['cached']})"
        )
        f = h1.frequencies_Hz
        print(
            f"  reduced modes (Hz): {np.array2string(f[:8], precision=0)} ... "
            f"highest {h1.highest_frequency_Hz:.0f} Hz"
        )
        if check_full:
            from worker.engine.housing.craig_bampton import full_modes
            from worker.engine.housing.fem import build_fe

            fe = build_fe(geo)
            t0 = time.perf_counter()
            ff = full_modes(fe, 12)
            print(f"  unreduced eigensolve (12 modes) {time.perf_counter() - t0:.1f} s")
            cb, _ = cb_cached(geo, directory=d)
            fcb = np.sqrt(np.abs(sla.eigh(cb.K, cb.M, eigvals_only=True)[:12])) / (2 * np.pi)
            for k in range(12):
                print(
                    f"    {ff[k]:9.1f} Hz  CB {fcb[k] / ff[k] - 1:+.2e}  "
                    f"twice-reduced {f[k] / ff[k] - 1:+.2e}"
                )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="rotor only")
    ap.add_argument("--check-full", action="store_true")
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    print(
        f"machine: {cpu_model()}, {__import__('os').cpu_count()} cores, "
        f"python {platform.python_version()}"
    )
    bench_rotor(a.repeats)
    if not a.quick:
        bench_housing(a.check_full)


if __name__ == "__main__":
    main()
