"""Run the demo (full fidelity) and the seed's two studies on coarse settings; write tables and
Plotly figure JSON under docs/figures/ (kaleido/matplotlib are not available offline).

    .venv/bin/python examples/studies/run_studies.py [--grid 32x8] [--settle 0.01]
                                                     [--record 0.02] [--study-rpm 100000]
                                                     [--skip-demo] [--thermal [MODE]]
                                                     [--max-settle S]

``--thermal [MODE]``: film temperatures by heat balance (``analysis.full.thermal`` = MODE,
``effective_temperature`` (default) or ``thermal_network``) in every case; figures and tables
get the suffix ``_thermal`` (``_network`` for ``thermal_network``). ``--max-settle S``: each
point settles until steady, for at most S seconds (``analysis.full.max_settle_time_s``,
docs/engine_full.md *Settling*); outputs get the suffix ``_settled``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
FIG = ROOT / "docs" / "figures"


def _load(path: Path, a: argparse.Namespace, speeds: list[float] | None = None) -> dict:
    d = json.loads(path.read_text())
    nt, nz = (int(x) for x in a.grid.split("x"))
    d["analysis"].update(settle_time_s=a.settle, record_time_s=a.record)
    d["analysis"]["full"].update(inner_grid={"n_theta": nt, "n_z": nz},
                                 outer_grid={"n_theta": nt, "n_z": nz})
    if speeds is not None:
        d["operating"] = {"mode": "stepped", "speeds_rpm": speeds}
    if a.thermal:
        d["analysis"]["full"]["thermal"] = a.thermal
    if a.max_settle is not None:
        d["analysis"]["full"]["max_settle_time_s"] = a.max_settle
    return d


def _fmt(x: float | None, nd: int = 2) -> str:
    return "–" if x is None else f"{x:.{nd}f}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grid", default="32x8")
    ap.add_argument("--settle", type=float, default=0.01)
    ap.add_argument("--record", type=float, default=0.02)
    ap.add_argument("--study-rpm", type=float, default=100000.0)
    ap.add_argument("--skip-demo", action="store_true")
    ap.add_argument("--thermal", nargs="?", const="effective_temperature", default=None,
                    choices=["effective_temperature", "thermal_network"])
    ap.add_argument("--max-settle", type=float, default=None)
    a = ap.parse_args()
    sfx = {None: "", "effective_temperature": "_thermal", "thermal_network": "_network"}[a.thermal]
    sfx += "" if a.max_settle is None else "_settled"
    from backend.spec.design import Design
    from worker.engine.runup import EngineFailure, run_runup, run_speed_point

    FIG.mkdir(parents=True, exist_ok=True)
    lines: list[str] = [f"settings: grid {a.grid}, settle {a.settle} s, record {a.record} s"
                        + (f", film temperatures: {a.thermal}" if a.thermal else "")
                        + ("" if a.max_settle is None else
                           f", settled until steady (at most {a.max_settle} s)") + "\n"]
    if not a.skip_demo:
        t0 = time.perf_counter()
        d = Design.model_validate(_load(ROOT / "examples/demo_turbocharger_full.json", a))
        try:
            res = run_runup(d)
            pts = res.points
            note = ""
        except EngineFailure as exc:
            pts = exc.completed
            note = f"\nrun failed: {exc.reason}\n"
        lines.append(f"## Demo run-up ({time.perf_counter() - t0:.0f} s wall)\n{note}")
        lines.append("| rpm | p_in max MPa (C/T) | p_in p99 | p_out max MPa (C/T) | p_out p99 "
                     "| h_min in µm | RSR (C/T) "
                     "| housing 1X mm/s | housing subsync max mm/s | largest housing peak |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|")
        for p in pts:
            hp = [q for q in p.peaks if q["location"] == "housing"]
            top = max(hp, key=lambda q: q["amplitude_mm_s"]) if hp else None
            p99_in = p.extra_per_bearing["peak_pressure_inner_p99_MPa"]
            p99_out = p.extra_per_bearing["peak_pressure_outer_p99_MPa"]
            lines.append(
                f"| {p.speed_rpm:.0f} | {p.peak_pressure_inner_MPa[0]:.2f} / "
                f"{p.peak_pressure_inner_MPa[1]:.2f} | {p99_in[0]:.2f} / {p99_in[1]:.2f} | "
                f"{p.peak_pressure_outer_MPa[0]:.2f} / "
                f"{p.peak_pressure_outer_MPa[1]:.2f} | {p99_out[0]:.2f} / {p99_out[1]:.2f} | "
                f"{p.h_min_inner_um[0]:.2f} / "
                f"{p.h_min_inner_um[1]:.2f} | {p.ring_speed_ratio[0]:.3f} / "
                f"{p.ring_speed_ratio[1]:.3f} | {_fmt(p.housing_velocity_1x_mm_s, 3)} | "
                f"{_fmt(p.housing_velocity_subsync_max_mm_s, 3)} | "
                + (f"{top['label']} {top['frequency_Hz']:.0f} Hz {top['amplitude_mm_s']:.3f}"
                   if top else "–") + " |")
        if pts:
            freqs = pts[0].frequencies_Hz.tolist()
            fig = {"data": [{"type": "heatmap", "x": freqs, "y": [p.speed_rpm for p in pts],
                             "z": [p.spectrum_housing_mm_s.tolist() for p in pts
                                   if p.spectrum_housing_mm_s is not None],
                             "colorbar": {"title": "mm/s"}}],
                   "layout": {"title": "Housing velocity waterfall (demo, full)",
                              "xaxis": {"title": "frequency (Hz)"},
                              "yaxis": {"title": "speed (rpm)"}}}
            (FIG / f"demo_housing_waterfall{sfx}.json").write_text(json.dumps(fig))
            fig = {"data": [{"type": "scatter", "x": [p.speed_rpm for p in pts],
                             "y": [p.peak_pressure_inner_MPa[k] for p in pts],
                             "name": f"inner, bearing {k}"} for k in range(2)]
                   + [{"type": "scatter", "x": [p.speed_rpm for p in pts],
                       "y": [p.peak_pressure_outer_MPa[k] for p in pts],
                       "name": f"outer, bearing {k}"} for k in range(2)],
                   "layout": {"title": "Peak film pressure vs speed",
                              "xaxis": {"title": "speed (rpm)"},
                              "yaxis": {"title": "MPa"}}}
            (FIG / f"demo_peak_pressure{sfx}.json").write_text(json.dumps(fig))
    for title, files in (
        ("Unbalance study", [f"unbalance_{u}gmm.json" for u in (0.05, 0.1, 0.2, 0.4)]),
        ("Outer clearance study", [f"outer_clearance_{c}um.json" for c in (30, 25, 20, 15)]),
    ):
        lines.append(f"\n## {title} at {a.study_rpm:.0f} rpm (from the static equilibrium)\n")
        lines.append("| case | housing 1X mm/s | housing subsync max mm/s | compressor 1X mm/s "
                     "| ε_out max (C/T) | largest housing peaks |")
        lines.append("|---|---|---|---|---|---|")
        spectra = []
        for f in files:
            d = Design.model_validate(_load(ROOT / "examples/studies" / f, a, [a.study_rpm]))
            try:
                p = run_speed_point(d, 0)
            except EngineFailure as exc:
                lines.append(f"| {f} | failed: {exc.reason} | | | | |")
                continue
            hp = sorted((q for q in p.peaks if q["location"] == "housing"),
                        key=lambda q: -q["amplitude_mm_s"])[:3]
            lines.append(
                f"| {f[:-5]} | {_fmt(p.housing_velocity_1x_mm_s, 3)} | "
                f"{_fmt(p.housing_velocity_subsync_max_mm_s, 3)} | "
                f"{p.rotor_velocity_1x_mm_s['compressor']:.2f} | "
                f"{p.eccentricity_outer_max[0]:.2f} / {p.eccentricity_outer_max[1]:.2f} | "
                + ", ".join(f"{q['label']} {q['frequency_Hz']:.0f} Hz {q['amplitude_mm_s']:.3f}"
                            for q in hp) + " |")
            spectra.append({"type": "scatter", "name": f[:-5],
                            "x": p.frequencies_Hz.tolist(),
                            "y": (p.spectrum_housing_mm_s.tolist()
                                  if p.spectrum_housing_mm_s is not None else [])})
            print(lines[-1], flush=True)
        fig = {"data": spectra, "layout": {"title": f"{title}: housing spectrum",
                                           "xaxis": {"title": "Hz"},
                                           "yaxis": {"title": "mm/s"}}}
        slug = title.split()[0].lower() if "Unbalance" in title else "outer_clearance"
        (FIG / f"study_{slug}_housing_spectra{sfx}.json").write_text(json.dumps(fig))
    (FIG / f"results_tables{sfx}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
