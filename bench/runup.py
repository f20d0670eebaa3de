"""Bench: stepped run-up at fidelity "full" (prints figures, asserts nothing).

    .venv/bin/python bench/runup.py [design.json] [--points N] [--record S] [--settle S]
                                    [--max-settle S] [--grid NTxNZ] [--spr N]
                                    [--housing standard|coarse|rigid] [--workers N]

Default: examples/demo_turbocharger_full.json (10 points, four 64×16 JFO films, reduced
built-in housing, settle 0.05 s + record 0.05 s per point). Prints wall time per point and in
total, split into films (solves incl. Jacobian perturbations, and since the compiled Newton
loop the iterations' back-substitutions of the reduced Newton matrix, a few µs each), Newton
linear algebra (the factorizations) and the rest (Python step loop, structure, recording),
film solves per revolution, the film solves' SOR sweeps (a work count that the host's load
does not move: compare sweeps, not seconds, across hosts), and the share of the transient film
evaluations that ran on two threads (``films.batch.ThreadChoice``).

``--max-settle S`` settles each point until steady, for at most S seconds
(``analysis.full.max_settle_time_s``; ``worker/engine/full/settle.py``).

``--workers N`` (N ≥ 1) runs the speed points as the service's fan-out does (``fan_out``: each
point an independent job from the static equilibrium, ``run_speed_point``) on N worker
processes and prints the wall time from submission to the last point; the default (0) is the
serial chain of one worker (each point from the previous one's end state).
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
    ap.add_argument("design", nargs="?", default=str(ROOT / "examples/demo_turbocharger_full.json"))
    ap.add_argument("--points", type=int, default=None)
    ap.add_argument("--record", type=float, default=None)
    ap.add_argument("--settle", type=float, default=None)
    ap.add_argument("--max-settle", type=float, default=None)
    ap.add_argument("--grid", default=None)
    ap.add_argument("--spr", type=int, default=None)
    ap.add_argument("--housing", default=None)
    ap.add_argument("--workers", type=int, default=0)
    args = ap.parse_args()

    from backend.spec.design import Design
    from worker.engine.runup import run_runup

    d = json.loads(Path(args.design).read_text())
    d["analysis"]["fidelity"] = "full"
    full = d["analysis"].setdefault("full", {})
    if args.points is not None:
        d["operating"]["speeds_rpm"] = d["operating"]["speeds_rpm"][: args.points]
    if args.record is not None:
        d["analysis"]["record_time_s"] = args.record
    if args.settle is not None:
        d["analysis"]["settle_time_s"] = args.settle
    if args.max_settle is not None:
        full["max_settle_time_s"] = args.max_settle
    if args.grid:
        nt, nz = (int(x) for x in args.grid.lower().split("x"))
        full["inner_grid"] = full["outer_grid"] = {"n_theta": nt, "n_z": nz}
    if args.spr:
        full["steps_per_revolution"] = args.spr
    if args.housing:
        h = d.setdefault("housing", {})
        if args.housing == "rigid":
            h["model"] = "rigid"
        else:
            h.update(model="builtin", mesh=args.housing)
    design = Design.model_validate(d)
    from worker.engine.warmup import warm_up

    print(f"kernels loaded (compiled in a child process if the cache was cold): "
          f"{warm_up():.1f} s, not in the figures below")
    t0 = time.perf_counter()

    def on_point(i: int, n: int, r) -> None:  # type: ignore[no-untyped-def]
        s = r.stats
        print(f"  {r.speed_rpm:8.0f} rpm  {s['wall_time_s']:7.2f} s  steps {s['n_steps']:6.0f}"
              f"  settle {s.get('settle_time_s', 0.0) * 1e3:5.1f} ms"
              f"  newton/step {s['n_newton_iterations'] / s['n_steps']:.2f}"
              f"  jac {s['n_jacobians']:4.0f}  films {s['films_s']:6.2f} s"
              f"  linalg {s['linalg_s']:5.2f} s  rest {s['rest_s']:5.2f} s"
              f"  solves/rev {s['film_solves_per_revolution']:5.0f}"
              f"  1X comp {r.rotor_velocity_1x_mm_s['compressor']:6.2f} mm/s"
              f"  housing 1X {r.housing_velocity_1x_mm_s or 0:6.3f} mm/s"
              f"  p_in {max(r.peak_pressure_inner_MPa):5.2f} p_out "
              f"{max(r.peak_pressure_outer_MPa):5.2f} MPa"
              f"  RSR {r.ring_speed_ratio[0]:.3f}/{r.ring_speed_ratio[1]:.3f}"
              f"  threaded {s.get('threaded_share', 0.0):.2f}", flush=True)

    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; "
          f"{'serial chain' if args.workers == 0 else f'fan-out on {args.workers} processes'}")
    if args.workers > 0:
        from worker.engine.parallel import run_points_parallel

        points = run_points_parallel(design, args.workers, on_point).points
    else:
        points = run_runup(design, on_point=on_point).points
    wall = time.perf_counter() - t0
    st = [p.stats for p in points]
    tot = {k: sum(s[k] for s in st) for k in ("films_s", "linalg_s", "rest_s", "integrate_s",
                                              "equilibrium_s", "n_film_solves", "n_film_sweeps",
                                              "n_steps")}
    other = wall - tot["integrate_s"]
    print(f"total wall {wall:.1f} s for {len(points)} points "
          f"({tot['n_steps']:.0f} steps, {tot['n_film_solves']:.0f} film solves, "
          f"{tot['n_film_sweeps'] / 1e6:.2f} M SOR sweeps)")
    print(f"  films {tot['films_s']:.1f} s | Newton linear algebra {tot['linalg_s']:.1f} s | "
          f"step loop/structure {tot['rest_s']:.1f} s | "
          + (f"equilibrium + build + reduce {other:.1f} s" if args.workers == 0 else
             f"sum over the points {sum(s['wall_time_s'] for s in st):.1f} s on "
             f"{args.workers} processes")
          + f" (equilibrium {tot['equilibrium_s']:.1f} s)")
    print(f"  film solve mean {1e6 * tot['films_s'] / max(tot['n_film_solves'], 1):.0f} µs, "
          f"{tot['n_film_sweeps'] / max(tot['n_film_solves'], 1):.1f} sweeps; per sweep "
          f"{1e6 * tot['films_s'] / max(tot['n_film_sweeps'], 1):.2f} µs (films' time incl. "
          "assembly, outputs and Newton back-substitutions)")
    print(f"  load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
