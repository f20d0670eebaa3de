"""Run-up results: per speed point and whole run; JSON summary + array blobs (a contract).

``RunupResult.summary()`` keys and ``RunupResult.arrays()`` names are relied on by the API,
worker and CLI; see docs/engine_quick.md. Units are in the names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypedDict, cast

import numpy as np

from . import engine_build

if TYPE_CHECKING:
    from backend.spec.design import Design

ENGINE_VERSION = "quick-0.1.0"  # RunupResult.engine_version of each fidelity
ENGINE_VERSION_FULL = "full-0.1.0"

PER_BEARING = ("ring_speed_ratio", "peak_pressure_inner_MPa", "peak_pressure_outer_MPa",
               "h_min_inner_um", "h_min_outer_um", "power_loss_W",
               "eccentricity_inner_mean", "eccentricity_inner_max",
               "eccentricity_outer_mean", "eccentricity_outer_max")
EXTRA_PER_BEARING = ("film_temperature_inner_C", "film_temperature_outer_C",
                     "viscosity_inner_mPas", "viscosity_outer_mPas",
                     "contact_share_inner", "contact_share_outer",
                     "peak_pressure_inner_p99_MPa", "peak_pressure_outer_p99_MPa",
                     "clearance_inner_um", "clearance_outer_um", "ring_temperature_C",
                     "ring_speed_drift")
POINT_ARRAYS = ("spectrum_compressor_mm_s", "spectrum_turbine_mm_s", "time_s",
                "velocity_compressor_mm_s", "velocity_turbine_mm_s",
                "orbit_compressor_um", "orbit_turbine_um", "orbit_journal_um", "orbit_ring_um")


@dataclass
class SpeedPointResult:
    """One held speed point (recording window only). Per-bearing lists are [bearing 0, 1]."""

    speed_rpm: float
    ring_speed_ratio: list[float]  # mean Ω_R/Ω_J over the recording
    peak_pressure_inner_MPa: list[float]  # max over the recording
    peak_pressure_outer_MPa: list[float]
    h_min_inner_um: list[float]  # min over the recording, c (1 − ε)
    h_min_outer_um: list[float]
    power_loss_W: list[float]  # mean film dissipation, inner + outer film
    eccentricity_inner_mean: list[float]  # journal in ring
    eccentricity_inner_max: list[float]
    eccentricity_outer_mean: list[float]  # ring in housing
    eccentricity_outer_max: list[float]
    rotor_velocity_1x_mm_s: dict[str, float]  # {"compressor", "turbine"}
    peaks: list[dict[str, Any]]  # frequency_Hz, amplitude_mm_s, label, location
    frequencies_Hz: np.ndarray
    spectrum_compressor_mm_s: np.ndarray  # max(|X_x|, |X_y|), Hann, amplitude-corrected
    spectrum_turbine_mm_s: np.ndarray
    time_s: np.ndarray  # decimated time signals (fs ≥ 2.5 max_frequency_Hz)
    velocity_compressor_mm_s: np.ndarray  # n_t × 2 (x, y), node 0
    velocity_turbine_mm_s: np.ndarray  # n_t × 2, last node
    orbit_compressor_um: np.ndarray  # n_o × 2, last samples at the integrator rate
    orbit_turbine_um: np.ndarray
    orbit_journal_um: np.ndarray  # 2 × n_o × 2, journal centre (absolute)
    orbit_ring_um: np.ndarray  # 2 × n_o × 2, ring centre
    orders: np.ndarray | None = None  # ramp only: order axis and order-tracked spectra
    order_spectrum_compressor_mm_s: np.ndarray | None = None
    order_spectrum_turbine_mm_s: np.ndarray | None = None
    housing_velocity_1x_mm_s: float | None = None  # rigid housing in "quick"
    housing_velocity_subsync_max_mm_s: float | None = None
    stats: dict[str, float] = field(default_factory=dict)
    # fidelity "full": housing normal velocity at the output node (spectrum n_f, signal n_t)
    spectrum_housing_mm_s: np.ndarray | None = None
    velocity_housing_mm_s: np.ndarray | None = None
    # further per-bearing lists (film temperatures, viscosities, contact share), in summary
    extra_per_bearing: dict[str, list[float]] = field(default_factory=dict)
    record: np.ndarray | None = field(default=None, repr=False)  # diagnostics, not serialized

    def summary(self) -> dict[str, Any]:
        d: dict[str, Any] = {"speed_rpm": float(self.speed_rpm)}
        for k in PER_BEARING:
            d[k] = [float(v) for v in getattr(self, k)]
        for k, v in self.extra_per_bearing.items():
            d[k] = [float(x) for x in v]
        d["housing_velocity_1x_mm_s"] = self.housing_velocity_1x_mm_s
        d["housing_velocity_subsync_max_mm_s"] = self.housing_velocity_subsync_max_mm_s
        d["rotor_velocity_1x_mm_s"] = {k: float(v) for k, v in
                                       self.rotor_velocity_1x_mm_s.items()}
        d["peaks"] = [dict(p) for p in self.peaks]
        d["stats"] = {k: float(v) for k, v in self.stats.items()}
        return d


def _pad(arrs: list[np.ndarray]) -> np.ndarray:
    """Stack arrays of differing first dimension, NaN-padded."""
    n = max(a.shape[0] for a in arrs)
    out = np.full((len(arrs), n) + arrs[0].shape[1:], np.nan)
    for i, a in enumerate(arrs):
        out[i, : a.shape[0]] = a
    return out


def _pad_axis1(arrs: list[np.ndarray]) -> np.ndarray:
    n = max(a.shape[1] for a in arrs)
    out = np.full((len(arrs), arrs[0].shape[0], n) + arrs[0].shape[2:], np.nan)
    for i, a in enumerate(arrs):
        out[i, :, : a.shape[1]] = a
    return out


def builds_of(design: Design) -> list[str]:
    """``RunupResult.engine_builds`` of the design's run computed in this process
    (``worker.engine.engine_build``: with the sparse solver only if it builds an FE housing,
    i.e. the built-in one; an imported ``.npz`` housing is reduced by dense LAPACK)."""
    return [engine_build(design.analysis.fidelity == "full"
                         and design.housing.model == "builtin")]


@dataclass
class RunupResult:
    fidelity: str
    bearings: list[str]
    points: list[SpeedPointResult]
    wall_time_s: float
    engine_version: str
    design_name: str = ""
    mode: str = "stepped"
    # full fidelity: the reduced housing's modes {frequencies_Hz, damping_ratio, highest_Hz,
    # n_coordinates, n_fe_dofs}
    housing: dict[str, Any] | None = None
    # the engine builds (``builds_of``: hash of the engine's sources, with the sparse solver for
    # an FE housing) that computed the points: this process's; a fanned-out run's merged from
    # its points; [] for a result stored before builds were recorded. Required, so that no
    # result records a build it did not take from its design
    engine_builds: list[str] = field(kw_only=True)

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable summary (the contract listed in docs/engine_quick.md)."""
        return {
            "design_name": self.design_name,
            "fidelity": self.fidelity,
            "mode": self.mode,
            "bearings": list(self.bearings),
            "wall_time_s": float(self.wall_time_s),
            "engine_version": self.engine_version,
            "engine_builds": list(self.engine_builds),
            "speed_points": [p.summary() for p in self.points],
            **({"housing": self.housing} if self.housing is not None else {}),
        }

    def arrays(self) -> dict[str, np.ndarray]:
        """Arrays for an .npz blob: cascades (n_s × n_f), per-bearing (n_s × 2), signals."""
        pts = self.points
        if not pts:
            return {"speeds_rpm": np.zeros(0), "frequencies_Hz": np.zeros(0)}
        out: dict[str, np.ndarray] = {
            "speeds_rpm": np.array([p.speed_rpm for p in pts], dtype=float),
            "frequencies_Hz": np.asarray(pts[0].frequencies_Hz, dtype=float),
            "cascade_compressor_mm_s": np.stack([p.spectrum_compressor_mm_s for p in pts]),
            "cascade_turbine_mm_s": np.stack([p.spectrum_turbine_mm_s for p in pts]),
        }
        for k in PER_BEARING:
            out[k] = np.array([getattr(p, k) for p in pts], dtype=float)
        out["time_s"] = _pad([p.time_s for p in pts])
        for k in ("velocity_compressor_mm_s", "velocity_turbine_mm_s",
                  "orbit_compressor_um", "orbit_turbine_um"):
            out[k] = _pad([getattr(p, k) for p in pts])
        for k in ("orbit_journal_um", "orbit_ring_um"):
            out[k] = _pad_axis1([getattr(p, k) for p in pts])
        if all(p.spectrum_housing_mm_s is not None for p in pts):
            out["cascade_housing_mm_s"] = np.stack(
                [np.asarray(p.spectrum_housing_mm_s) for p in pts])
            out["velocity_housing_mm_s"] = _pad(
                [np.asarray(p.velocity_housing_mm_s) for p in pts])
        for k in pts[0].extra_per_bearing:
            if all(k in p.extra_per_bearing for p in pts):
                out[k] = np.array([p.extra_per_bearing[k] for p in pts], dtype=float)
        if all(p.orders is not None for p in pts):
            out["orders"] = np.asarray(pts[0].orders, dtype=float)
            out["order_cascade_compressor_mm_s"] = np.stack(
                [np.asarray(p.order_spectrum_compressor_mm_s) for p in pts])
            out["order_cascade_turbine_mm_s"] = np.stack(
                [np.asarray(p.order_spectrum_turbine_mm_s) for p in pts])
        return out

    @classmethod
    def from_arrays(cls, summary: dict[str, Any], arrays: dict[str, np.ndarray]) -> RunupResult:
        """Rebuild from :meth:`summary` and :meth:`arrays` (e.g. after an .npz round trip)."""
        pts: list[SpeedPointResult] = []
        freqs = np.asarray(arrays["frequencies_Hz"])
        has_orders = "orders" in arrays
        has_h = "cascade_housing_mm_s" in arrays
        for i, sp in enumerate(summary["speed_points"]):
            t = np.asarray(arrays["time_s"][i])
            nt = int(np.sum(~np.isnan(t)))

            def rows(key: str, i: int = i) -> np.ndarray:
                a = np.asarray(arrays[key][i])
                keep = ~np.isnan(a.reshape(a.shape[0], -1)).all(axis=1)
                return a[keep]

            def rows1(key: str, i: int = i) -> np.ndarray:
                a = np.asarray(arrays[key][i])
                keep = ~np.isnan(a[0].reshape(a.shape[1], -1)).all(axis=1)
                return a[:, keep]

            per_bearing: dict[str, Any] = {k: list(sp[k]) for k in PER_BEARING}
            pts.append(SpeedPointResult(
                speed_rpm=sp["speed_rpm"],
                **per_bearing,
                rotor_velocity_1x_mm_s=dict(sp["rotor_velocity_1x_mm_s"]),
                peaks=[dict(p) for p in sp["peaks"]],
                frequencies_Hz=freqs,
                spectrum_compressor_mm_s=np.asarray(arrays["cascade_compressor_mm_s"][i]),
                spectrum_turbine_mm_s=np.asarray(arrays["cascade_turbine_mm_s"][i]),
                time_s=t[:nt],
                velocity_compressor_mm_s=rows("velocity_compressor_mm_s"),
                velocity_turbine_mm_s=rows("velocity_turbine_mm_s"),
                orbit_compressor_um=rows("orbit_compressor_um"),
                orbit_turbine_um=rows("orbit_turbine_um"),
                orbit_journal_um=rows1("orbit_journal_um"),
                orbit_ring_um=rows1("orbit_ring_um"),
                orders=np.asarray(arrays["orders"]) if has_orders else None,
                order_spectrum_compressor_mm_s=(
                    np.asarray(arrays["order_cascade_compressor_mm_s"][i]) if has_orders else None),
                order_spectrum_turbine_mm_s=(
                    np.asarray(arrays["order_cascade_turbine_mm_s"][i]) if has_orders else None),
                housing_velocity_1x_mm_s=sp.get("housing_velocity_1x_mm_s"),
                housing_velocity_subsync_max_mm_s=sp.get("housing_velocity_subsync_max_mm_s"),
                stats=dict(sp.get("stats", {})),
                spectrum_housing_mm_s=(
                    np.asarray(arrays["cascade_housing_mm_s"][i]) if has_h else None),
                velocity_housing_mm_s=(
                    np.asarray(arrays["velocity_housing_mm_s"][i])[:nt] if has_h else None),
                extra_per_bearing={k: list(sp[k]) for k in EXTRA_PER_BEARING if k in sp},
            ))
        return cls(fidelity=summary["fidelity"], bearings=list(summary["bearings"]), points=pts,
                   wall_time_s=summary["wall_time_s"], engine_version=summary["engine_version"],
                   design_name=summary.get("design_name", ""),
                   mode=summary.get("mode", "stepped"), housing=summary.get("housing"),
                   engine_builds=list(summary.get("engine_builds") or []))


