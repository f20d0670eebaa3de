"""Speed points of the full model: static equilibrium, settle + record, reduction to results.

Public:
    static_equilibrium(model, films, speed_rpm) -> FullState
    simulate_speed_point_full(model, speed_rpm, state0, films=None) -> (SpeedPointResult, FullState)
    simulate_ramp_segment_full(model, rpm_start, rpm_end, duration_s, state0, films, n_rev_orders)
``state0`` None or "equilibrium": start from the static equilibrium at that speed (gravity,
no unbalance; ring speeds from the torque balance); a :class:`FullState` of another speed is
continued with the ring speeds scaled by the speed ratio.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from functools import partial

import numpy as np
import scipy.linalg as sla

from worker.engine import spectra
from worker.engine.failures import PointInterrupted
from worker.engine.full import record as R  # noqa: N812
from worker.engine.full import transient as T  # noqa: N812
from worker.engine.full.films import HMIN, FilmSet
from worker.engine.full.foundation import BaseExcitation
from worker.engine.full.kernels import film_closure
from worker.engine.full.model import FullModel
from worker.engine.full.settle import SettleRule, ring_speed_drift, settled_after
from worker.engine.full.thermal import (
    ThermalFailure,
    effective_temperatures,
    film_model,
    given_temperatures,
)
from worker.engine.full.transient import FullState, Integrator, TransientFailure
from worker.engine.point_signals import decimation, end_spectra, frequency_axis, signal_fields
from worker.engine.results import SpeedPointResult, bearing_statistics

_DEBUG = False
INTERRUPT_EVERY = 256  # steps between two interrupt() calls (a cancel's latency: ~0.1–0.5 s)
Interrupt = Callable[[], bool] | None


class FullFailure(RuntimeError):  # noqa: N818 - mirrors EngineFailure
    """Physical failure message of a full-model speed point (wrapped into EngineFailure)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def steps_per_revolution(model: FullModel) -> int:
    fo = model.design.analysis.full
    return fo.steps_per_revolution or model.inputs.analysis.steps_per_revolution


def time_grid(model: FullModel, speed_rpm: float) -> tuple[float, int, int]:
    """dt = min(2π/(Ω n_rev), 1/(2.5 f_max)) shrunk to an integer number of steps per record."""
    a = model.inputs.analysis
    om = speed_rpm * math.pi / 30.0
    dt = min(2.0 * math.pi / (om * steps_per_revolution(model)),
             1.0 / (2.5 * a.max_frequency_Hz))
    n_record = max(int(math.ceil(a.record_time_s / dt - 1e-9)), 8)
    dt = a.record_time_s / n_record
    return dt, int(round(a.settle_time_s / dt)), n_record


