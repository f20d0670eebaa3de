"""Campbell diagram from mode lists ({frequency_Hz, whirl, log_dec, body} per speed): markers by
whirl direction, unstable modes (log dec < 0) circled, 1X and ½X lines."""

from __future__ import annotations

from typing import Any


def campbell_from_modes(speeds_rpm: list[float], modes: list[list[dict[str, Any]]],
                        title: str) -> dict[str, Any]:
    data: list[dict[str, Any]] = []
    for whirl, symbol, colour in (("forward", "triangle-up", "#1f77b4"),
                                  ("backward", "triangle-down", "#d62728")):
        xs, ys, text = [], [], []
        for s, ms in zip(speeds_rpm, modes, strict=True):
            for m in ms:
                if m["whirl"] == whirl:
                    xs.append(s)
                    ys.append(m["frequency_Hz"])
                    text.append(f"{m.get('body', 'rotor')} mode, log dec {m['log_dec']:.3f}")
        data.append({"type": "scatter", "mode": "markers", "name": f"{whirl} whirl", "x": xs,
                     "y": ys, "text": text, "marker": {"symbol": symbol, "color": colour,
                                                        "size": 8}})
    ux = [s for s, ms in zip(speeds_rpm, modes, strict=True) for m in ms if m["log_dec"] < 0]
    uy = [m["frequency_Hz"] for ms in modes for m in ms if m["log_dec"] < 0]
    data.append({"type": "scatter", "mode": "markers", "name": "unstable (log dec < 0)",
                 "x": ux, "y": uy, "marker": {"symbol": "circle-open", "size": 15,
                                               "color": "black"}})
    top = max(speeds_rpm) if speeds_rpm else 1.0
    for order, name in ((1.0, "1X"), (0.5, "½X")):
        data.append({"type": "scatter", "mode": "lines", "name": name, "x": [0, top],
                     "y": [0, order * top / 60.0],
                     "line": {"dash": "dash" if order == 1 else "dot", "color": "#555"}})
    return {"data": data, "layout": {
        "title": {"text": title}, "margin": {"l": 60, "r": 20, "t": 40, "b": 90},
        "xaxis": {"title": {"text": "rotor speed (rpm)"}},
        "yaxis": {"title": {"text": "damped natural frequency (Hz)"}},
        "legend": {"orientation": "h", "y": -0.3}}}
