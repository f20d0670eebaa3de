"""Plotly figure dicts ({data, layout}) for the structural results: Campbell diagram, rotor mode
shapes, housing mode table. Plain dicts, no plotly import needed; JSON-serializable."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from worker.engine.housing.interface import ReducedHousing
from worker.engine.linear import CampbellResult

_FWD, _BWD = "#1f77b4", "#d62728"


def _f(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def campbell_figure(res: CampbellResult, max_frequency_Hz: float | None = None) -> dict:
    """Damped natural frequency vs speed, forward/backward whirl markers (hover: log dec),
    the 1X line and the critical speeds."""
    speeds = [float(s) for s in res.speeds_rpm]
    table = res.frequency_table()
    data: list[dict] = []
    for i in range(table.shape[1]):
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": speeds,
                "y": [_f(v) for v in table[:, i]],
                "line": {"color": "#bbbbbb", "width": 1},
                "hoverinfo": "skip",
                "showlegend": False,
            }
        )
    for whirl, colour, symbol in (
        ("forward", _FWD, "triangle-up"),
        ("backward", _BWD, "triangle-down"),
    ):
        xs, ys, text = [], [], []
        for s, ms in zip(speeds, res.modes, strict=True):
            for m in ms:
                if m.whirl == whirl:
                    xs.append(s)
                    ys.append(m.frequency_Hz)
                    text.append(f"log dec {m.log_dec:.3f}")
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "name": f"{whirl} whirl",
                "x": xs,
                "y": ys,
                "text": text,
                "marker": {"color": colour, "symbol": symbol, "size": 7},
                "hovertemplate": "%{x:.0f} rpm<br>%{y:.1f} Hz<br>%{text}<extra></extra>",
            }
        )
    smax = max(speeds) if speeds else 0.0
    data.append(
        {
            "type": "scatter",
            "mode": "lines",
            "name": "1X",
            "x": [0.0, smax],
            "y": [0.0, smax / 60.0],
            "line": {"color": "black", "dash": "dash"},
        }
    )
    if res.critical_speeds:
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "name": "critical speeds",
                "x": [c.speed_rpm for c in res.critical_speeds],
                "y": [c.speed_rpm / 60.0 for c in res.critical_speeds],
                "text": [f"{c.whirl}, log dec {c.log_dec:.3f}" for c in res.critical_speeds],
                "marker": {"color": "black", "symbol": "circle-open", "size": 12},
                "hovertemplate": "%{x:.0f} rpm<br>%{text}<extra></extra>",
            }
        )
    ymax = max_frequency_Hz or (float(np.nanmax(table)) * 1.05 if table.size else 1.0)
    layout = {
        "title": {"text": "Campbell diagram"},
        "xaxis": {"title": {"text": "rotor speed (rpm)"}},
        "yaxis": {"title": {"text": "damped natural frequency (Hz)"}, "range": [0, ymax]},
        "legend": {"orientation": "h"},
    }
    return {"data": data, "layout": layout}


def mode_shape_figure(
    res: CampbellResult, speed_index: int = 0, mode_indices: Sequence[int] | None = None
) -> dict:
    """Rotor mode shapes at one speed: the x deflection along the rotor (phase-aligned real
    part, normalized to unit peak), one line per mode, labelled with frequency and whirl."""
    modes = res.modes[speed_index]
    idx = list(mode_indices) if mode_indices is not None else list(range(min(6, len(modes))))
    z_mm = [float(v) for v in res.node_z * 1e3]
    data = []
    for i in idx:
        m = modes[i]
        ux = m.shape[0::4]
        k = int(np.argmax(np.abs(ux)))
        ux = ux * np.exp(-1j * np.angle(ux[k])) if abs(ux[k]) > 0 else ux
        y = ux.real / (np.max(np.abs(ux.real)) or 1.0)
        data.append(
            {
                "type": "scatter",
                "mode": "lines+markers",
                "x": z_mm,
                "y": [float(v) for v in y],
                "name": f"{m.frequency_Hz:.0f} Hz {m.whirl}",
            }
        )
    speed = float(res.speeds_rpm[speed_index])
    layout = {
        "title": {"text": f"Rotor mode shapes at {speed:.0f} rpm"},
        "xaxis": {"title": {"text": "axial position from compressor end (mm)"}},
        "yaxis": {"title": {"text": "normalized deflection x"}, "range": [-1.1, 1.1]},
    }
    return {"data": data, "layout": layout}


def housing_mode_table(h: ReducedHousing, max_frequency_Hz: float = 9600.0) -> dict:
    """Table of the reduced housing's modes up to ``max_frequency_Hz`` plus the highest
    retained frequency and model sizes."""
    f = h.frequencies_Hz
    keep = np.flatnonzero(f <= max_frequency_Hz)
    zeta = np.diag(h.D)[keep] / (2 * np.maximum(2 * np.pi * f[keep], 1e-30))
    info = h.info
    rows = [
        [str(i + 1) for i in keep] + ["highest"],
        [f"{v:.1f}" for v in f[keep]] + [f"{h.highest_frequency_Hz:.0f}"],
        [f"{v:.3f}" for v in zeta] + [""],
    ]
    title = f"Housing modes (FE DOFs {info.get('n_fe_dofs', '?')}, reduced to {h.n} coords)"
    return {
        "data": [
            {
                "type": "table",
                "header": {"values": ["mode", "frequency (Hz)", "damping ratio"]},
                "cells": {"values": rows},
            }
        ],
        "layout": {"title": {"text": title}},
    }