def settle_rule(model: FullModel, speed_rpm: float, dt: float,
                n_settle: int) -> SettleRule | None:
    """The settle-until-steady rule of a speed point whose minimum settle is ``n_settle``
    steps of ``dt`` (None: a fixed settle)."""
    fo = model.design.analysis.full
    if fo.max_settle_time_s is None:
        return None
    return SettleRule(n_window=max(n_settle // 2, 1),
                      n_max=int(round(fo.max_settle_time_s / dt)), om=speed_rpm * math.pi / 30.0,
                      ring_tol=fo.settle_ring_speed_tol, rms_tol=fo.settle_velocity_rms_tol)


def static_equilibrium(model: FullModel, films: FilmSet, speed_rpm: float, *,
                       max_iter: int = 60) -> FullState:
    """Newton on K u = f_grav + Q_film(u, u̇ = 0, Ω_R) and the ring torque balances, steady
    films (no unbalance). Leaves the films warm-started and accepted at the equilibrium."""
    n_d = model.n_d
    om = speed_rpm * math.pi / 30.0
    y = np.zeros(model.n_state)
    for k, b in enumerate(model.inputs.bearings):
        y[2 * n_d + k] = b.petroff_ring_speed_ratio() * om
    films.reset()
    itg = Integrator(model, films, speed_rpm, 1.0, 1e-6)
    typ = itg.typ
    c_i = [b.c_i for b in model.inputs.bearings]
    c_o = [b.c_o for b in model.inputs.bearings]
    idx = np.r_[0:n_d, 2 * n_d:2 * n_d + 2]
    ring_angle = np.zeros(2)
    save = model.unb_cos.copy(), model.unb_sin.copy()
    model.unb_cos[:] = 0.0
    model.unb_sin[:] = 0.0
    try:
        for _ in range(max_iter):
            dy, out, _ = itg.rhs(0.0, y, 0.0, ring_angle, None)
            g = np.concatenate([dy[n_d:2 * n_d], dy[2 * n_d:]])
            J = itg.jacobian(0.0, y, ring_angle, None)  # steady films
            Jr = J[np.ix_(np.r_[n_d:2 * n_d, 2 * n_d:2 * n_d + 2], idx)]
            delta = sla.solve(Jr, -g)
            # globalization: no film eccentricity may change by more than 0.2 c in one step
            du = delta[:n_d]
            lim = max(float(np.hypot(*(E[k] @ du))) / (0.2 * c[k]) for k in range(2)
                      for E, c in ((model.E_inner, c_i), (model.E_outer, c_o)))
            if lim > 1.0:
                delta /= lim
            y[idx] += delta
            if _DEBUG:
                print("eq", float(np.max(np.abs(delta) / typ[idx])), lim, _eps(model, y))
            if float(np.max(np.abs(delta) / typ[idx])) < 1e-4:
                break
        else:
            raise FullFailure(f"static equilibrium at {speed_rpm:.0f} rpm did not converge "
                              f"(eccentricities {_eps_text(model, y)})")
    finally:
        model.unb_cos[:], model.unb_sin[:] = save
    films.evaluate(y[:n_d], y[n_d:2 * n_d], om, y[2 * n_d:], ring_angle, None)
    films.accept()
    del out
    return FullState(y, speed_rpm, 0.0, ring_angle.copy())


def _eps(model: FullModel, y: np.ndarray) -> list[tuple[float, float]]:
    u = y[:model.n_d]
    out = []
    for k, b in enumerate(model.inputs.bearings):
        ei, eo = model.E_inner[k] @ u, model.E_outer[k] @ u
        out.append((math.hypot(*ei) / b.c_i, math.hypot(*eo) / b.c_o))
    return out


def _eps_text(model: FullModel, y: np.ndarray) -> str:
    return "; ".join(f"{n}: ε_inner = {e[0]:.3f}, ε_outer = {e[1]:.3f}"
                     for n, e in zip(model.bearing_names, _eps(model, y), strict=True))


def _rupture_limit(model: FullModel) -> float:
    """The eccentricity ratio taken as film rupture (``transient.EPS_FAIL*``)."""
    return T.EPS_FAIL_CONTACT if model.design.analysis.full.asperity_contact else T.EPS_FAIL


def _failure_reason(model: FullModel, exc: TransientFailure, speed_txt: str,
                    last_y: np.ndarray) -> str:
    where = f"{speed_txt}, t = {exc.t * 1e3:.3f} ms into the speed point"
    eps_last = _eps(model, last_y)
    eps_try = _eps(model, exc.y) if np.all(np.isfinite(exc.y)) else eps_last
    emax = max(max(max(e) for e in eps_last), max(max(e) for e in eps_try))
    if emax >= 0.9:
        k, f = max(((k, f) for k in range(2) for f in range(2)),
                   key=lambda kf: max(eps_last[kf[0]][kf[1]], eps_try[kf[0]][kf[1]]))
        limit = _rupture_limit(model)
        # a step that failed short of the rupture limit: the film is near contact and the
        # iteration (modified, then full Newton, then sub-steps) could not follow its squeeze
        short = exc.reason != "film rupture" and emax < limit
        touches = "nearly touches" if short else "touches"
        what = (f"journal {touches} the ring bore (inner film)" if f == 0
                else f"ring {touches} the housing bore (outer film)")
        if short:
            what += f" and the time step did not converge there (rupture at {limit})"
        return (f"film rupture / contact {where}: {model.bearing_names[k]} — {what}, "
                f"eccentricity ratio {emax:.3f} (last converged state: "
                f"{_eps_text(model, last_y)}). The clearance is too small or the unbalance/load "
                "too large for a hydrodynamic film.")
    return (f"{exc.reason} {where} (last converged state: {_eps_text(model, last_y)}); "
            "raise analysis.full.steps_per_revolution.")


def _start(model: FullModel, films: FilmSet, speed_rpm: float,
           state0: FullState | str | None) -> FullState:
    if state0 is None or isinstance(state0, str):
        return static_equilibrium(model, films, speed_rpm)
    if state0.speed_rpm == speed_rpm:
        return state0
    y = state0.y.copy()
    y[2 * model.n_d:] *= speed_rpm / state0.speed_rpm
    return FullState(y, speed_rpm, state0.angle_rad, state0.ring_angle.copy(),
                     state0.engine_angle_rad)


def integrate(model: FullModel, films: FilmSet, st: FullState, speed_rpm: float, dt: float,
              n_skip: int, n_rec: int, *, accel: float = 0.0, speed_txt: str = "",
              base: BaseExcitation | None = None, unbalance_fade_s: float = 0.0,
              settle: SettleRule | None = None, interrupt: Interrupt = None
              ) -> tuple[np.ndarray, FullState, Integrator]:
    """n_skip + n_rec steps from ``st``; returns the recorded rows (n_rec × N_COLS). With a
    ``settle`` rule the n_skip settling steps grow window by window until the point is steady
    (``settle.py``); ``itg.stats.n_settle_steps`` says how many were taken. ``interrupt()``
    is asked every ``INTERRUPT_EVERY`` steps; True raises ``PointInterrupted``."""
    tol = model.design.analysis.full.newton_tol
    itg = Integrator(model, films, speed_rpm, dt, tol, accel_rad_s2=accel, base=base,
                     unbalance_fade_s=unbalance_fade_s,
                     lte_tol=model.design.analysis.full.step_error_tol)
    n_d = model.n_d
    rec = np.zeros((n_rec, R.N_COLS))
    hist = [st.y.copy()]
    phi0 = st.angle_rad
    ring_angle = st.ring_angle.copy()
    t = 0.0
    n_max = n_skip if settle is None else max(n_skip, settle.n_max)
    # the settle's last two windows of rows (step i in row i mod 2 n_window), for its
    # steadiness test (only with a rule that can extend it)
    settle_rows = (np.zeros((2 * settle.n_window, R.N_COLS)) if settle is not None
                   and n_max > n_skip and 2 * settle.n_window <= n_skip else None)
    y = st.y
    eps_fail = _rupture_limit(model)
    # per step: eccentricity ratios from the stacked film maps (rows 2f, 2f + 1 of film f)
    c_film = itg.c_film
    i = 0
    while i < n_skip + n_rec:
        if interrupt is not None and i % INTERRUPT_EVERY == 0 and i > 0 and interrupt():
            raise PointInterrupted()
        t1 = (i + 1) * dt
        om0 = itg.om0
        phi1 = phi0 + om0 * t1 + 0.5 * accel * t1 * t1
        try:
            y, out, _ = itg.step(t, hist, phi1, ring_angle)
        except TransientFailure as exc:
            raise FullFailure(_failure_reason(model, exc, speed_txt or f"at {speed_rpm:.0f} rpm",
                                              hist[0])) from None
        emax, f, h_rel_min = film_closure(films.E_all, y, out, c_film)
        if emax >= eps_fail:
            raise FullFailure(_failure_reason(
                model, TransientFailure("film rupture", t1, y),
                speed_txt or f"at {speed_rpm:.0f} rpm", y))
        if h_rel_min <= 1.0 - eps_fail:  # the film closes locally, not at its centre
            e = films.E_all @ y[:n_d]
            if f % 2 == 0:
                what = "journal touches the ring bore (inner film)"
                why = (" with the journal tilted (misalignment)"
                       if model.design.analysis.full.journal_tilt else "")
            else:
                what = "ring touches the housing bore (outer film)"
                why = " where the bore deforms" if model.housing is not None else ""
            raise FullFailure(
                f"film rupture / contact {speed_txt or f'at {speed_rpm:.0f} rpm'}, "
                f"t = {t1 * 1e3:.3f} ms into the speed point: {model.bearing_names[f // 2]} — "
                f"{what}, minimum film thickness {out[f, HMIN] * 1e6:.3f} µm = "
                f"{h_rel_min:.3f} of the clearance{why} (eccentricity ratio at the film's "
                f"centre {math.hypot(e[2 * f], e[2 * f + 1]) / c_film[f]:.3f}); last state: "
                f"{_eps_text(model, y)}. The "
                "clearance is too small or the unbalance/load too large for a hydrodynamic "
                "film.")
        ring_angle = ring_angle + 0.5 * dt * (hist[0][2 * n_d:] + y[2 * n_d:])
        hist = [y] + hist[:2]
        t = t1
        if i >= n_skip:
            itg.record(t, phi1, y, out, rec[i - n_skip])
        elif settle_rows is not None and settle is not None:
            itg.record(t, phi1, y, out, settle_rows[i % settle_rows.shape[0]])
            if i + 1 == n_skip < n_max and not settled_after(
                    np.roll(settle_rows, -(n_skip % settle_rows.shape[0]), axis=0), settle):
                n_skip = min(n_skip + settle.n_window, n_max)
        i += 1
    itg.stats.n_settle_steps = n_skip
    end = FullState(y.copy(), speed_rpm, math.fmod(phi0 + itg.om0 * t + 0.5 * accel * t * t,
                                                   2.0 * math.pi),
                    np.fmod(ring_angle, 2.0 * math.pi),
                    st.engine_angle_rad if base is None else base.crank_angle(t))
    return rec, end, itg


def _held(model: FullModel, films: FilmSet, st: FullState, rpm: float, n_record: int | None,
          *, from_equilibrium: bool, interrupt: Interrupt = None
          ) -> tuple[np.ndarray, FullState, Integrator, float, BaseExcitation | None]:
    """Settle, then record ``n_record`` steps (None: the analysis's record time) at ``rpm``
    from ``st`` (``integrate``; settle until steady by ``settle_rule``). From the static
    equilibrium (no unbalance, no mount motion in it) the unbalance and the foundation
    excitation fade in over half the minimum settle; a continued state already carries its
    orbit and the engine's crank angle. Returns (rows, end state, integrator, dt, excitation)."""
    dt, n_settle, n_rec = time_grid(model, rpm)
    fade = 0.5 * dt * n_settle if from_equilibrium else 0.0
    fnd = model.design.foundation
    base = (None if fnd is None else
            BaseExcitation.from_spec(fnd, rpm, fade_in_s=fade, theta0=st.engine_angle_rad))
    rec, end, itg = integrate(model, films, st, rpm, dt, n_settle,
                              n_rec if n_record is None else n_record, base=base,
                              unbalance_fade_s=fade, settle=settle_rule(model, rpm, dt, n_settle),
                              interrupt=interrupt)
    return rec, end, itg, dt, base


def simulate_speed_point_full(model: FullModel, speed_rpm: float,
                              state0: FullState | str | None = None,
                              films: FilmSet | None = None, *, interrupt: Interrupt = None
                              ) -> tuple[SpeedPointResult, FullState]:
    """Integrate one held speed point (settle, then record) and reduce it (raises
    :class:`FullFailure`; ``PointInterrupted`` when ``interrupt()`` says so, ``integrate``)."""
    t_wall = time.perf_counter()
    fo = model.design.analysis.full
    temps = None
    film_temp = given_temperatures(model)
    if fo.thermal != "isothermal":
        try:  # on films of its own: the run's films keep their state
            temps = effective_temperatures(
                model, lambda m, f: static_equilibrium(m, f, speed_rpm))
        except ThermalFailure as exc:
            raise FullFailure(f"heat balance at {speed_rpm:.0f} rpm: {exc}") from None
        film_temp = temps.temperature_C
    carrier = films  # the caller's films carry the film state from point to point
    if fo.thermal_growth:  # the point runs at its grown clearances, on films built for them
        try:
            model = film_model(model, film_temp, None if temps is None
                               else temps.ring_temperature_C)
        except ThermalFailure as exc:
            raise FullFailure(f"thermal growth at {speed_rpm:.0f} rpm: {exc}") from None
        films = FilmSet(model)
        if carrier is not None:  # continue the previous point's films (same grids; the
            films.restore_states(carrier.save_states())  # clearances may differ) and
            films.threads = carrier.threads  # their thread choice
    films = films if films is not None else FilmSet(model)
    if temps is not None:
        films.set_viscosities(temps.viscosity_Pas)
    st = _start(model, films, speed_rpm, state0)
    n0, t0s, sw0 = films.n_solves, films.t_solve, films.n_sweeps
    booked0 = list(films.threads.n_booked)
    t_eq = time.perf_counter() - t_wall
    t_int = time.perf_counter()
    rec, end, itg, dt, base = _held(model, films, st, speed_rpm, None,
                                    from_equilibrium=state0 is None or isinstance(state0, str),
                                    interrupt=interrupt)
    n_settle, n_record = itg.stats.n_settle_steps, rec.shape[0]
    if carrier is not None and carrier is not films:
        carrier.restore_states(films.save_states())
    t_red = time.perf_counter()
    om = speed_rpm * math.pi / 30.0
    res = reduce_record(model, speed_rpm, om, dt, rec, base)
    # stationarity of the recording (held speed only): relative change of the mean ring speed
    # ratio from its first to its second half
    res.extra_per_bearing["ring_speed_drift"] = [
        ring_speed_drift(R.bearing_column(rec, k, R.B_OMR) / om) for k in range(2)]
    if temps is not None:
        t, mu = temps.temperature_C, temps.viscosity_Pas * 1e3
        res.extra_per_bearing.update(
            film_temperature_inner_C=[float(t[0]), float(t[2])],
            film_temperature_outer_C=[float(t[1]), float(t[3])],
            viscosity_inner_mPas=[float(mu[0]), float(mu[2])],
            viscosity_outer_mPas=[float(mu[1]), float(mu[3])])
        if temps.ring_temperature_C is not None:
            res.extra_per_bearing["ring_temperature_C"] = [float(x)
                                                           for x in temps.ring_temperature_C]
    if fo.thermal_growth:
        bs = model.inputs.bearings
        res.extra_per_bearing.update(clearance_inner_um=[b.c_i * 1e6 for b in bs],
                                     clearance_outer_um=[b.c_o * 1e6 for b in bs])
    s = itg.stats
    n_rev = om / (2 * math.pi) * dt * (n_settle + n_record)
    t_films = films.t_solve - t0s
    res.stats = {
        "dt_s": dt, "n_steps": float(s.n_steps), "n_rhs": float(s.n_f),
        "n_jacobians": float(s.n_jac), "n_newton_iterations": float(s.n_newton),
        "n_film_solves": float(films.n_solves - n0),
        "n_film_sweeps": float(films.n_sweeps - sw0),
        "film_solves_per_revolution": float((films.n_solves - n0) / max(n_rev, 1e-12)),
        "lte_max_rel": s.lte_max_rel, "n_substepped_steps": float(s.n_substepped),
        "n_damped_iterations": float(s.n_damped),
        "n_repredicted_steps": float(s.n_repredicted),
        "n_full_newton_steps": float(s.n_full_newton),
        "n_stalled_steps": float(s.n_stalled), "n_split_steps": float(s.n_split),
        # share of the transient film evaluations run on two threads (films.batch.ThreadChoice)
        "threaded_share": _share(films.threads.n_booked, booked0),
        "settle_time_s": dt * n_settle,
        "equilibrium_s": t_eq, "integrate_s": t_red - t_int,
        "films_s": t_films, "linalg_s": s.t_linalg,
        "rest_s": (t_red - t_int) - t_films - s.t_linalg,
        "reduce_s": time.perf_counter() - t_red,
        "wall_time_s": time.perf_counter() - t_wall,
    }
    return res, end


def _share(booked: list[int], before: list[int]) -> float:
    serial, threaded = booked[0] - before[0], booked[1] - before[1]
    return threaded / max(serial + threaded, 1)


def reduce_record(model: FullModel, speed_rpm: float, om: float, dt: float,
                  rec: np.ndarray, base: BaseExcitation | None = None) -> SpeedPointResult:
    """Recorded rows → SpeedPointResult (spectra, peaks, per-bearing extremes, orbits)."""
    a = model.inputs.analysis
    freqs = frequency_axis(dt, rec.shape[0], a.max_frequency_Hz)
    n_f = freqs.size
    df = 1.0 / (rec.shape[0] * dt)
    v0 = rec[:, R.C_VX0:R.C_VY0 + 1] * 1e3
    vn = rec[:, R.C_VXN:R.C_VYN + 1] * 1e3
    vh = rec[:, R.C_HV] * 1e3
    spec_c, spec_t = end_spectra(v0, vn, dt, n_f)
    spec_h = None
    if model.housing is not None:
        _, ah = spectra.amplitude_spectrum(vh, 1.0 / dt)
        spec_h = np.zeros(n_f)
        spec_h[:min(n_f, ah.size)] = ah[:n_f]
    series = []
    for k in range(2):
        col = partial(R.bearing_column, rec, k)
        series.append({"rsr": col(R.B_OMR) / om, "p_in": col(R.B_PI), "p_out": col(R.B_PO),
                       "h_in": col(R.B_HI), "h_out": col(R.B_HO),
                       "power": col(R.B_POWI) + col(R.B_POWO),
                       "eps_in": col(R.B_EPSI), "eps_out": col(R.B_EPSO)})
    per = bearing_statistics(series)
    f1 = om / (2.0 * math.pi)
    locs = [("compressor", spec_c), ("turbine", spec_t)]
    if spec_h is not None:
        locs.append(("housing", spec_h))
    eo = None
    if base is not None:
        eo = {f"engine_order_{k:g}": float(f) for k, f in zip(base.orders, base.frequencies_Hz(),
                                                                strict=True)}
    peaks = spectra.labelled_peaks(freqs, locs, f1, per["ring_speed_ratio"], eo)
    h1x = hsub = None
    if spec_h is not None:
        h1x = spectra.amplitude_near(freqs, spec_h, f1)
        sub = (freqs > 2.5 * df) & (freqs < f1 - 2.5 * df)
        hsub = float(spec_h[sub].max()) if np.any(sub) else 0.0
    bs = model.design.bearings
    oil = model.design.oil
    bo = [R.C_B0 + R.B_STRIDE * k for k in range(2)]
    res = SpeedPointResult(
        **per, peaks=peaks,
        **signal_fields(speed_rpm, f1, dt, a.max_frequency_Hz, freqs, spec_c, spec_t, v0, vn,
                        rec[:, R.C_X0:R.C_Y0 + 1], rec[:, R.C_XN:R.C_YN + 1],
                        np.stack([rec[:, o + R.B_XJ:o + R.B_YJ + 1] for o in bo]),
                        np.stack([rec[:, o + R.B_XR:o + R.B_YR + 1] for o in bo])),
        housing_velocity_1x_mm_s=h1x, housing_velocity_subsync_max_mm_s=hsub,
        spectrum_housing_mm_s=spec_h,
        velocity_housing_mm_s=(None if spec_h is None else
                               np.ascontiguousarray(vh[decimation(dt, a.max_frequency_Hz)])),
        extra_per_bearing={
            "film_temperature_inner_C": [b.inner_film_temperature_C for b in bs],
            "film_temperature_outer_C": [b.outer_film_temperature_C for b in bs],
            "viscosity_inner_mPas": [oil.viscosity_mPas(b.inner_film_temperature_C) for b in bs],
            "viscosity_outer_mPas": [oil.viscosity_mPas(b.outer_film_temperature_C) for b in bs],
            # share of the recording with asperity contact (Greenwood-Tripp load > 0)
            "contact_share_inner": [float(np.mean(R.bearing_column(rec, k, R.B_FCI) > 0.0))
                                    for k in range(2)],
            "contact_share_outer": [float(np.mean(R.bearing_column(rec, k, R.B_FCO) > 0.0))
                                    for k in range(2)],
            # the 99th percentile of the per-step film maximum: the peak without the ~10 µs
            # near-contact squeeze spikes, whose height is not converged in the time step
            "peak_pressure_inner_p99_MPa": [float(np.percentile(s["p_in"], 99)) * 1e-6
                                            for s in series],
            "peak_pressure_outer_p99_MPa": [float(np.percentile(s["p_out"], 99)) * 1e-6
                                            for s in series],
        },
    )
    res.record = rec  # full-rate rows for tests/diagnostics (not serialized)
    return res


def settle_from_equilibrium(model: FullModel, films: FilmSet, rpm: float,
                            interrupt: Interrupt = None) -> tuple[float, FullState]:
    """The static equilibrium at ``rpm`` integrated for settle_time_s, or until steady with
    ``analysis.full.max_settle_time_s`` (a ramp's start), the unbalance and any foundation
    excitation faded in over the first half of settle_time_s; returns (settle [s], state)."""
    st = static_equilibrium(model, films, rpm)
    _, end, itg, dt, _ = _held(model, films, st, rpm, 1, from_equilibrium=True,
                               interrupt=interrupt)
    return dt * itg.stats.n_settle_steps, end


def simulate_ramp_segment_full(model: FullModel, rpm_start: float, rpm_end: float,
                               duration_s: float, state0: FullState | None, films: FilmSet,
                               *, n_rev_orders: int, interrupt: Interrupt = None
                               ) -> tuple[SpeedPointResult, FullState]:
    """Constant-acceleration segment rpm_start → rpm_end, all recorded; spectra smeared over
    the segment, order-tracked spectra over the last ``n_rev_orders`` revolutions (as quick)."""
    from worker.engine.points import MAX_ORDER

    t_wall = time.perf_counter()
    a = model.inputs.analysis
    om0, om1 = rpm_start * math.pi / 30.0, rpm_end * math.pi / 30.0
    st = _start(model, films, rpm_start, state0)
    alpha = (om1 - om0) / duration_s
    dt = min(2.0 * math.pi / (max(om0, om1) * steps_per_revolution(model)),
             1.0 / (2.5 * a.max_frequency_Hz))
    n = max(int(math.ceil(duration_s / dt - 1e-9)), 8)
    dt = duration_s / n
    txt = f"on the ramp {rpm_start:.0f} → {rpm_end:.0f} rpm"
    fnd = model.design.foundation
    base = (None if fnd is None
            else BaseExcitation.from_spec(fnd, rpm_start, rpm_end, duration_s,
                                          theta0=st.engine_angle_rad))
    rec, end, itg = integrate(model, films, st, rpm_start, dt, 0, n, accel=alpha, speed_txt=txt,
                              base=base, interrupt=interrupt)
    rpm_mean = 0.5 * (rpm_start + rpm_end)
    res = reduce_record(model, rpm_mean, 0.5 * (om0 + om1), dt, rec,
                        None if fnd is None else BaseExcitation.from_spec(fnd, rpm_mean))
    ang = np.unwrap(rec[:, R.C_ANG])
    n_ord = MAX_ORDER * n_rev_orders + 1
    sig = {"compressor": (R.C_VX0, R.C_VY0), "turbine": (R.C_VXN, R.C_VYN)}
    osp = {k: spectra.location_order_spectrum(ang, rec[:, i] * 1e3, rec[:, j] * 1e3,
                                              n_rev_orders, n_ord) for k, (i, j) in sig.items()}
    res.orders = np.arange(n_ord) / n_rev_orders
    res.order_spectrum_compressor_mm_s = osp["compressor"]
    res.order_spectrum_turbine_mm_s = osp["turbine"]
    res.rotor_velocity_1x_mm_s = {k: float(v[n_rev_orders]) for k, v in osp.items()}
    s = itg.stats
    res.stats = {"dt_s": dt, "n_steps": float(s.n_steps), "n_rhs": float(s.n_f),
                 "n_jacobians": float(s.n_jac), "n_newton_iterations": float(s.n_newton),
                 "speed_start_rpm": rpm_start, "speed_end_rpm": rpm_end,
                 "wall_time_s": time.perf_counter() - t_wall}
    end.speed_rpm = rpm_end
    end.y[2 * model.n_d:] *= 1.0  # ring speeds are the integrated ones
    return res, end
