"""Assembly of the full-fidelity system: reduced rotor + two floating rings + reduced housing.

Displacement vector u (n_d) = [η (rotor modal, n_r), q (housing modal, n_h), x_R0, y_R0,
x_R1, y_R1]; state y = [u, u̇, Ω_R0, Ω_R1] (n = 2 n_d + 2). Structural equations (SI):

    M ü + (D + Ω G) u̇ + K u = f_unb(ϑ, Ω) + f_grav + Σ_films Q_f

M = diag(I_r, I_h, m_R), K = diag(ω_r², ω_h², 0), D = diag(D_r, D_h, 0), G only on η.
Film kinematics are linear maps of u (and u̇): inner film of bearing k, e = x_J,k − r_k
(journal rows of the reduced rotor minus the ring) with the journal's slopes as the film's
tilt (misalignment, ``analysis.full.journal_tilt``; rings do not tilt); outer film,
e = r_k − b_k (ring minus the bore centre, ``BoreInterface.centre``), plus the bore's elastic
deformation as an additive gap field δ(θ, z) = D_k q (``BoreInterface.deformation``).
Generalized film loads by virtual work: Q = E_fᵀ F_f + A_fᵀ M_f (tilt moments) for the rigid
parts (the bore gets −centreᵀ F_outer, contact included) plus the elastic part of the
outer-film pressure load, Q_h += deformationᵀ (p A) (pressure pushes the bore outward;
``BoreInterface.load`` minus its rigid part). Ring spin: J_R Ω̇_R = T_ring,inner film +
T_ring,outer film. Coordinates are relative to the mount; a moving mount (foundation
excitation, ``foundation.py``) loads every body by −M r a_b (``weight_xy``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from backend.spec.design import Design
from worker.engine.params import EngineInputs, from_design
from worker.engine.rotor.reduction import ReducedRotor, reduce_rotor
from worker.engine.rotor.spec import rotor_model_from_spec

FloatArray = NDArray[np.float64]


@dataclass
class HousingPart:
    """Housing in modal coordinates q (M = I): K, D (n_h × n_h); per bearing the bore-centre map
    (2, n_h) and the radial/deformation maps on the outer film's cells (n_cells, n_h);
    ``output_row`` (n_h,): displacement at the output node along its direction.
    ``deformation_basis`` U (n_cells, r) and ``deformation_coords`` W (r, n_h): the same
    deformation maps as U W of their rank r (``low_rank``; the interface reduction leaves
    r = 20 of n_h = 50 for the standard housing), what the transient computes with."""

    K: FloatArray
    D: FloatArray
    centre: list[FloatArray]
    radial: list[FloatArray]
    deformation: list[FloatArray]
    output_row: FloatArray
    frequencies_Hz: FloatArray
    info: dict
    deformation_basis: list[FloatArray] = field(default_factory=list)
    deformation_coords: list[FloatArray] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.deformation_basis:
            pairs = [low_rank(d) for d in self.deformation]
            self.deformation_basis = [u for u, _ in pairs]
            self.deformation_coords = [w for _, w in pairs]


def low_rank(D: FloatArray, rel_tol: float = 1e-10) -> tuple[FloatArray, FloatArray]:
    """D (m × n) = U W with U (m × r) orthonormal and W = S Vᵀ (r × n), r the number of
    singular values above ``rel_tol`` × the largest (SVD): exact to rounding when D has rank
    r. The bore deformation D_k q costs m r + r n instead of m n multiply-adds (the housing
    load Dᵀ (p ΔA) likewise): the Fourier interface reduction gives each bore r = 20 shapes.
    LAPACK on one thread, as in ``housing/blas.py``."""
    if D.size == 0:
        return np.zeros((D.shape[0], 0)), np.zeros((0, D.shape[1]))
    with threadpool_limits(limits=1, user_api="blas"):  # the same bits on any core count
        U, s, Vt = np.linalg.svd(D, full_matrices=False)
    r = int(np.count_nonzero(s > rel_tol * s[0])) if s[0] > 0.0 else 0
    return np.ascontiguousarray(U[:, :r]), np.ascontiguousarray(s[:r, None] * Vt[:r])


@dataclass
class FullModel:
    """Everything the full-fidelity transient needs, in SI (see the module docstring)."""

    inputs: EngineInputs
    design: Design
    rotor: ReducedRotor
    housing: HousingPart | None
    n_r: int
    n_h: int
    n_d: int
    E_inner: list[FloatArray]  # (2, n_d) per bearing: e_inner = E u
    E_outer: list[FloatArray]
    A_inner: list[FloatArray]  # (2, n_d) per bearing: tilt (de/dz) of the inner film = A u
    end_rows: list[FloatArray]  # (2, n_r): x, y at node 0 and at the last node
    mass: FloatArray  # (n_d,) diagonal mass
    K: FloatArray  # (n_d, n_d)
    D: FloatArray
    G: FloatArray  # (n_d, n_d), per rad/s
    f_grav: FloatArray
    unb_cos: FloatArray
    unb_sin: FloatArray
    weight_xy: FloatArray  # (2, n_d): load of a unit acceleration field along x, y (M r)

    @property
    def n_state(self) -> int:
        return 2 * self.n_d + 2

    @property
    def bearing_names(self) -> list[str]:
        return [b.name for b in self.inputs.bearings]

    def ring_slice(self, k: int) -> slice:
        """Displacement indices (x_R, y_R) of ring k in u."""
        a = self.n_r + self.n_h + 2 * k
        return slice(a, a + 2)

    @classmethod
    def build(cls, design: Design, housing_part: HousingPart | None | str = "auto") -> FullModel:
        """Reduce the rotor, load/build the housing (cached) and assemble the coupling maps."""
        inputs = from_design(design)
        fo = design.analysis.full
        jn = tuple(b.node for b in design.bearings)
        rm = rotor_model_from_spec(design.rotor, journal_nodes=jn)  # (validated already)
        rotor = reduce_rotor(rm, f_cut_Hz=fo.rotor_f_cut_Hz, damping_ratio=fo.rotor_damping_ratio)
        if isinstance(housing_part, str):
            rigid = design.housing.model == "rigid"
            housing_part = None if rigid else build_housing(design, inputs)
        n_r = rotor.n
        n_h = 0 if housing_part is None else housing_part.K.shape[0]
        n_d = n_r + n_h + 4
        mass = np.ones(n_d)
        K = np.zeros((n_d, n_d))
        D = np.zeros((n_d, n_d))
        G = np.zeros((n_d, n_d))
        K[:n_r, :n_r] = rotor.K
        D[:n_r, :n_r] = rotor.D
        G[:n_r, :n_r] = rotor.G
        if housing_part is not None:
            h = slice(n_r, n_r + n_h)
            K[h, h] = housing_part.K
            D[h, h] = housing_part.D
        g = inputs.analysis.gravity_m_s2
        f_grav = np.zeros(n_d)
        f_grav[:n_r] = rotor.gravity_force(g)
        weight_xy = np.zeros((2, n_d))
        weight_xy[:, :n_r] = rotor.weight_xy
        E_in, E_out, A_in = [], [], []
        for k, b in enumerate(inputs.bearings):
            Ai = np.zeros((2, n_d))
            if fo.journal_tilt:  # a_x = dux/dz = ry, a_y = duy/dz = −rx (rotor.elements)
                nj = design.bearings[k].node
                Ai[0, :n_r] = rotor.Phi[4 * nj + 3]
                Ai[1, :n_r] = -rotor.Phi[4 * nj + 2]
            A_in.append(Ai)
            rs = slice(n_r + n_h + 2 * k, n_r + n_h + 2 * k + 2)
            mass[rs] = b.ring_mass_kg
            weight_xy[0, rs.start] = weight_xy[1, rs.start + 1] = b.ring_mass_kg
            f_grav[rs.start + 1] = -b.ring_mass_kg * g
            Ei = np.zeros((2, n_d))
            Ei[:, :n_r] = rotor.journal_rows[2 * k:2 * k + 2]
            Ei[:, rs] = -np.eye(2)
            Eo = np.zeros((2, n_d))
            Eo[:, rs] = np.eye(2)
            if housing_part is not None:
                Eo[:, n_r:n_r + n_h] = -housing_part.centre[k]
            E_in.append(Ei)
            E_out.append(Eo)
        n_last = rm.n_nodes - 1
        ends = [rotor.Phi[[0, 1]], rotor.Phi[[4 * n_last, 4 * n_last + 1]]]
        uc = np.zeros(n_d)
        us = np.zeros(n_d)
        uc[:n_r] = rotor.unbalance_cos
        us[:n_r] = rotor.unbalance_sin
        return cls(inputs, design, rotor, housing_part, n_r, n_h, n_d, E_in, E_out, A_in, ends,
                   mass, K, D, G, f_grav, uc, us, weight_xy)

    # ------------------------------------------------------------------ linear structure
    def structural_accel(self, u: FloatArray, v: FloatArray, omega: float, phi: float,
                         q_film: FloatArray, base_accel: FloatArray | None = None,
                         unbalance_scale: float = 1.0) -> FloatArray:
        """ü = M⁻¹ (s f_unb + f_grav − M r a_b + Q_film − (D + ΩG) u̇ − K u); u relative to the
        mount, whose acceleration is ``base_accel`` (x, y) [m/s²] (foundation excitation); s:
        ``unbalance_scale`` (a fade-in from the static equilibrium)."""
        c, s = math.cos(phi), math.sin(phi)
        w2 = unbalance_scale * omega * omega
        f = w2 * (c * self.unb_cos + s * self.unb_sin) + self.f_grav + q_film
        if base_accel is not None:
            f = f - base_accel @ self.weight_xy
        f -= self.D @ v + omega * (self.G @ v) + self.K @ u
        return f / self.mass

    def scales(self, speed_rpm: float) -> FloatArray:
        """Typical magnitudes per state component: c_i on rotor coordinates (per unit journal
        displacement), c_o on rings, 1e-3 c_o on housing coordinates; ×Ω for velocities; Ω."""
        om = speed_rpm * math.pi / 30.0
        b = self.inputs.bearings
        c_i = min(x.c_i for x in b)
        c_o = min(x.c_o for x in b)
        typ_u = np.empty(self.n_d)
        typ_u[:self.n_r] = c_i / max(float(np.abs(self.rotor.journal_rows).max()), 1e-30)
        typ_u[self.n_r:self.n_r + self.n_h] = 1e-3 * c_o
        typ_u[self.n_r + self.n_h:] = c_o
        return np.concatenate([typ_u, typ_u * om, [om, om]])


def housing_geometry(design: Design, inputs: EngineInputs) -> Any:
    from worker.engine.housing import HousingGeometry

    hs = design.housing
    b0, b1 = inputs.bearings
    margin = hs.margin_mm * 1e-3
    span = abs(b1.s_m - b0.s_m)
    # the FE mesh cannot resolve µm: bore radius rounded to 0.1 mm (the film uses exact c_o);
    # lengths rounded to 1 µm so that equal geometries hash equally (housing cache key)
    bore = hs.bore_radius_mm * 1e-3 if hs.bore_radius_mm else round(b0.R_o + b0.c_o, 4)
    out = hs.output_point_mm

    def r6(x: float) -> float:
        return round(x, 6)

    kw: dict = dict(
        bore_radius=r6(bore), outer_radius=r6(hs.outer_radius_mm * 1e-3),
        length=r6(span + 2 * margin), bearing_z=(r6(margin), r6(margin + span)),
        land_length=r6(max(b0.L_o, b1.L_o)),
        output_point=((0.0, r6(hs.outer_radius_mm * 1e-3), r6(margin)) if out is None
                      else tuple(r6(x * 1e-3) for x in out)),
        output_direction=tuple(float(x) for x in hs.output_direction),
    )
    if hs.mesh == "coarse":
        return HousingGeometry.coarse(**kw)
    return HousingGeometry(**kw)


def build_housing(design: Design, inputs: EngineInputs) -> HousingPart:
    """The housing reduced twice (cached Craig-Bampton), with the outer films' cell maps."""
    from worker.engine.housing import housing, load_npz, reduce_interface

    hs = design.housing
    if hs.model == "npz":
        assert hs.npz_path is not None
        red = reduce_interface(load_npz(hs.npz_path), damping_ratio=hs.damping_ratio)
    else:
        red = housing(housing_geometry(design, inputs), n_modes=hs.n_modes,
                      damping_ratio=hs.damping_ratio)
    gr = design.analysis.full.outer_grid
    nt, nz = gr.n_theta, gr.n_z
    centre, radial, deform = [], [], []
    for k, b in enumerate(inputs.bearings):
        bore = red.bores[k]
        th = np.arange(nt) * 2.0 * math.pi / nt  # FilmSolver cell centres, θ slow, z fast
        z = -0.5 * b.L_o + (np.arange(nz) + 0.5) * b.L_o / nz
        T, Z = np.meshgrid(th, z, indexing="ij")
        rad = bore.radial(T.ravel(), Z.ravel())
        cen = bore.centre()
        cs = np.stack([np.cos(T.ravel()), np.sin(T.ravel())], axis=1)
        centre.append(np.ascontiguousarray(cen))
        radial.append(np.ascontiguousarray(rad))
        deform.append(np.ascontiguousarray(rad - cs @ cen))
    return HousingPart(K=np.asarray(red.K), D=np.asarray(red.D), centre=centre, radial=radial,
                       deformation=deform, output_row=np.asarray(red.output_row),
                       frequencies_Hz=np.asarray(red.frequencies_Hz), info=dict(red.info))
