"""The four 2D JFO films of the full model (inner and outer film per bearing), warm-started.

Film f of bearing k: ``FilmSolver`` from ``worker.engine.films`` (its public API only). Inner
film: inner surface = journal (Ω), outer = ring bore (Ω_R); ring feed holes rotate with the ring
(``feed_rotation`` = ring angle). Outer film: inner = ring (Ω_R), outer = housing bore (0); the
housing supply holes are fixed at the feed-hole angles. Both fed at the bearing's supply pressure.

Per evaluation the relative kinematics (e, ė) of each film come from the model's maps
(``FullModel.E_inner/E_outer``); outputs are forces on the inner surfaces, torques on each
surface, peak pressure, h_min, power loss and (outer film) the pressure field for the housing.
The Jacobian ∂F/∂(e, ė) is a forward difference with the same transient step (4 extra solves
per film); the solver's warm-start state is saved and restored around it.
"""

from __future__ import annotations

import math
import time

import numpy as np

from worker.engine.contact import GreenwoodTripp
from worker.engine.films import loads as ld
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply
from worker.engine.full.model import FullModel

# outputs per film (row of FilmSet.out)
FX, FY, T_IN, T_OUT, PMAX, HMIN, POW, ITER, FC, MX, MY = range(11)
N_OUT = 11
JAC_REL_STEP = 1e-3  # forward-difference step of the film Jacobian, relative to the clearance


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
        self.cell_area = [s.geometry.radius * (2 * math.pi / s.grid.n_theta)
                          * s.geometry.length / s.grid.n_z for s in self.solvers[1::2]]

    def evaluate_loads(self, u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                       ring_angle: np.ndarray, dt: float | None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Solve the four films; (out 4 × N_OUT, generalized film load Q (n_d), ring torques
        (2)): Q = Σ Eᵀ F + Aᵀ M (tilt moments) + the housing rows Dᵀ (p ΔA)."""
        m = self.model
        out = self.evaluate(u, v, omega, om_r, ring_angle, dt)
        Q = np.zeros(m.n_d)
        torque = np.zeros(2)
        for k in range(2):
            fi, fo = out[2 * k], out[2 * k + 1]
            Q += m.E_inner[k].T @ fi[[FX, FY]] + m.E_outer[k].T @ fo[[FX, FY]]
            Q += m.A_inner[k].T @ fi[[MX, MY]]
            if m.housing is not None:
                Q[m.n_r:m.n_r + m.n_h] += self.housing_load[k]
            torque[k] = fi[T_OUT] + fo[T_IN]
        return out, Q, torque

    # ----------------------------------------------------------------------- kinematics
    def kinematics(self, u: np.ndarray, v: np.ndarray, omega: float,
                   om_r: np.ndarray) -> list[tuple[float, float, float, float, float, float]]:
        """(e_x, e_y, ė_x, ė_y, Ω_in, Ω_out) per film."""
        m = self.model
        ks = []
        for k in range(2):
            ei, dei = m.E_inner[k] @ u, m.E_inner[k] @ v
            eo, deo = m.E_outer[k] @ u, m.E_outer[k] @ v
            ks.append((ei[0], ei[1], dei[0], dei[1], omega, om_r[k]))
            ks.append((eo[0], eo[1], deo[0], deo[1], om_r[k], 0.0))
        return ks

    def tilts(self, u: np.ndarray, v: np.ndarray
              ) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """(tilt a, tilt rate ȧ) per film: the journal's slopes in the inner films, 0 outer."""
        m = self.model
        out: list[tuple[tuple[float, float], tuple[float, float]]] = []
        for k in range(2):
            a, da = m.A_inner[k] @ u, m.A_inner[k] @ v
            out.append(((float(a[0]), float(a[1])), (float(da[0]), float(da[1]))))
            out.append(((0.0, 0.0), (0.0, 0.0)))
        return out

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
        """Solve the four films; fills and returns ``out`` (4 × N_OUT) and ``housing_load``.

        (Two things were tried and dropped: reusing a barely moved film with F + J Δx — with
        the Jacobian refreshed only every 4–16 steps that is a first-order error of ~1 % of
        J Δx; and solving bearing 0's films on a second thread — the kernel releases the GIL
        and scales 2× on its own, but a thread hand-off costs ~100 µs here.)"""
        t0 = time.perf_counter()
        kin = self.kinematics(u, v, omega, om_r)
        tilt = self.tilts(u, v)
        for f, s in enumerate(self.solvers):
            k = f // 2
            ex, ey, dex, dey, oi, oo = kin[f]
            outer = f % 2 == 1
            r = s.solve(ex, ey, dex, dey, oi, oo, self.mu[f], tilt[f][0], tilt[f][1],
                        extra_gap=self.extra_gap(k, u) if outer else None, dt=dt,
                        feed_rotation=0.0 if outer else float(ring_angle[k]))
            o, ro = self.out[f], r.out
            o[FX], o[FY], o[T_IN], o[T_OUT] = ro[ld.FX], ro[ld.FY], ro[ld.TIN], ro[ld.TOUT]
            o[PMAX], o[HMIN], o[POW], o[ITER] = ro[ld.PMAX], ro[ld.HMIN], r.power_loss, ro[ld.ITERS]
            o[FC] = math.hypot(ro[ld.FCX], ro[ld.FCY])
            o[MX], o[MY] = ro[ld.MX], ro[ld.MY]
            if outer and self.model.housing is not None:
                self.housing_load[k] = self.model.housing.deformation[k].T @ (
                    r.pressure.ravel() * self.cell_area[k])
        self.n_solves += 4
        self.t_solve += time.perf_counter() - t0
        return self.out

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
        jac = [self._film_jacobian(f, u, kin, tilt, ring_angle, dt) for f in range(4)]
        self.n_solves += 20
        self.t_solve += time.perf_counter() - t0
        return jac

    def _film_jacobian(self, f: int, u: np.ndarray, kin: list, tilt: list,
                       ring_angle: np.ndarray, dt: float | None) -> np.ndarray:
        """Film f's forward-difference Jacobian (see ``jacobian``); its state is restored."""
        s = self.solvers[f]
        k = f // 2
        outer = f % 2 == 1
        extra = self.extra_gap(k, u) if outer else None
        rot = 0.0 if outer else float(ring_angle[k])
        state = s.get_state()
        x0 = np.array(kin[f][:4], dtype=float)
        oi, oo = kin[f][4], kin[f][5]
        c = s.geometry.clearance
        de = JAC_REL_STEP * c
        dv = de * max(abs(oi + oo) / 2.0, 1.0)
        hmap = (self.model.housing.deformation[k]
                if outer and self.model.housing is not None else None)
        area = self.cell_area[k]

        def outs(x: np.ndarray) -> np.ndarray:
            r = s.solve(x[0], x[1], x[2], x[3], oi, oo, self.mu[f], tilt[f][0], tilt[f][1],
                        extra_gap=extra, dt=dt, feed_rotation=rot)
            head = np.array([r.force_x, r.force_y, r.torque_inner] if outer else
                            [r.force_x, r.force_y, r.torque_outer, r.moment_x, r.moment_y])
            if outer and hmap is not None:
                return np.concatenate([head, hmap.T @ (r.pressure.ravel() * area)])
            return head

        try:
            f0 = outs(x0)
            J = np.zeros((f0.size, 4))
            for j, step in enumerate((de, de, dv, dv)):
                xp = x0.copy()
                xp[j] += step
                J[:, j] = (outs(xp) - f0) / step
        finally:
            s.set_state(state)
        return J

    def petroff_torque_slope(self) -> np.ndarray:
        """∂T_ring/∂Ω_R per bearing (N·m·s, negative): −2π R³ L (μ_i/c_i + μ_o/c_o · R_o³L_o
        / (R_i³L_i)) in the concentric Petroff limit (analytic.md), used in the Newton matrix."""
        out = np.zeros(2)
        for k, b in enumerate(self.model.inputs.bearings):
            out[k] = -2.0 * math.pi * (b.mu_i * b.R_i ** 3 * b.L_i / b.c_i
                                       + b.mu_o * b.R_o ** 3 * b.L_o / b.c_o)
        return out

