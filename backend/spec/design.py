"""The design spec: one pydantic model tree shared by the API, the CLI, the worker and the engine.

Field names carry engineering units (``clearance_um``, ``speed_rpm``, ``temperature_C``); the
engine converts to SI (see ``worker.engine.params``). Physical rules are checked here so that a
bad design never reaches a worker; every error names the field, the value and the rule.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

MAX_SPEED_RPM = 400_000.0
MAX_GRID_NODES = 128 * 48
MAX_SIMULATED_TIME_S = 5.0
MAX_SPEED_POINTS = 60

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class SpecRuleError(ValueError):
    """A physical rule that a design breaks; ``field`` is a dotted path relative to the model."""

    def __init__(self, field: str, value: object, rule: str) -> None:
        self.field, self.value, self.rule = field, value, rule
        super().__init__(f"{field} = {value!r}: {rule}")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


# --------------------------------------------------------------------------- rotor
class Material(_Strict):
    """Isotropic shaft material; give ``G_GPa`` or ``poisson`` (G = E / (2 (1 + ν)))."""

    E_GPa: PositiveFloat = 210.0
    G_GPa: PositiveFloat | None = None
    poisson: Annotated[float, Field(gt=-1.0, lt=0.5)] | None = 0.3
    density_kg_m3: PositiveFloat = 7850.0

    def shear_modulus_GPa(self) -> float:
        if self.G_GPa is not None:
            return self.G_GPa
        return self.E_GPa / (2.0 * (1.0 + (self.poisson if self.poisson is not None else 0.3)))


class ShaftElement(_Strict):
    """One shaft element, in order from the compressor end."""

    length_mm: PositiveFloat
    outer_diameter_mm: PositiveFloat
    inner_diameter_mm: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _bore_inside(self) -> ShaftElement:
        if self.inner_diameter_mm >= self.outer_diameter_mm:
            raise SpecRuleError(
                "inner_diameter_mm", self.inner_diameter_mm,
                f"must be < outer_diameter_mm ({self.outer_diameter_mm})",
            )
        return self


class Disk(_Strict):
    """A rigid disk (wheel or collar) at a shaft node, with an optional unbalance."""

    name: str = "disk"
    node: Annotated[int, Field(ge=0)]
    mass_kg: PositiveFloat
    Ip_kgm2: NonNegFloat
    Id_kgm2: NonNegFloat
    unbalance_gmm: NonNegFloat = 0.0
    unbalance_phase_deg: Annotated[float, Field(allow_inf_nan=False)] = 0.0


class Support(_Strict):
    """A linear support for linear analyses (N/m, N s/m)."""

    node: Annotated[int, Field(ge=0)]
    kxx_N_m: NonNegFloat = 0.0
    kyy_N_m: NonNegFloat = 0.0
    kxy_N_m: Annotated[float, Field(allow_inf_nan=False)] = 0.0
    kyx_N_m: Annotated[float, Field(allow_inf_nan=False)] = 0.0
    cxx_Ns_m: NonNegFloat = 0.0
    cyy_Ns_m: NonNegFloat = 0.0
    cxy_Ns_m: Annotated[float, Field(allow_inf_nan=False)] = 0.0
    cyx_Ns_m: Annotated[float, Field(allow_inf_nan=False)] = 0.0


class Rotor(_Strict):
    """Shaft (elements from the compressor end; node 0 is its left end), material, disks."""

    shaft_elements: Annotated[list[ShaftElement], Field(min_length=1, max_length=200)]
    material: Material = Material()
    disks: list[Disk] = []
    supports: list[Support] = []

    @property
    def n_nodes(self) -> int:
        return len(self.shaft_elements) + 1

    def node_positions_mm(self) -> list[float]:
        pos = [0.0]
        for el in self.shaft_elements:
            pos.append(pos[-1] + el.length_mm)
        return pos

    @model_validator(mode="after")
    def _nodes_exist(self) -> Rotor:
        nodes = [("disks", i, d.node) for i, d in enumerate(self.disks)]
        nodes += [("supports", i, s.node) for i, s in enumerate(self.supports)]
        for kind, i, node in nodes:
            if node >= self.n_nodes:
                raise SpecRuleError(
                    f"{kind}.{i}.node", node, f"must be a shaft node 0..{self.n_nodes - 1}"
                )
        return self


# --------------------------------------------------------------------------- oil
class Oil(_Strict):
    """Oil: Vogel law μ(T) = a exp(b / (T + c)) with T in °C (analytic.md, oil_viscosity.csv)."""

    name: str = "SAE 5W-30"
    vogel_a_mPas: PositiveFloat = 0.0743691
    vogel_b_C: PositiveFloat = 1047.66
    vogel_c_C: PositiveFloat = 119.19
    density_kg_m3: PositiveFloat = 830.0
    specific_heat_J_kgK: PositiveFloat = 2000.0
    thermal_conductivity_W_mK: PositiveFloat = 0.13

    def viscosity_mPas(self, temperature_C: float) -> float:
        return self.vogel_a_mPas * math.exp(self.vogel_b_C / (temperature_C + self.vogel_c_C))


# --------------------------------------------------------------------------- bearings
class FeedHole(_Strict):
    """A radial feed hole through the ring; angle from the +x axis in the direction of rotation."""

    angle_deg: Annotated[float, Field(ge=0, lt=360)]
    diameter_mm: PositiveFloat = 1.0


class FloatingRingBearing(_Strict):
    """A floating ring bearing: inner film (journal ↔ ring bore), outer film (ring ↔ housing).

    Film temperatures are the isothermal assumption (fidelity "full" can instead find them by a
    heat balance at each speed: ``analysis.full.thermal``).
    """

    name: str = "bearing"
    node: Annotated[int, Field(ge=0)]
    journal_radius_mm: PositiveFloat
    inner_clearance_um: PositiveFloat
    ring_inner_radius_mm: PositiveFloat
    ring_outer_radius_mm: PositiveFloat
    outer_clearance_um: PositiveFloat
    inner_length_mm: PositiveFloat
    outer_length_mm: PositiveFloat
    ring_mass_g: PositiveFloat
    ring_polar_inertia_kgm2: PositiveFloat
    feed_holes: list[FeedHole] = [FeedHole(angle_deg=a) for a in (0.0, 90.0, 180.0, 270.0)]
    supply_temperature_C: Annotated[float, Field(gt=-40, lt=200)] = 90.0
    supply_pressure_bar: NonNegFloat = 3.0
    inner_film_temperature_C: Annotated[float, Field(gt=-40, lt=250)] = 130.0
    outer_film_temperature_C: Annotated[float, Field(gt=-40, lt=250)] = 110.0
    # thermal growth of the clearances (``analysis.full.thermal_growth``) and the thermal
    # network: the clearances above hold at the reference temperature; journal None = the inner
    # film's temperature (the supply temperature in the network), housing None = the supply
    # temperature; expansion coefficients: steel, bronze/brass, grey cast iron
    clearance_reference_temperature_C: Annotated[float, Field(gt=-40, lt=200)] = 20.0
    journal_temperature_C: Annotated[float, Field(gt=-40, lt=400)] | None = None
    housing_temperature_C: Annotated[float, Field(gt=-40, lt=400)] | None = None
    journal_expansion_ppm_K: Annotated[float, Field(ge=0, le=50)] = 11.5
    ring_expansion_ppm_K: Annotated[float, Field(ge=0, le=50)] = 18.5
    housing_expansion_ppm_K: Annotated[float, Field(ge=0, le=50)] = 10.5

    @property
    def housing_wall_temperature_C(self) -> float:
        """The housing bore's temperature: ``housing_temperature_C``, else the oil supply's."""
        return (self.housing_temperature_C if self.housing_temperature_C is not None
                else self.supply_temperature_C)

    @model_validator(mode="after")
    def _geometry(self) -> FloatingRingBearing:
        for field, c_um, r_mm in (
            ("inner_clearance_um", self.inner_clearance_um, self.journal_radius_mm),
            ("outer_clearance_um", self.outer_clearance_um, self.ring_outer_radius_mm),
        ):
            ratio = c_um * 1e-3 / r_mm
            if ratio > 0.02:
                raise SpecRuleError(
                    field, c_um,
                    f"clearance/radius = {ratio:.4f} must be ≤ 0.02 (thin-film assumption)",
                )
        expected = self.journal_radius_mm + self.inner_clearance_um * 1e-3
        if abs(self.ring_inner_radius_mm - expected) > 0.1 * self.inner_clearance_um * 1e-3:
            raise SpecRuleError(
                "ring_inner_radius_mm", self.ring_inner_radius_mm,
                f"must equal journal_radius_mm + inner_clearance_um/1000 = {expected:.4f} mm "
                "(within 10 % of the clearance)",
            )
        if self.ring_outer_radius_mm <= self.ring_inner_radius_mm:
            raise SpecRuleError(
                "ring_outer_radius_mm", self.ring_outer_radius_mm,
                f"must be > ring_inner_radius_mm ({self.ring_inner_radius_mm})",
            )
        return self


# --------------------------------------------------------------------------- operation
class SteppedRunup(_Strict):
    """Speed points held one after the other (the seed: 20,000 → 200,000 rpm every 20,000)."""

    mode: Literal["stepped"] = "stepped"
    speeds_rpm: Annotated[
        list[Annotated[float, Field(gt=0, le=MAX_SPEED_RPM, allow_inf_nan=False)]],
        Field(min_length=1, max_length=MAX_SPEED_POINTS),
    ]


class RampRunup(_Strict):
    """A continuous ramp from start to end speed at a constant rate."""

    mode: Literal["ramp"] = "ramp"
    start_rpm: Annotated[float, Field(gt=0, le=MAX_SPEED_RPM)]
    end_rpm: Annotated[float, Field(gt=0, le=MAX_SPEED_RPM)]
    duration_s: Annotated[float, Field(gt=0, le=MAX_SIMULATED_TIME_S)]


class Grid(_Strict):
    n_theta: Annotated[int, Field(ge=8, le=256)] = 64
    n_z: Annotated[int, Field(ge=2, le=64)] = 16

    @model_validator(mode="after")
    def _cap(self) -> Grid:
        if self.n_theta * self.n_z > MAX_GRID_NODES:
            raise SpecRuleError(
                "n_theta", self.n_theta,
                f"n_theta × n_z = {self.n_theta * self.n_z} must be ≤ {MAX_GRID_NODES}",
            )
        return self


class FullOptions(_Strict):
    """Options of fidelity "full" (2D JFO films, flexible rotor and housing).

    ``steps_per_revolution`` None uses ``analysis.steps_per_revolution``; ``newton_tol`` is the
    Newton tolerance relative to the film clearances (and × Ω for velocities; at 20–40 krpm
    1e-4 converges the 1X amplitudes to < 1 % and the 99th-percentile film pressures to ~5 %,
    while 1e-3, ~11 % fewer film solves, left inner-film maxima 2–20× too high; a maximum, one
    step's value, can still spike at 1e-4; docs/engine_full.md);
    ``journal_tilt``: the journal's slopes tilt the inner films (misalignment) and their
    moments load the rotor (off by default: the rings have no tilt DOF, so a tilting journal
    in an untilted ring overstates the edge loading); ``film_time_scheme``: the films' content
    θh in time (BDF2 like the structure, or implicit Euler); ``thermal``: film temperatures
    as given per bearing (``isothermal``) or by the effective-temperature heat balance of each
    film at each speed point (``effective_temperature``, ``worker/engine/full/thermal.py``), or
    by a lumped network with conduction into the journal, ring and housing
    (``thermal_network``, ``worker/engine/full/thermal_network.py``; both stepped run-ups
    only); ``thermal_growth``: the clearances grow or shrink with the journal, ring and housing
    temperatures (``worker/engine/full/clearances.py``); ``step_error_tol``: a step whose local
    error estimate (relative to the state's scales) exceeds it is redone as two half steps
    (None: fixed step); ``film_tol``: the films' SOR tolerance (per-sweep pressure change
    relative to 6μU R/c², ``docs/films.md``); ``max_settle_time_s``: a held speed point (and a
    ramp's start speed) settles
    past ``analysis.settle_time_s`` until it is steady, for at most this long (None: a fixed
    settle of settle_time_s): steady when, over the last two windows of settle_time_s/2, the
    mean ring speed ratios of both bearings agree within ``settle_ring_speed_tol`` and the RMS
    rotor velocities at both ends within ``settle_velocity_rms_tol`` (relative;
    ``worker/engine/full/settle.py``).
    """

    inner_grid: Grid = Grid(n_theta=64, n_z=16)
    outer_grid: Grid = Grid(n_theta=64, n_z=16)
    steps_per_revolution: Annotated[int, Field(ge=8, le=2000)] | None = None
    cavitation: Literal["jfo", "reynolds", "half_sommerfeld"] = "jfo"
    rotor_f_cut_Hz: Annotated[float, Field(gt=0, le=200_000)] = 25_000.0
    rotor_damping_ratio: Annotated[float, Field(ge=0, le=0.2)] = 0.0
    newton_tol: Annotated[float, Field(gt=0, le=1e-2)] = 1e-4
    asperity_contact: bool = True
    roughness_um: Annotated[float, Field(gt=0, le=5)] = 0.3
    journal_tilt: bool = False
    film_time_scheme: Literal["bdf2", "euler"] = "bdf2"
    thermal: Literal["isothermal", "effective_temperature", "thermal_network"] = "isothermal"
    thermal_growth: bool = False
    step_error_tol: Annotated[float, Field(gt=0, le=1)] | None = None
    film_tol: Annotated[float, Field(ge=1e-10, le=1e-4)] = 1e-7
    max_settle_time_s: Annotated[float, Field(gt=0, le=1.0)] | None = None
    settle_ring_speed_tol: Annotated[float, Field(gt=0, le=0.5)] = 0.015
    settle_velocity_rms_tol: Annotated[float, Field(gt=0, le=2.0)] = 0.5


class Housing(_Strict):
    """The housing for fidelity "full": the built-in parametric housing (``builtin``, meshed
    ``standard`` or ``coarse``), an imported Craig-Bampton ``.npz`` (``npz_path`` on this
    machine, or ``npz_sha256`` of one uploaded to the service) or a rigid bore (``rigid``).
    ``bore_radius_mm`` None: ring outer radius + outer clearance of the first bearing, rounded
    to 0.1 mm (the mesh does not resolve µm). Output node for the housing surface velocity in
    the housing frame (z along the rotor axis from the housing's compressor end, y up); None:
    on top of the housing above the compressor-side bearing.
    """

    model: Literal["builtin", "npz", "rigid"] = "builtin"
    mesh: Literal["standard", "coarse"] = "standard"
    npz_path: str | None = None
    # an .npz uploaded to the service (POST /api/v1/housings), by its SHA-256
    npz_sha256: Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")] | None = None
    bore_radius_mm: PositiveFloat | None = None
    outer_radius_mm: PositiveFloat = 20.0
    margin_mm: PositiveFloat = 12.0
    n_modes: Annotated[int, Field(ge=1, le=200)] = 30
    damping_ratio: Annotated[float, Field(ge=0, le=0.2)] = 0.02
    output_point_mm: tuple[float, float, float] | None = None
    output_direction: tuple[float, float, float] = (0.0, 1.0, 0.0)

    @model_validator(mode="after")
    def _npz(self) -> Housing:
        if self.model == "npz" and not (self.npz_path or self.npz_sha256):
            raise SpecRuleError("npz_path", self.npz_path, "is required when model = 'npz' "
                                "(or npz_sha256 of a housing uploaded to the service)")
        if self.npz_path and self.npz_sha256:
            raise SpecRuleError("npz_sha256", self.npz_sha256, "give npz_path or npz_sha256, "
                                "not both")
        return self


class EngineSpeedPoint(_Strict):
    """One point of the engine (crankshaft) speed vs turbocharger speed map."""

    turbo_rpm: Annotated[float, Field(gt=0, le=MAX_SPEED_RPM, allow_inf_nan=False)]
    engine_rpm: Annotated[float, Field(gt=0, le=20_000, allow_inf_nan=False)]


class EngineOrder(_Strict):
    """One engine order of the mount's acceleration: a(t) = A d cos(k Ω_e t + φ), with the
    amplitude A in m/s², d the unit vector at ``direction_deg`` from x in the x–y plane."""

    order: Annotated[float, Field(gt=0, le=48, allow_inf_nan=False)]
    acceleration_m_s2: Annotated[float, Field(ge=0, le=2000, allow_inf_nan=False)]
    direction_deg: Annotated[float, Field(allow_inf_nan=False)] = 90.0
    phase_deg: Annotated[float, Field(allow_inf_nan=False)] = 0.0


class Foundation(_Strict):
    """Foundation (engine) excitation at the housing mount, fidelity "full" only.

    ``engine_speed_map``: engine speed at turbocharger speeds (piecewise linear, constant
    beyond the ends; the seed's engine runs 1000–6000 rpm while the turbocharger runs up).
    """

    engine_speed_map: Annotated[list[EngineSpeedPoint], Field(min_length=1, max_length=50)]
    orders: Annotated[list[EngineOrder], Field(min_length=1, max_length=12)]

    @model_validator(mode="after")
    def _increasing(self) -> Foundation:
        pts = self.engine_speed_map
        for i in range(1, len(pts)):
            if pts[i].turbo_rpm <= pts[i - 1].turbo_rpm:
                raise SpecRuleError(f"engine_speed_map.{i}.turbo_rpm", pts[i].turbo_rpm,
                                    "turbo speeds of the map must increase")
        return self

    def engine_rpm(self, turbo_rpm: float) -> float:
        """Engine speed [rpm] at a turbocharger speed (linear interpolation of the map)."""
        t = [p.turbo_rpm for p in self.engine_speed_map]
        e = [p.engine_rpm for p in self.engine_speed_map]
        if turbo_rpm <= t[0]:
            return e[0]
        for i in range(1, len(t)):
            if turbo_rpm <= t[i]:
                w = (turbo_rpm - t[i - 1]) / (t[i] - t[i - 1])
                return e[i - 1] + w * (e[i] - e[i - 1])
        return e[-1]


class Analysis(_Strict):
    """How to simulate: fidelity, time windows, resolution, integrator step, grids."""

    fidelity: Literal["quick", "full"] = "quick"
    settle_time_s: Annotated[float, Field(ge=0, le=1.0)] = 0.05
    record_time_s: Annotated[float, Field(gt=0, le=1.0)] = 0.05
    max_frequency_Hz: Annotated[float, Field(gt=0, le=20_000)] = 6400.0
    steps_per_revolution: Annotated[int, Field(ge=16, le=2000)] = 64
    gravity_m_s2: Annotated[float, Field(ge=0, le=100)] = 9.81
    grid: Grid = Grid()
    full: FullOptions = FullOptions()

    @model_validator(mode="after")
    def _settle(self) -> Analysis:
        m = self.full.max_settle_time_s
        if m is not None and m < self.settle_time_s:
            raise SpecRuleError("full.max_settle_time_s", m,
                                f"must be ≥ settle_time_s = {self.settle_time_s:g} s (the "
                                "settle runs at least that long)")
        return self

    @property
    def longest_settle_s(self) -> float:
        """The longest a held speed point, or a ramp's start, may settle [s] (fixed, or until
        steady)."""
        m = self.full.max_settle_time_s if self.fidelity == "full" else None
        return self.settle_time_s if m is None else m


class Design(_Strict):
    """A turbocharger design and how to run it up."""

    name: Annotated[str, Field(min_length=1, max_length=200, pattern=r"^[^\x00]*$")] = "design"
    description: str = ""
    rotor: Rotor
    bearings: Annotated[list[FloatingRingBearing], Field(min_length=2, max_length=2)]
    oil: Oil = Oil()
    operating: Annotated[SteppedRunup | RampRunup, Field(discriminator="mode")]
    analysis: Analysis = Analysis()
    housing: Housing = Housing()
    foundation: Foundation | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Design:
        if self.foundation is not None and self.analysis.fidelity != "full":
            raise SpecRuleError("foundation", "(set)", 'foundation excitation is modelled at '
                                'analysis.fidelity "full" only')
        if (self.analysis.full.thermal != "isothermal"
                and not isinstance(self.operating, SteppedRunup)):
            raise SpecRuleError("analysis.full.thermal", self.analysis.full.thermal,
                                'film temperatures by heat balance need operating.mode '
                                '"stepped" (they are found at each held speed)')
        if self.analysis.full.thermal_growth and not isinstance(self.operating, SteppedRunup):
            raise SpecRuleError("analysis.full.thermal_growth", True,
                                'thermal growth of the clearances needs operating.mode '
                                '"stepped" (the clearances are set per held speed)')
        if self.foundation is not None:
            e_max = max(p.engine_rpm for p in self.foundation.engine_speed_map)
            f_lim = self.analysis.max_frequency_Hz
            for i, o in enumerate(self.foundation.orders):
                if o.order * e_max / 60.0 > f_lim:
                    raise SpecRuleError(
                        f"foundation.orders.{i}.order", o.order,
                        f"order × the highest engine speed ({e_max:g} rpm) = "
                        f"{o.order * e_max / 60.0:.0f} Hz must not exceed "
                        f"analysis.max_frequency_Hz = {f_lim:g} Hz (the time step resolves "
                        "frequencies up to it)")
        n_nodes = self.rotor.n_nodes
        for i, b in enumerate(self.bearings):
            if b.node >= n_nodes:
                raise SpecRuleError(
                    f"bearings.{i}.node", b.node, f"must be a shaft node 0..{n_nodes - 1}"
                )
        if self.bearings[0].node == self.bearings[1].node:
            raise SpecRuleError("bearings.1.node", self.bearings[1].node,
                                "the two bearings must sit at different nodes")
        settle = self.analysis.longest_settle_s
        until_steady = settle != self.analysis.settle_time_s
        if isinstance(self.operating, SteppedRunup):
            total = (settle + self.analysis.record_time_s) * len(self.operating.speeds_rpm)
        else:
            total = settle + self.operating.duration_s
        if total > MAX_SIMULATED_TIME_S:
            longest = "analysis.full.max_settle_time_s" if until_steady else "settle"
            if isinstance(self.operating, SteppedRunup):
                field, value = "analysis.record_time_s", self.analysis.record_time_s
                what = f"({longest} + record) × speed points"
            else:
                field, value = "operating.duration_s", self.operating.duration_s
                what = f"{longest} + ramp duration"
            raise SpecRuleError(
                field, value,
                f"simulated time {what} = {total:.3g} s must be ≤ {MAX_SIMULATED_TIME_S} s",
            )
        return self

    def speed_points_rpm(self) -> list[float]:
        if isinstance(self.operating, SteppedRunup):
            return list(self.operating.speeds_rpm)
        return [self.operating.start_rpm, self.operating.end_rpm]
