"""Bench: what the Newton tolerance costs and what it changes (prints figures, asserts nothing).

    .venv/bin/python bench/newton_tol.py [--tols 1e-3,3e-4,1e-4,3e-5] [--points 0,1,4,9]
                                         [--settle S] [--record S]

Each speed point of the demo (``examples/demo_turbocharger_full.json``) from its static
equilibrium, as a fanned-out point runs (``run_speed_point``), once per ``analysis.full.
newton_tol``; one film thread, so the points time alike. Per run: wall time, Newton
iterations, film solves, failed steps rescued by full Newton; the rotor 1X at both ends, the
housing 1X, the inner and outer films' pressure maximum and 99th percentile per bearing
(compressor / turbine). Compare each tolerance's figures with the tightest one's
(self-convergence, as the step-halving test is in the step); the script prints, it does not
compute the differences.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tols", default="1e-3,3e-4,1e-4,3e-5")
    ap.add_argument("--points", default="0,1,4,9", help="indices into the demo's speeds")
    ap.add_argument("--settle", type=float, default=None)
    ap.add_argument("--record", type=float, default=None)
    args = ap.parse_args()
    os.environ.setdefault("RINGWHIRL_ENGINE_THREADS", "1")

    from backend.spec.design import Design
    from worker.engine.runup import EngineFailure, run_speed_point
    from worker.engine.warmup import warm_up

    d = json.loads((ROOT / "examples/demo_turbocharger_full.json").read_text())
    if args.settle is not None:
        d["analysis"]["settle_time_s"] = args.settle
    if args.record is not None:
        d["analysis"]["record_time_s"] = args.record
    print(f"kernels loaded: {warm_up():.1f} s; machine: {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}")

    def pair(xs: list[float]) -> str:
        return "/".join(f"{x:.3f}" for x in xs)

    for idx in (int(x) for x in args.points.split(",")):
        for tol in (float(x) for x in args.tols.split(",")):
            d["analysis"]["full"]["newton_tol"] = tol
            t0 = time.perf_counter()
            try:
                r = run_speed_point(Design.model_validate(d), idx)
            except EngineFailure as exc:
                print(f"  point {idx} tol {tol:g}: failed: {exc.reason[:100]}", flush=True)
                continue
            s, ex = r.stats, r.extra_per_bearing
            print(f"  {r.speed_rpm:7.0f} rpm  tol {tol:6.0e}  {time.perf_counter() - t0:5.1f} s"
                  f"  newton {s['n_newton_iterations']:6.0f}  solves {s['n_film_solves']:7.0f}"
                  f"  full-Newton steps {s['n_full_newton_steps']:3.0f}"
                  f"  1X {r.rotor_velocity_1x_mm_s['compressor']:.3f}/"
                  f"{r.rotor_velocity_1x_mm_s['turbine']:.3f} mm/s"
                  f"  housing 1X {r.housing_velocity_1x_mm_s or 0.0:.4f}"
                  f"  p_in max {pair(r.peak_pressure_inner_MPa)}"
                  f" p99 {pair(ex['peak_pressure_inner_p99_MPa'])}"
                  f"  p_out max {pair(r.peak_pressure_outer_MPa)}"
                  f" p99 {pair(ex['peak_pressure_outer_p99_MPa'])} MPa", flush=True)


if __name__ == "__main__":
    main()
