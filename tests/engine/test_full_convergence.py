"""Full model: time-step convergence and failure reporting.

Reference for convergence: the same speed point at half the step (Richardson-style self
convergence of a second-order scheme): 1X amplitudes and whirl frequencies (Hann peak,
log-parabolic interpolation between bins, Grandke 1983) change by < 1 % — for whirl lines of
at least ``STATIONARY_SHARE`` of the strongest; weaker, wandering lines within one bin.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from backend.spec.design import Design, FullOptions
from tests.engine.test_full_linear import design
from tests.engine.test_settle import DEMO_FULL
from worker.engine.full.films import FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.runup import simulate_speed_point_full
from worker.engine.runup import EngineFailure, run_runup


def _with(des: Design, **bearing: float) -> Design:
    d = des.model_dump()
    for b in d["bearings"]:
        b.update(bearing)
    return Design.model_validate(d)


def _peak_frequency(freqs: np.ndarray, amp: np.ndarray, k: int) -> float:
    y0, y1, y2 = np.log(amp[k - 1:k + 2])
    return float(freqs[k] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * (freqs[1] - freqs[0]))


def _subsync_peaks(freqs: np.ndarray, amp: np.ndarray, f1: float, n: int = 2) -> list[int]:
    idx = [i for i in range(2, len(amp) - 1) if freqs[i] < 0.9 * f1
           and amp[i] > amp[i - 1] and amp[i] >= amp[i + 1]]
    return sorted(idx, key=lambda i: -amp[i])[:n]


# Whirl lines weaker than this share of the strongest sub-synchronous peak are not stationary
# at 60 krpm: the weak outer-whirl line (~110 Hz, ~4 % of the inner whirl) moves by 4 % when the
# record is doubled at a fixed step, and by 0.2 % (Intel AVX-512) or 1.7 % (AMD AVX2) between
# 64 and 128 steps/rev, as the rounding of the machine steers the weakly chaotic orbit. Such a
# line has no frequency to 1 %; the strong inner-whirl line (0.51X) changes by 0.01 %.
STATIONARY_SHARE = 0.2


@pytest.mark.slow
def test_halving_the_step_changes_1x_and_whirl_frequencies_below_1_percent() -> None:
    rpm = 60000.0
    out = []
    for spr in (64, 128):
        # 0.4 g·mm (the seed's largest study level): 1X dominates the weakly chaotic whirl, whose
        # leakage into the 1X bin otherwise changes with the trajectory rather than the step
        # (±1–2 % at 0.1 g·mm); settle 50 ms so the whirl peaks are stationary
        des = _with(design(0.4, settle=0.05, record=0.04, spr=spr, newton_tol=1e-4),
                    outer_clearance_um=30.0)
        m = FullModel.build(des)
        res, _ = simulate_speed_point_full(m, rpm, None, FilmSet(m))
        out.append(res)
    a, b = out
    for loc in ("compressor", "turbine"):
        assert b.rotor_velocity_1x_mm_s[loc] == pytest.approx(a.rotor_velocity_1x_mm_s[loc],
                                                              rel=0.01)
    f = a.frequencies_Hz
    ka = _subsync_peaks(f, a.spectrum_compressor_mm_s, rpm / 60.0)
    kb = _subsync_peaks(f, b.spectrum_compressor_mm_s, rpm / 60.0)
    assert ka == kb and len(ka) == 2  # the same whirl peaks (bins) at both steps
    strongest = max(a.spectrum_compressor_mm_s[k] for k in ka)
    for k in ka:
        fa = _peak_frequency(f, a.spectrum_compressor_mm_s, k)
        fb = _peak_frequency(f, b.spectrum_compressor_mm_s, k)
        if a.spectrum_compressor_mm_s[k] >= STATIONARY_SHARE * strongest:
            assert fb == pytest.approx(fa, rel=0.01)
        else:  # a weak line that wanders over the record: located to within a bin
            assert abs(fb - fa) <= f[1] - f[0]


REFERENCE_TOL = 3e-5  # the Newton tolerance taken as converged (docs/engine_full.md, Numerics)


def test_default_newton_tolerance_converges_1x_and_film_pressures() -> None:
    """Self-convergence in the Newton tolerance, as the test above is in the step: the demo at
    20 krpm (settle 50 ms + record 50 ms from the static equilibrium) at the default
    ``newton_tol`` against ``REFERENCE_TOL``: 1X at both rotor ends within 1 % and the inner
    films' 99th-percentile pressure within 10 %. Measured (ninth session, default 1e-4): 1X
    0.2 % / 0.0 %, p99 0.0 % / 4.1 % with cache-loaded kernels, 0.2 % / 0.1 % and 0.2 % / 4.7 %
    with kernels compiled in the process (other last bits); the former default 1e-3 fails both
    (1X 1.2 % / 1.8 %, p99 3.8 % / 11.8 %). The maximum, one step's value, is not asserted: at
    1e-4 the turbine side's was 1.18 MPa in one trajectory and 1.64 in the other against 1.13
    (at 1e-3: 2.72; docs/engine_full.md, Numerics)."""
    from worker.engine.runup import run_speed_point

    d = json.loads(DEMO_FULL.read_text())
    d["operating"]["speeds_rpm"] = [20000.0]
    assert FullOptions().newton_tol > REFERENCE_TOL
    default = run_speed_point(Design.model_validate(d), 0)
    d["analysis"]["full"]["newton_tol"] = REFERENCE_TOL
    tight = run_speed_point(Design.model_validate(d), 0)
    for loc in ("compressor", "turbine"):
        assert default.rotor_velocity_1x_mm_s[loc] == pytest.approx(
            tight.rotor_velocity_1x_mm_s[loc], rel=0.01), loc
    key = "peak_pressure_inner_p99_MPa"
    for a, b in zip(default.extra_per_bearing[key], tight.extra_per_bearing[key], strict=True):
        assert a == pytest.approx(b, rel=0.10)


def test_clearance_too_small_fails_with_physical_reason_and_keeps_points() -> None:
    """6 g·mm per wheel, no asperity contact: 20 krpm runs, 150 krpm drives a film to rupture
    (the compressor-side journal at ε_inner 0.98 within 0.4 ms). 2 g·mm sufficed at the former
    ``newton_tol`` 1e-3, whose looser iterates let the turbine-side ring reach ε_outer 0.985; at
    1e-4 that case peaks at 0.968 and runs through, 4 g·mm just reaches the limit (0.981)."""
    des = design(6.0, settle=0.005, record=0.005, asperity_contact=False)
    d = des.model_dump()
    d["operating"] = {"mode": "stepped", "speeds_rpm": [20000, 150000]}
    with pytest.raises(EngineFailure) as ei:
        run_runup(Design.model_validate(d))
    exc = ei.value
    assert len(exc.completed) == 1 and exc.completed[0].speed_rpm == 20000
    assert "150000 rpm" in exc.reason
    assert "touches" in exc.reason and "nearly" not in exc.reason  # a rupture, not a failed step
    # no journal tilt: the centre eccentricity is named (it reaches the rupture limit, or the
    # film's minimum thickness does a step earlier; both messages give it)
    assert "eccentricity ratio" in exc.reason


def test_failure_reason_tells_a_rupture_from_a_step_that_failed_near_contact() -> None:
    """The compressor-side ring moved by 0.95 c_i with the journal centred: its inner film at
    ε 0.95, below the rupture limit (0.995 with asperity contact). A converged state there that
    was declared ruptured reads "touches"; a step whose iteration failed there reads "nearly
    touches" and says that the step did not converge (ninth session: such failures at ε_outer
    0.92–0.97 had been worded as contacts)."""
    from worker.engine.full.runup import _failure_reason
    from worker.engine.full.transient import TransientFailure

    m = FullModel.build(design(0.1))
    y = np.zeros(m.n_state)
    y[m.n_r + m.n_h] = 0.95 * m.inputs.bearings[0].c_i
    newton = _failure_reason(m, TransientFailure("Newton did not converge", 1e-3, y), "here", y)
    rupture = _failure_reason(m, TransientFailure("film rupture", 1e-3, y), "here", y)
    assert "journal nearly touches the ring bore" in newton, newton
    assert "did not converge" in newton and "eccentricity ratio 0.950" in newton, newton
    assert "journal touches the ring bore" in rupture and "nearly" not in rupture, rupture
