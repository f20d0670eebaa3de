"""Implicit time integration of the full model: BDF2 + damped modified Newton, film Jacobian.

    y_{n+1} − (4 y_n − y_{n−1})/3 = (2/3) h f(t_{n+1}, y_{n+1})     (BDF2; first step: BE)

y = [u, u̇, Ω_R] (``FullModel``). f evaluates the four transient JFO films (their content θh
over the same step h by BDF2 or implicit Euler, ``analysis.full.film_time_scheme``; accepted
once per converged step) and the linear structure, in one compiled call (``kernels.full_rhs``;
a step's Newton iterations run in one compiled loop, ``newton_loop.newton_iterate``, with the
factorization and failure policy here). Newton matrix A = I − γ h J with

    J = [[0, I, 0], [−M⁻¹(K + Σ (E + A)ᵀ K_f E + H_e), −M⁻¹(D + ΩG + Σ (E + A)ᵀ C_f E + H_ė), 0],
         [J_R⁻¹ Σ ∂T/∂e E, J_R⁻¹ Σ ∂T/∂ė E, J_R⁻¹ ∂T/∂Ω_R]]

(K_f, C_f = −∂(F, M)/∂(e, ė) of each film by forward differences in the transient film, the
tilt-moment rows through A for inner films, H the outer films' elastic housing loads
∂(Dᵀ p ΔA)/∂(e, ė); ∂T/∂Ω_R from Petroff; tilt and bore-deformation derivatives are left
out), reduced to the velocity and ring-speed unknowns (u̇ = v eliminates δu:
``kernels.reduced_newton_matrix``, n_d + 2 instead of 2 n_d + 2 unknowns), factorized once
and reused over steps (modified Newton) until Newton needs more than
``SLOW_ITERS`` iterations or contracts worse than ``SLOW_RATE``, or the Jacobian is older than
``MAX_AGE`` steps. Predictor: quadratic extrapolation of the last three steps; Newton's first
evaluation there solves the films only to ``films.PREDICTOR_FILM_TOL`` and may not end the
iteration. Stop when ‖Δ‖ ≤ 1 or η‖Δ‖ ≤ 1 (η = θ/(1 − θ), Hairer & Wanner IV.8),
‖Δ‖ = max_i |Δy_i| / (tol · typ_i) (typ from ``FullModel.scales``, velocities on the
(sub-)step's scale). Updates moving a film
by more than ``MAX_DE`` of its clearance are shortened (``MAX_DE_RETRY`` in a failed step's
retries). Failures: re-prediction from y_n, then
full Newton from y_n (a fresh Jacobian at every iterate: next to a near-contact film modified
Newton can fall into a 2-cycle, ``_full_newton``), then backward-Euler sub-steps (``step``).
Accuracy control: the local error estimate LTE ≈ (2/9) max_i |y_i − y_pred,i| / typ_i (BDF2
against the quadratic predictor) of every step; a step whose estimate exceeds ``lte_tol``
(``analysis.full.step_error_tol``) is redone as two half steps (variable-step BDF2, step ratio
½ then 1; the next full step follows at ratio 2, inside BDF2's zero-stability bound 1 + √2),
so short squeeze events get a finer step while the recorded grid stays uniform. Reported per
speed point: ``lte_max_rel`` (largest estimate of the accepted full steps), ``n_split_steps``,
``n_full_newton_steps``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from worker.engine.dense_lu import lu_factor
from worker.engine.full.films import PREDICTOR_FILM_TOL, FilmSet
from worker.engine.full.foundation import BaseExcitation
from worker.engine.full.kernels import (
    N_OUT,
    bdf2_start,
    full_rhs,
    reduced_newton_matrix,
    scaled_max_difference,
)
from worker.engine.full.model import FullModel
from worker.engine.full.newton_loop import (
    STATUS_CONVERGED,
    STATUS_FAILED,
    STATUS_NONFINITE,
    STATUS_STALLED,
    newton_iterate,
)
from worker.engine.full.newton_matrix import full_jacobian
from worker.engine.full.record import fill_row

MAX_ITERS = 12
STALL_ACCEPT = 10.0  # a fresh-Jacobian Newton stalled below this × tol is accepted
SLOW_ITERS = 4
SLOW_RATE = 0.6
MAX_AGE = 200
N_SUB = 4
MAX_DE = 0.05
# the same limit in a failed step's retries (re-prediction, full Newton, sub-steps): next to
# a near-contact inner film with the elastic housing, the iteration at 0.05 cycled with period
# three (housing modal velocities the worst rows) down to 1/64 sub-steps; at 0.02 the
# outer-clearance-15 µm study's 20 krpm point runs through (twelfth session). Normal steps
# keep 0.05, so runs without failed steps are unchanged
MAX_DE_RETRY = 0.02
FULL_NEWTON_ITERS = 12  # a failed step's Newton with a fresh Jacobian at every iterate
DEBUG: list | None = None  # set to a list to collect (iteration, worst index, norm)
EPS_FAIL = 0.98  # eccentricity ratio treated as film rupture (no asperity-contact model)
EPS_FAIL_CONTACT = 0.995  # with Greenwood-Tripp contact: h below 0.5 % of the clearance


class TransientFailure(RuntimeError):  # noqa: N818 - mirrors EngineFailure
    """Newton failure or film rupture; ``reason`` is physical, ``t`` the time into the run."""

    def __init__(self, reason: str, t: float, y: np.ndarray) -> None:
        super().__init__(reason)
        self.reason, self.t, self.y = reason, t, y


@dataclass
class FullState:
    """State between steps / speed points: y, rotor angle ϑ, ring angles, speed, and the
    engine's crank angle (foundation excitation; unwrapped, so non-integer orders stay
    continuous)."""

    y: np.ndarray
    speed_rpm: float
    angle_rad: float = 0.0
    ring_angle: np.ndarray = field(default_factory=lambda: np.zeros(2))
    engine_angle_rad: float = 0.0


@dataclass
class Stats:
    n_steps: int = 0
    n_newton: int = 0
    n_jac: int = 0
    n_f: int = 0
    t_jac_films: float = 0.0
    t_linalg: float = 0.0
    lte_max_rel: float = 0.0
    n_substepped: int = 0
    n_damped: int = 0
    n_repredicted: int = 0
    n_full_newton: int = 0
    n_stalled: int = 0
    n_split: int = 0
    n_settle_steps: int = 0  # settling steps before the recording (runup.integrate)


class _FilmsAtStart:
    """The films' state at the start of a step, to go back to: a ``FilmSet.checkpoint`` (the
    step history only, valid while nothing is accepted) until a full ``save_states`` is needed
    (before sub-steps, which accept; ``full``: from the start, for a split step, which comes
    after the accept). Bitwise the same as restoring a full copy every time."""

    def __init__(self, films: FilmSet, full: bool) -> None:
        self.films = films
        self._states = films.save_states() if full else None
        self._cp = None if full else films.checkpoint()

    def restore(self) -> None:
        """Back to the start; from then on held as a full copy (a retry may accept)."""
        if self._states is None:
            assert self._cp is not None
            self.films.rollback(self._cp)
            self._states = self.films.save_states()
        else:
            self.films.restore_states(self._states)

    def states(self) -> list:
        assert self._states is not None, "a full copy is taken up front for split steps"
        return self._states


class Integrator:
    """Step loop of one speed (Ω constant, or Ω(t) = Ω₀ + Ω̇ t on a ramp)."""

    def __init__(self, model: FullModel, films: FilmSet, speed_rpm: float, dt: float,
                 tol: float, accel_rad_s2: float = 0.0,
                 base: BaseExcitation | None = None, unbalance_fade_s: float = 0.0,
                 lte_tol: float | None = None) -> None:
        self.m, self.films = model, films
        self.lte_tol = lte_tol  # None: no accuracy control (fixed step)
        self.base = base
        self.unbalance_fade_s = unbalance_fade_s
        self.om0 = speed_rpm * math.pi / 30.0
        self.alpha = accel_rad_s2
        self.dt = dt
        self.typ = model.scales(max(speed_rpm, 1.0))
        self._typ_plain = self.typ.copy()  # ×Ω velocity scales, before the step-size floor
        # velocities: u̇ increments of a BDF2 Newton step are Δu/(γh) — judge them on the
        # displacement scale (typ_u / h), else the velocity rows (×Ω) are ~10× stricter
        n_d0 = model.n_d
        self.typ[n_d0:2 * n_d0] = np.maximum(self.typ[n_d0:2 * n_d0], self.typ[:n_d0] / dt)
        self.tol = tol
        self.stats = Stats()
        self.lu: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.gamma_lu = 0.0
        self.age = 0
        self.eta = 1.0  # η = θ/(1 − θ) of the last Newton contraction (stopping criterion)
        # the Jacobian's perturbed solves at the films' own tolerance (a failed step's retries)
        self.exact_jacobian = False
        self.max_de = MAX_DE  # the Newton update limit (``MAX_DE_RETRY`` in retries)
        n_d = model.n_d
        self.n_d = n_d
        self.J_R = np.array([b.ring_J_kgm2 for b in model.inputs.bearings])
        d = np.asarray(model.design.housing.output_direction, dtype=float)
        self.output_dir_xy = d[:2] / float(np.linalg.norm(d))  # housing output, x-y part
        # film clearances per film, and per row of films.E_all (x, y of each film: Newton damping)
        self.c_film = np.array([s.geometry.clearance for s in films.solvers])
        self.c_all = np.repeat(self.c_film, 2)
        self._dy = np.zeros(model.n_state)
        n_y = model.n_state
        # the compiled Newton loop's work arrays (update, best iterate, per-iteration trace)
        self._work: dict[str, np.ndarray] = {
            "delta": np.zeros(n_y), "y": np.zeros(n_y), "out": np.zeros((4, N_OUT)),
            "Q": np.zeros(model.n_d), "trace": np.zeros((MAX_ITERS, 2))}
        self._no_base = np.zeros(2)
        m = model
        h_out = m.housing.output_row if m.housing is not None else np.zeros(0)
        # ``record``'s constant arguments (``record.fill_row``)
        self._record_args = (
            np.vstack(m.end_rows), np.ascontiguousarray(h_out), m.n_r, m.n_h, m.unb_cos,
            m.unb_sin, m.f_grav, np.ascontiguousarray(m.weight_xy), m.D, m.K, m.mass, self.J_R,
            np.ascontiguousarray(m.rotor.journal_rows), films.E_all, self.c_film)

    def record(self, t: float, phi: float, y: np.ndarray, out: np.ndarray,
               row: np.ndarray) -> None:
        """Fill one recorded row (``record.py``'s columns) for the state y at t (rotor angle
        phi, film outputs out): displacements relative to the mount, velocities absolute (+ the
        mount's, if it moves)."""
        zero = self._no_base
        vb = zero if self.base is None else self.base.velocity(t)
        ab = zero if self.base is None else self.base.acceleration(t)
        fill_row(row, t, phi, y, out, float(self.omega(t)), self.unbalance_scale(t), vb, ab,
                 self.output_dir_xy, *self._record_args)

    # ------------------------------------------------------------------ f(t, y)
    def omega(self, t: float) -> float:
        return self.om0 + self.alpha * t

    def _typ_for(self, h: float) -> np.ndarray:
        """Typical magnitudes for a (sub-)step h: velocity increments of a Newton step are
        Δu/(γh), so velocities are judged on typ_u / h (with the full step this is ``typ``; a
        64× sub-step would otherwise be judged 64× more strictly)."""
        if h == self.dt:
            return self.typ
        n = self.n_d
        t = self._typ_plain.copy()
        t[n:2 * n] = np.maximum(t[n:2 * n], t[:n] / h)
        return t

    def unbalance_scale(self, t: float) -> float:
        """½(1 − cos πt/T) for t < T = ``unbalance_fade_s``, else 1: a point started from the
        static equilibrium takes its unbalance in smoothly (a sudden load overshoots ~2×)."""
        T = self.unbalance_fade_s
        if t >= T:
            return 1.0
        return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / T))

    def _rhs_args(self, t: float, y: np.ndarray, phi: float, ring_angle: np.ndarray,
                  dt_film: float | None) -> tuple:
        """``kernels.full_rhs``'s arguments for the state y at t (``phi`` = rotor angle at t)
        but the last, ``solve_films``; it writes f(y) into self._dy and the films' out, Q,
        torque."""
        m, f = self.m, self.films
        a = f.kernel_args(y[:self.n_d])
        base = self._no_base if self.base is None else self.base.acceleration(t)
        return (y, self.omega(t), phi, self.unbalance_scale(t), self.alpha, base, ring_angle,
                0.0 if dt_film is None else dt_film, f.E_all, f.A_all, f.states, a[0], a[1],
                a[2], a[3], f.projections[0], f.projections[1], f.coords[0], f.coords[1],
                m.n_r, f.threaded, m.rotor.n,
                self.J_R, m.K, m.D, m.G, m.mass, m.unb_cos, m.unb_sin, m.f_grav, m.weight_xy,
                f.out, f.Q, f.torque, self._dy)

    def rhs(self, t: float, y: np.ndarray, phi: float, ring_angle: np.ndarray,
            dt_film: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dy, film outputs, generalized film force Q) at y; ``phi`` = rotor angle at t."""
        f = self.films
        args = self._rhs_args(t, y, phi, ring_angle, dt_film)
        t0 = time.perf_counter()
        full_rhs(*(args + (True,)))
        seconds = time.perf_counter() - t0
        f.count(4, seconds, f.last_sweeps())
        if dt_film:  # transient steps time the thread choice (not the equilibrium's solves)
            f.time_threads(seconds)
        self.stats.n_f += 1
        return self._dy.copy(), f.out.copy(), f.Q.copy()

    def jacobian(self, t: float, y: np.ndarray, ring_angle: np.ndarray,
                 dt_film: float | None) -> np.ndarray:
        """J = ∂f/∂y at y from the films' forward differences (``newton_matrix``); dt_film
        None: steady films (the static equilibrium, which uses the displacement and ring-speed
        columns)."""
        m, n_d, f = self.m, self.n_d, self.films
        u, v, omr = y[:n_d], y[n_d:2 * n_d], y[2 * n_d:]
        om = self.omega(t)
        t0 = time.perf_counter()
        # the films stay solved at y (the Jacobian's base solves): the Newton iteration's next
        # evaluation, at the same y, skips them (bitwise the same: the same solves)
        steps = f.perturb(u, v, om, omr, ring_angle, dt_film, keep_base=True,
                          exact=self.exact_jacobian)
        self.stats.t_jac_films += time.perf_counter() - t0
        n = 2 * n_d + 2
        J = np.empty((n, n))
        full_jacobian(f.jac_outputs, steps, f.jac_fields[1], f.jac_fields[3], f.E_all, f.A_all,
                      f.projections[0], f.projections[1], f.coords[0], f.coords[1], m.K, m.D,
                      m.G, m.mass, self.J_R,
                      f.petroff_torque_slope(), om, m.n_r, J)
        self.stats.n_jac += 1
        return J

    def _factor(self, t: float, y: np.ndarray, ring_angle: np.ndarray, gamma_h: float,
                h: float) -> None:
        """Film Jacobian at y with the films' (sub-)step h, the Newton matrix I − γh J reduced
        to the velocity and ring-speed unknowns (``reduced_newton_matrix``), its LU."""
        J = self.jacobian(t, y, ring_angle, h)
        t0 = time.perf_counter()
        S, C = reduced_newton_matrix(J, self.m.n_d, gamma_h)
        piv = np.zeros(S.shape[0], dtype=np.int64)
        if lu_factor(S, piv) != 0:
            raise TransientFailure("singular Newton matrix", t, y)
        self.lu = (S, piv, C)  # Numba LU: no BLAS threads (LAPACK via OpenBLAS thrashed here)
        self.gamma_lu = gamma_h
        self.stats.t_linalg += time.perf_counter() - t0
        self.age = 0

    # ------------------------------------------------------------------ one step
    def _newton(self, t1: float, psi: np.ndarray, y: np.ndarray, gh: float, phi1: float,
                ring_angle: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Solve y − ψ − γh f(t₁, y) = 0 by modified Newton from the predictor ``y``: the
        iterations in ``newton_loop.newton_iterate``; here the policy (factorize when the
        Jacobian is missing, stale or too slow; accept a stall; fail)."""
        refreshed = False
        if self.lu is None or abs(gh - self.gamma_lu) > 1e-12 * gh or self.age > MAX_AGE:
            self._factor(t1, y, ring_angle, gh, h)
            refreshed = True
        f = self.films
        scale = self.tol * self._typ_for(h)
        rate = 0.0
        eta = max(self.eta, 1e-3) ** 0.8
        given = refreshed  # the films are solved at y (``jacobian``'s keep_base)
        y = y.copy()  # iterated in place by the compiled loop
        # the kernel arguments are taken once per call below: the bore deformation must be
        # held (``_freeze_bore``) for them to stay right while y moves
        assert self.m.housing is None or f.frozen_q is not None
        w = self._work
        while True:
            assert self.lu is not None
            threaded = f.threaded  # (fixed for the call: captured in args)
            args = self._rhs_args(t1, y, phi1, ring_angle, h)
            t0 = time.perf_counter()
            status, it, rate, eta, n_damped, sweeps = newton_iterate(
                args, given, psi, gh, self.lu[0], self.lu[1], self.lu[2], scale, f.E_all,
                self.c_all, self.max_de, PREDICTOR_FILM_TOL, MAX_ITERS, STALL_ACCEPT, refreshed,
                eta, rate, w["delta"], w["y"], w["out"], w["Q"], w["trace"])
            self._book(time.perf_counter() - t0, it, it - int(given), n_damped, sweeps,
                       threaded)
            if DEBUG is not None:
                for k in range(min(it, MAX_ITERS)):
                    DEBUG.append((k + 1, int(w["trace"][k, 0]), float(w["trace"][k, 1]),
                                  self.age, refreshed, t1))
            if status == STATUS_CONVERGED:
                out, Q = f.out.copy(), f.Q.copy()
                break
            if status == STATUS_STALLED:
                # a fresh Jacobian's Newton stalled (not diverging) within STALL_ACCEPT × tol —
                # the films' noise floor, seen on the stiff housing modes next to a
                # near-contact outer film: keep its best iterate, count it
                self.stats.n_stalled += 1
                y, out, Q = w["y"].copy(), w["out"].copy(), w["Q"].copy()
                break
            if status == STATUS_NONFINITE:
                raise TransientFailure("state became non-finite (the simulation blew up)", t1, y)
            if status == STATUS_FAILED:
                raise TransientFailure("Newton did not converge", t1, y)
            self._factor(t1, y, ring_angle, gh, h)  # STATUS_REFACTOR
            refreshed = given = True
        self.age += 1
        self.eta = eta if math.isfinite(eta) else 1.0
        if it > SLOW_ITERS or rate > SLOW_RATE:
            self.lu = None  # refresh at the next step
        return y, out, Q

    def _full_newton(self, t1: float, psi: np.ndarray, y: np.ndarray, gh: float, phi1: float,
                     ring_angle: np.ndarray, h: float
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Solve y − ψ − γh f(t₁, y) = 0 by Newton with the Jacobian taken afresh at every
        iterate (``FULL_NEWTON_ITERS`` at most; each costs a Jacobian's film solves), stopping on
        ‖Δ‖ ≤ 1. For a step whose modified Newton failed with a fresh Jacobian: next to a
        near-contact film the film stiffness changes by orders of magnitude within the
        ``MAX_DE`` move, and the modified iteration falls into a 2-cycle between a squeezed film
        (a large update, damped) and a released one. Seen at 200 krpm: the turbine-side outer
        film alternated between ε 0.972 (p_max 1200 MPa) and 0.923 (0.4 MPa) for 12
        iterations, and full Newton converged to ε 0.968 in 8."""
        f = self.films
        scale = self.tol * self._typ_for(h)
        w = self._work
        y = y.copy()  # iterated in place by the compiled loop
        assert self.m.housing is None or f.frozen_q is not None  # as in ``_newton``
        # the last iterate's LU stays for the next step (fresh, η reset to 1)
        for _ in range(FULL_NEWTON_ITERS):
            self._factor(t1, y, ring_angle, gh, h)  # leaves the films solved at y
            assert self.lu is not None
            args = self._rhs_args(t1, y, phi1, ring_angle, h)
            t0 = time.perf_counter()
            # one iteration on the base solves; no early stop (η = ∞), no stall accepted
            status, it, _, _, n_damped, sweeps = newton_iterate(
                args, True, psi, gh, self.lu[0], self.lu[1], self.lu[2], scale, f.E_all,
                self.c_all, self.max_de, 0.0, 1, 0.0, True, math.inf, 0.0, w["delta"], w["y"],
                w["out"], w["Q"], w["trace"])
            self._book(time.perf_counter() - t0, it, 0, n_damped, sweeps, f.threaded)
            if status == STATUS_CONVERGED:
                self.eta = 1.0
                return y, f.out.copy(), f.Q.copy()
            if status == STATUS_NONFINITE:
                raise TransientFailure("state became non-finite (the simulation blew up)", t1, y)
        raise TransientFailure("Newton did not converge", t1, y)

    def _book(self, seconds: float, n_eval: int, n_solved: int, n_damped: int, sweeps: float,
              threaded: bool) -> None:
        """Stats and the films' thread choice for ``n_eval`` evaluations of one compiled Newton
        loop that ran ``threaded``, ``n_solved`` of them with film solves (the first may reuse
        the Jacobian's base solves; its back-substitutions, a few µs each, are booked with the
        films). The choice is booked solve by solve (averages) until it switches: the rest ran
        in the old mode and would spoil the new mode's timing."""
        f = self.films
        f.count(4 * n_solved, seconds, sweeps)
        for _ in range(n_solved):
            if f.threads.threaded != threaded:
                break
            f.threads.record(seconds / n_solved, sweeps / n_solved)
        self.stats.n_f += n_eval
        self.stats.n_newton += n_eval
        self.stats.n_damped += n_damped

    def step(self, t: float, hist: list[np.ndarray], phi1: float,
             ring_angle: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance from t to t + dt; ``hist`` = [y_n, y_{n−1}, y_{n−2}] (most recent first,
        as many as available). Returns (y_{n+1}, film outputs, Q). A step whose Newton fails
        is retried from y_n with a fresh Jacobian (with ≥ 2 history entries), then by full
        Newton from y_n (``_full_newton``), then as N_SUB, N_SUB², N_SUB³ backward-Euler
        sub-steps (films accepted after each) before :class:`TransientFailure` is raised."""
        psi, y0 = np.empty_like(hist[0]), np.empty_like(hist[0])
        gamma = bdf2_start(hist[0], hist[min(1, len(hist) - 1)], hist[min(2, len(hist) - 1)],
                           len(hist), psi, y0)
        # the films' state at t: a light checkpoint, made a full copy (``_films_at_start``)
        # once a retry needs it (sub-steps accept) or up front when the step may be split
        start = _FilmsAtStart(self.films, full=self.lte_tol is not None)
        # bore deformation from the predicted housing state (O(h³) off the converged one):
        # keeps the deformation–pressure feedback, absent from the film Jacobian, out of the
        # Newton iteration (it diverged at ε_outer ≈ 0.95 otherwise)
        self._freeze_bore(y0)
        try:
            y, out, Q, failed = self._solve_step(t, hist, psi, y0, gamma, phi1, ring_angle,
                                                 start)
        finally:  # the step's hold on the bore and its retry settings end with it
            self.films.frozen_q = None
            self.exact_jacobian = False
            self.max_de = MAX_DE
        self.stats.n_steps += 1
        if len(hist) >= 3:
            lte = scaled_max_difference(y, y0, self.typ) * 2.0 / 9.0
            if self.lte_tol is not None and lte > self.lte_tol and not failed:
                split = self._split(t, hist, phi1, ring_angle, start.states())
                if split is not None:
                    self.stats.n_split += 1
                    return split
            self.stats.lte_max_rel = max(self.stats.lte_max_rel, lte)
        return y, out, Q

    def _solve_step(self, t: float, hist: list[np.ndarray], psi: np.ndarray, y0: np.ndarray,
                    gamma: float, phi1: float, ring_angle: np.ndarray, start: _FilmsAtStart
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """``step``'s solve from the predictor y0 (ψ, γ of the step), with the films accepted:
        Newton, else the retries and sub-steps (their settings are ``step``'s to reset).
        Returns (y, film outputs, Q, whether the first Newton failed)."""
        h = self.dt
        t1 = t + h
        failure: TransientFailure | None = None
        y: np.ndarray | None = None
        try:
            y, out, Q = self._newton(t1, psi, y0, gamma * h, phi1, ring_angle, h)
            self.films.accept()
        except TransientFailure as exc:
            failure = exc
            y = None
            # the retries take Jacobians from fully converged perturbed solves (near contact
            # the loose ones can steer a fresh-Jacobian Newton wrong: with the elastic housing
            # rows on, a fanned-out 160 krpm demo point failed at ε_outer 0.96 with them)
            self.exact_jacobian = True
            self.max_de = MAX_DE_RETRY
            # from y_n: modified Newton with a fresh Jacobian (near contact the history has
            # kinks — the stiff housing modes follow the film load quasi-statically — and the
            # quadratic predictor can land far off; needs a history), then full Newton (a
            # near-contact film can hold modified Newton in a 2-cycle, ``_full_newton``)
            retries = [(self._full_newton, "n_full_newton")]
            if len(hist) >= 2:
                retries.insert(0, (self._newton, "n_repredicted"))
            for solve, counter in retries:
                start.restore()
                self.lu = None
                self._freeze_bore(hist[0])
                try:
                    y, out, Q = solve(t1, psi, hist[0].copy(), gamma * h, phi1, ring_angle, h)
                except TransientFailure as exc2:
                    failure = exc2
                    y = None
                    continue
                self.films.accept()
                setattr(self.stats, counter, getattr(self.stats, counter) + 1)
                break
        if y is None:
            for n_sub in (N_SUB, N_SUB ** 2, N_SUB ** 3):
                start.restore()
                self.lu = None
                try:
                    y, out, Q = self._substeps(t, hist[0], n_sub, phi1, ring_angle)
                    break
                except TransientFailure as exc2:
                    failure = exc2
            if y is None:
                assert failure is not None
                raise failure from None
            self.stats.n_substepped += 1
            self.lu = None
            self.films.restart_content_history()
        assert y is not None
        return y, out, Q, failure is not None

    def _freeze_bore(self, y: np.ndarray) -> None:
        """Hold the bore deformation at the housing coordinates of y during the Newton
        iterations (``FilmSet.frozen_q``; nothing without a housing)."""
        m = self.m
        if m.housing is not None:
            self.films.frozen_q = y[m.n_r:m.n_r + m.n_h].copy()

    def _split(self, t: float, hist: list[np.ndarray], phi1: float, ring_angle: np.ndarray,
               states: list) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The step from t as two half steps: variable-step BDF2 with ratio ω = ½
        (y − (9/8) y_n + (1/8) y_{n−1} = (3/4)(h/2) f), then constant-step BDF2 at h/2; the
        films restart from their states at t. None (the full step stands, films restored to
        it) if a half step's Newton fails."""
        films = self.films
        kept = films.save_states()
        films.restore_states(states)
        hh = 0.5 * self.dt
        y_n, y_1, y_2 = hist[0], hist[1], hist[2]
        phi_half = phi1 - self.omega(t) * hh
        try:
            y0 = 1.875 * y_n - 1.25 * y_1 + 0.375 * y_2  # quadratic predictor at t + h/2
            self._freeze_bore(y0)
            y_h, _, _ = self._newton(t + hh, 1.125 * y_n - 0.125 * y_1, y0, 0.75 * hh,
                                     phi_half, ring_angle, hh)
            films.accept()
            y0 = (8.0 * y_h - 6.0 * y_n + y_1) / 3.0  # quadratic through t + h/2, t, t − h
            self._freeze_bore(y0)
            y, out, Q = self._newton(t + self.dt, (4.0 * y_h - y_n) / 3.0, y0, hh / 1.5,
                                     phi1, ring_angle, hh)
            films.accept()
        except TransientFailure:
            films.restore_states(kept)
            return None
        finally:
            films.frozen_q = None
            self.lu = None  # factored for the half step's γh
        return y, out, Q

    def _substeps(self, t: float, y: np.ndarray, n_sub: int, phi1: float,
                  ring_angle: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        h = self.dt / n_sub
        om = self.omega(t)
        phi_end = phi1
        for j in range(n_sub):
            tj = t + (j + 1) * h
            phi = phi_end - om * (self.dt - (j + 1) * h)
            y, out, Q = self._newton(tj, y.copy(), y.copy(), h, phi, ring_angle, h)
            self.films.accept()
        return y, out, Q

