"""Thermal growth of the film clearances (``analysis.full.thermal_growth``).

Lumped solids, as in San Andrés & Kerth (2004, Proc. IMechE J 218): each part grows freely and
uniformly, ΔR = α R (T − T_ref), from the clearances given at ``clearance_reference_temperature_C``.
Per bearing:

    c_i(T) = c_i,ref + α_R R_ri (T_R − T_ref) − α_J R_J (T_J − T_ref)      (inner film)
    c_o(T) = c_o,ref + α_H R_H  (T_H − T_ref) − α_R R_ro (T_R − T_ref)     (outer film)

with the temperatures T_J (journal) = ``journal_temperature_C`` or, when not given, the inner
film's (the supply temperature with the thermal network); T_R (ring) = the thermal network's
ring temperature, else the mean of its two films' (one uniform ring temperature, no radial
gradient); T_H (housing bore) = ``housing_temperature_C`` or, when not given, the oil supply
temperature. The film temperatures are the given isothermal ones or the heat balance's
(``thermal.py``, ``thermal_network.py``). Not modelled: temperature gradients in the parts
(thermal crowning, ovality), centrifugal growth (< 0.2 µm for the journal at 200,000 rpm), the
journal's axial growth.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from backend.spec.design import FloatingRingBearing
from worker.engine.full.model import FullModel


class ClearanceClosed(RuntimeError):  # noqa: N818 - a physical outcome, like FullFailure
    """A film's clearance vanishes at the parts' temperatures."""


def grown_clearances(b: FloatingRingBearing, t_inner_C: float, t_outer_C: float,
                     t_ring_C: float | None = None, t_journal_C: float | None = None
                     ) -> tuple[float, float]:
    """(c_i, c_o) [m] of bearing ``b`` with the films at t_inner_C, t_outer_C [°C] (module
    docstring; a thermal network's ring and default journal temperatures replace the mean
    and the inner film's); raises :class:`ClearanceClosed` when one is ≤ 0."""
    t_ref = b.clearance_reference_temperature_C
    t_j = (b.journal_temperature_C if b.journal_temperature_C is not None
           else t_journal_C if t_journal_C is not None else t_inner_C)
    t_r = 0.5 * (t_inner_C + t_outer_C) if t_ring_C is None else t_ring_C
    t_h = b.housing_wall_temperature_C
    a_j, a_r, a_h = (x * 1e-6 for x in (b.journal_expansion_ppm_K, b.ring_expansion_ppm_K,
                                         b.housing_expansion_ppm_K))
    r_j, r_ri, r_ro = (x * 1e-3 for x in (b.journal_radius_mm, b.ring_inner_radius_mm,
                                           b.ring_outer_radius_mm))
    r_h = r_ro + b.outer_clearance_um * 1e-6
    c_i = b.inner_clearance_um * 1e-6 + a_r * r_ri * (t_r - t_ref) - a_j * r_j * (t_j - t_ref)
    c_o = b.outer_clearance_um * 1e-6 + a_h * r_h * (t_h - t_ref) - a_r * r_ro * (t_r - t_ref)
    for film, c in (("inner", c_i), ("outer", c_o)):
        if c <= 0.0:
            raise ClearanceClosed(
                f"{b.name}: the {film} clearance closes by thermal growth (journal {t_j:.0f} °C, "
                f"ring {t_r:.0f} °C, housing {t_h:.0f} °C → {c * 1e6:.1f} µm)")
    return c_i, c_o


def film_clearances(model: FullModel, film_temperatures_C: np.ndarray,
                    ring_C: np.ndarray | None = None, journal_C: np.ndarray | None = None
                    ) -> np.ndarray:
    """Grown clearances [m] in film order (bearing 0 inner, outer, bearing 1 inner, outer) for
    film temperatures [°C] in the same order (ring, journal: per bearing, or None)."""
    out = np.zeros(4)
    for k, b in enumerate(model.design.bearings):
        out[2 * k], out[2 * k + 1] = grown_clearances(
            b, float(film_temperatures_C[2 * k]), float(film_temperatures_C[2 * k + 1]),
            None if ring_C is None else float(ring_C[k]),
            None if journal_C is None else float(journal_C[k]))
    return out


def with_clearances(model: FullModel, clearances_m: np.ndarray) -> FullModel:
    """The model with its film clearances replaced (film order); nothing else in the model
    depends on them (the housing maps live on the outer films' θ-z cells)."""
    bearings = [dataclasses.replace(b, c_i=float(clearances_m[2 * k]),
                                    c_o=float(clearances_m[2 * k + 1]))
                for k, b in enumerate(model.inputs.bearings)]
    return dataclasses.replace(model, inputs=dataclasses.replace(model.inputs, bearings=bearings))
