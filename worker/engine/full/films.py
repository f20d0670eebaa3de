"""The four 2D JFO films of the full model (inner and outer film per bearing), warm-started.

Film f of bearing k: ``FilmSolver`` from ``worker.engine.films`` (its public API only). Inner
film: inner surface = journal (Ω), outer = ring bore (Ω_R); ring feed holes rotate with the ring
(``feed_rotation`` = ring angle). Outer film: inner = ring (Ω_R), outer = housing bore (0); the
housing supply holes are fixed at the feed-hole angles. Both fed at the bearing's supply pressure.

Per evaluation the relative kinematics (e, ė) of each film come from the model's maps
(``FullModel.E_inner/E_outer``); outputs are forces on the inner surfaces, torques on each
surface, peak pressure, h_min, power loss and (outer film) the pressure field for the housing.
The Jacobian ∂F/∂(e, ė) is a forward difference with the same transient step (4 extra solves
per film); the solver's warm-start state is saved and restored around it. Evaluations and
Jacobians go through ``films.batch`` (one compiled call for the four films, the two bearings on
two threads when ``engine_threads()`` allows).
"""

from __future__ import annotations

import math
import time

import numpy as np

from worker.engine.contact import GreenwoodTripp
from worker.engine.films import loads as ld
from worker.engine.films.batch import (
    N_STATE,
    S_HASX,
    S_MU,
    S_OMIN,
    S_OMOUT,
    ThreadChoice,
    accept_four,
    check_four,
    perturb_four,
    perturb_four_serial,
    use_engine_threads,
)
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply
from worker.engine.full.kernels import (  # noqa: F401 - the out columns, re-exported
    FC,
    FX,
    FY,
    HMIN,
    ITER,
    MX,
    MY,
    N_OUT,
    PMAX,
    POW,
    T_IN,
    T_OUT,
    bore_deformation,
    film_loads,
    film_states,
)
from worker.engine.full.model import FullModel

JAC_REL_STEP = 1e-3  # forward-difference step of the film Jacobian, relative to the clearance
# film tolerance of the transient Jacobian's perturbed solves (the base solve keeps the films'
# own, 1e-7). The Jacobian only steers modified Newton, whose residual uses the base films: on
# the 10-point demo (settle and record 10 ms) 1e-5 cut the perturbed solves' sweeps 25.3 → 18.3
# and all film sweeps by 5.5 %, with 2 % fewer Newton evaluations and 4 % fewer Jacobians; 3e-5
# needed as many sweeps in all (more Newton iterations), 1e-4 broke the static equilibrium
JAC_FILM_TOL = 1e-5
# film tolerance of a Newton solve's first evaluation when it solves the films (at the step's
# predictor; ``newton_loop.newton_iterate``'s first_tol). That evaluation is hardly ever the
# last: its update moves the films further than this tolerance, and a loose evaluation may
# not end the iteration, so the converged state and the accepted films rest on solves at the
# films' own tolerance. Demo (10 points, 0.05 + 0.05 s, eleventh session): SOR sweeps
# 22.75 M → 19.37 M (−15 %), film solves +0.8 %, wall −4 … −5 % (alternating runs); 1e-5 cut
# the sweeps to 20.44 M. Thirteenth session, looser: 1e-3 cut the demo's sweeps 19.45 M →
# 18.16 M (−6.6 %, solves 810,052 → 809,068), but the outer-clearance-15 µm study's 20 krpm
# point (inner films at ε ≈ 0.96) then failed at 72–77 ms with 3e-4, 5e-4 and 1e-3 alike,
# where 1e-4 runs through: not taken
PREDICTOR_FILM_TOL = 1e-4


