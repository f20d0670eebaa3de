"""A self-contained HTML report (plotly.js inlined from the plotly package, no network)."""

from __future__ import annotations

import html
import json
from typing import Any

from plotly.offline import get_plotlyjs


def _peaks_table(summary: dict[str, Any]) -> str:
    rows = []
    for p in summary.get("speed_points", []):
        for peak in p.get("peaks", []):
            rows.append(
                f"<tr><td>{p['speed_rpm']:.0f}</td><td>{html.escape(str(peak['location']))}</td>"
                f"<td>{html.escape(str(peak['label']))}</td><td>{peak['frequency_Hz']:.1f}</td>"
                f"<td>{peak['amplitude_mm_s']:.4g}</td></tr>"
            )
    return ("<table><tr><th>speed (rpm)</th><th>location</th><th>label</th>"
            "<th>frequency (Hz)</th><th>amplitude (mm/s)</th></tr>" + "".join(rows) + "</table>")


def _builds(summary: dict[str, Any]) -> str:
    """The engine build(s) that computed the points (``engine_builds``), with a warning when
    there are several: results may then differ by the whirl's scatter."""
    builds = [str(b) for b in summary.get("engine_builds", [])]
    if not builds:
        return "engine build not recorded"
    names = ", ".join(html.escape(b) for b in builds)
    if len(builds) == 1:
        return f"engine build {names}"
    return (f'<strong class="warn">engine builds {names}: the speed points were computed by '
            "different engine builds, which can differ by the whirl's scatter</strong>")


def render_report(title: str, summary: dict[str, Any], figures: dict[str, dict[str, Any]]) -> str:
    divs = "\n".join(f'<div class="fig" id="fig-{name}"></div>' for name in figures)
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{html.escape(title)} — Ringwhirl report</title>
<style>body{{font-family:system-ui,sans-serif;margin:2em;color:#222}}
.fig{{height:460px;margin-bottom:1em}} table{{border-collapse:collapse;font-size:13px}}
td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}} .warn{{color:#a40}}</style>
<script>{get_plotlyjs()}</script></head>
<body><h1>{html.escape(title)}</h1>
<p>Fidelity: {html.escape(str(summary.get("fidelity")))};
engine wall time {summary.get("wall_time_s", float("nan")):.1f} s;
{len(summary.get("speed_points", []))} speed points; {_builds(summary)}.</p>
{divs}
<h2>Spectral peaks</h2>{_peaks_table(summary)}
<script>const FIGS = {json.dumps(figures)};
for (const [name, fig] of Object.entries(FIGS)) {{
  Plotly.newPlot("fig-" + name, fig.data, fig.layout, {{responsive: true}});
}}</script></body></html>
"""
