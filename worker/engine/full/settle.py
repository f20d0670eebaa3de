"""When a held speed point has settled: its ring speeds and rotor vibration are stationary.

With ``analysis.full.max_settle_time_s`` set, a speed point settles for at least
``analysis.settle_time_s`` and then, window by window of settle_time_s/2, until it is steady
(or the maximum is reached): over the last two windows, the mean ring speed ratio Ω_R/Ω_J of
each bearing has changed by at most ``settle_ring_speed_tol`` and the RMS rotor velocity |v| at
each rotor end by at most ``settle_velocity_rms_tol`` (both relative to the last window).

Why both. The ring speed is the slow state: its spin-up time constant J_R/(∂T/∂Ω_R) is tens of
ms, and a whirl orbit changes the films' torques, so the ratio keeps drifting after the orbit
has grown. The RMS catches the orbit itself still growing from the static equilibrium while
the ring speed has not yet responded. Measured on the demo at 20 krpm from the static
equilibrium (unbalance faded in over 25 ms; 25 ms windows): at 50 ms the ring speed ratios had
changed by 0.2 % and 0.8 % from the window before but the RMS velocities by 76 % and 87 % (the
orbit grew 4× per window); the ratios then drifted 0.244 → 0.273 and 0.222 → 0.295 (3–11 %
per window) until ~125 ms and moved by 0–2.7 % per window after, while the compressor end's
RMS of the chaotic whirl kept scattering by 12–42 % (the turbine end's by 0–8 %). Hence the
defaults 1.5 % and 50 %; relative to the last window, 50 % flags an RMS growing more than 2×
per window.

From the static equilibrium the first test compares the window in which the unbalance fades in
(the first half of settle_time_s) with the next one; it almost always fails, so such a point
settles at least 1.5 settle_time_s (75 ms for the demo).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from worker.engine.full import record as R  # noqa: N812


@dataclass(frozen=True)
class SettleRule:
    """After the minimum settle, windows of ``n_window`` steps until steady, at most ``n_max``
    steps in all; ``om`` the shaft speed [rad/s]."""

    n_window: int
    n_max: int
    om: float
    ring_tol: float
    rms_tol: float


def window_measures(rows: np.ndarray, om: float) -> np.ndarray:
    """[mean Ω_R/Ω_J of bearing 0, 1; RMS |v| [m/s] at the compressor end, turbine end] of
    recorded rows (``record.py`` columns)."""
    rsr = [float(np.mean(R.bearing_column(rows, k, R.B_OMR))) / om for k in range(2)]
    rms = [float(np.sqrt(np.mean(rows[:, vx] ** 2 + rows[:, vx + 1] ** 2)))
           for vx in (R.C_VX0, R.C_VXN)]
    return np.array(rsr + rms)


def is_steady(prev: np.ndarray, last: np.ndarray, ring_tol: float, rms_tol: float) -> bool:
    """Whether two consecutive windows' :func:`window_measures` agree within the tolerances
    (relative to the last window; an RMS below 1 µm/s counts as at rest)."""
    d_ring = np.abs(last[:2] - prev[:2]) / np.maximum(np.abs(last[:2]), 1e-12)
    d_rms = np.abs(last[2:] - prev[2:]) / np.maximum(last[2:], 1e-6)
    return bool(np.all(d_ring <= ring_tol) and np.all(d_rms <= rms_tol))


def settled_after(rows: np.ndarray, rule: SettleRule) -> bool:
    """Whether the settle whose rows so far are ``rows`` (n ≥ 2 n_window) may end now."""
    w = rule.n_window
    n = rows.shape[0]
    return is_steady(window_measures(rows[n - 2 * w:n - w], rule.om),
                     window_measures(rows[n - w:n], rule.om), rule.ring_tol, rule.rms_tol)


def ring_speed_drift(rsr: np.ndarray) -> float:
    """Relative change of the mean ring speed ratio from the first to the second half of a
    recording (its stationarity; the settle test's measure over the recording)."""
    h = rsr.shape[0] // 2
    a, b = float(np.mean(rsr[:h])), float(np.mean(rsr[h:]))
    return (b - a) / b if b != 0.0 else 0.0