class FilmSet:
    """Four FilmSolvers (order: bearing 0 inner, bearing 0 outer, bearing 1 inner, outer)."""

    def __init__(self, model: FullModel, *, tol: float | None = None) -> None:
        """``tol``: the films' SOR tolerance (docs/films.md), default
        ``analysis.full.film_tol``."""
        self.model = model
        fo = model.design.analysis.full
        tol = fo.film_tol if tol is None else tol
        self.solvers: list[FilmSolver] = []
        contact = None
        if fo.asperity_contact:  # Greenwood-Tripp, ηβσ = 0.04, σ/β = 0.01 (analytic.md)
            sg = fo.roughness_um * 1e-6
            contact = GreenwoodTripp(sigma=sg, beta=100 * sg, eta=0.04 / (sg * 100 * sg))
        mus: list[float] = []
        for k, (b, bs) in enumerate(zip(model.inputs.bearings, model.design.bearings,
                                        strict=True)):
            p_sup = bs.supply_pressure_bar * 1e5
            for R, c, L, mu, gr in ((b.R_i, b.c_i, b.L_i, b.mu_i, fo.inner_grid),
                                    (b.R_o, b.c_o, b.L_o, b.mu_o, fo.outer_grid)):
                feeds = tuple(
                    Feed(angle=math.radians(fh.angle_deg), pressure=p_sup,
                         width=fh.diameter_mm * 1e-3 / R, z=0.0,
                         axial_length=min(fh.diameter_mm * 1e-3, L))
                    for fh in bs.feed_holes)
                s = FilmSolver(FilmGeometry(R, c, L), FilmGrid(gr.n_theta, gr.n_z),
                               fo.cavitation, Supply(feeds=feeds), contact, tol=tol,
                               time_scheme=fo.film_time_scheme)
                self.solvers.append(s)
                mus.append(mu)
            del k
        self.out = np.zeros((4, N_OUT))
        self.n_solves = 0
        self.n_sweeps = 0.0  # SOR sweeps of those solves: a work count that no host's load moves
        self.t_solve = 0.0
        # housing coordinates held for the bore deformation during a time step's Newton
        # iterations (the transient sets it to the predictor; None: from u)
        self.frozen_q: np.ndarray | None = None
        self._bore_from: np.ndarray | None = None  # the frozen_q the bore buffers hold
        m = model
        # coupling maps stacked in film order (e of film r = rows 2r, 2r + 1), film state rows
        self.E_all = np.vstack([m.E_inner[0], m.E_outer[0], m.E_inner[1], m.E_outer[1]])
        self.A_all = np.vstack([m.A_inner[0], m.A_inner[1]])
        # the Jacobian's base and perturbed solves: outputs (film, solve, column), pressure fields
        self.jac_outputs = np.zeros((4, 5, ld.NOUT))
        self.jac_fields = [np.zeros((5, s.grid.n_theta * s.grid.n_z)) for s in self.solvers]
        check_four(self.solvers)
        self.threads = ThreadChoice(use_engine_threads() > 1)
        self.states = np.zeros((4, N_STATE))
        self.states[:, S_MU] = mus
        self.states[1::2, S_HASX] = 1.0 if model.housing is not None else 0.0
        self.cell_area = [s.geometry.radius * (2 * math.pi / s.grid.n_theta)
                          * s.geometry.length / s.grid.n_z for s in self.solvers[1::2]]
        # housing load of the outer films Σ_c p_c ΔA D[c, :] = Wᵀ (Σ_c p_c ΔA U[c, :]) with
        # D = U W (``model.low_rank``): the ΔA-weighted basis U ΔA and the coordinates W
        hp = model.housing
        self.projections = ([np.ascontiguousarray(hp.deformation_basis[k] * self.cell_area[k])
                             for k in range(2)] if hp is not None
                            else [np.zeros((1, 0)), np.zeros((1, 0))])
        self.coords = ([np.ascontiguousarray(hp.deformation_coords[k]) for k in range(2)]
                       if hp is not None else [np.zeros((0, 0)), np.zeros((0, 0))])
        self.Q = np.zeros(model.n_d)
        self.torque = np.zeros(2)
        # the outer films' bore deformation (m), filled in place (``kernel_args``), and the four
        # films' kernel arguments on the solvers' arrays and these buffers
        self._fields = [s.fields for s in self.solvers]
        self._bore = [np.zeros((s.grid.n_theta, s.grid.n_z)) for s in self.solvers[1::2]]
        self._basis_t = ([np.ascontiguousarray(hp.deformation_basis[k].T) for k in range(2)]
                         if hp is not None else [])
        self._args = [s.kernel_args(self._bore[k // 2] if k % 2 and hp is not None else None)
                      for k, s in enumerate(self.solvers)]

    # ----------------------------------------------------------------------- evaluation
    def kernel_args(self, u: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """The four films' kernel arguments (always the same list: the solvers' arrays and the
        outer films' bore-deformation buffers, updated in place). The buffers are filled from
        ``frozen_q`` (the step's predicted housing coordinates) or, when it is None, from u;
        not again while ``frozen_q`` is the array they were filled from (a time step's Newton
        iterations and Jacobian)."""
        m = self.model
        q = self.frozen_q
        if m.housing is not None and (q is None or q is not self._bore_from):
            qh = np.ascontiguousarray(u[m.n_r:m.n_r + m.n_h] if q is None else q)
            for k in range(2):
                bore_deformation(self._basis_t[k], self.coords[k], qh, self._bore[k])
                self.solvers[2 * k + 1].extra_gap_changed()
            self._bore_from = q
        return self._args

    def evaluate(self, u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                 ring_angle: np.ndarray, dt: float | None) -> np.ndarray:
        """Solve the four films in one compiled call (``films.batch.solve_four``: two films
        per Numba thread, ``kernels.film_loads``); fills and returns ``out``
        (4 × N_OUT), and ``Q``, ``torque``.

        (Tried and dropped: reusing a barely moved film with F + J Δx — with the Jacobian
        refreshed only every 4–16 steps that is a first-order error of ~1 % of J Δx; and
        Python threads for the films — a hand-off costs ~100 µs, the compiled prange ~10 µs.)"""
        t0 = time.perf_counter()
        a = self.kernel_args(u)
        film_loads(u, v, omega, om_r, ring_angle, 0.0 if dt is None else dt, self.E_all,
                   self.A_all, self.states, a[0], a[1], a[2], a[3], self.projections[0],
                   self.projections[1], self.coords[0], self.coords[1], self.model.n_r,
                   self.threaded, True, self.out, self.Q,
                   self.torque)
        self.count(4, time.perf_counter() - t0, self.last_sweeps())
        return self.out

    @property
    def mu(self) -> np.ndarray:
        """Film viscosities [Pa·s] in film order (view of the state rows)."""
        return self.states[:, S_MU]

    @property
    def threaded(self) -> bool:
        """Batched films on two threads (else serial): ``ThreadChoice``'s current pick."""
        return self.threads.threaded

    def count(self, n: int, seconds: float, sweeps: float) -> None:
        """Book n film solves taking ``seconds`` and ``sweeps`` SOR sweeps in all (stats; also
        for ``kernels.full_rhs`` calls)."""
        self.n_solves += n
        self.n_sweeps += sweeps
        self.t_solve += seconds

    def last_sweeps(self) -> float:
        """SOR sweeps of the last four-film evaluation (``out``; a film that hit its sweep
        limit reports them negative)."""
        return float(np.abs(self.out[:, ITER]).sum())

    def time_threads(self, seconds: float) -> None:
        """Book a transient evaluation of the four films with the thread choice (steady
        solves, slower per sweep, would skew its timing)."""
        self.threads.record(seconds, self.last_sweeps())

    def save_states(self) -> list:
        """The four solvers' states (fields and content history), for ``restore_states``."""
        return [s.get_state() for s in self.solvers]

    def checkpoint(self) -> list:
        """The four solvers' ``FilmSolver.checkpoint``: undoes solves, not an ``accept``."""
        return [s.checkpoint() for s in self.solvers]

    def rollback(self, checkpoints: list) -> None:
        for s, cp in zip(self.solvers, checkpoints, strict=True):
            s.rollback(cp)

    def restore_states(self, states: list) -> None:
        """Back to ``save_states``' result (also from another FilmSet on the same grids)."""
        for s, st in zip(self.solvers, states, strict=True):
            s.set_state(st)

    def accept(self) -> None:
        """Accept the last evaluation as the films' new time level (``FilmSolver.accept``; the
        four films' field copies in one compiled call)."""
        accept_four(*self._fields)
        for s in self.solvers:
            s.accepted_fields()

    def reset(self) -> None:
        for s in self.solvers:
            s.reset()

    def restart_content_history(self) -> None:
        """Next transient film step by implicit Euler (after sub-steps: variable-step BDF2 is
        not zero-stable for a step more than 1 + √2 times the previous one)."""
        for s in self.solvers:
            s.restart_time_history()

    def perturb(self, u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                ring_angle: np.ndarray, dt: float | None, keep_base: bool = False,
                exact: bool = False) -> np.ndarray:
        """The base solve and the four perturbed ones of each film (δe = 1e-3 c,
        δė = δe · max(|Ω_in + Ω_out|/2, 1/s)) into ``jac_outputs`` and ``jac_fields``, the
        forward differences ``newton_matrix.full_jacobian`` builds J from; returns the steps
        (4 films × 4). The tilt is held at the current value (its derivatives are
        left out of the Jacobian). ``keep_base``: leave the films as solved at (u, u̇)
        (``batch._perturbed``), so that an evaluation there next can skip the solves
        (``kernels.full_rhs``'s ``solve_films``)."""
        t0 = time.perf_counter()
        states = self.states
        film_states(u, v, omega, om_r, ring_angle, 0.0 if dt is None else dt, self.E_all,
                    self.A_all, states)
        args = self.kernel_args(u)
        jobs = []
        steps = np.empty((4, 4))
        for f, s in enumerate(self.solvers):
            de = JAC_REL_STEP * s.geometry.clearance
            dv = de * max(abs(states[f, S_OMIN] + states[f, S_OMOUT]) / 2.0, 1.0)
            steps[f] = (de, de, dv, dv)
            jobs.append((args[f], states[f], steps[f], self.jac_outputs[f], self.jac_fields[f]))
        perturb = perturb_four if self.threaded else perturb_four_serial
        # steady Jacobians (the static equilibrium) keep the films' tolerance
        # (``exact``: the same for all five, as a failed step's retries ask)
        loose = JAC_FILM_TOL if dt and not exact else 0.0
        perturb(jobs[0], jobs[1], jobs[2], jobs[3], keep_base, loose)
        self.count(20, time.perf_counter() - t0,
                   float(np.abs(self.jac_outputs[:, :, ld.ITERS]).sum()))
        return steps

    def set_viscosities(self, mu: np.ndarray) -> None:
        """Film viscosities [Pa·s] in film order (a thermal model's result)."""
        self.states[:, S_MU] = mu

    def side_flows(self) -> np.ndarray:
        """Net outflow at the film ends of the last evaluation, per film [m³/s]."""
        return np.array([s.kernel_result().out[ld.QSIDE] for s in self.solvers])

    def petroff_torque_slope(self) -> np.ndarray:
        """∂T_ring/∂Ω_R per bearing (N·m·s, negative): −2π R³ L (μ_i/c_i + μ_o/c_o · R_o³L_o
        / (R_i³L_i)) in the concentric Petroff limit (analytic.md), used in the Newton matrix."""
        out = np.zeros(2)
        for k, b in enumerate(self.model.inputs.bearings):
            mu_i, mu_o = self.mu[2 * k], self.mu[2 * k + 1]
            out[k] = -2.0 * math.pi * (mu_i * b.R_i ** 3 * b.L_i / b.c_i
                                       + mu_o * b.R_o ** 3 * b.L_o / b.c_o)
        return out

