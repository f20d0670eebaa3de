"""Amplitude spectra and peak labelling of rotor vibration velocity.

Spectrum: mean removed, periodic Hann window w, single-sided amplitude |X_k| · 2 / Σw
(DC: / Σw), so a pure sine of amplitude A on a bin reads A (off-bin Hann scalloping: up to
−1.42 dB / 15 % low).
Per location the reported spectrum is max(|X_x|, |X_y|) bin by bin: what the worse of two
orthogonal probes would read (a circular orbit of velocity amplitude V reads V).

Labels (per peak, frequency f, 1X frequency f₁ = Ω/2π, bin width Δf):
    "1X"           |f − f₁| ≤ 2 Δf
    "<k>X"         |f − k f₁| ≤ 2 Δf, k = 2…8
    "inner_whirl"  within ±15 % of ½(Ω_J + Ω_R)/2π for either bearing
    "outer_whirl"  within ±15 % of ½ Ω_R/2π for either bearing
    "engine_order_<k>"  within 1 Δf of k Ω_e/2π (foundation excitation, full fidelity)
    "other"        otherwise
(1X and <k>X win first; then, of the whirl bands and engine orders that match, the one whose
centre is nearest to f. Whirl bands are wide on purpose: the film whirl ratio of a loaded
short bearing falls below ½.)
"""

from __future__ import annotations

from typing import Any

import numpy as np

WHIRL_TOL = 0.15


def amplitude_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed, amplitude-corrected single-sided spectrum of ``x`` sampled at ``fs`` Hz."""
    x = np.asarray(x, dtype=float)
    n = x.size
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)  # periodic (DFT-even) Hann
    if n == 1:
        w = np.ones(1)
    X = np.fft.rfft((x - x.mean()) * w)
    amp = np.abs(X) * (2.0 / w.sum())
    amp[0] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), amp


def location_spectrum(vx: np.ndarray, vy: np.ndarray, fs: float,
                      n_f: int) -> np.ndarray:
    """max(|X_x|, |X_y|) of two orthogonal velocity signals, the first ``n_f`` bins."""
    _, ax = amplitude_spectrum(vx, fs)
    _, ay = amplitude_spectrum(vy, fs)
    out = np.zeros(n_f)
    m = min(n_f, ax.size)
    out[:m] = np.maximum(ax[:m], ay[:m])
    return out


def find_peaks(amp: np.ndarray, *, rel: float = 0.03, floor: float = 1e-3,
               max_peaks: int = 8) -> list[int]:
    """Indices of local maxima ≥ max(rel · max(amp), floor), largest first (DC excluded)."""
    if amp.size < 3:
        return []
    thr = max(rel * float(amp[1:].max()), floor)
    a = amp
    idx = [i for i in range(1, a.size - 1) if a[i] >= thr and a[i] >= a[i - 1] and a[i] > a[i + 1]]
    idx.sort(key=lambda i: -a[i])
    return idx[:max_peaks]


def label_frequency(f: float, f1x: float, df: float, inner_whirl_Hz: list[float],
                    outer_whirl_Hz: list[float],
                    engine_orders_Hz: dict[str, float] | None = None) -> str:
    """Label of a spectral peak at ``f`` (rules in the module docstring)."""
    tol = 2.0 * df
    if abs(f - f1x) <= tol:
        return "1X"
    for k in range(2, 9):
        if abs(f - k * f1x) <= tol:
            return f"{k}X"
    candidates = [(abs(f - fw), "inner_whirl") for fw in inner_whirl_Hz
                  if abs(f - fw) <= WHIRL_TOL * fw]
    candidates += [(abs(f - fw), "outer_whirl") for fw in outer_whirl_Hz
                   if abs(f - fw) <= WHIRL_TOL * fw]
    candidates += [(abs(f - fe), name) for name, fe in (engine_orders_Hz or {}).items()
                   if abs(f - fe) <= df]
    return min(candidates)[1] if candidates else "other"


def labelled_peaks(freqs: np.ndarray, spectra_by_location: list[tuple[str, np.ndarray]],
                   f1x: float, ring_speed_ratios: list[float],
                   engine_orders_Hz: dict[str, float] | None = None) -> list[dict[str, Any]]:
    """Peaks of each location's spectrum, labelled against 1X and the whirl frequencies of every
    bearing: inner ½(Ω_J + Ω_R), outer ½Ω_R (analytic.md, floating-ring kinematics)."""
    df = float(freqs[1] - freqs[0]) if freqs.size > 1 else 1.0
    f_in = [0.5 * (1.0 + r) * f1x for r in ring_speed_ratios]
    f_out = [0.5 * r * f1x for r in ring_speed_ratios]
    peaks = []
    for loc, amp in spectra_by_location:
        for i in find_peaks(amp):
            f = float(freqs[i])
            peaks.append({"frequency_Hz": f, "amplitude_mm_s": float(amp[i]),
                          "label": label_frequency(f, f1x, df, f_in, f_out,
                                                   engine_orders_Hz),
                          "location": loc})
    return peaks


def amplitude_near(freqs: np.ndarray, amp: np.ndarray, f: float, n_bins: int = 1) -> float:
    """Largest amplitude within ± ``n_bins`` bins of ``f``."""
    if freqs.size == 0:
        return 0.0
    df = freqs[1] - freqs[0] if freqs.size > 1 else 1.0
    k = int(round(f / df))
    lo, hi = max(k - n_bins, 0), min(k + n_bins + 1, amp.size)
    return float(amp[lo:hi].max()) if hi > lo else 0.0


def order_spectrum(angle: np.ndarray, v: np.ndarray, n_rev: int,
                   samples_per_rev: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """Order-tracked amplitude spectrum: ``v`` resampled (linear) at uniform rotor angle over
    the last ``n_rev`` whole revolutions of the unwrapped ``angle`` (rad), then Hann-windowed
    and amplitude-corrected as :func:`amplitude_spectrum`; the axis is in orders (k / n_rev)."""
    th_end = float(angle[-1])
    m = samples_per_rev * n_rev
    th = th_end - 2.0 * np.pi * n_rev + 2.0 * np.pi * np.arange(m) / samples_per_rev
    vg = np.interp(th, angle, v)
    return amplitude_spectrum(vg, float(samples_per_rev))


def location_order_spectrum(angle: np.ndarray, vx: np.ndarray, vy: np.ndarray, n_rev: int,
                            n_orders: int) -> np.ndarray:
    """max(|X_x|, |X_y|) of the order spectra, first ``n_orders`` order bins."""
    _, ax = order_spectrum(angle, vx, n_rev)
    _, ay = order_spectrum(angle, vy, n_rev)
    out = np.zeros(n_orders)
    m = min(n_orders, ax.size)
    out[:m] = np.maximum(ax[:m], ay[:m])
    return out
