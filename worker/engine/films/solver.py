"""Stateful oil-film solver for one film of a (floating-ring) journal bearing.

Conventions
-----------
* x, y: fixed (housing) frame axes; z: axial, from the film's mid-plane, −L/2 … L/2.
* θ: angle measured from the x axis in the direction of rotation (positive Ω turns +θ).
  Cell centres θ_i = i·2π/n_θ (cell 0 is centred on the x axis), z_j = −L/2 + (j + ½)L/n_z.
* e = (e_x, e_y): centre of the INNER surface relative to the OUTER surface [m]; de its rate
  [m/s]; tilt a = (a_x, a_y) = de/dz [rad] (misalignment), tilt_rate its rate [rad/s].
  h = c − (e_x + a_x z) cos θ − (e_y + a_y z) sin θ + δ(θ, z), so h_min lies in the direction
  of e.
* Ω_in, Ω_out: angular speeds of the inner and outer surfaces [rad/s], same sign convention.
  Inner film of a floating ring bearing: inner = journal, outer = ring; outer film: inner =
  ring, outer = housing (Ω_out = 0). Feed holes in the ring rotate with it: pass the ring's
  angle as ``feed_rotation``.
* Pressures are gauge, relative to the cavitation pressure (0) [Pa].
* Outputs are loads ON THE INNER SURFACE: F = −∫ (p + p_c) n dA, n = (cos θ, sin θ); the outer
  surface receives −F. Moments M = −∫ z (p + p_c) n dA are conjugate to the tilt slopes.
  Torques about each surface's own centre, positive along +θ (see ``loads``).

Method: finite-volume Reynolds equation with both surfaces moving (Couette speed
U_m = R(Ω_in + Ω_out)/2, squeeze ∂h/∂t from the relative centre velocity), cavitation by the
mass-conserving Elrod–Adams p–θ formulation (JFO, default), Swift–Stieber (Reynolds) or
half-Sommerfeld; solved by Numba SOR / Gauss–Seidel sweeps warm-started from the last solution.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..contact import GreenwoodTripp, gt_table
from . import loads as ld
from .assembly import C_H, new_inputs, slot_cells
from .batch import load_state, state_row
from .fast import POWER as _POWER
from .fast import fast_step, packed_shapes
from .fv import QX, QZ, face_fluxes, new_work
from .step import (
    NP,
    P_ACM,
    P_BDF,
    P_C,
    P_DTLAST,
    P_DTPREV,
    P_DX,
    P_DZ,
    P_EXTRAP,
    P_FULLSHEAR,
    P_HFLOOR,
    P_KX,
    P_KZ,
    P_LEN,
    P_LEVELS,
    P_MAXIT,
    P_MODE,
    P_OMEGA,
    P_R,
    P_ROTLAST,
    P_TOL,
    P_TOL32,
    P_XPACK,
    gaps_and_coefficients,
    journal_step,
)

MODES = {"jfo": 0, "reynolds": 1, "half_sommerfeld": 2, "full_film": 3}


@dataclass(frozen=True)
class FilmGeometry:
    """Film geometry [m]: surface radius R, radial clearance c, axial length L."""

    radius: float
    clearance: float
    length: float

    def __post_init__(self) -> None:
        for k in ("radius", "clearance", "length"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{k} = {v}: must be a positive finite number")


@dataclass(frozen=True)
class FilmGrid:
    """Number of cells around (n_theta) and along (n_z) the film."""

    n_theta: int
    n_z: int

    def __post_init__(self) -> None:
        if self.n_theta < 4 or self.n_z < 1:
            raise ValueError(f"grid {self.n_theta}x{self.n_z}: need n_theta >= 4, n_z >= 1")


@dataclass(frozen=True)
class Feed:
    """A feed hole or groove held at ``pressure`` [Pa gauge].

    angle [rad] (θ of its centre, in the solver frame before ``feed_rotation``); width [rad]
    (angular extent); z [m] axial centre; axial_length [m] (None: the full length, i.e. an
    axial groove). Cells whose centres fall in the rectangle are fixed (at least one cell in
    each direction): a round hole of diameter d is approximated by width d/R × length d.
    """

    angle: float
    pressure: float = 0.0
    width: float = 0.0
    z: float = 0.0
    axial_length: float | None = None


@dataclass(frozen=True)
class Supply:
    """Oil supply: pressures at the film ends [Pa] (``ends='ambient'``) or sealed ends
    (``ends='sealed'``, no axial flux), plus feed holes/grooves."""

    p_end_lo: float = 0.0
    p_end_hi: float = 0.0
    ends: str = "ambient"
    feeds: tuple[Feed, ...] = ()

    def __post_init__(self) -> None:
        if self.ends not in ("ambient", "sealed"):
            raise ValueError(f"ends = {self.ends!r}: must be 'ambient' or 'sealed'")


class FilmResult:
    """Result of one film evaluation (SI). Scalars are copied; ``pressure``, ``fluid_fraction``
    and ``gap`` are views of the solver's arrays (valid until its next solve) unless the solve
    was called with ``copy_fields=True``."""

    __slots__ = ("out", "pressure", "fluid_fraction", "_gap", "power_loss")

    def __init__(
        self, out: np.ndarray, p: np.ndarray, th: np.ndarray,
        h: np.ndarray | Callable[[], np.ndarray], power: float
    ) -> None:
        self.out = out
        self.pressure = p
        self.fluid_fraction = th
        self._gap = h  # the fast path's is unpacked on first read (a function)
        self.power_loss = power

    @property
    def gap(self) -> np.ndarray:
        """Film thickness h[θ_i, z_j] [m]."""
        if callable(self._gap):
            self._gap = self._gap()
        return self._gap

    force_x = property(lambda s: float(s.out[ld.FX]), doc="F_x on the inner surface [N]")
    force_y = property(lambda s: float(s.out[ld.FY]), doc="F_y on the inner surface [N]")
    moment_x = property(lambda s: float(s.out[ld.MX]), doc="−∫ z p cos θ dA [N·m]")
    moment_y = property(lambda s: float(s.out[ld.MY]), doc="−∫ z p sin θ dA [N·m]")
    contact_force_x = property(lambda s: float(s.out[ld.FCX]), doc="asperity part of F_x [N]")
    contact_force_y = property(lambda s: float(s.out[ld.FCY]), doc="asperity part of F_y [N]")
    torque_inner = property(lambda s: float(s.out[ld.TIN]), doc="torque on inner surface [N·m]")
    torque_outer = property(lambda s: float(s.out[ld.TOUT]), doc="torque on outer surface [N·m]")
    p_max = property(lambda s: float(s.out[ld.PMAX]), doc="max film pressure [Pa]")
    h_min = property(lambda s: float(s.out[ld.HMIN]), doc="min film thickness [m]")
    p_contact_max = property(lambda s: float(s.out[ld.PCMAX]), doc="max contact pressure [Pa]")
    side_flow = property(lambda s: float(s.out[ld.QSIDE]), doc="net outflow at the ends [m³/s]")
    end_inflow = property(lambda s: float(s.out[ld.QEND_IN]), doc="inflow at the ends [m³/s]")
    feed_inflow = property(lambda s: float(s.out[ld.QFEED]), doc="net feed inflow [m³/s]")
    storage = property(lambda s: float(s.out[ld.STORE]), doc="d/dt ∫θh dA [m³/s]")
    cavitated_fraction = property(lambda s: float(s.out[ld.CAVF]), doc="cavitated cell share")
    iterations = property(lambda s: int(s.out[ld.ITERS]), doc="sweeps (<0: not converged)")
    single_precision_sweeps = property(
        lambda s: int(s.out[ld.ITERS32]),
        doc="of the sweeps, those in float32 (fast path; negative: a float32 stage that was "
            "discarded, not converged in 60 sweeps or non-finite)")

    @property
    def converged(self) -> bool:
        return bool(self.out[ld.ITERS] > 0)

    @property
    def force(self) -> tuple[float, float]:
        return float(self.out[ld.FX]), float(self.out[ld.FY])


@dataclass
class StiffnessDamping:
    """K_ij = −∂F_i/∂e_j [N/m], C_ij = −∂F_i/∂ė_j [N·s/m] (i, j ∈ {x, y}) and the base force."""

    K: np.ndarray
    C: np.ndarray
    force: tuple[float, float]
    extra: dict[str, float] = field(default_factory=dict)


def default_omega(n_theta: int, n_z: int) -> float:
    """SOR factor of the fast (red-black) sweep: 1.6 up to 256 cells, rising by 0.047 per
    doubling of the cell count, at most 1.85 (the measured optimum on the bench orbit:
    32×8 ≤ 1.6, 64×16 ≈ 1.7, 128×24 ≈ 1.75–1.8 for both JFO and Swift–Stieber)."""
    n = max(n_theta * n_z, 256)
    return min(1.6 + 0.047 * math.log2(n / 256.0), 1.85)


# float32 sweeps down to this per-sweep change (float32 resolves ~2.5e-7 of max |p|, a few
# times p_scale in the films in use)
SINGLE_PRECISION_TOL = 3e-6
SINGLE_MIN_CELLS = 512  # below (32×8: 256 cells) the float32 copies cost what the sweeps save


class FilmSolver:
    """Keeps work arrays and the last p, θ for warm starts; see the module docstring.

    cavitation: 'jfo' (Elrod–Adams, default), 'reynolds' (Swift–Stieber), 'half_sommerfeld'
    (full-film solve, negative pressures set to 0 in the loads) or 'full_film' (same solve;
    loads integrate the raw pressure, negative values included: the Sommerfeld film).
    full_film_shear: Couette shear over the whole film (True; the Raimondi–Boyd convention) or
    weighted by the fluid fraction (False); default False for JFO, True otherwise.
    short_bearing / long_bearing switch off the θ- / z-pressure-flow terms (Ocvirk / Sommerfeld
    limits). omega: SOR factor; tol: convergence on the per-sweep change (relative to the
    pressure scale 6μU_mR/c², and absolute on θ); coarse_every: apply the additive column
    correction (``relaxation.column_correction``) every n sweeps (0: off; it halves the sweep
    count but costs about a sweep, so it does not pay on warm starts at ω ≈ 1.6).
    omega None: 1.6 for the reference kernel, ``default_omega`` for the fast one.
    kernel: 'fast' (default; ``fast.fast_step``: one fused compiled call, same iteration) or
    'reference' (``step.journal_step``, the original per-stage kernels); they agree to
    rounding. coarse_every > 0 always uses the reference path.
    time_scheme: film content θh of a transient (``dt`` given) by 'euler' (implicit Euler from
    the last accepted level, default) or 'bdf2' (second order, variable step, from the last
    two accepted levels; the first step after ``reset`` and any step after a steady accepted
    solve use implicit Euler).
    single_precision_tol: the fast kernel sweeps in float32 first, down to this per-sweep change
    (same measure as tol), then in float64 down to tol (only when tol is smaller and the grid
    has at least SINGLE_MIN_CELLS cells; 0: float64 only). The float32 sweeps cost ~0.6 of a
    float64 sweep and do not slow convergence; the converged solution is the float64 sweeps'
    (docs/films.md, "Fast path").
    """

    def __init__(
        self,
        geometry: FilmGeometry,
        grid: FilmGrid,
        cavitation: str = "jfo",
        supply: Supply | None = None,
        contact: GreenwoodTripp | None = None,
        *,
        omega: float | None = None,
        tol: float = 1e-6,
        max_sweeps: int = 20000,
        full_film_shear: bool | None = None,
        short_bearing: bool = False,
        long_bearing: bool = False,
        h_floor: float | None = None,
        coarse_every: int = 0,
        kernel: str = "fast",
        time_scheme: str = "euler",
        single_precision_tol: float = SINGLE_PRECISION_TOL,
    ) -> None:
        if cavitation not in MODES:
            raise ValueError(f"cavitation = {cavitation!r}: must be one of {sorted(MODES)}")
        if kernel not in ("fast", "reference"):
            raise ValueError(f"kernel = {kernel!r}: must be 'fast' or 'reference'")
        if time_scheme not in ("euler", "bdf2"):
            raise ValueError(f"time_scheme = {time_scheme!r}: must be 'euler' or 'bdf2'")
        self.time_scheme = time_scheme
        self._fast = kernel == "fast" and coarse_every == 0 and grid.n_theta % 2 == 0
        self.geometry = geometry
        self.grid = grid
        self.cavitation = cavitation
        self.supply = supply if supply is not None else Supply()
        self.contact = contact
        nx, nz = grid.n_theta, grid.n_z
        R, c, Lz = geometry.radius, geometry.clearance, geometry.length
        dth = 2.0 * math.pi / nx
        self.theta = np.arange(nx) * dth
        theta_f = (np.arange(nx + 1) - 0.5) * dth
        self.z = -0.5 * Lz + (np.arange(nz) + 0.5) * Lz / nz
        z_f = -0.5 * Lz + np.arange(nz + 1) * Lz / nz
        self._trig = np.zeros((4, nx + 1))
        self._trig[0, :nx] = np.cos(self.theta)
        self._trig[1, :nx] = np.sin(self.theta)
        self._trig[2] = np.cos(theta_f)
        self._trig[3] = np.sin(theta_f)
        self._zz = np.zeros((2, nz + 1))
        self._zz[0, :nz] = self.z
        self._zz[1] = z_f
        self._extra0 = np.zeros((nx, nz))
        self._wk, self._co = new_work(nx, nz)
        self._ws = np.zeros((8, nx))
        # current, last accepted and the one before: (nx, nz + 2, 2) each, p and θ
        # interleaved, ghost z-columns stay 0; stacked so the fast kernel takes one array
        self._stall = np.zeros((3, nx, nz + 2, 2))
        self._stall[:, :, 1 : nz + 1, 1] = 1.0
        self._st = self._stall[0]
        self._acc = self._stall[1]  # last accepted time level
        self._acc2 = self._stall[2]  # the one before
        qs, cs = packed_shapes(nx, nz)
        self._qp = np.zeros(qs)
        self._c8 = np.zeros(cs)
        self._accw = np.zeros(2 * qs[1] * qs[2])
        self._w32 = np.zeros(self._c8.size + self._qp.size + self._accw.size, dtype=np.float32)
        self._flist = np.zeros(nx * nz, dtype=np.int64)
        self._gapv = self._wk[0, :nx, :nz]  # the reference path's gap (fv plane H)
        # the fast path's per-slot inputs (``assembly``) and the slot of each cell (i·n_z + j)
        self._inputs = new_inputs(self.theta, self.z) if self._fast else np.zeros((0, 0))
        ii, jj = slot_cells(nx, nz) if self._fast else (np.zeros(0, int), np.zeros(0, int))
        on = jj < nz
        self._slot_of_cell = np.zeros(nx * nz, dtype=np.int64)
        self._slot_of_cell[ii[on] * nz + jj[on]] = np.nonzero(on)[0]
        self._last_extra: np.ndarray | None = None
        self._n_accepted = 0
        self._p = self._st[:, 1 : nz + 1, 0]
        self._th = self._st[:, 1 : nz + 1, 1]
        self._out = np.zeros(ld.NOUT)
        self._bc = np.array(
            [
                1.0,
                0.0,
                0.0,
                1.0,
                1.0,
                0.0 if self.supply.ends == "ambient" else 1.0,
                self.supply.p_end_lo,
                self.supply.p_end_hi,
            ]
        )
        self._fixed = np.zeros((nx, nz), dtype=np.int8)
        self._pfix = np.zeros((nx, nz))
        self._feeds = np.array(
            [
                [
                    f.angle,
                    0.5 * f.width,
                    f.z,
                    -1.0 if f.axial_length is None else 0.5 * f.axial_length,
                    f.pressure,
                ]
                for f in self.supply.feeds
            ]
        ).reshape(-1, 5)
        if contact is not None:
            self._cp = contact.kernel_params()
            self._logf52 = np.ascontiguousarray(gt_table()[1])
        else:
            self._cp = np.zeros(6)
            self._logf52 = np.zeros(2)
        P = np.zeros(NP)
        P[P_C] = c
        P[P_R] = R
        P[P_DX] = R * dth
        P[P_DZ] = Lz / nz
        P[P_LEN] = Lz
        P[P_KX] = 0.0 if short_bearing else 1.0
        P[P_KZ] = 0.0 if long_bearing else 1.0
        if omega is None:
            omega = default_omega(nx, nz) if self._fast else 1.6
        self.omega = omega
        P[P_OMEGA] = omega
        P[P_TOL] = tol
        # single-precision sweeps first down to this per-sweep change (docs/films.md)
        P[P_TOL32] = single_precision_tol if self._fast and nx * nz >= SINGLE_MIN_CELLS else 0.0
        P[P_MAXIT] = max_sweeps
        P[P_ACM] = coarse_every
        P[P_MODE] = MODES[cavitation]
        if full_film_shear is None:
            full_film_shear = cavitation != "jfo"
        P[P_FULLSHEAR] = 1.0 if full_film_shear else 0.0
        P[P_HFLOOR] = h_floor if h_floor is not None else 1e-4 * c
        P[P_ROTLAST] = 1e300  # no feed cells yet (not NaN: the kernels use fastmath)
        self._P = P
        # fast_step's arguments (the extra gap, slot 4, is swapped in per call)
        self._kargs = (
            P, self._bc, self._trig, self._zz, self._extra0, self._feeds, self._fixed,
            self._pfix, self._flist, self._stall, self._inputs, self._c8, self._qp, self._accw,
            self._cp, self._logf52, self._out, self._w32,
        )  # fmt: skip

    # -- state -------------------------------------------------------------------------
    @property
    def tol(self) -> float:
        """Convergence tolerance of the sweeps (per-sweep change relative to the pressure scale
        6μU_mR/c², and of θ); settable between solves."""
        return float(self._P[P_TOL])

    @tol.setter
    def tol(self, value: float) -> None:
        self._P[P_TOL] = value

    @property
    def pressure(self) -> np.ndarray:
        """Current pressure field p[θ_i, z_j] [Pa] (view)."""
        return self._p

    @property
    def fluid_fraction(self) -> np.ndarray:
        """Current fluid fraction θ[θ_i, z_j] [–] (view; 1 for non-JFO models)."""
        return self._th

    @property
    def gap(self) -> np.ndarray:
        """Film thickness of the last solve h[θ_i, z_j] [m] (reference path: a view; fast
        path: unpacked from the slot layout)."""
        if self._fast:
            nx, nz = self.grid.n_theta, self.grid.n_z
            return self._c8[C_H, self._slot_of_cell].reshape(nx, nz)
        return self._gapv

    def circumferential_flow(self, face: int) -> float:
        """Volume flow [m³/s] along +θ through θ-face ``face`` (between cells face − 1 and
        face, θ = (face − ½)Δθ) in the last solve (on the fast path the face coefficients are
        recomputed by the reference stages first)."""
        nx, nz = self.grid.n_theta, self.grid.n_z
        if self._fast:
            extra = self._extra0 if self._last_extra is None else self._last_extra
            gaps_and_coefficients(self._P, self._bc, self._trig, self._zz, extra, self._fixed,
                                  self._pfix, self._acc, self._acc2, self._wk, self._co)
        qx = self._wk[QX, : nx + 1, :nz]
        qz = self._wk[QZ, :nx, : nz + 1]
        face_fluxes(self._wk, nx, nz, self._bc, self._p, self._th, qx, qz)
        return float(qx[face].sum())

    @property
    def feed_mask(self) -> np.ndarray:
        """Cells held at feed pressure (int8, 1 = fixed)."""
        return self._fixed

    def reset(self) -> None:
        """Forget the warm start and the transient history (p = 0, θ = 1)."""
        for a in (self._st, self._acc, self._acc2):
            a[:] = 0.0
            a[:, 1:-1, 1] = 1.0
        self._n_accepted = 0
        self._P[P_EXTRAP] = 0.0
        self._P[P_BDF] = 0.0
        self._P[P_DTPREV] = 0.0
        self._P[P_LEVELS] = 0.0

    def accept(self) -> None:
        """Accept the last solve as the new time level (θ_prev ← θ) of a transient. The next
        solve then starts from the linear extrapolation of the last two accepted levels; with
        ``time_scheme='bdf2'`` its film content is BDF2 over these two levels (step sizes: the
        last solve's dt and the one accepted before; implicit Euler if that one was steady)."""
        self._acc2[:] = self._acc
        self._acc[:] = self._st
        self.accepted_fields()

    def accepted_fields(self) -> None:
        """``accept``'s bookkeeping after the field copies (θ_prev2 ← θ_prev ← θ), for a caller
        that copies several films' fields in one compiled call (``batch.accept_four``)."""
        P = self._P
        self._n_accepted += 1
        P[P_LEVELS] = 0.0  # the fast path regathers the levels' θ
        P[P_EXTRAP] = 1.0 if self._n_accepted >= 2 else 0.0
        P[P_DTPREV] = P[P_DTLAST]
        P[P_BDF] = 1.0 if (self.time_scheme == "bdf2" and P[P_DTLAST] > 0.0) else 0.0

    @property
    def fields(self) -> np.ndarray:
        """The current and the two accepted levels' (p, θ) stacked, (3, n_θ, n_z + 2, 2). A
        caller that writes the accepted levels calls ``accepted_fields`` afterwards."""
        return self._stall

    def restart_time_history(self) -> None:
        """Take the next transient step by implicit Euler from the last accepted level (for
        example after much smaller sub-steps: variable-step BDF2 is not zero-stable for a step
        more than 1 + √2 times the previous one)."""
        self._P[P_BDF] = 0.0

    def get_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float, np.ndarray]:
        """A copy of the solver state (current and accepted fields, time-step history) for
        checkpoints and rejected steps."""
        P = self._P
        return (
            self._st.copy(),
            self._acc.copy(),
            self._acc2.copy(),
            self._n_accepted,
            float(P[P_EXTRAP]),
            np.array([P[P_BDF], P[P_DTPREV], P[P_DTLAST]]),
        )

    def checkpoint(self) -> tuple[np.ndarray | None, int, float, float, float, float]:
        """What ``rollback`` needs to undo the solves that follow, provided no ``accept``
        comes in between (a rejected time step): the step history, and a copy of the current
        field only where the next solve starts from it (before the second accepted level;
        afterwards it starts from the extrapolation of the accepted levels, which the solves
        do not change). Much cheaper than ``get_state`` (three field copies)."""
        P = self._P
        st = None if P[P_EXTRAP] != 0.0 else self._st.copy()
        return (st, self._n_accepted, float(P[P_EXTRAP]), float(P[P_BDF]),
                float(P[P_DTPREV]), float(P[P_DTLAST]))

    def rollback(self, cp: tuple[np.ndarray | None, int, float, float, float, float]) -> None:
        """Back to ``checkpoint``'s state (the next solve starts as it would have then)."""
        st, self._n_accepted, P_ex, bdf, dt_prev, dt_last = cp
        if st is not None:
            self._st[:] = st
        P = self._P
        P[P_EXTRAP], P[P_BDF], P[P_DTPREV], P[P_DTLAST] = P_ex, bdf, dt_prev, dt_last

    def set_state(
        self,
        state: tuple[np.ndarray, np.ndarray, np.ndarray, int, float]
        | tuple[np.ndarray, np.ndarray, np.ndarray, int, float, np.ndarray],
    ) -> None:
        self._st[:], self._acc[:], self._acc2[:] = state[0], state[1], state[2]
        self._n_accepted = state[3]
        self._P[P_EXTRAP] = state[4]
        self._P[P_LEVELS] = 0.0
        if len(state) > 5:  # (a 5-tuple from an older checkpoint: no BDF2 history)
            self._P[P_BDF], self._P[P_DTPREV], self._P[P_DTLAST] = state[5]

    @property
    def fluid_fraction_prev(self) -> np.ndarray:
        """Fluid fraction of the last accepted time level (view)."""
        return self._acc[:, 1:-1, 1]

    # -- solve --------------------------------------------------------------------------
    def solve(
        self,
        e_x: float,
        e_y: float,
        de_x: float,
        de_y: float,
        omega_in: float,
        omega_out: float,
        viscosity: float,
        tilt: tuple[float, float] = (0.0, 0.0),
        tilt_rate: tuple[float, float] = (0.0, 0.0),
        extra_gap: np.ndarray | None = None,
        *,
        dt: float | None = None,
        feed_rotation: float = 0.0,
        copy_fields: bool = False,
    ) -> FilmResult:
        """Solve the film for one state (SI units: m, m/s, rad, rad/s, Pa·s).

        dt: None → steady film with squeeze (∂θ/∂t neglected); dt > 0 → transient of the film
        content θh from the accepted level(s) (implicit Euler or BDF2, ``time_scheme``; see
        ``accept``).
        """
        P = self._P
        load_state(P, state_row((e_x, e_y, de_x, de_y), (omega_in, omega_out), viscosity,
                                (tilt, tilt_rate), extra_gap is not None, dt, feed_rotation))
        if self._fast:
            fast_step(*self.kernel_args(extra_gap))  # (flags a given extra gap as changed)
            return self.kernel_result(copy_fields)
        out = self._out
        extra = self._extra0 if extra_gap is None else extra_gap
        journal_step(
            P, self._bc, self._trig, self._zz, extra, self._feeds, self._fixed, self._pfix,
            self._st, self._acc, self._acc2, self._wk, self._co, self._cp, self._logf52, out,
            self._ws,
        )  # fmt: skip
        P[P_EXTRAP] = 0.0
        o = out.copy()
        power = -(o[ld.TIN] * omega_in + o[ld.TOUT] * omega_out) - (
            o[ld.FX] * de_x + o[ld.FY] * de_y + o[ld.MX] * tilt_rate[0] + o[ld.MY] * tilt_rate[1]
        )
        if copy_fields:
            return FilmResult(o, self._p.copy(), self._th.copy(), self.gap.copy(), power)
        return FilmResult(o, self._p, self._th, self.gap, power)

    @property
    def batchable(self) -> bool:
        """True when ``solve`` runs the fused fast kernel, so ``kernel_args`` applies."""
        return self._fast

    def kernel_args(self, extra_gap: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """The arguments of ``fast.fast_step`` on this solver's arrays (the state is loaded into
        the first one, P, by ``batch.load_state``), for a caller that runs several films in one
        compiled call (``batch``); read the result with ``kernel_result``. Fast path only.
        The kernel keeps the extra gap in its own layout: after writing into ``extra_gap``
        (here or later, in place), call ``extra_gap_changed`` before the next solve."""
        if not self._fast:
            raise ValueError("kernel_args: this solver uses the reference kernel")
        self._last_extra = extra_gap  # (for ``circumferential_flow``)
        if extra_gap is None:
            return self._kargs
        self.extra_gap_changed()
        return (*self._kargs[:4], extra_gap, *self._kargs[5:])

    def extra_gap_changed(self) -> None:
        """The extra gap array of ``kernel_args`` was written: the next solve repacks it."""
        self._P[P_XPACK] = -1.0

    def kernel_result(self, copy_fields: bool = False) -> FilmResult:
        """The result of the last fast-kernel run on this solver's arguments."""
        o = self._out.copy()
        if copy_fields:
            return FilmResult(o, self._p.copy(), self._th.copy(), self.gap, o[_POWER])
        return FilmResult(o, self._p, self._th, self._gap_of_last_solve, o[_POWER])

    def _gap_of_last_solve(self) -> np.ndarray:
        return self.gap

    def stiffness_damping(
        self,
        e_x: float,
        e_y: float,
        omega_in: float,
        omega_out: float,
        viscosity: float,
        de_x: float = 0.0,
        de_y: float = 0.0,
        *,
        rel_step: float = 2e-3,
        tol: float = 1e-9,
        **kw: object,
    ) -> StiffnessDamping:
        """The 8 coefficients by central differences about (e, ė) (steady film with squeeze):
        δe = rel_step·c, δė = rel_step·c·max(|Ω_in + Ω_out|/2, 1 rad/s). The solver's warm
        start state is restored afterwards."""
        state = self.get_state()
        tol0 = self.tol
        self.tol = tol
        c = self.geometry.clearance
        de = rel_step * c
        dv = de * max(abs(omega_in + omega_out) / 2.0, 1.0)
        x0 = np.array([e_x, e_y, de_x, de_y], dtype=float)

        def force(x: np.ndarray) -> np.ndarray:
            r = self.solve(x[0], x[1], x[2], x[3], omega_in, omega_out, viscosity, **kw)  # type: ignore[arg-type]
            return np.array(r.force)

        try:
            f0 = force(x0)
            J = np.zeros((2, 4))
            for k, step in enumerate((de, de, dv, dv)):
                xp = x0.copy()
                xm = x0.copy()
                xp[k] += step
                xm[k] -= step
                J[:, k] = (force(xp) - force(xm)) / (2.0 * step)
        finally:
            self.tol = tol0
            self.set_state(state)
        return StiffnessDamping(K=-J[:, :2], C=-J[:, 2:], force=(float(f0[0]), float(f0[1])))
