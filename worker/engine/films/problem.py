"""``ringwhirl film solve PROBLEM.json``: a film problem as a dict in, a flat result dict out.

Two modes (the field names are a contract that scripts rely on; see docs/films.md):

* journal bearing (key ``eccentricity_ratio``): plain 360° film, inner surface at ``inner_rpm``,
  outer at ``outer_rpm``; the eccentricity points at ``position_angle_deg`` from the x axis.
  Default supply: an axial line at h_max held at ambient pressure (the Raimondi–Boyd set-up).
* gap field (key ``gap_um``): a given gap array, one surface sliding along x.

Units in the dict are those in the field names (mm, µm, rpm, mPa·s, kPa, MPa); the engine is SI.
Pressures are gauge relative to the cavitation pressure (0). Bad input raises ``ProblemError``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .gap_field import solve_gap_field
from .solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

MAX_N_THETA = 1024
MAX_N_Z = 256
MAX_CELLS = 200_000
CAVITATION = ("jfo", "reynolds", "half_sommerfeld")


class ProblemError(ValueError):
    """Bad input: ``str()`` reads like 'grid.n_theta = 5000: must be ≤ 1024'."""

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(
            f"{field} = {value!r}: {rule}"
            if isinstance(value, str)
            else f"{field} = {value}: {rule}"
        )


def _num(
    d: dict[str, Any],
    key: str,
    prefix: str = "",
    *,
    default: float | None = None,
    positive: bool = False,
    nonneg: bool = False,
) -> float:
    name = prefix + key
    if key not in d or d[key] is None:
        if default is None:
            raise ProblemError(name, None, "is required")
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProblemError(name, v, "must be a number")
    v = float(v)
    if not math.isfinite(v):
        raise ProblemError(name, v, "must be finite")
    if positive and not v > 0.0:
        raise ProblemError(name, v, "must be > 0")
    if nonneg and v < 0.0:
        raise ProblemError(name, v, "must be ≥ 0")
    return v


def _int(d: dict[str, Any], key: str, prefix: str, lo: int, hi: int, default: int) -> int:
    name = prefix + key
    v = d.get(key, default)
    if (
        isinstance(v, bool)
        or not isinstance(v, (int, float))
        or (isinstance(v, float) and not v.is_integer())
    ):
        raise ProblemError(name, v, "must be an integer")
    v = int(v)
    if v < lo:
        raise ProblemError(name, v, f"must be ≥ {lo}")
    if v > hi:
        raise ProblemError(name, v, f"must be ≤ {hi}")
    return v


def _cavitation(problem: dict[str, Any]) -> str:
    cav = problem.get("cavitation", "jfo")
    if cav not in CAVITATION:
        raise ProblemError("cavitation", cav, f"must be one of {', '.join(CAVITATION)}")
    return str(cav)


def _solver_opts(problem: dict[str, Any]) -> tuple[float, int]:
    s = problem.get("solver", {}) or {}
    if not isinstance(s, dict):
        raise ProblemError("solver", s, "must be an object")
    tol = _num(s, "tol", "solver.", default=1e-8, positive=True)
    if tol > 1e-2:
        raise ProblemError("solver.tol", tol, "must be ≤ 0.01")
    its = _int(s, "max_sweeps", "solver.", 1, 10_000_000, 500_000)
    return tol, its


def solve_problem(problem: dict[str, Any]) -> dict[str, Any]:
    """Solve a journal-bearing or gap-field problem; see the module docstring."""
    if not isinstance(problem, dict):
        raise ProblemError("problem", type(problem).__name__, "must be a JSON object")
    if "gap_um" in problem:
        return _solve_gap(problem)
    if "eccentricity_ratio" in problem:
        return _solve_journal(problem)
    raise ProblemError("problem", "?", "needs 'eccentricity_ratio' (journal) or 'gap_um' (gap)")


# -- journal bearing -------------------------------------------------------------------------
def _journal_supply(
    problem: dict[str, Any], p_amb: float, frame: float, length: float, radius: float
) -> tuple[Supply, bool]:
    """Supply in the computational frame (θ′ = θ − frame). Returns (supply, default_used)."""
    sup = problem.get("supply", "h_max")
    if sup is None or sup == "h_max":
        return Supply(p_amb, p_amb, "ambient", (Feed(angle=0.0, pressure=p_amb),)), True
    if sup == "none":
        return Supply(p_amb, p_amb, "ambient", ()), False
    if not isinstance(sup, dict):
        raise ProblemError("supply", sup, "must be 'h_max', 'none' or an object")
    p_sup = _num(sup, "pressure_kPa", "supply.", default=p_amb / 1e3) * 1e3
    ends = sup.get("ends", "ambient")
    if ends not in ("ambient", "sealed"):
        raise ProblemError("supply.ends", ends, "must be 'ambient' or 'sealed'")
    feeds_in = sup.get("feeds", [])
    if not isinstance(feeds_in, list):
        raise ProblemError("supply.feeds", feeds_in, "must be a list")
    feeds = []
    for k, f in enumerate(feeds_in):
        pre = f"supply.feeds[{k}]."
        if not isinstance(f, dict):
            raise ProblemError(pre[:-1], f, "must be an object")
        ang = math.radians(_num(f, "angle_deg", pre))
        dia = _num(f, "diameter_mm", pre, default=0.0, nonneg=True) * 1e-3
        width = math.radians(_num(f, "width_deg", pre, default=0.0, nonneg=True))
        ax = f.get("axial_length_mm")
        axial = None if ax is None else _num(f, "axial_length_mm", pre, positive=True) * 1e-3
        if dia > 0.0:
            width = max(width, dia / radius)
            axial = dia if axial is None else axial
        z = _num(f, "z_mm", pre, default=0.0) * 1e-3
        if abs(z) > 0.5 * length:
            raise ProblemError(pre + "z_mm", z * 1e3, "must lie within ±length_mm/2")
        p = _num(f, "pressure_kPa", pre, default=p_sup / 1e3) * 1e3
        feeds.append(Feed(angle=ang - frame, pressure=p, width=width, z=z, axial_length=axial))
    return Supply(p_amb, p_amb, str(ends), tuple(feeds)), False


def _solve_journal(pb: dict[str, Any]) -> dict[str, Any]:
    R = _num(pb, "radius_mm", positive=True) * 1e-3
    c = _num(pb, "clearance_um", positive=True) * 1e-6
    Lz = _num(pb, "length_mm", positive=True) * 1e-3
    if c >= R:
        raise ProblemError("clearance_um", c * 1e6, "must be smaller than the radius")
    eps = _num(pb, "eccentricity_ratio", nonneg=True)
    if eps >= 1.0:
        raise ProblemError("eccentricity_ratio", eps, "must be < 1")
    psi = math.radians(_num(pb, "position_angle_deg", default=0.0))
    rpm_in = _num(pb, "inner_rpm")
    rpm_out = _num(pb, "outer_rpm", default=0.0)
    mu = _num(pb, "viscosity_mPas", positive=True) * 1e-3
    cav = _cavitation(pb)
    grid = pb.get("grid", {}) or {}
    if not isinstance(grid, dict):
        raise ProblemError("grid", grid, "must be an object")
    nx = _int(grid, "n_theta", "grid.", 8, MAX_N_THETA, 64)
    nz = _int(grid, "n_z", "grid.", 2, MAX_N_Z, 16)
    if nx * nz > MAX_CELLS:
        raise ProblemError("grid", f"{nx}x{nz}", f"must have ≤ {MAX_CELLS} cells")
    p_amb = _num(pb, "ambient_kPa", default=0.0) * 1e3
    tol, max_sweeps = _solver_opts(pb)
    # computational frame: θ′ = θ − (ψ + π), so h_max lies on the centre of cell 0
    frame = psi + math.pi
    supply, default_supply = _journal_supply(pb, p_amb, frame, Lz, R)
    if cav == "jfo" and not supply.feeds and (supply.ends == "sealed" or p_amb <= 0.0):
        raise ProblemError(
            "supply", pb.get("supply"), "must give a steady JFO film oil (feeds or ambient_kPa > 0)"
        )
    w_in = rpm_in * math.pi / 30.0
    w_out = rpm_out * math.pi / 30.0
    solver = FilmSolver(
        FilmGeometry(R, c, Lz),
        FilmGrid(nx, nz),
        cav,
        supply,
        tol=tol,
        max_sweeps=max_sweeps,
        omega=_auto_omega(nx, nz, R, Lz),
    )
    t0 = time.perf_counter()
    r = solver.solve(-eps * c, 0.0, 0.0, 0.0, w_in, w_out, mu)
    solve_s = time.perf_counter() - t0
    fxp, fyp = r.force  # computational frame, e along −x′
    w_r, w_t = fxp, -fyp  # along the line of centres (towards the bearing centre), along +θ
    cf, sf = math.cos(frame), math.sin(frame)
    fx, fy = cf * fxp - sf * fyp, sf * fxp + cf * fyp
    load = math.hypot(fx, fy)
    n_sum = (w_in + w_out) / (2.0 * math.pi)
    proj = load / (Lz * 2.0 * R)
    somm = (R / c) ** 2 * mu * abs(n_sum) / proj if proj > 0.0 else math.inf
    out: dict[str, Any] = {
        "mode": "journal",
        "load_N": load,
        "force_radial_N": w_r,
        "force_tangential_N": w_t,
        "attitude_deg": math.degrees(math.atan2(w_t, w_r)) if load > 0.0 else 0.0,
        "force_x_N": fx,
        "force_y_N": fy,
        "p_max_MPa": r.p_max / 1e6,
        "h_min_um": r.h_min * 1e6,
        "friction_torque_inner_Nm": r.torque_inner,
        "friction_torque_outer_Nm": r.torque_outer,
        "power_loss_W": r.power_loss,
        "side_flow_m3_s": r.side_flow,
        "feed_inflow_m3_s": r.feed_inflow,
        "cavitated_fraction": r.cavitated_fraction,
        "sommerfeld": somm,
        "friction_variable": (R / c) * abs(r.torque_inner) / R / load if load > 0 else math.inf,
        "iterations": r.iterations,
        "converged": r.converged,
        "solve_s": solve_s,
    }
    if default_supply:
        out["inlet_flow_m3_s"] = solver.circumferential_flow(1)
    return out


def _auto_omega(nx: int, nz: int, radius: float, length: float) -> float:
    """SOR factor from the grid: ω ≈ 2/(1 + π/n), n the cells across the shorter
    characteristic direction (z with ambient ends, scaled by the aspect ratio)."""
    n = nz * min(1.0, 2.0 * math.pi * radius / length) if nz > 1 else nx
    n = max(min(n, nx), 4)
    return min(1.95, max(1.3, 2.0 / (1.0 + math.pi / n)))


# -- gap field ---------------------------------------------------------------------------------
def _solve_gap(pb: dict[str, Any]) -> dict[str, Any]:
    g = pb["gap_um"]
    try:
        gap = np.asarray(g, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProblemError("gap_um", "…", "must be a numeric n_x × n_z array") from exc
    if gap.ndim == 1:
        gap = gap[:, None]
    if gap.ndim != 2 or gap.size == 0:
        raise ProblemError("gap_um", f"shape {gap.shape}", "must be a 2-D array n_x × n_z")
    nx, nz = gap.shape
    if nx < 2:
        raise ProblemError("gap_um", f"shape {gap.shape}", "needs n_x ≥ 2")
    if nx > 4096 or nz > MAX_N_Z or nx * nz > MAX_CELLS:
        raise ProblemError(
            "gap_um", f"shape {gap.shape}", f"must be ≤ 4096 × {MAX_N_Z} and ≤ {MAX_CELLS} cells"
        )
    if not np.all(np.isfinite(gap)):
        raise ProblemError("gap_um", "NaN/inf", "must be finite")
    if np.any(gap <= 0.0):
        raise ProblemError("gap_um", float(gap.min()), "must be > 0 everywhere")
    lx = _num(pb, "length_x_mm", positive=True) * 1e-3
    lz = _num(pb, "length_z_mm", positive=True) * 1e-3
    u = _num(pb, "u_m_s")
    mu = _num(pb, "viscosity_mPas", positive=True) * 1e-3
    cav = _cavitation(pb)
    p_amb = _num(pb, "ambient_kPa", default=0.0) * 1e3
    xb = pb.get("x_boundary", "periodic")
    if xb == "periodic":
        xbc = None
    elif isinstance(xb, dict):
        th_in = _num(xb, "fluid_fraction_in", "x_boundary.", default=1.0, positive=True)
        if th_in > 1.0:
            raise ProblemError("x_boundary.fluid_fraction_in", th_in, "must be ≤ 1")
        xbc = (
            _num(xb, "p_in_kPa", "x_boundary.") * 1e3,
            _num(xb, "p_out_kPa", "x_boundary.") * 1e3,
            th_in,
        )
    else:
        raise ProblemError("x_boundary", xb, "must be 'periodic' or {p_in_kPa, p_out_kPa}")
    zb = pb.get("z_boundary", "ambient")
    if zb not in ("ambient", "no_flux"):
        raise ProblemError("z_boundary", zb, "must be 'ambient' or 'no_flux'")
    tol, max_sweeps = _solver_opts(pb)
    r = solve_gap_field(
        gap * 1e-6, lx, lz, u, mu, cav, xbc, zb, p_amb, tol=tol, max_sweeps=max_sweeps
    )
    return {
        "mode": "gap_field",
        "load_N": r.load,
        "p_max_MPa": r.p_max / 1e6,
        "h_min_um": r.h_min * 1e6,
        "flux_per_width_m2_s": r.flux_in / lz,
        "flux_out_per_width_m2_s": r.flux_out / lz,
        "side_flow_m3_s": r.side_flow,
        "cavitated_fraction": r.cavitated_fraction,
        "iterations": r.iterations,
        "converged": r.iterations > 0,
        "solve_s": r.solve_s,
    }
