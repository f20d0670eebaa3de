"""Plotly figure dicts ({data, layout}) built from a run's stored summary and arrays.

Heatmaps and plain scatter only (no WebGL): a page shows many figures at once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

Figure = dict[str, Any]
_MARGIN = {"l": 60, "r": 20, "t": 40, "b": 90}
_LAYOUT: dict[str, Any] = {"margin": _MARGIN, "plot_bgcolor": "white",
                           "legend": {"orientation": "h", "y": -0.3}}
_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"]


def _layout(title: str, x: str, y: str, **extra: Any) -> dict[str, Any]:
    return {**_LAYOUT, "title": {"text": title}, "xaxis": {"title": {"text": x}},
            "yaxis": {"title": {"text": y}}, **extra}


def _subtitled(fig: Figure, text: str) -> Figure:
    """A subtitle under the figure's title (a short title fits a half-width panel)."""
    fig["layout"]["title"]["subtitle"] = {"text": text}
    fig["layout"]["margin"] = {**_MARGIN, "t": 64}
    return fig


def _cascade(key: str, where: str) -> Callable[[dict, dict], Figure]:
    def build(_summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
        f = arrays["frequencies_Hz"]
        s = arrays["speeds_rpm"]
        z = arrays[key]
        orders = []  # light grey: seen on the dark heatmap and on the white legend
        for order, name in ((1.0, "1X"), (0.5, "½X")):
            orders.append({"type": "scatter", "mode": "lines", "name": name,
                           "x": (order * s / 60.0).tolist(), "y": s.tolist(),
                           "line": {"color": "#d9d9d9", "dash": "dot", "width": 1}})
        heat = {"type": "heatmap", "x": f.tolist(), "y": s.tolist(), "z": z.tolist(),
                "colorscale": "Viridis", "colorbar": {"title": {"text": "mm/s"}},
                "name": "velocity", "hovertemplate": "%{x:.0f} Hz, %{y:.0f} rpm: "
                "%{z:.3g} mm/s<extra></extra>"}
        return {"data": [heat, *orders],
                "layout": _layout(f"Vibration velocity cascade, {where}",
                                  "frequency (Hz)", "rotor speed (rpm)",
                                  xaxis={"title": {"text": "frequency (Hz)"},
                                         "range": [0, float(f[-1])]})}
    return build


def _per_bearing(summary: dict, arrays: dict[str, np.ndarray], keys: list[tuple[str, str]],
                 title: str, ylabel: str) -> Figure:
    s = arrays["speeds_rpm"].tolist()
    names = summary.get("bearings", ["bearing 0", "bearing 1"])
    data = []
    for k, (key, label) in enumerate(keys):
        values = arrays[key]
        for b in range(values.shape[1]):
            data.append({"type": "scatter", "mode": "lines+markers", "x": s,
                         "y": values[:, b].tolist(), "name": f"{label}, {names[b]}",
                         "line": {"color": _COLOURS[b], "dash": "solid" if k == 0 else "dash"}})
    return {"data": data, "layout": _layout(title, "rotor speed (rpm)", ylabel)}


def _ring_speed_ratio(summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    return _per_bearing(summary, arrays, [("ring_speed_ratio", "RSR")],
                        "Ring speed ratio", "Ω_ring / Ω_rotor (–)")


def _peak_pressures(summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    return _per_bearing(summary, arrays, [("peak_pressure_inner_MPa", "inner film"),
                                          ("peak_pressure_outer_MPa", "outer film")],
                        "Peak film pressure", "p_max (MPa)")


def _peak_pressures_p99(summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    """The 99th percentile of the per-step film maximum: the trend without the single-step
    squeeze spikes that set the maxima near contact (docs/results_demo.md)."""
    fig = _per_bearing(summary, arrays, [("peak_pressure_inner_p99_MPa", "inner film"),
                                         ("peak_pressure_outer_p99_MPa", "outer film")],
                       "Peak film pressure (p99)", "p_max, 99th percentile (MPa)")
    return _subtitled(fig, "99th percentile of the per-step maximum: single-step spikes left out")


def _h_min(summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    return _per_bearing(summary, arrays, [("h_min_inner_um", "inner film"),
                                          ("h_min_outer_um", "outer film")],
                        "Minimum film thickness", "h_min (µm)")


def _waterfall(key: str, where: str) -> Callable[[dict, dict], Figure]:
    """Engineers' waterfall: one spectrum line per speed, drawn at its speed (2D, no WebGL)."""
    def build(_summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
        f = arrays["frequencies_Hz"]
        s = arrays["speeds_rpm"]
        z = arrays[key]
        zmax = float(np.nanmax(z)) if z.size else 1.0
        step = float(np.min(np.diff(s))) if s.size > 1 else max(float(s[0]), 1.0)
        scale = 0.9 * step / (zmax or 1.0)
        data = []
        for i in range(s.size):
            data.append({"type": "scatter", "mode": "lines", "x": f.tolist(),
                         "y": (s[i] + scale * z[i]).tolist(), "name": f"{s[i]:.0f} rpm",
                         "line": {"color": _COLOURS[i % len(_COLOURS)], "width": 1},
                         "customdata": z[i].tolist(), "showlegend": False,
                         "hovertemplate": f"{s[i]:.0f} rpm, " + "%{x:.0f} Hz: %{customdata:.3g}"
                         " mm/s<extra></extra>"})
        for order, name in ((1.0, "1X"), (0.5, "½X")):
            data.append({"type": "scatter", "mode": "lines", "name": name,
                         "x": (order * s / 60.0).tolist(), "y": s.tolist(),
                         "line": {"color": "#888", "dash": "dot", "width": 1}})
        layout = _layout(f"Waterfall, {where}", "frequency (Hz)",
                         "rotor speed (rpm) + amplitude",
                         xaxis={"title": {"text": "frequency (Hz)"}, "range": [0, float(f[-1])]})
        return _subtitled({"data": data, "layout": layout},
                          f"line height: {zmax:.3g} mm/s = {0.9 * step:.0f} rpm")
    return build


def _orbit_figure(orb: np.ndarray, s: np.ndarray, names: list[str], title: str) -> Figure:
    """One panel per bearing, one line per speed point (first, middle and last shown) of
    orb (n_s × 2 bearings × n_t × 2, µm)."""
    data = []
    for b in range(orb.shape[1]):
        for i in range(s.size):
            xy = orb[i, b]
            keep = ~np.isnan(xy).any(axis=1)
            data.append({"type": "scatter", "mode": "lines", "x": xy[keep, 0].tolist(),
                         "y": xy[keep, 1].tolist(), "name": f"{names[b]}, {s[i]:.0f} rpm",
                         "visible": True if i in (0, s.size // 2, s.size - 1) else "legendonly",
                         "xaxis": "x" if b == 0 else "x2", "yaxis": "y" if b == 0 else "y2",
                         "line": {"width": 1}})
    layout = _layout(title, "x (µm)", "y (µm)")
    layout.update({"grid": {"rows": 1, "columns": 2, "pattern": "independent"},
                   "xaxis": {"title": {"text": f"x (µm), {names[0]}"}},
                   "yaxis": {"title": {"text": "y (µm)"}, "scaleanchor": "x"},
                   "xaxis2": {"title": {"text": f"x (µm), {names[-1]}"}},
                   "yaxis2": {"scaleanchor": "x2"}})
    return {"data": data, "layout": layout}


def _orbits(summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    """Journal centre relative to the ring centre (µm): the inner film's orbit, bounded by the
    inner clearance (the engine records both centres in the fixed frame)."""
    rel = arrays["orbit_journal_um"] - arrays["orbit_ring_um"]
    return _orbit_figure(rel, arrays["speeds_rpm"],
                         summary.get("bearings", ["bearing 0", "bearing 1"]),
                         "Journal orbits in the ring bore (inner film)")


def _ring_orbits(summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    """Ring centre in the fixed frame (µm): the outer film's orbit, bounded by the outer
    clearance (an elastic housing's own bore motion, ~0.1 µm on the demo, is not subtracted)."""
    return _orbit_figure(arrays["orbit_ring_um"], arrays["speeds_rpm"],
                         summary.get("bearings", ["bearing 0", "bearing 1"]),
                         "Ring orbits in the housing bore (outer film)")


_BUILDERS: dict[str, tuple[tuple[str, ...], Callable[[dict, dict], Figure]]] = {
    "cascade_compressor": (("cascade_compressor_mm_s",),
                           _cascade("cascade_compressor_mm_s", "rotor, compressor end")),
    "cascade_turbine": (("cascade_turbine_mm_s",), _cascade("cascade_turbine_mm_s",
                                                            "rotor, turbine end")),
    "cascade_housing": (("cascade_housing_mm_s",),
                        _cascade("cascade_housing_mm_s", "housing output node (normal)")),
    "waterfall_housing": (("cascade_housing_mm_s",),
                          _waterfall("cascade_housing_mm_s", "housing output node (normal)")),
    "waterfall_compressor": (("cascade_compressor_mm_s",),
                             _waterfall("cascade_compressor_mm_s", "rotor, compressor end")),
    "ring_speed_ratio": (("ring_speed_ratio",), _ring_speed_ratio),
    "peak_pressures": (("peak_pressure_inner_MPa", "peak_pressure_outer_MPa"), _peak_pressures),
    "peak_pressures_p99": (("peak_pressure_inner_p99_MPa", "peak_pressure_outer_p99_MPa"),
                           _peak_pressures_p99),
    "h_min": (("h_min_inner_um", "h_min_outer_um"), _h_min),
    "orbits": (("orbit_journal_um", "orbit_ring_um"), _orbits),
    "ring_orbits": (("orbit_ring_um",), _ring_orbits),
}


def _housing_modes(summary: dict, _arrays: dict[str, np.ndarray]) -> Figure:
    """Table of the reduced housing's modes up to 1.5 × 6.4 kHz, and the highest retained."""
    h = summary["housing"]
    f = np.asarray(h["frequencies_Hz"])
    z = np.asarray(h["damping_ratio"])
    keep = np.flatnonzero(f <= 9600.0)
    cells = [[str(i + 1) for i in keep] + ["highest"],
             [f"{v:.1f}" for v in f[keep]] + [f"{h['highest_Hz']:.0f}"],
             [f"{v:.3f}" for v in z[keep]] + [""]]
    return {"data": [{"type": "table",
                      "header": {"values": ["mode", "frequency (Hz)", "damping ratio"]},
                      "cells": {"values": cells}}],
            "layout": {"title": {"text": f"Housing modes (FE DOFs {h.get('n_fe_dofs')}, reduced "
                                         f"to {h['n_coordinates']} coordinates)"}}}


def available(summary: dict, arrays: dict[str, np.ndarray]) -> list[str]:
    """Names of the figures this run's arrays can draw."""
    have = set(arrays)
    if "speeds_rpm" not in have:
        return []
    names = [name for name, (needs, _) in _BUILDERS.items() if set(needs) <= have
             and ("frequencies_Hz" in have or not name.startswith(("cascade", "waterfall")))]
    if summary.get("housing"):
        names.append("housing_modes")
    return names


def build(name: str, summary: dict, arrays: dict[str, np.ndarray]) -> Figure:
    if name == "housing_modes":
        return _housing_modes(summary, arrays)
    return _BUILDERS[name][1](summary, arrays)


def build_all(summary: dict, arrays: dict[str, np.ndarray]) -> dict[str, Figure]:
    return {name: build(name, summary, arrays) for name in available(summary, arrays)}


def overlay(labels: list[str], summaries: list[dict | None]) -> dict[str, Figure]:
    """Ring speed ratio and peak pressures of several runs on common axes."""
    rsr: list[dict] = []
    pp: list[dict] = []
    for i, (label, summary) in enumerate(zip(labels, summaries, strict=True)):
        if not summary:
            continue
        pts = summary["speed_points"]
        s = [p["speed_rpm"] for p in pts]
        colour = _COLOURS[i % len(_COLOURS)]
        names = summary.get("bearings", ["bearing 0", "bearing 1"])
        for b, dash in ((0, "solid"), (1, "dash")):
            rsr.append({"type": "scatter", "mode": "lines+markers", "x": s,
                        "y": [p["ring_speed_ratio"][b] for p in pts],
                        "name": f"{label} · {names[b]}", "line": {"color": colour, "dash": dash}})
            for film, sym in (("inner", "circle"), ("outer", "square")):
                pp.append({"type": "scatter", "mode": "lines+markers", "x": s,
                           "y": [p[f"peak_pressure_{film}_MPa"][b] for p in pts],
                           "name": f"{label} · {names[b]} {film}",
                           "marker": {"symbol": sym},
                           "line": {"color": colour, "dash": dash}})
    return {
        "ring_speed_ratio": {"data": rsr, "layout": _layout(
            "Ring speed ratio", "rotor speed (rpm)", "Ω_ring / Ω_rotor (–)")},
        "peak_pressures": {"data": pp, "layout": _layout(
            "Peak film pressure", "rotor speed (rpm)", "p_max (MPa)")},
    }