class BearingStatistics(TypedDict):
    """The per-bearing fields of ``SpeedPointResult`` (one value per bearing)."""

    ring_speed_ratio: list[float]
    peak_pressure_inner_MPa: list[float]
    peak_pressure_outer_MPa: list[float]
    h_min_inner_um: list[float]
    h_min_outer_um: list[float]
    power_loss_W: list[float]
    eccentricity_inner_mean: list[float]
    eccentricity_inner_max: list[float]
    eccentricity_outer_mean: list[float]
    eccentricity_outer_max: list[float]


assert set(BearingStatistics.__annotations__) == set(PER_BEARING)  # one list of the fields


def bearing_statistics(series: list[dict[str, np.ndarray]]) -> BearingStatistics:
    """Per-bearing results of a recorded speed point, keyed by the ``SpeedPointResult`` fields.

    ``series``: per bearing, time series (SI) ``rsr`` (Ω_R/Ω), ``p_in``, ``p_out`` (peak film
    pressure, Pa), ``h_in``, ``h_out`` (minimum film thickness, m), ``power`` (film power loss,
    W), ``eps_in``, ``eps_out`` (eccentricity ratios). Ring speed ratio and power: means; peak
    pressures: maxima (MPa); film thickness: minima (µm); eccentricities: mean and maximum."""
    out = cast(BearingStatistics, {k: [] for k in PER_BEARING})
    for b in series:
        out["ring_speed_ratio"].append(float(np.mean(b["rsr"])))
        out["peak_pressure_inner_MPa"].append(float(np.max(b["p_in"])) * 1e-6)
        out["peak_pressure_outer_MPa"].append(float(np.max(b["p_out"])) * 1e-6)
        out["h_min_inner_um"].append(float(np.min(b["h_in"])) * 1e6)
        out["h_min_outer_um"].append(float(np.min(b["h_out"])) * 1e6)
        out["power_loss_W"].append(float(np.mean(b["power"])))
        out["eccentricity_inner_mean"].append(float(np.mean(b["eps_in"])))
        out["eccentricity_inner_max"].append(float(np.max(b["eps_in"])))
        out["eccentricity_outer_mean"].append(float(np.mean(b["eps_out"])))
        out["eccentricity_outer_max"].append(float(np.max(b["eps_out"])))
    return out
