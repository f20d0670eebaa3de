"""Fidelity "quick" (short-bearing films, rigid rotor; :mod:`worker.engine.quick.model`): speed
points and ramp segments, integrated by the compiled BDF2 loop
(:func:`worker.engine.integrate.bdf2_run`).

Per speed point (stepped run-up): dt = min(2π/(Ω · steps_per_revolution), 1/(2.5 f_max)),
shrunk so that an integer number of steps spans record_time_s exactly (common frequency axis
k / record_time_s for all points); settle_time_s is integrated and discarded, then every
integrator step of the recording is kept for the spectra (no aliasing); time signals are
decimated to ≥ 2.5 f_max.

Importing this module compiles the quick kernels (their first-class-function signatures make
Numba compile at decoration), so :mod:`worker.engine.runup` imports it only when a quick run
starts, after ``warm_up`` has filled the disk cache.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from backend.spec.design import Design
from worker.engine import spectra
from worker.engine.failures import EngineFailure
from worker.engine.integrate import STATUS_MODEL, STATUS_NEWTON, STATUS_NONFINITE, bdf2_run
from worker.engine.params import from_design
from worker.engine.point_signals import end_spectra, frequency_axis, signal_fields
from worker.engine.points import MAX_ORDER, chain, ramp_segments
from worker.engine.quick import kernels as K  # noqa: N812
from worker.engine.quick.model import QuickModel, QuickState
from worker.engine.results import (
    ENGINE_VERSION,
    RunupResult,
    SpeedPointResult,
    bearing_statistics,
    builds_of,
)

RTOL = 1e-6
NEAR_CONTACT = 0.9  # ε above which a Newton failure is reported as film rupture


def _time_grid(model: QuickModel, speed_rpm: float) -> tuple[float, int, int]:
    a = model.inputs.analysis
    om = speed_rpm * math.pi / 30.0
    dt = min(2.0 * math.pi / (om * a.steps_per_revolution), 1.0 / (2.5 * a.max_frequency_Hz))
    n_record = max(int(math.ceil(a.record_time_s / dt - 1e-9)), 8)
    dt = a.record_time_s / n_record
    n_settle = int(round(a.settle_time_s / dt))
    return dt, n_settle, n_record


def _eps(model: QuickModel, y: np.ndarray, speed_rpm: float) -> list[tuple[float, float]]:
    """(ε_inner, ε_outer) per bearing of a state vector."""
    p = model.param_vector(speed_rpm)
    row = np.zeros(K.N_OBS)
    K.quick_obs(0.0, np.ascontiguousarray(y, dtype=np.float64), p, row)
    out = []
    for k in range(2):
        o = K.O_B0 + K.O_STRIDE * k
        out.append((float(row[o + K.OB_EPSI]), float(row[o + K.OB_EPSO])))
    return out


def _failure_reason(model: QuickModel, status: int, info: np.ndarray, y: np.ndarray,
                    speed_rpm: float, t0: float = 0.0) -> str:
    names = model.bearing_names
    t_fail = float(info[2]) - t0
    where = f"at {speed_rpm:.0f} rpm, t = {t_fail * 1e3:.3f} ms into the speed point"

    def eps_text(state: np.ndarray) -> tuple[str, float]:
        eps = _eps(model, state, speed_rpm)
        txt = "; ".join(f"{names[k]}: ε_inner = {eps[k][0]:.3f}, ε_outer = {eps[k][1]:.3f}"
                        for k in range(2))
        return txt, max(max(e) for e in eps)

    last_txt, last_max = eps_text(y)
    code = int(info[1])
    tried_txt, tried_max = "", 0.0
    if status == STATUS_NEWTON and code == 0 and info.size >= 7 + K.N_STATE:
        tried = np.ascontiguousarray(info[7:7 + K.N_STATE])
        if np.all(np.isfinite(tried)):
            tried_txt, tried_max = eps_text(tried)
            tried_txt = f"; rejected Newton iterate: {tried_txt}"
    if status == STATUS_MODEL or (status == STATUS_NEWTON and code > 0):
        k, film = (code - 1) // 2, (code - 1) % 2
        what = ("journal touches the ring bore (inner film)" if film == 0
                else "ring touches the housing bore (outer film)")
        return (f"film rupture / contact {where}: {names[k]} — {what}, eccentricity ratio "
                f"reached 1 (last converged state: {last_txt}). The clearance is too small or "
                "the unbalance/load too large for a hydrodynamic film.")
    if status == STATUS_NONFINITE:
        return f"state became non-finite {where} ({last_txt}): the simulation blew up."
    eps_max = max(last_max, tried_max)
    if eps_max >= NEAR_CONTACT:
        return (f"film rupture / contact {where}: a film reaches eccentricity ratio "
                f"{eps_max:.3f} (minimum film thickness {100 * max(1 - eps_max, 0):.1f} % of its "
                f"clearance; last converged state: {last_txt}{tried_txt}) and the implicit "
                "integrator (Newton) cannot follow it further. The clearance is too small or "
                "the unbalance/load too large for a hydrodynamic film.")
    return (f"implicit integrator (Newton) did not converge {where} (last converged state: "
            f"{last_txt}). Near-rupture films (ε → 1: clearance too small or unbalance too "
            "large) make the system extremely stiff; if the eccentricities are moderate, raise "
            "analysis.steps_per_revolution.")


def simulate_speed_point(model: QuickModel, speed_rpm: float,
                         state0: QuickState | None) -> tuple[SpeedPointResult, QuickState]:
    """Integrate one held speed point (settle, then record) and reduce it to results.

    ``state0`` None starts centred with the rings at the Petroff ratio; otherwise the previous
    end state is continued with the ring speeds scaled by the speed ratio. Raises
    :class:`EngineFailure` (``completed`` empty) on a numerical/physical failure.
    """
    t_wall = time.perf_counter()
    if state0 is None:
        st = model.initial_state(speed_rpm)
    elif state0.speed_rpm != speed_rpm:
        st = model.continue_state(state0, speed_rpm)
    else:
        st = state0
    om = speed_rpm * math.pi / 30.0
    dt, n_settle, n_record = _time_grid(model, speed_rpm)
    p = model.param_vector(speed_rpm, angle_rad=st.angle_rad)  # continuous unbalance phase
    atol, typ = model.scales(speed_rpm)
    t0 = 0.0
    t_int = time.perf_counter()
    status, y_end, rec, info = bdf2_run(
        K.quick_rhs, K.quick_obs, np.ascontiguousarray(st.y, dtype=np.float64), t0, dt,
        n_settle, n_record, p, atol, typ, RTOL, K.N_OBS)
    if status != 0:
        raise EngineFailure(_failure_reason(model, status, info, y_end, speed_rpm, t0))
    t_red = time.perf_counter()
    res = _reduce(model, speed_rpm, om, dt, rec)
    res.stats = {"dt_s": dt, "n_steps": float(n_settle + n_record), "n_rhs": float(info[3]),
                 "n_jacobians": float(info[4]), "n_newton_iterations": float(info[5]),
                 "n_substepped_steps": float(info[6]),
                 "integrate_s": t_red - t_int, "reduce_s": time.perf_counter() - t_red,
                 "wall_time_s": time.perf_counter() - t_wall}
    angle = math.fmod(st.angle_rad + om * (n_settle + n_record) * dt, 2.0 * math.pi)
    return res, QuickState(y_end, speed_rpm, angle)


def _reduce(model: QuickModel, speed_rpm: float, om: float, dt: float,
            rec: np.ndarray) -> SpeedPointResult:
    a = model.inputs.analysis
    bearings = model.inputs.bearings
    freqs = frequency_axis(dt, rec.shape[0], a.max_frequency_Hz)
    v0 = rec[:, K.O_END0 + 2:K.O_END0 + 4] * 1e3
    vn = rec[:, K.O_ENDN + 2:K.O_ENDN + 4] * 1e3
    spec_c, spec_t = end_spectra(v0, vn, dt, freqs.size)

    series = []
    for k, b in enumerate(bearings):
        o = K.O_B0 + K.O_STRIDE * k
        eps_i, eps_o = rec[:, o + K.OB_EPSI], rec[:, o + K.OB_EPSO]
        series.append({"rsr": rec[:, o + K.OB_OMR] / rec[:, K.O_OMEGA],
                       "p_in": rec[:, o + K.OB_PI], "p_out": rec[:, o + K.OB_PO],
                       "h_in": b.c_i * (1.0 - eps_i), "h_out": b.c_o * (1.0 - eps_o),
                       "power": rec[:, o + K.OB_POWI] + rec[:, o + K.OB_POWO],
                       "eps_in": eps_i, "eps_out": eps_o})
    per = bearing_statistics(series)

    f1 = om / (2.0 * math.pi)
    peaks = spectra.labelled_peaks(freqs, [("compressor", spec_c), ("turbine", spec_t)], f1,
                                   per["ring_speed_ratio"])
    bo = [K.O_B0 + K.O_STRIDE * k for k in range(2)]
    return SpeedPointResult(
        **per, peaks=peaks,
        **signal_fields(speed_rpm, f1, dt, a.max_frequency_Hz, freqs, spec_c, spec_t, v0, vn,
                        rec[:, K.O_END0:K.O_END0 + 2], rec[:, K.O_ENDN:K.O_ENDN + 2],
                        np.stack([rec[:, o + K.OB_XJ:o + K.OB_YJ + 1] for o in bo]),
                        np.stack([rec[:, o + K.OB_XR:o + K.OB_YR + 1] for o in bo])))


def run_quick(design: Design, t0: float,
              on_point: Callable[[int, int, SpeedPointResult], None] | None,
              should_cancel: Callable[[], bool] | None) -> RunupResult:
    """The design's run-up at fidelity "quick": stepped (each point from the previous one's
    end state, the first centred with the rings at the Petroff ratio) or ramp."""
    inputs = from_design(design)
    model = QuickModel.build(inputs)
    if inputs.mode == "ramp":
        return _run_ramp(model, design, t0, on_point, should_cancel)
    jobs = [(s, s) for s in inputs.speeds_rpm]
    done = chain(jobs, lambda job, st: simulate_speed_point(model, job[0], st), None,
                 on_point, should_cancel)
    return RunupResult(fidelity="quick", bearings=model.bearing_names, points=done,
                       wall_time_s=time.perf_counter() - t0, engine_version=ENGINE_VERSION,
                       design_name=design.name, mode="stepped", engine_builds=builds_of(design))


def run_quick_point(design: Design, speed_rpm: float) -> SpeedPointResult:
    """One stepped speed point on its own, from the centred state (fan-out)."""
    res, _ = simulate_speed_point(QuickModel.build(from_design(design)), speed_rpm, None)
    return res


def simulate_ramp_segment(model: QuickModel, rpm_start: float, rpm_end: float,
                          duration_s: float, state0: QuickState | None, *,
                          n_rev_orders: int) -> tuple[SpeedPointResult, QuickState]:
    """Integrate a constant-acceleration segment rpm_start → rpm_end and reduce it.

    Everything is recorded (no settling); the result's ``speed_rpm`` is the mean speed, its
    spectra are smeared over the segment's speed range, and ``orders`` /
    ``order_spectrum_*`` are order-tracked over the last ``n_rev_orders`` revolutions
    (resampled at 32 per revolution; the 1X amplitude is read there).
    """
    t_wall = time.perf_counter()
    a = model.inputs.analysis
    om0, om1 = rpm_start * math.pi / 30.0, rpm_end * math.pi / 30.0
    st = state0 if state0 is not None else model.initial_state(rpm_start)
    alpha = (om1 - om0) / duration_s
    om_max = max(om0, om1)
    dt = min(2.0 * math.pi / (om_max * a.steps_per_revolution), 1.0 / (2.5 * a.max_frequency_Hz))
    n = max(int(math.ceil(duration_s / dt - 1e-9)), 8)
    dt = duration_s / n
    p = model.param_vector(rpm_start, angle_rad=st.angle_rad, accel_rad_s2=alpha)
    atol, typ = model.scales(max(rpm_start, rpm_end))
    status, y_end, rec, info = bdf2_run(
        K.quick_rhs, K.quick_obs, np.ascontiguousarray(st.y, dtype=np.float64), 0.0, dt, 0, n,
        p, atol, typ, RTOL, K.N_OBS)
    rpm_mean = 0.5 * (rpm_start + rpm_end)
    if status != 0:
        raise EngineFailure(_failure_reason(model, status, info, y_end, rpm_mean).replace(
            f"at {rpm_mean:.0f} rpm", f"on the ramp {rpm_start:.0f} → {rpm_end:.0f} rpm"))
    res = _reduce(model, rpm_mean, 0.5 * (om0 + om1), dt, rec)
    ang = rec[:, K.O_ANGLE]
    n_ord = MAX_ORDER * n_rev_orders + 1
    oc = spectra.location_order_spectrum(ang, rec[:, K.O_END0 + 2] * 1e3,
                                         rec[:, K.O_END0 + 3] * 1e3, n_rev_orders, n_ord)
    ot = spectra.location_order_spectrum(ang, rec[:, K.O_ENDN + 2] * 1e3,
                                         rec[:, K.O_ENDN + 3] * 1e3, n_rev_orders, n_ord)
    res.orders = np.arange(n_ord) / n_rev_orders
    res.order_spectrum_compressor_mm_s = oc
    res.order_spectrum_turbine_mm_s = ot
    res.rotor_velocity_1x_mm_s = {"compressor": float(oc[n_rev_orders]),
                                  "turbine": float(ot[n_rev_orders])}
    res.stats = {"dt_s": dt, "n_steps": float(n), "n_rhs": float(info[3]),
                 "n_jacobians": float(info[4]), "n_newton_iterations": float(info[5]),
                 "n_substepped_steps": float(info[6]),
                 "speed_start_rpm": rpm_start, "speed_end_rpm": rpm_end,
                 "wall_time_s": time.perf_counter() - t_wall}
    angle = math.fmod(float(ang[-1]), 2.0 * math.pi)
    y = y_end.copy()
    return res, QuickState(y, rpm_end, angle)


def _run_ramp(model: QuickModel, design: Design, t0: float,
              on_point: Callable[[int, int, SpeedPointResult], None] | None,
              should_cancel: Callable[[], bool] | None) -> RunupResult:
    """Settle at start_rpm for settle_time_s, then ramp in windows of ≈ record_time_s."""
    a = model.inputs.analysis
    jobs, t_seg, n_rev = ramp_segments(model.inputs)
    rpm0 = jobs[0][0]
    state = model.initial_state(rpm0)
    if a.settle_time_s > 0.0:
        dt, _, _ = _time_grid(model, rpm0)
        n_settle = int(round(a.settle_time_s / dt))
        p = model.param_vector(rpm0)
        atol, typ = model.scales(rpm0)
        status, y_end, _, info = bdf2_run(
            K.quick_rhs, K.quick_obs, state.y, 0.0, dt, n_settle, 1, p, atol, typ, RTOL,
            K.N_OBS)
        if status != 0:
            raise EngineFailure(_failure_reason(model, status, info, y_end, rpm0))
        om0 = rpm0 * math.pi / 30.0
        state = QuickState(y_end, rpm0, math.fmod(om0 * (n_settle + 1) * dt, 2.0 * math.pi))
    done = chain(jobs, lambda job, st: simulate_ramp_segment(
        model, job[0], job[1], t_seg, st, n_rev_orders=n_rev), state, on_point, should_cancel)
    return RunupResult(fidelity="quick", bearings=model.bearing_names, points=done,
                       wall_time_s=time.perf_counter() - t0, engine_version=ENGINE_VERSION,
                       design_name=design.name, mode="ramp", engine_builds=builds_of(design))
