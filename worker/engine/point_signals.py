"""The reduction both fidelities share: a speed point's recorded end-node signals → amplitude
spectra, decimated time signals and orbits, as :class:`SpeedPointResult` fields."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from worker.engine import spectra

N_ORBIT = 512  # orbit samples kept (the last ones, at the integrator rate)


def frequency_axis(dt: float, n: int, max_frequency_Hz: float) -> np.ndarray:
    """k / T_record for k = 0 … up to max_frequency_Hz (Hz), T_record = n dt."""
    t_rec = n * dt
    return np.arange(int(math.floor(max_frequency_Hz * t_rec + 1e-9)) + 1) / t_rec


def end_spectra(v0: np.ndarray, vn: np.ndarray, dt: float,
                n_f: int) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude spectra (mm/s) at the compressor (``v0``) and turbine (``vn``) ends from
    n × 2 velocity signals (x, y; mm/s): max(|X_x|, |X_y|), Hann, amplitude-corrected."""
    fs = 1.0 / dt
    return (spectra.location_spectrum(v0[:, 0], v0[:, 1], fs, n_f),
            spectra.location_spectrum(vn[:, 0], vn[:, 1], fs, n_f))


def signal_fields(speed_rpm: float, f1: float, dt: float, max_frequency_Hz: float,
                  freqs: np.ndarray, spec_c: np.ndarray, spec_t: np.ndarray,
                  v0: np.ndarray, vn: np.ndarray, x0: np.ndarray, xn: np.ndarray,
                  journal: np.ndarray, ring: np.ndarray) -> dict[str, Any]:
    """The SpeedPointResult fields from the recorded signals: 1X amplitudes at ``f1`` (Hz),
    spectra, time signals decimated to ≥ 2.5 max_frequency_Hz, and the last N_ORBIT samples of
    the end-node displacements ``x0``, ``xn`` (n × 2, m) and of the journal and ring centres
    (2 bearings × n × 2, m) as orbits in µm."""
    n = v0.shape[0]
    sl = decimation(dt, max_frequency_Hz)
    tail = slice(n - min(N_ORBIT, n), n)
    return {
        "speed_rpm": float(speed_rpm),
        "rotor_velocity_1x_mm_s": {"compressor": spectra.amplitude_near(freqs, spec_c, f1),
                                   "turbine": spectra.amplitude_near(freqs, spec_t, f1)},
        "frequencies_Hz": freqs,
        "spectrum_compressor_mm_s": spec_c, "spectrum_turbine_mm_s": spec_t,
        "time_s": (np.arange(n) * dt)[sl],
        "velocity_compressor_mm_s": np.ascontiguousarray(v0[sl]),
        "velocity_turbine_mm_s": np.ascontiguousarray(vn[sl]),
        "orbit_compressor_um": x0[tail] * 1e6, "orbit_turbine_um": xn[tail] * 1e6,
        "orbit_journal_um": journal[:, tail] * 1e6, "orbit_ring_um": ring[:, tail] * 1e6,
    }


def decimation(dt: float, max_frequency_Hz: float) -> slice:
    """The time signals' decimation (keeps ≥ 2.5 max_frequency_Hz samples per second)."""
    return slice(None, None, max(1, int((1.0 / dt) // (2.5 * max_frequency_Hz))))
