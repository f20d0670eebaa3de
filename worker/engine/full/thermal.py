"""Film temperatures by the effective-temperature heat balance (``analysis.full.thermal``).

Raimondi & Boyd (1958), as in Shigley's design method: each film's friction power P heats its
own throughflow Q (adiabatic — the heat leaves with the oil, none through the ring or the
housing), so the oil warms by ΔT = P / (ρ c_p Q) from the supply temperature, and the film
runs at the effective temperature

    T_eff = T_supply + ΔT / 2,      μ = μ(T_eff)  (the oil's Vogel law).

P and Q (net outflow at the film ends) come from the four 2D films at the static equilibrium of
the speed point, so T_eff and μ are a fixed point, found by relaxed iteration. With
``analysis.full.thermal_growth`` the clearances follow the temperatures inside the same fixed
point (``clearances.py``: lumped journal, ring and housing). The rest of the TEHD physics of the
seed (temperature fields, heat conducted into the parts) is not modelled: one temperature per
film and speed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from worker.engine.full.clearances import ClearanceClosed, film_clearances, with_clearances
from worker.engine.full.films import POW, FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.thermal_network import network_temperatures, wall_conductances

RELAX = 0.5  # T ← T + RELAX (T_eff(T) − T): μ(T) is steep, a full step oscillates
TOL_C = 0.2
MAX_ITER = 40


class ThermalFailure(RuntimeError):  # noqa: N818 - mirrors FullFailure
    """The heat balance has no solution (no throughflow) or did not converge."""


@dataclass
class FilmTemperatures:
    """Per film (bearing 0 inner, outer, bearing 1 inner, outer): °C, Pa·s, W, m³/s, and the
    clearances [m] the films ran at (the design's, or grown with ``thermal_growth``)."""

    temperature_C: np.ndarray
    viscosity_Pas: np.ndarray
    power_W: np.ndarray
    flow_m3_s: np.ndarray
    clearance_m: np.ndarray
    iterations: int
    ring_temperature_C: np.ndarray | None = None  # per bearing (thermal network only)


def given_temperatures(model: FullModel) -> np.ndarray:
    """The design's film temperatures [°C] in film order (the isothermal assumption)."""
    return np.array([t for b in model.design.bearings
                     for t in (b.inner_film_temperature_C, b.outer_film_temperature_C)])


def film_model(model: FullModel, temperature_C: np.ndarray,
               ring_C: np.ndarray | None = None) -> FullModel:
    """The model at these film (and, from a thermal network, ring) temperatures: with grown
    clearances when ``analysis.full.thermal_growth`` is set, else ``model`` itself."""
    design = model.design
    if not design.analysis.full.thermal_growth:
        return model
    journal = (_wall_temperatures(model)[1] if design.analysis.full.thermal == "thermal_network"
               else None)
    try:
        return with_clearances(model, film_clearances(model, temperature_C, ring_C, journal))
    except ClearanceClosed as exc:
        raise ThermalFailure(str(exc)) from None


def _wall_temperatures(model: FullModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(supply, journal, housing) temperatures per bearing [°C] of the thermal network."""
    bs = model.design.bearings
    sup = np.array([b.supply_temperature_C for b in bs])
    journal = np.array([b.journal_temperature_C if b.journal_temperature_C is not None
                        else b.supply_temperature_C for b in bs])
    housing = np.array([b.housing_wall_temperature_C for b in bs])
    return sup, journal, housing


def effective_temperatures(model: FullModel,
                           equilibrium: Callable[[FullModel, FilmSet], object]
                           ) -> FilmTemperatures:
    """The fixed point T = T_target(P(μ(T), c(T)), Q(μ(T), c(T))) of the four films, with
    T_target = T_supply + P / (2 ρ c_p Q) (``effective_temperature``) or the thermal network's
    (``thermal_network``, ``thermal_network.py``); ``equilibrium(model, films)`` solves the
    static equilibrium with the films' current viscosities and leaves their outputs at it.
    Starts from the design's film temperatures; the films are built per iteration when the
    clearances follow the temperatures."""
    design = model.design
    oil = design.oil
    rho_c = oil.density_kg_m3 * oil.specific_heat_J_kgK
    temp = given_temperatures(model)
    network = design.analysis.full.thermal == "thermal_network"
    walls = _wall_temperatures(model)
    t_sup = np.repeat(walls[0], 2)
    ring = 0.5 * (temp[0::2] + temp[1::2]) if network else None
    films: FilmSet | None = None
    for it in range(1, MAX_ITER + 1):
        mu = np.array([oil.viscosity_mPas(t) * 1e-3 for t in temp])
        op = film_model(model, temp, ring)
        if films is None or op is not model:  # grown clearances: films of their own
            films = FilmSet(op)
        films.set_viscosities(mu)
        equilibrium(op, films)
        power = films.out[:, POW].copy()
        flow = films.side_flows()
        if np.any(flow <= 0.0):
            f = int(np.argmin(flow))
            raise ThermalFailure(
                f"{model.bearing_names[f // 2]} {('inner', 'outer')[f % 2]} film: net outflow "
                f"{flow[f]:.3g} m³/s at the static equilibrium — no throughflow to carry its "
                f"friction heat ({power[f]:.3g} W); raise the supply pressure or use "
                "analysis.full.thermal = \"isothermal\"")
        c = np.array([s.geometry.clearance for s in films.solvers])
        ring_target = None
        if network:
            radii = np.array([s.geometry.radius for s in films.solvers])
            lengths = np.array([s.geometry.length for s in films.solvers])
            g = wall_conductances(radii, lengths, c, oil.thermal_conductivity_W_mK)
            target, ring_target = network_temperatures(power, flow, g, rho_c, *walls)
        else:
            target = t_sup + power / (2.0 * rho_c * flow)
        change = float(np.max(np.abs(target - temp)))
        if ring is not None and ring_target is not None:
            change = max(change, float(np.max(np.abs(ring_target - ring))))
        if change <= TOL_C:
            return FilmTemperatures(temp, mu, power, flow, c, it, ring)
        temp = temp + RELAX * (target - temp)
        if ring is not None and ring_target is not None:
            ring = ring + RELAX * (ring_target - ring)
    raise ThermalFailure(f"film temperatures did not converge in {MAX_ITER} iterations "
                         f"(last {np.round(temp, 1).tolist()} °C)")
