"""Steady film on a given gap field h(x, z): textured or grooved surfaces, sliders.

One surface moves along +x at speed U, the other is at rest (Couette speed U/2). Same finite
volumes, cavitation models and sweeps as the journal film (``fv``, ``relaxation``); face gaps
are the mean of the two adjacent cells (the cell's own gap at a domain boundary).

x boundary: periodic, or Dirichlet pressures p_in (x = 0), p_out (x = L_x) with an inlet fluid
fraction θ_in (< 1: starved inlet, the oil layer arriving is θ_in·h thick; JFO only).
z boundary: 'ambient' (p = p_ambient at z = 0, L_z) or 'no_flux'.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .fv import (
    HAVG,
    HDOT,
    HX,
    HZ,
    QX,
    QZ,
    H,
    assemble,
    face_fluxes,
    new_work,
)
from .relaxation import relax
from .solver import MODES


@dataclass
class GapFieldResult:
    """Loads [N], pressures [Pa], fluxes [m³/s] (x-fluxes through the x = 0 and x = L_x faces;
    per unit width: divide by L_z), fields (n_x, n_z)."""

    load: float
    p_max: float
    h_min: float
    flux_in: float
    flux_out: float
    side_flow: float
    cavitated_fraction: float
    iterations: int
    solve_s: float
    pressure: np.ndarray
    fluid_fraction: np.ndarray


def solve_gap_field(
    gap: np.ndarray,
    length_x: float,
    length_z: float,
    u: float,
    viscosity: float,
    cavitation: str = "jfo",
    x_boundary: tuple[float, float, float] | None = None,
    z_boundary: str = "ambient",
    p_ambient: float = 0.0,
    *,
    omega: float | None = None,
    tol: float = 1e-9,
    max_sweeps: int = 500000,
) -> GapFieldResult:
    """Solve the steady Reynolds equation on ``gap`` [m] (n_x, n_z).

    x_boundary: None → periodic, else (p_in [Pa], p_out [Pa], θ_in [–]).
    """
    t0 = time.perf_counter()
    h = np.ascontiguousarray(gap, dtype=float)
    nx, nz = h.shape
    mode = MODES[cavitation]
    dx, dz = length_x / nx, length_z / nz
    wk, co = new_work(nx, nz)
    wk[H, :nx, :nz] = h
    wk[HAVG, :nx, :nz] = h
    wk[HDOT] = 0.0
    periodic = x_boundary is None
    if periodic:
        hx = 0.5 * (h + np.roll(h, 1, axis=0))
        wk[HX, :nx, :nz] = hx
        wk[HX, nx, :nz] = hx[0]
    else:
        wk[HX, 1:nx, :nz] = 0.5 * (h[1:] + h[:-1])
        wk[HX, 0, :nz] = h[0]
        wk[HX, nx, :nz] = h[-1]
    wk[HZ, :nx, 1:nz] = 0.5 * (h[:, 1:] + h[:, :-1])
    wk[HZ, :nx, 0] = h[:, 0]
    wk[HZ, :nx, nz] = h[:, -1]
    zmode = 0.0 if z_boundary == "ambient" else 1.0
    if x_boundary is None:
        bc = np.array([1.0, 0.0, 0.0, 1.0, 1.0, zmode, p_ambient, p_ambient])
    else:
        p_in, p_out, th_in = x_boundary
        if mode != 0:
            th_in = 1.0  # only the mass-conserving model knows about a starved inlet
        bc = np.array([0.0, p_in, p_out, th_in, 1.0, zmode, p_ambient, p_ambient])
    theta_prev = np.ones((nx, nz))
    fixed = np.zeros((nx, nz), dtype=np.int8)
    assemble(
        wk, co, nx, nz, viscosity, dx, dz, 0.5 * u, 1.0, 1.0, bc, 0.0, theta_prev, fixed,
        np.zeros((nx, nz)), theta_prev, 0.0, False,
    )  # fmt: skip
    st = np.zeros((nx, nz + 2, 2))
    st[:, 1:-1, 1] = 1.0
    if omega is None:
        n_eff = max(nx, nz) if z_boundary == "no_flux" else min(max(nx, nz), 4 * nz)
        omega = min(1.97, 2.0 / (1.0 + math.pi / max(n_eff, 4)))
    p_scale = 6.0 * viscosity * abs(u) * length_x / float(np.min(h)) ** 2 + abs(p_ambient)
    if not periodic:
        p_scale += abs(bc[1]) + abs(bc[2])
    ws = np.zeros((8, nx))
    its = relax(
        co, st, nx, nz, periodic, mode, omega, tol, p_scale + 1.0, max_sweeps, u < 0.0, ws, 1
    )
    p = np.ascontiguousarray(st[:, 1:-1, 0])
    th = np.ascontiguousarray(st[:, 1:-1, 1])
    qx = wk[QX, : nx + 1, :nz]
    qz = wk[QZ, :nx, : nz + 1]
    face_fluxes(wk, nx, nz, bc, p, th, qx, qz)
    pl = np.maximum(p, 0.0) if mode == 2 else p
    cav = (p <= 0.0) & ((th < 1.0 - 1e-12) if mode == 0 else True)
    return GapFieldResult(
        load=float(pl.sum() * dx * dz),
        p_max=float(pl.max()),
        h_min=float(h.min()),
        flux_in=float(qx[0].sum()),
        flux_out=float(qx[nx].sum()),
        side_flow=float(qz[:, nz].sum() - qz[:, 0].sum()),
        cavitated_fraction=float(cav.mean()),
        iterations=int(its),
        solve_s=time.perf_counter() - t0,
        pressure=pl,
        fluid_fraction=th,
    )
