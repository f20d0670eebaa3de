"""Mass-conserving (JFO, Elrod–Adams) cavitation: conservation and starvation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from worker.engine.films.gap_field import solve_gap_field
from worker.engine.films.solver import Feed, FilmGeometry, FilmGrid, FilmSolver, Supply

R, C, LEN, MU = 4e-3, 15e-6, 5e-3, 6e-3
OM_J = 100e3 * math.pi / 30
OM_R = 0.35 * OM_J


def _frb_inner(nx: int = 48, nz: int = 12, tol: float = 1e-13) -> FilmSolver:
    feeds = tuple(
        Feed(angle=k * math.pi / 2, pressure=3e5, width=1e-3 / R, axial_length=1e-3)
        for k in range(4)
    )
    return FilmSolver(
        FilmGeometry(R, C, LEN), FilmGrid(nx, nz), "jfo", Supply(feeds=feeds),
        tol=tol, max_sweeps=200000,
    )  # fmt: skip


def _cell_balance(
    s: FilmSolver,
    e: tuple[float, float],
    de: tuple[float, float],
    om_sum: float,
    theta_prev: np.ndarray | None,
    dt: float | None,
    bdf2: tuple[np.ndarray, float] | None = None,
) -> tuple[np.ndarray, float, float, float]:
    """Independent NumPy bookkeeping of the discrete film: per-cell net outflow + storage,
    and the end inflow/outflow. Gaps from the geometry, not from the solver. bdf2 = (θ of
    the level before theta_prev, the step dt_prev that led to theta_prev): the storage is the
    variable-step BDF2 difference of θh, r = dt/dt_prev,
    [(1+2r)/(1+r) θh − (1+r) θ_n h_n + r²/(1+r) θ_{n−1} h_{n−1}]/dt, with the earlier gaps
    h_n = h − dt ḣ, h_{n−1} = h − (dt + dt_prev) ḣ."""
    nx, nz = s.grid.n_theta, s.grid.n_z
    dth, dz = 2 * math.pi / nx, LEN / nz
    dx = R * dth
    th_c = np.arange(nx) * dth
    th_f = (np.arange(nx) - 0.5) * dth  # face i − ½ (west face of cell i)
    z_c = -LEN / 2 + (np.arange(nz) + 0.5) * dz
    z_f = -LEN / 2 + np.arange(nz + 1) * dz
    gap = lambda th, z: C - e[0] * np.cos(th) - e[1] * np.sin(th) + 0 * z  # noqa: E731
    # film content per cell: the exact cell average of h over θ (⟨cos⟩ = σ cos θ_i)
    sig = math.sin(dth / 2) / (dth / 2)
    h = C - sig * (e[0] * np.cos(th_c) + e[1] * np.sin(th_c))[:, None] + 0 * z_c
    hdot = -sig * (de[0] * np.cos(th_c) + de[1] * np.sin(th_c))[:, None] + 0 * z_c
    hx = gap(th_f[:, None], z_c[None, :])
    hz = gap(th_c[:, None], z_f[None, :])
    p, th = s.pressure.copy(), s.fluid_fraction.copy()
    um = 0.5 * om_sum * R
    # west-face fluxes (periodic), + along θ
    pw, tw = np.roll(p, 1, axis=0), np.roll(th, 1, axis=0)
    qx = um * hx * dz * np.where(um >= 0, tw, th) - hx**3 * dz / (12 * MU * dx) * (p - pw)
    # z-face fluxes with ambient (0) ghosts at half a cell
    pz = np.concatenate([np.zeros((nx, 1)), p, np.zeros((nx, 1))], axis=1)
    k = hz**3 * dx / (12 * MU * dz)
    k[:, [0, -1]] *= 2
    qz = -k * (pz[:, 1:] - pz[:, :-1])
    area = dx * dz
    if dt is None:
        store = area * th * hdot
    elif bdf2 is None:
        store = area * (th * h - theta_prev * (h - dt * hdot)) / dt
    else:
        assert theta_prev is not None
        th2, dtp = bdf2
        r = dt / dtp
        store = (
            area
            * (
                (1 + 2 * r) / (1 + r) * th * h
                - (1 + r) * theta_prev * (h - dt * hdot)
                + r * r / (1 + r) * th2 * (h - (dt + dtp) * hdot)
            )
            / dt
        )
    net = np.roll(qx, -1, axis=0) - qx + qz[:, 1:] - qz[:, :-1] + store
    end_out = float(np.sum(-qz[:, 0]) + np.sum(qz[:, -1]))
    return net, end_out, float(store.sum()), float(np.abs(qx).max() * nz)


def test_jfo_steady_mass_conservation_with_feed_holes_and_squeeze() -> None:
    """Reference: conservation of mass (Elrod & Adams 1974; Vijayaraghavan & Keith 1989):
    every free cell balances, and feed inflow = end outflow + storage to 1e-8 relative;
    the balance is recomputed here in NumPy from the fields and the geometry."""
    s = _frb_inner()
    e, de = (0.5 * C, 0.2 * C), (0.3 * C * OM_J, -0.1 * C * OM_J)
    r = s.solve(e[0], e[1], de[0], de[1], OM_J, OM_R, MU)
    assert r.converged
    assert 0.05 < r.cavitated_fraction < 0.8  # a real cavitation zone
    net, end_out, store, scale = _cell_balance(s, e, de, OM_J + OM_R, None, None)
    free = s.feed_mask == 0
    assert np.abs(net[free]).max() < 1e-8 * scale
    feed_in = float(net[~free].sum())
    assert feed_in == pytest.approx(r.feed_inflow, rel=1e-8)
    assert end_out == pytest.approx(r.side_flow, rel=1e-8)
    assert abs(feed_in - end_out - store) < 1e-8 * abs(feed_in)
    # and the fluid fraction obeys the complementarity
    p, th = s.pressure, s.fluid_fraction
    assert np.all(p >= 0) and np.all((th > 0) & (th <= 1))
    assert np.all(th[p > 0] == 1.0)


def test_jfo_transient_mass_conservation_orbit() -> None:
    """Reference: conservation of mass in time (implicit Euler on the film content θh):
    inflow = outflow + d/dt ∫θh dA to 1e-8 relative at every step of an orbit, with the
    storage from the gaps of two consecutive positions (independent of the solver's ė)."""
    s = _frb_inner(40, 10)
    dt = 2 * math.pi / OM_J / 40
    w = 0.5 * (OM_J + OM_R)
    pos = [
        (0.6 * C * math.cos(w * k * dt), 0.6 * C * math.sin(w * k * dt) * 0.7) for k in range(16)
    ]
    theta_prev = s.fluid_fraction.copy()
    h_prev = None
    for k in range(1, len(pos)):
        e = pos[k]
        de = ((pos[k][0] - pos[k - 1][0]) / dt, (pos[k][1] - pos[k - 1][1]) / dt)
        r = s.solve(e[0], e[1], de[0], de[1], OM_J, OM_R, MU, dt=dt, feed_rotation=OM_R * k * dt)
        assert r.converged
        net, end_out, store, scale = _cell_balance(s, e, de, OM_J + OM_R, theta_prev, dt)
        free = s.feed_mask == 0
        assert np.abs(net[free]).max() < 1e-8 * scale
        sig = math.sin(math.pi / 40) / (math.pi / 40)
        h = (C - sig * (e[0] * np.cos(s.theta) + e[1] * np.sin(s.theta)))[:, None] + 0 * s.z
        if h_prev is not None:  # storage from the two gaps, not from ė
            area = (2 * math.pi * R / 40) * (LEN / 10)
            store2 = float(np.sum(s.fluid_fraction * h - theta_prev * h_prev) * area / dt)
            assert store2 == pytest.approx(store, rel=1e-9, abs=1e-12 * scale)
        feed_in = float(net[~free].sum())
        assert abs(feed_in - end_out - r.storage) < 1e-8 * max(abs(feed_in), abs(end_out))
        s.accept()
        theta_prev = s.fluid_fraction.copy()
        h_prev = h
    assert 0.0 < r.cavitated_fraction < 1.0


@pytest.mark.parametrize("kernel", ["fast", "reference"])
def test_jfo_transient_mass_conservation_bdf2_variable_step(kernel: str) -> None:
    """Reference: conservation of mass in time with the BDF2 film content (variable step):
    every free cell balances and inflow = outflow + storage to 1e-8 relative at every step,
    the balance and the BDF2 storage recomputed here in NumPy (formula in ``_cell_balance``)
    from the fields of the two previous accepted levels and the geometry."""
    feeds = tuple(
        Feed(angle=k * math.pi / 2, pressure=3e5, width=1e-3 / R, axial_length=1e-3)
        for k in range(4)
    )
    s = FilmSolver(
        FilmGeometry(R, C, LEN), FilmGrid(40, 10), "jfo", Supply(feeds=feeds), tol=1e-13,
        max_sweeps=200000, time_scheme="bdf2", kernel=kernel,
    )  # fmt: skip
    w = 0.5 * (OM_J + OM_R)
    dts = [2 * math.pi / OM_J / 40 * f for f in (1.0, 1.3, 0.7, 1.0, 0.6, 1.4, 1.0, 1.1, 0.9)]
    t = 0.0
    th1 = s.fluid_fraction.copy()  # level n (reset state: θ = 1)
    th0 = th1.copy()  # level n − 1
    dt_prev = None
    for k, dt in enumerate(dts):
        t += dt
        e = (0.6 * C * math.cos(w * t), 0.42 * C * math.sin(w * t))
        de = (-0.6 * C * w * math.sin(w * t), 0.42 * C * w * math.cos(w * t))
        r = s.solve(e[0], e[1], de[0], de[1], OM_J, OM_R, MU, dt=dt, feed_rotation=OM_R * t)
        assert r.converged
        bdf = None if dt_prev is None else (th0, dt_prev)  # first step: implicit Euler
        net, end_out, store, scale = _cell_balance(s, e, de, OM_J + OM_R, th1, dt, bdf)
        free = s.feed_mask == 0
        assert np.abs(net[free]).max() < 1e-8 * scale
        assert store == pytest.approx(r.storage, rel=1e-9, abs=1e-12 * scale)
        feed_in = float(net[~free].sum())
        assert feed_in == pytest.approx(r.feed_inflow, rel=1e-8)
        assert abs(feed_in - end_out - r.storage) < 1e-8 * max(abs(feed_in), abs(end_out))
        if k == 0:  # the second level differs from the first by a real transient
            assert 0.0 < r.cavitated_fraction < 1.0
        s.accept()
        th0, th1, dt_prev = th1, s.fluid_fraction.copy(), dt
    assert np.abs(th1 - th0).max() > 1e-3  # θ does change from step to step


def _slider(nx: int, model: str, theta_in: float) -> float:
    B, h2, u = 0.01, 10e-6, 5.0
    x = (np.arange(nx) + 0.5) / nx * B
    h = (2 * h2 - h2 * x / B)[:, None]
    r = solve_gap_field(h, B, 1.0, u, MU, model, (0.0, 0.0, theta_in), "no_flux")
    assert r.iterations > 0
    return r.load / (6 * MU * u * B**2 / h2**2)


def test_starved_slider_jfo_differs_from_reynolds_as_derived() -> None:
    """Reference: infinitely wide inclined slider, h1 = 2 h2 (textbook: flux U h1h2/(h1+h2),
    W = 6μUB²/((k−1)²h2²)[ln k − 2(k−1)/(k+1)]). Starved inlet, oil layer 0.6 h1: JFO
    carries the layer as a cavitated film (θh const) until the full film can start at x_s,
    where the sub-slider x_s…B passes exactly the supplied U·0.6h1/2: h(x_s) = 1.5 h2,
    x_s = B/2, W = 6μU(B/2)²/(0.25h2²)[ln 1.5 − 0.4]. Swift–Stieber ignores the supply and
    keeps the flooded load, so JFO must be much lower (about 21 % of it)."""
    flooded = math.log(2.0) - 2.0 / 3.0
    starved = (0.25 / 0.25) * (math.log(1.5) - 0.4)
    w_rey = _slider(400, "reynolds", 0.6)
    w_jfo = _slider(400, "jfo", 0.6)
    w_jfo2 = _slider(800, "jfo", 0.6)
    assert w_rey == pytest.approx(flooded, rel=2e-3)
    assert w_jfo == pytest.approx(starved, rel=0.03)
    assert abs(w_jfo2 - starved) < abs(w_jfo - starved)  # converging on the derived answer
    assert w_jfo < 0.3 * w_rey
    assert _slider(400, "jfo", 1.0) == pytest.approx(flooded, rel=2e-3)
