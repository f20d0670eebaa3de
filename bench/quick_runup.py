"""Benchmark: the demo quick run-up (examples/demo_turbocharger.json), wall time per point.

Usage: .venv/bin/python bench/quick_runup.py [--repeats 3] [--design path.json]
Prints the machine, the warm-up (JIT/cache load) time, then per speed point the median over
the repeats of the wall time (and its integrator statistics), and the median total.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--design", default=str(ROOT / "examples" / "demo_turbocharger.json"))
    args = ap.parse_args()
    t_imp = time.perf_counter()
    from backend.spec.design import Design
    from worker.engine.runup import run_runup
    from worker.engine.warmup import warm_up

    t_imp = time.perf_counter() - t_imp
    design = Design.model_validate(json.loads(Path(args.design).read_text()))
    print(f"machine: {platform.node()} {platform.machine()} {platform.processor() or ''} "
          f"cpus={os.cpu_count()} python={platform.python_version()} "
          f"loadavg(1 min)={os.getloadavg()[0]:.2f}")
    print(f"imports incl. Numba cache load: {t_imp:.2f} s; warm_up run: {warm_up():.2f} s")
    totals: list[float] = []
    per_point: list[list[float]] = []
    stats = None
    for _ in range(args.repeats):
        times: list[float] = []
        t0 = time.perf_counter()
        res = run_runup(design, on_point=lambda i, n, r, times=times: times.append(
            r.stats["wall_time_s"]))
        totals.append(time.perf_counter() - t0)
        per_point.append(times)
        stats = res
    assert stats is not None
    print(f"{'speed_rpm':>10} {'wall_s':>8} {'integ_s':>8} {'reduce_s':>8} {'steps':>7} "
          f"{'rhs':>8} {'jac':>6} {'newton':>7} {'substep':>7}")
    for i, p in enumerate(stats.points):
        med = statistics.median(t[i] for t in per_point)
        s = p.stats
        print(f"{p.speed_rpm:10.0f} {med:8.3f} {s['integrate_s']:8.3f} {s['reduce_s']:8.3f} "
              f"{s['n_steps']:7.0f} {s['n_rhs']:8.0f} "
              f"{s['n_jacobians']:6.0f} {s['n_newton_iterations']:7.0f} "
              f"{s['n_substepped_steps']:7.0f}")
    print(f"loadavg(1 min) after: {os.getloadavg()[0]:.2f} (other jobs on the 2 cores inflate "
          "the wall time)")
    print(f"total wall time, median of {args.repeats}: {statistics.median(totals):.2f} s "
          f"(runs: {', '.join(f'{t:.2f}' for t in totals)})")


if __name__ == "__main__":
    main()
