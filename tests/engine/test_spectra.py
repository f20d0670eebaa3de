"""Spectra: amplitude correction and peak labels (references: sine amplitude; Hann scalloping)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from worker.engine import spectra


def test_hann_amplitude_correction_on_bin():
    """Reference: a pure sine of amplitude A (on an FFT bin) reads A; a DC offset is removed."""
    fs, n, A, f = 16000.0, 1600, 3.7, 1230.0  # Δf = 10 Hz
    t = np.arange(n) / fs
    freqs, amp = spectra.amplitude_spectrum(A * np.sin(2 * math.pi * f * t + 0.4) + 5.0, fs)
    k = int(np.argmax(amp))
    assert freqs[k] == pytest.approx(f)
    assert amp[k] == pytest.approx(A, rel=1e-9)
    assert amp[0] < 1e-9


def test_hann_scalloping_off_bin():
    """Reference: Hann scalloping loss at half a bin is 1.42 dB (factor 0.8488)."""
    fs, n, A = 16000.0, 1600, 2.0
    t = np.arange(n) / fs
    _, amp = spectra.amplitude_spectrum(A * np.cos(2 * math.pi * 1235.0 * t), fs)
    assert amp.max() == pytest.approx(A * 0.8488, rel=5e-3)


def test_location_spectrum_reads_circular_orbit_amplitude():
    """A circular forward orbit with velocity amplitude V reads V (max of x, y probes)."""
    fs, n, V, f = 16000.0, 1600, 12.0, 500.0
    t = np.arange(n) / fs
    s = spectra.location_spectrum(V * np.cos(2 * math.pi * f * t), V * np.sin(2 * math.pi * f * t),
                                  fs, 641)
    assert s.max() == pytest.approx(V, rel=1e-9)
    assert np.argmax(s) == 50


def test_peaks_and_labels():
    """Labels follow the module rules: 1X, harmonics, inner (½(Ω_J+Ω_R)), outer (½Ω_R) whirl."""
    f1, rsr, df = 1000.0, 0.3, 10.0
    fi, fo = [0.5 * (1 + rsr) * f1], [0.5 * rsr * f1]
    lab = spectra.label_frequency
    assert lab(1010.0, f1, df, fi, fo) == "1X"
    assert lab(2000.0, f1, df, fi, fo) == "2X"
    assert lab(600.0, f1, df, fi, fo) == "inner_whirl"
    assert lab(140.0, f1, df, fi, fo) == "outer_whirl"
    assert lab(400.0, f1, df, fi, fo) == "other"
    amp = np.zeros(200)
    amp[[20, 65, 100]] = [1.0, 3.0, 0.01]
    assert spectra.find_peaks(amp) == [65, 20]


def test_order_tracking_of_a_chirp():
    """Reference: v = A cos ϑ(t), ϑ = Ω₀t + ½αt² (speed doubling in the window) reads A at
    order 1 after angle resampling, although its frequency spectrum is smeared."""
    om0, alpha, T, A = 2000.0, 2000.0 / 0.05, 0.05, 4.0
    t = np.linspace(0.0, T, 20001)
    th = om0 * t + 0.5 * alpha * t**2
    n_rev = int(om0 * T / (2 * math.pi))
    orders, amp = spectra.order_spectrum(th, A * np.cos(th + 0.3), n_rev)
    assert orders[n_rev] == pytest.approx(1.0)
    assert amp[n_rev] == pytest.approx(A, rel=1e-3)
    _, famp = spectra.amplitude_spectrum(A * np.cos(th + 0.3), 1.0 / (t[1] - t[0]))
    assert famp.max() < 0.7 * A
