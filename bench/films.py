"""Film solver benchmark: warm-started transient sequence (journal orbiting in the ring).

Inner film of the representative passenger-car FRB (reference/frb_parameter_ranges.csv):
R = 4 mm, c = 15 µm, L = 5 mm, μ = 6 mPa·s, journal 100 krpm, ring 0.35 of it, four Ø1 mm
feed holes at 3 bar turning with the ring, ambient ends. The journal orbits at the inner-film
whirl frequency ½(Ω_J + Ω_R) with ε = 0.45 ± 0.15 (1.3 whirl cycles per orbit), 50 time steps
per journal revolution; each solve is a transient (dt) step started from the previous solution.

Prints the machine, then per grid and model: median warm solve time (the whole
``FilmSolver.solve`` call; wall and thread CPU time), median sweeps, cold solve time (fresh
solver, p = 0), and the median time of a Newton-corrector-like re-solve of the same step with
the state moved by 1e-3 c (what an implicit integrator's later iterations see); plus the
first-call compile time (fresh NUMBA_CACHE_DIR) and the cached-load time, in subprocesses.

    .venv/bin/python bench/films.py            # table
    .venv/bin/python bench/films.py --json     # JSON list, one object per grid and model
    .venv/bin/python bench/films.py --kernel reference   # the original per-stage kernels
    .venv/bin/python bench/films.py --float64-only       # fast kernel without float32 sweeps
    .venv/bin/python bench/films.py --grid 64x16 --option omega=1.5   # one grid, a solver keyword

Three more rows mimic the coupled run-up (``run_coupled``): tol 1e-7 and, per step, the four
forward-difference Jacobian solves, at ε = 0.45 ± 0.15, at high eccentricity ε = 0.9 ± 0.05
and at ε = 0.98 ± 0.04 (up to 1.02: the surfaces overlap for part of the orbit, as a Newton
iterate past contact does); they report sweep-limit hits.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

GRIDS = ((32, 8), (64, 16), (128, 24))
MODELS = ("jfo", "reynolds")

R, C, LEN, MU = 4e-3, 15e-6, 5e-3, 6e-3
OMEGA_J = 100e3 * 2 * math.pi / 60
OMEGA_R = 0.35 * OMEGA_J
STEPS_PER_REV = 50


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


KERNEL = "fast"
SINGLE: dict[str, int | float | str] = {}  # FilmSolver keywords: --float64-only, --option


def make_solver(nx: int, nz: int, model: str, tol: float = 1e-6) -> FilmSolver:
    feeds = tuple(
        Feed(angle=k * math.pi / 2, pressure=3e5, width=1e-3 / R, axial_length=1e-3)
        for k in range(4)
    )
    return FilmSolver(
        FilmGeometry(R, C, LEN), FilmGrid(nx, nz), model, Supply(feeds=feeds), kernel=KERNEL,
        **{"tol": tol, **SINGLE},
    )  # fmt: skip


def orbit(
    n: int, eps0: float = 0.45, eps_amp: float = 0.15
) -> list[tuple[float, float, float, float, float]]:
    """(e_x, e_y, ė_x, ė_y, ring angle) for n steps, ε = eps0 + eps_amp sin(ω_a t)."""
    dt = 2 * math.pi / OMEGA_J / STEPS_PER_REV
    w = 0.5 * (OMEGA_J + OMEGA_R)
    wa = w / 1.3
    seq = []
    for k in range(n):
        t = k * dt
        eps = eps0 + eps_amp * math.sin(wa * t)
        deps = eps_amp * wa * math.cos(wa * t)
        ex, ey = eps * C * math.cos(w * t), eps * C * math.sin(w * t)
        dex = deps * C * math.cos(w * t) - w * ey
        dey = deps * C * math.sin(w * t) + w * ex
        seq.append((ex, ey, dex, dey, OMEGA_R * t))
    return seq


def _number(text: str) -> int | float | str:
    """A command-line value as int, else float, else the text itself."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def run_grid(
    nx: int, nz: int, model: str, n_steps: int = 600, rotating: bool = True
) -> dict[str, object]:
    dt = 2 * math.pi / OMEGA_J / STEPS_PER_REV
    seq = orbit(n_steps)
    if not rotating:
        seq = [(a, b, c, d, 0.0) for a, b, c, d, _ in seq]
    s = make_solver(nx, nz, model)
    ex, ey, dex, dey, rot = seq[0]
    t0 = time.perf_counter()
    r = s.solve(ex, ey, dex, dey, OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
    cold = time.perf_counter() - t0
    cold_its = r.iterations
    s.accept()
    times, cpu, its, newton, newton_its = [], [], [], [], []
    for k, (ex, ey, dex, dey, rot) in enumerate(seq[1:]):
        c0 = time.thread_time()
        t0 = time.perf_counter()
        r = s.solve(ex, ey, dex, dey, OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
        t1 = time.perf_counter()
        c1 = time.thread_time()
        # a Newton-corrector-like re-solve of the same step: state moved by 1e-3 c
        d = 1e-3 * C
        t2 = time.perf_counter()
        r2 = s.solve(
            ex + d, ey - d, dex + d / dt, dey - d / dt, OMEGA_J, OMEGA_R, MU, dt=dt,
            feed_rotation=rot,
        )  # fmt: skip
        t3 = time.perf_counter()
        s.solve(ex, ey, dex, dey, OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
        s.accept()
        if k >= STEPS_PER_REV:  # skip the first revolution (start-up transient)
            times.append(t1 - t0)
            cpu.append(c1 - c0)
            its.append(abs(r.iterations))
            newton.append(t3 - t2)
            newton_its.append(abs(r2.iterations))
    return {
        "grid": f"{nx}x{nz}",
        "kernel": KERNEL,
        "cavitation": model,
        "feeds": "rotating" if rotating else "fixed",
        "warm_median_us": round(statistics.median(times) * 1e6, 2),
        "warm_median_cpu_us": round(statistics.median(cpu) * 1e6, 2),
        "warm_p90_us": round(float(np.percentile(times, 90)) * 1e6, 2),
        "newton_resolve_median_us": round(statistics.median(newton) * 1e6, 2),
        "newton_resolve_iterations_median": statistics.median(newton_its),
        "cold_us": round(cold * 1e6, 1),
        "cold_iterations": cold_its,
        "iterations_median": statistics.median(its),
        "ns_per_node_sweep": round(
            statistics.median(times) * 1e9 / (nx * nz * max(statistics.median(its), 1)), 2
        ),
    }


def run_coupled(
    nx: int, nz: int, n_steps: int, eps0: float, eps_amp: float, tol: float = 1e-7
) -> dict[str, object]:
    """The film as the coupled run-up uses it (``full/films.py``): tol 1e-7, per step one
    transient solve plus the four forward-difference Jacobian solves (e_x, e_y by 1e-3 c;
    ė_x, ė_y by 1e-3 c·(Ω_J + Ω_R)/2; the run-up does them in ``films.batch.perturb_four``,
    here one by one between ``get_state``/``set_state``), then ``accept``.
    Rotating feeds, JFO, ε = eps0 ± eps_amp."""
    dt = 2 * math.pi / OMEGA_J / STEPS_PER_REV
    seq = orbit(n_steps, eps0, eps_amp)
    s = make_solver(nx, nz, "jfo", tol)
    de = 1e-3 * C
    dv = de * 0.5 * (OMEGA_J + OMEGA_R)
    times, its, ptimes, pits = [], [], [], []
    caps = 0
    eps_max = 0.0
    for k, (ex, ey, dex, dey, rot) in enumerate(seq):
        t0 = time.perf_counter()
        r = s.solve(ex, ey, dex, dey, OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
        t1 = time.perf_counter()
        caps += r.iterations < 0
        state = s.get_state()
        x0 = (ex, ey, dex, dey)
        for j, step in enumerate((de, de, dv, dv)):
            x = list(x0)
            x[j] += step
            t2 = time.perf_counter()
            r2 = s.solve(x[0], x[1], x[2], x[3], OMEGA_J, OMEGA_R, MU, dt=dt, feed_rotation=rot)
            t3 = time.perf_counter()
            caps += r2.iterations < 0
            if k >= STEPS_PER_REV:
                ptimes.append(t3 - t2)
                pits.append(abs(r2.iterations))
        s.set_state(state)
        s.accept()
        if k >= STEPS_PER_REV:
            times.append(t1 - t0)
            its.append(abs(r.iterations))
            eps_max = max(eps_max, math.hypot(ex, ey) / C)
    return {
        "grid": f"{nx}x{nz}",
        "kernel": KERNEL,
        "cavitation": "jfo",
        "feeds": "rotating",
        "case": f"coupled tol {tol:g}, eps {eps0:g}±{eps_amp:g}",
        "tol": tol,
        "eps_max": round(eps_max, 3),
        "warm_median_us": round(statistics.median(times) * 1e6, 2),
        "warm_p90_us": round(float(np.percentile(times, 90)) * 1e6, 2),
        "iterations_median": statistics.median(its),
        "iterations_max": max(its),
        "perturbed_median_us": round(statistics.median(ptimes) * 1e6, 2),
        "perturbed_iterations_median": statistics.median(pits),
        "perturbed_iterations_max": max(pits),
        "mean_solve_us": round((sum(times) + sum(ptimes)) / (len(times) + len(ptimes)) * 1e6, 2),
        "sweep_cap_hits": caps,
        "cold_us": None,
    }


_COMPILE_SNIPPET = (
    "import time;t=time.perf_counter();"
    "import bench.films as b;s=b.make_solver(32,8,'jfo');"
    "s.solve(-5e-6,0,0,0,b.OMEGA_J,b.OMEGA_R,b.MU);print(time.perf_counter()-t)"
)


def compile_times() -> tuple[float, float]:
    """(first call with an empty cache, first call with the cache filled) [s]."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        res = []
        for _ in range(2):
            out = subprocess.run(
                [sys.executable, "-c", _COMPILE_SNIPPET],
                env=env,
                cwd=root,
                capture_output=True,
                text=True,
                check=True,
            )
            res.append(float(out.stdout.strip().splitlines()[-1]))
    return res[0], res[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print a JSON list")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time runs")
    ap.add_argument("--kernel", choices=("fast", "reference"), default="fast")
    ap.add_argument("--float64-only", action="store_true",
                    help="fast kernel without its float32 sweeps (single_precision_tol 0)")
    ap.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                    help="a FilmSolver keyword for every solver, e.g. omega=1.5 (repeatable)")
    ap.add_argument("--grid", action="append", default=[], metavar="NXxNZ",
                    help="only these grids (repeatable; default 32x8, 64x16, 128x24)")
    a = ap.parse_args()
    for opt in a.option:
        name, _, value = opt.partition("=")
        SINGLE[name] = _number(value)
    grids = [tuple(int(v) for v in g.split("x")) for g in a.grid] or GRIDS
    global KERNEL
    KERNEL = a.kernel
    if a.float64_only:
        SINGLE["single_precision_tol"] = 0.0
    load0 = os.getloadavg()
    run_grid(32, 8, "jfo", 60)  # load/compile outside the timings
    rows = [
        run_grid(nx, nz, m, a.steps, rot)
        for rot in (True, False)
        for nx, nz in grids
        for m in MODELS
    ]
    coupled = [
        run_coupled(64, 16, a.steps, 0.45, 0.15),
        run_coupled(64, 16, a.steps, 0.9, 0.05),  # high eccentricity, ε up to 0.95
        run_coupled(64, 16, a.steps, 0.98, 0.04),  # ε up to 1.02: the surfaces overlap
    ]
    comp = None if a.no_compile else compile_times()
    load1 = os.getloadavg()
    if a.json:
        for r in rows + coupled:
            r["loadavg_1min_start_end"] = [round(load0[0], 2), round(load1[0], 2)]
            r["solver_options"] = dict(SINGLE)
            if comp:
                r["compile_first_call_s"] = round(comp[0], 2)
                r["cached_first_call_s"] = round(comp[1], 2)
        print(json.dumps(rows + coupled))
        return
    print(f"machine: {cpu_model()} ({os.cpu_count()} cpus); kernel {KERNEL}"
          f"{'; solver options ' + str(SINGLE) if SINGLE else ''}")
    print(f"load average (1 min) at start / end: {load0[0]:.2f} / {load1[0]:.2f}")
    print(
        f"{'feeds':>9} {'grid':>8} {'model':>9} {'warm µs':>9} {'cpu µs':>8} {'p90 µs':>8}"
        f" {'sweeps':>7} {'ns/node/sw':>10} {'cold µs':>10} {'cold sw':>8} {'newton µs':>9}"
        f" {'sw':>4}"
    )
    for r in rows:
        print(
            f"{r['feeds']:>9} {r['grid']:>8} {r['cavitation']:>9} {r['warm_median_us']:>9}"
            f" {r['warm_median_cpu_us']:>8} {r['warm_p90_us']:>8}"
            f" {r['iterations_median']:>7} {r['ns_per_node_sweep']:>10} {r['cold_us']:>10}"
            f" {r['cold_iterations']:>8} {r['newton_resolve_median_us']:>9}"
            f" {r['newton_resolve_iterations_median']:>4}"
        )
    print("coupled-run use (per step: 1 solve + 4 Jacobian solves; µs per solve call, medians):")
    print(
        f"{'case':>34} {'eps max':>7} {'base µs':>8} {'sweeps':>7} {'max':>5}"
        f" {'pert µs':>8} {'sweeps':>7} {'max':>5} {'mean µs':>8} {'cap hits':>8}"
    )
    for r in coupled:
        print(
            f"{r['case']:>34} {r['eps_max']:>7} {r['warm_median_us']:>8}"
            f" {r['iterations_median']:>7} {r['iterations_max']:>5}"
            f" {r['perturbed_median_us']:>8} {r['perturbed_iterations_median']:>7}"
            f" {r['perturbed_iterations_max']:>5} {r['mean_solve_us']:>8}"
            f" {r['sweep_cap_hits']:>8}"
        )
    if comp:
        print(f"first-call compile (empty cache): {comp[0]:.2f} s; with cache: {comp[1]:.2f} s")


if __name__ == "__main__":
    main()
