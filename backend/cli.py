"""The ``ringwhirl`` command: local runs with no server, the server and worker, submission,
and the engine's single-purpose tools (film solve, rotor modes). Bad input exits 2."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from pydantic import ValidationError

from backend.spec import Design, format_errors

EXIT_BAD_INPUT = 2


def _fail(msg: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    print(f"ringwhirl: {msg}", file=sys.stderr)
    raise SystemExit(code)


def _read_json(path: str) -> Any:
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        _fail(f"{path}: no such file")
    except json.JSONDecodeError as exc:
        _fail(f"{path}: not valid JSON: {exc}")
    except (OSError, UnicodeDecodeError) as exc:
        _fail(f"{path}: cannot be read: {exc}")


def load_design(path: str, fidelity: str | None = None) -> Design:
    raw = _read_json(path)
    if not isinstance(raw, dict):
        _fail(f"{path}: a design must be a JSON object, not {type(raw).__name__}")
    if fidelity and isinstance(raw.setdefault("analysis", {}), dict):
        raw["analysis"]["fidelity"] = fidelity
    try:
        return Design.model_validate(raw)
    except ValidationError as exc:
        _fail(f"{path}: invalid design\n{format_errors(exc)}")


# --------------------------------------------------------------------------- run
def cmd_run(args: argparse.Namespace) -> int:
    design = load_design(args.design, args.fidelity)
    if design.housing.model == "npz" and design.housing.npz_sha256:
        _fail(f"housing.npz_sha256 = {design.housing.npz_sha256!r}: an uploaded housing is "
              "read by the service's workers; for a local run give housing.npz_path")

    from backend.figures.runup import build_all
    from backend.report import render_report
    from worker.engine.runup import EngineFailure, RunCancelled, run_runup

    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _fail(f"--out = {args.out!r}: cannot be used as a results folder ({exc})")
    n = len(design.speed_points_rpm())
    if args.workers < 1:
        _fail(f"--workers = {args.workers}: must be at least 1")
    if args.workers > 1 and design.operating.mode != "stepped":
        _fail(f"--workers = {args.workers}: needs a stepped run-up "
              f"(operating.mode = {design.operating.mode!r})")

    def on_point(i: int, n_points: int, point: Any) -> None:
        print(f"  speed point {i + 1}/{n_points}: {point.speed_rpm:.0f} rpm done", flush=True)

    print(f"ringwhirl: running {design.name!r} ({n} speed point{'' if n == 1 else 's'}, "
          f"fidelity {design.analysis.fidelity})", flush=True)
    from worker.engine.warmup import warm_up

    # kernels from the disk cache (filled in a child process): the same result on a cold cache
    warm_up(full=design.analysis.fidelity == "full")
    from worker.housing_store import BUILDING, housing_cache_file

    housing = housing_cache_file(design)
    if housing is not None and not housing.exists():  # (~45 s before the first point)
        print(f"  {BUILDING}", flush=True)
    t0 = time.perf_counter()
    code = 0
    try:
        if args.workers > 1:
            from worker.engine.parallel import run_points_parallel

            result = run_points_parallel(design, args.workers, on_point)
        else:
            result = run_runup(design, on_point=on_point)
    except NotImplementedError as exc:
        _fail(f"not available: {exc}", 1)
    except (EngineFailure, RunCancelled) as exc:
        from worker.partial import partial_result

        print(f"ringwhirl: run failed: {exc}", file=sys.stderr)
        partial = partial_result(design, exc, time.perf_counter() - t0)
        code = 1
        if partial is None:
            return code
        result = partial
    summary, arrays = result.summary(), result.arrays()
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    np.savez_compressed(out / "arrays.npz", **arrays)  # type: ignore[arg-type]
    arr_dir = out / "arrays"
    arr_dir.mkdir(exist_ok=True)
    for name, arr in arrays.items():
        flat = arr.reshape(arr.shape[0], -1) if arr.ndim > 1 else arr[:, None]
        np.savetxt(arr_dir / f"{name}.csv", flat, delimiter=",", fmt="%.9g",
                   header=f"{name} shape={list(arr.shape)}")
    figures = build_all(summary, arrays)
    if not args.no_structure:
        from backend.figures.structure import structure_report

        figures.update(structure_report(design.model_dump())["figures"])
    (out / "report.html").write_text(render_report(design.name, summary, figures))
    print(f"ringwhirl: wrote {out}/summary.json, arrays/, report.html "
          f"in {time.perf_counter() - t0:.1f} s", flush=True)
    return code


# --------------------------------------------------------------------------- service
def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    uvicorn.run("backend.app:create_app", factory=True, host=args.host, port=args.port,
                log_level="info")
    return 0


def cmd_worker(args: argparse.Namespace) -> int:
    from worker.celery_app import celery_app

    argv = ["worker", "--loglevel", args.loglevel, "--queues", "runs", "--pool", "prefork",
            "--concurrency", str(args.concurrency), "--without-gossip", "--without-mingle"]
    if args.hostname:
        argv += ["--hostname", args.hostname]
    celery_app.worker_main(argv)
    return 0


def cmd_db_upgrade(_args: argparse.Namespace) -> int:
    from backend.db.migrate import upgrade
    from backend.settings import get_settings

    url = get_settings().resolved_database_url()
    upgrade(url)
    print(f"ringwhirl: database at head ({url.split('@')[-1]})")
    return 0


def cmd_submit(args: argparse.Namespace) -> int:
    import httpx

    from backend.db.repo import ACTIVE

    design = load_design(args.design, args.fidelity)
    base = args.server.rstrip("/")
    spec = _read_json(args.design)
    try:
        with httpx.Client(base_url=base, timeout=30) as client:
            if design.housing.model == "npz" and design.housing.npz_path:
                spec = _with_uploaded_housing(client, spec, design.housing.npz_path)
            r = client.post("/api/v1/designs", json={"name": design.name, "spec": spec})
            if r.status_code == 422:
                _fail("server rejected the design:\n" + "\n".join(
                    d["msg"] for d in r.json()["detail"]))
            r.raise_for_status()
            design_id = r.json()["id"]
            body: dict[str, Any] = {"fidelity": args.fidelity} if args.fidelity else {}
            if args.fan_out:
                body["fan_out"] = True
            rr = client.post(f"/api/v1/designs/{design_id}/runs", json=body)
            if rr.status_code == 422:
                _fail("server rejected the run request:\n" + "\n".join(
                    d["msg"] for d in rr.json()["detail"]))
            rr.raise_for_status()
            run = rr.json()
            print(json.dumps({"design_id": design_id, "run_id": run["id"],
                              "dashboard": f"{base}/#/runs/{run['id']}"}), flush=True)
            if not args.wait:
                return 0
            said = ""
            while run["status"] in ACTIVE:
                time.sleep(1.0)
                got = client.get(f"/api/v1/runs/{run['id']}")
                got.raise_for_status()
                run = got.json()
                p = run["progress"]
                line = (f"  {run['status']}: {p['points_done']}/{p['n_points']} speed points"
                        + (f" ({p['phase']})" if p.get("phase") else ""))
                if line != said:  # (a line when something changed, not one per poll)
                    print(line, file=sys.stderr, flush=True)
                    said = line
    except (httpx.HTTPError, ValueError) as exc:  # ValueError: a reply that is not JSON
        _fail(f"{base}: {exc}", 1)
    print(json.dumps(run), flush=True)
    return 0 if run["status"] == "succeeded" else 1


def _with_uploaded_housing(client: Any, spec: dict[str, Any], npz_path: str) -> dict[str, Any]:
    """Upload the design's local housing file (the service accepts no paths) and name it by
    its SHA-256 in the spec that is sent (the file on disk is left as it is)."""
    path = Path(npz_path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        _fail(f"housing.npz_path = {npz_path!r}: cannot be read ({exc})")
    r = client.post("/api/v1/housings", content=data, params={"name": path.name[:200]},
                    headers={"Content-Type": "application/octet-stream"}, timeout=300)
    if r.status_code == 422:
        _fail(f"housing.npz_path = {npz_path!r}: server rejected the housing:\n" + "\n".join(
            d["msg"] for d in r.json()["detail"]))
    r.raise_for_status()
    sha = r.json()["sha256"]
    print(f"ringwhirl: housing {path.name} uploaded as {sha}", file=sys.stderr, flush=True)
    housing = {k: v for k, v in spec["housing"].items() if k != "npz_path"}
    return {**spec, "housing": {**housing, "npz_sha256": sha}}


# --------------------------------------------------------------------------- engine tools
def cmd_film_solve(args: argparse.Namespace) -> int:
    from worker.engine.films.problem import ProblemError, solve_problem

    problem = _read_json(args.problem)
    try:
        print(json.dumps(solve_problem(problem)))
    except ProblemError as exc:
        _fail(f"{args.problem}: {exc}")
    return 0


def cmd_rotor_modes(args: argparse.Namespace) -> int:
    from worker.engine.rotor.cli_modes import RotorSpecError, rotor_modes

    design = _read_json(args.design)
    try:
        speeds = [float(s) for s in args.speeds_rpm.split(",") if s.strip()]
    except ValueError:
        _fail(f"--speeds-rpm = {args.speeds_rpm!r}: must be comma-separated numbers")
    if args.supports == "films":
        return _film_modes(args.design, speeds)
    try:
        print(json.dumps(rotor_modes(design, speeds, args.supports)))
    except RotorSpecError as exc:
        _fail(f"{args.design}: {exc}")
    return 0


def _film_modes(path: str, speeds: list[float]) -> int:
    """Modes of rotor + rings on the films linearized at equilibrium (needs a whole design)."""
    from worker.engine.full.linearized import film_supported_modes

    design = load_design(path)
    if any(s <= 0 for s in speeds):
        _fail("--speeds-rpm: every speed must be > 0 with --supports films (no film at rest)")
    try:
        modes = film_supported_modes(design, speeds)
    except ValueError as exc:
        _fail(f"--speeds-rpm: {exc}")
    except RuntimeError as exc:
        _fail(f"no static equilibrium: {exc}", 1)
    print(json.dumps({"speeds_rpm": speeds, "supports": "films", "modes": modes}))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ringwhirl", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a design locally (no server) and write results")
    r.add_argument("design")
    r.add_argument("--out", required=True)
    r.add_argument("--fidelity", choices=["quick", "full"])
    r.add_argument("--no-structure", action="store_true",
                   help="leave the Campbell diagrams and mode shapes out of report.html")
    r.add_argument("--workers", type=int, default=1,
                   help="run the speed points as independent jobs on N local processes "
                        "(each from the static equilibrium, as the service's fan-out)")
    r.set_defaults(func=cmd_run)

    s = sub.add_parser("serve", help="serve the API and dashboard")
    s.add_argument("--host", default="127.0.0.1")
    s.add_argument("--port", type=int, default=8000)
    s.set_defaults(func=cmd_serve)

    w = sub.add_parser("worker", help="start a Celery worker for runs")
    w.add_argument("--concurrency", type=int, default=1)
    w.add_argument("--loglevel", default="info")
    w.add_argument("--hostname", help="Celery node name, e.g. gpu1@%%h")
    w.set_defaults(func=cmd_worker)

    db = sub.add_parser("db", help="database maintenance")
    dbs = db.add_subparsers(dest="db_command", required=True)
    dbs.add_parser("upgrade", help="apply migrations").set_defaults(func=cmd_db_upgrade)

    sm = sub.add_parser("submit", help="submit a design to a server")
    sm.add_argument("design")
    sm.add_argument("--server", default="http://127.0.0.1:8000")
    sm.add_argument("--fidelity", choices=["quick", "full"])
    sm.add_argument("--wait", action="store_true")
    sm.add_argument("--fan-out", action="store_true",
                    help="stepped run-ups: one task per speed point, on any idle worker")
    sm.set_defaults(func=cmd_submit)

    f = sub.add_parser("film", help="oil-film tools")
    fs = f.add_subparsers(dest="film_command", required=True)
    fsolve = fs.add_parser("solve", help="solve one film problem, print JSON")
    fsolve.add_argument("problem")
    fsolve.set_defaults(func=cmd_film_solve)

    ro = sub.add_parser("rotor", help="rotor tools")
    ros = ro.add_subparsers(dest="rotor_command", required=True)
    rm = ros.add_parser("modes", help="damped modes vs speed, print JSON")
    rm.add_argument("design")
    rm.add_argument("--speeds-rpm", default="0,100000,200000")
    rm.add_argument("--supports", default="linear", choices=["linear", "none", "films"],
                    help="linear: the rotor's supports; none: free-free; films: the floating-"
                    "ring films linearized at the static equilibrium (needs a whole design)")
    rm.set_defaults(func=cmd_rotor_modes)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
