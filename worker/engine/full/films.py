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
from worker.engine.films.batch import check_four, perturb_four, solve_four, use_engine_threads
from worker.engine.films.fast import POWER
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply
from worker.engine.full.model import FullModel

# outputs per film (row of FilmSet.out)
FX, FY, T_IN, T_OUT, PMAX, HMIN, POW, ITER, FC, MX, MY = range(11)
N_OUT = 11
JAC_REL_STEP = 1e-3  # forward-difference step of the film Jacobian, relative to the clearance
# FilmSet.out columns ← the solver's output slots
_DST = np.array([FX, FY, T_IN, T_OUT, PMAX, HMIN, POW, ITER, MX, MY])
_SRC = np.array([ld.FX, ld.FY, ld.TIN, ld.TOUT, ld.PMAX, ld.HMIN, POWER, ld.ITERS, ld.MX, ld.MY])


class FilmSet:
    """Four FilmSolvers (order: bearing 0 inner, bearing 0 outer, bearing 1 inner, outer)."""

    def __init__(self, model: FullModel, *, tol: float = 1e-7) -> None:
        self.model = model
        fo = model.design.analysis.full
        self.solvers: list[FilmSolver] = []
        contact = None
        if fo.asperity_contact:  # Greenwood-Tripp, ηβσ = 0.04, σ/β = 0.01 (analytic.md)
            sg = fo.roughness_um * 1e-6
            contact = GreenwoodTripp(sigma=sg, beta=100 * sg, eta=0.04 / (sg * 100 * sg))
        self.mu: list[float] = []
        self.kind: list[str] = []
        for k, (b, bs) in enumerate(zip(model.inputs.bearings, model.design.bearings,
                                        strict=True)):
            p_sup = bs.supply_pressure_bar * 1e5
            for kind, R, c, L, mu, gr in (("inner", b.R_i, b.c_i, b.L_i, b.mu_i, fo.inner_grid),
                                          ("outer", b.R_o, b.c_o, b.L_o, b.mu_o, fo.outer_grid)):
                feeds = tuple(
                    Feed(angle=math.radians(fh.angle_deg), pressure=p_sup,
                         width=fh.diameter_mm * 1e-3 / R, z=0.0,
                         axial_length=min(fh.diameter_mm * 1e-3, L))
                    for fh in bs.feed_holes)
                s = FilmSolver(FilmGeometry(R, c, L), FilmGrid(gr.n_theta, gr.n_z),
                               fo.cavitation, Supply(feeds=feeds), contact, tol=tol,
                               time_scheme=fo.film_time_scheme)
                self.solvers.append(s)
                self.mu.append(mu)
                self.kind.append(kind)
            del k
        self.out = np.zeros((4, N_OUT))
        self.n_solves = 0
        self.t_solve = 0.0
        # housing coordinates held for the bore deformation during a time step's Newton
        # iterations (the transient sets it to the predictor; None: from u)
        self.frozen_q: np.ndarray | None = None
        self._gap_cache: list[tuple[np.ndarray, np.ndarray] | None] = [None, None]
        self.housing_load = [np.zeros(0), np.zeros(0)]  # Dᵀ (p ΔA) per outer film
        m = model
        self._E_all = np.vstack([m.E_inner[0], m.E_outer[0], m.E_inner[1], m.E_outer[1]])
        self._A_all = np.vstack([m.A_inner[0], m.A_inner[1]])
        self._jac_out = [np.zeros((5, ld.NOUT)) for _ in self.solvers]
        self._jac_fields = [np.zeros((5, s.grid.n_theta * s.grid.n_z)) for s in self.solvers]
        check_four(self.solvers)
        use_engine_threads()
        self.cell_area = [s.geometry.radius * (2 * math.pi / s.grid.n_theta)
                          * s.geometry.length / s.grid.n_z for s in self.solvers[1::2]]

    def evaluate_loads(self, u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                       ring_angle: np.ndarray, dt: float | None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Solve the four films; (out 4 × N_OUT, generalized film load Q (n_d), ring torques
        (2)): Q = Σ Eᵀ F + Aᵀ M (tilt moments) + the housing rows Dᵀ (p ΔA)."""
        m = self.model
        out = self.evaluate(u, v, omega, om_r, ring_angle, dt)
        Q = self._E_all.T @ out[:, FX:FY + 1].ravel() + self._A_all.T @ out[::2, MX:MY + 1].ravel()
        if m.housing is not None:
            Q[m.n_r:m.n_r + m.n_h] += self.housing_load[0] + self.housing_load[1]
        torque = out[::2, T_OUT] + out[1::2, T_IN]
        return out, Q, torque

    # ----------------------------------------------------------------------- kinematics
    def kinematics(self, u: np.ndarray, v: np.ndarray, omega: float,
                   om_r: np.ndarray) -> list[tuple[float, float, float, float, float, float]]:
        """(e_x, e_y, ė_x, ė_y, Ω_in, Ω_out) per film (order of ``solvers``)."""
        e = (self._E_all @ u).tolist()
        de = (self._E_all @ v).tolist()
        o0, o1 = float(om_r[0]), float(om_r[1])
        speeds = ((omega, o0), (o0, 0.0), (omega, o1), (o1, 0.0))
        return [(e[2 * f], e[2 * f + 1], de[2 * f], de[2 * f + 1], *speeds[f]) for f in range(4)]

    def tilts(self, u: np.ndarray, v: np.ndarray
              ) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """(tilt a, tilt rate ȧ) per film: the journal's slopes in the inner films, 0 outer."""
        a = (self._A_all @ u).tolist()
        da = (self._A_all @ v).tolist()
        z = ((0.0, 0.0), (0.0, 0.0))
        return [((a[0], a[1]), (da[0], da[1])), z, ((a[2], a[3]), (da[2], da[3])), z]

    def extra_gap(self, k: int, u: np.ndarray) -> np.ndarray | None:
        """Elastic bore deformation δ(θ, z) (m) of bearing k's outer film, or None; from
        ``frozen_q`` (the step's predicted housing coordinates) when set."""
        m = self.model
        if m.housing is None:
            return None
        q = u[m.n_r:m.n_r + m.n_h] if self.frozen_q is None else self.frozen_q
        cached = self._gap_cache[k]
        if cached is not None and cached[0] is q:  # the same frozen q: same field
            return cached[1]
        s = self.solvers[2 * k + 1]
        gap = (m.housing.deformation[k] @ q).reshape(s.grid.n_theta, s.grid.n_z)
        self._gap_cache[k] = (q, gap) if self.frozen_q is not None else None
        return gap

    def evaluate(self, u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                 ring_angle: np.ndarray, dt: float | None) -> np.ndarray:
        """Solve the four films in one compiled call (``films.batch.solve_four``: each bearing's
        two films on one Numba thread); fills and returns ``out`` (4 × N_OUT) and
        ``housing_load``.

        (Tried and dropped: reusing a barely moved film with F + J Δx — with the Jacobian
        refreshed only every 4–16 steps that is a first-order error of ~1 % of J Δx; and
        Python threads for the films — a hand-off costs ~100 µs, the compiled prange ~10 µs.)"""
        t0 = time.perf_counter()
        kin = self.kinematics(u, v, omega, om_r)
        tilt = self.tilts(u, v)
        args = [self._kernel_args(f, u, kin, tilt, ring_angle, dt) for f in range(4)]
        solve_four(*args)
        raw = np.vstack([a[-1] for a in args])  # each solver's out row (the kernel's last arg)
        self.out[:, _DST] = raw[:, _SRC]
        self.out[:, FC] = np.hypot(raw[:, ld.FCX], raw[:, ld.FCY])
        if self.model.housing is not None:
            for k in range(2):
                self.housing_load[k] = self.model.housing.deformation[k].T @ (
                    self.solvers[2 * k + 1].pressure.ravel() * self.cell_area[k])
        self.n_solves += 4
        self.t_solve += time.perf_counter() - t0
        return self.out

    def _kernel_args(self, f: int, u: np.ndarray, kin: list, tilt: list,
                     ring_angle: np.ndarray, dt: float | None) -> tuple[np.ndarray, ...]:
        """Film f's state loaded into its solver; the fast kernel's arguments."""
        k = f // 2
        outer = f % 2 == 1
        return self.solvers[f].kernel_args(
            kin[f][:4], kin[f][4:], self.mu[f], tilt=tilt[f],
            extra_gap=self.extra_gap(k, u) if outer else None, dt=dt,
            feed_rotation=0.0 if outer else float(ring_angle[k]))

    def accept(self) -> None:
        for s in self.solvers:
            s.accept()

    def reset(self) -> None:
        for s in self.solvers:
            s.reset()

    def restart_content_history(self) -> None:
        """Next transient film step by implicit Euler (after sub-steps: variable-step BDF2 is
        not zero-stable for a step more than 1 + √2 times the previous one)."""
        for s in self.solvers:
            s.restart_time_history()

    def jacobian(self, u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                 ring_angle: np.ndarray, dt: float | None) -> list[np.ndarray]:
        """Per film J: ∂(F_x, F_y, T_ring, …)/∂(e_x, e_y, ė_x, ė_y) by forward differences
        (δe = 1e-3 c, δė = δe · max(|Ω_in + Ω_out|/2, 1/s)); T_ring is the torque on the ring
        surface (outer surface of the inner film, inner surface of the outer film). Inner films
        add rows 3, 4: ∂(M_x, M_y)/∂(e, ė) (tilt moments on the journal); outer films with a
        housing add n_h rows: ∂(deformationᵀ p A)/∂(e, ė), the elastic housing load. The tilt
        itself is held at the current value (its derivatives are left out of the Jacobian)."""
        t0 = time.perf_counter()
        kin = self.kinematics(u, v, omega, om_r)
        tilt = self.tilts(u, v)
        jobs = []
        for f, s in enumerate(self.solvers):
            c = s.geometry.clearance
            de = JAC_REL_STEP * c
            dv = de * max(abs(kin[f][4] + kin[f][5]) / 2.0, 1.0)
            steps = np.array([de, de, dv, dv])
            n_cells = s.grid.n_theta * s.grid.n_z
            jobs.append((self._kernel_args(f, u, kin, tilt, ring_angle, dt), steps,
                         self._jac_out[f], self._jac_fields[f][:, :n_cells]))
        perturb_four(*jobs)
        jac = [self._film_jacobian(f, jobs[f][1]) for f in range(4)]
        self.n_solves += 20
        self.t_solve += time.perf_counter() - t0
        return jac

    def _film_jacobian(self, f: int, steps: np.ndarray) -> np.ndarray:
        """Film f's forward differences from the batched solves (see ``jacobian``)."""
        o = self._jac_out[f]
        outer = f % 2 == 1
        rows = [ld.FX, ld.FY, ld.TIN] if outer else [ld.FX, ld.FY, ld.TOUT, ld.MX, ld.MY]
        J = ((o[1:, rows] - o[0, rows]) / steps[:, None]).T
        if outer and self.model.housing is not None:
            k = f // 2
            dp = (self._jac_fields[f][1:] - self._jac_fields[f][0]) / steps[:, None]
            hj = self.model.housing.deformation[k].T @ (dp.T * self.cell_area[k])
            J = np.vstack([J, hj])
        return J

    def petroff_torque_slope(self) -> np.ndarray:
        """∂T_ring/∂Ω_R per bearing (N·m·s, negative): −2π R³ L (μ_i/c_i + μ_o/c_o · R_o³L_o
        / (R_i³L_i)) in the concentric Petroff limit (analytic.md), used in the Newton matrix."""
        out = np.zeros(2)
        for k, b in enumerate(self.model.inputs.bearings):
            out[k] = -2.0 * math.pi * (b.mu_i * b.R_i ** 3 * b.L_i / b.c_i
                                       + b.mu_o * b.R_o ** 3 * b.L_o / b.c_o)
        return out

