"""The fast film kernel (``FilmSolver(kernel='fast')``, the default) against the reference
kernel (``kernel='reference'``, the original per-stage Numba kernels).

The fast path sweeps in a different (red-black) order, so the two agree to the solver
tolerance, not to rounding: both are run at a tight tol and compared to a bound well above it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from worker.engine.films.solver import (
    Feed,
    FilmGeometry,
    FilmGrid,
    FilmResult,
    FilmSolver,
    Supply,
)

R, C, LEN, MU = 4e-3, 15e-6, 5e-3, 6e-3
OJ = 100e3 * 2 * math.pi / 60
OR = 0.35 * OJ
FEEDS = tuple(
    Feed(angle=k * math.pi / 2, pressure=3e5, width=1e-3 / R, axial_length=1e-3) for k in range(4)
)


def _pair(model: str, nx: int = 32, nz: int = 8, **kw: Any) -> tuple[FilmSolver, FilmSolver]:
    mk = lambda k: FilmSolver(  # noqa: E731
        FilmGeometry(R, C, LEN), FilmGrid(nx, nz), model, Supply(feeds=FEEDS), kernel=k,
        tol=1e-10, **kw,
    )  # fmt: skip
    return mk("reference"), mk("fast")


def _close(ra: FilmResult, rb: FilmResult) -> None:
    f = math.hypot(*ra.force)
    assert math.hypot(ra.force_x - rb.force_x, ra.force_y - rb.force_y) < 1e-6 * f
    assert abs(ra.torque_inner - rb.torque_inner) < 1e-6 * abs(ra.torque_inner)
    assert abs(ra.torque_outer - rb.torque_outer) < 1e-6 * abs(ra.torque_outer)
    m = max(abs(ra.moment_x), abs(ra.moment_y), 1e-3 * f * LEN)  # M ≈ 0 without tilt
    assert abs(ra.moment_x - rb.moment_x) < 1e-5 * m
    assert abs(ra.moment_y - rb.moment_y) < 1e-5 * m
    assert np.max(np.abs(ra.pressure - rb.pressure)) < 1e-6 * ra.p_max
    assert np.max(np.abs(ra.fluid_fraction - rb.fluid_fraction)) < 1e-6
    assert np.array_equal(ra.gap, rb.gap) or np.allclose(ra.gap, rb.gap, rtol=1e-14, atol=0)
    assert abs(ra.p_max - rb.p_max) < 1e-6 * ra.p_max
    assert ra.h_min == pytest.approx(rb.h_min, rel=1e-14)
    q = max(abs(ra.side_flow), abs(ra.feed_inflow), 1e-12)
    for k in ("side_flow", "feed_inflow", "storage", "end_inflow"):
        assert abs(getattr(ra, k) - getattr(rb, k)) < 1e-5 * q, k
    assert abs(ra.power_loss - rb.power_loss) < 1e-6 * abs(ra.power_loss)
    # cells with p = 0 at the cavitation boundary may fall either way at tol 1e-10
    assert abs(ra.cavitated_fraction - rb.cavitated_fraction) <= 2.0 / ra.pressure.size
    assert ra.converged and rb.converged


@pytest.mark.parametrize("model", ["jfo", "reynolds", "half_sommerfeld"])
def test_fast_equals_reference_on_a_transient_orbit(model: str) -> None:
    """Rotating feeds, whirling journal, 40 transient steps with accept() (θ history)."""
    sa, sb = _pair(model)
    dt = 2 * math.pi / OJ / 50
    w = 0.5 * (OJ + OR)
    for k in range(40):
        t = k * dt
        eps = 0.45 + 0.15 * math.sin(w * t / 1.3)
        ex, ey = eps * C * math.cos(w * t), eps * C * math.sin(w * t)
        dex, dey = -w * ey, w * ex
        args = (ex, ey, dex, dey, OJ, OR, MU)
        ra = sa.solve(*args, dt=dt, feed_rotation=OR * t)
        rb = sb.solve(*args, dt=dt, feed_rotation=OR * t)
        _close(ra, rb)
        sa.accept()
        sb.accept()


@pytest.mark.parametrize("model", ["jfo", "reynolds", "full_film"])
def test_fast_equals_reference_tilt_extra_gap_reverse_steady(model: str) -> None:
    rng = np.random.default_rng(3)
    extra = 2e-7 * rng.standard_normal((32, 8))
    cases: list[tuple[tuple[float, float, float, float, float, float, float], dict[str, Any]]] = [
        ((5e-6, 3e-6, 0.01, -0.02, 1000.0, 300.0, MU), {}),
        ((5e-6, 3e-6, 0.01, -0.02, -1000.0, -300.0, MU), {}),  # U_m < 0: reversed sweep
        (
            (5e-6, 3e-6, 0.01, -0.02, 1000.0, 300.0, MU),
            dict(extra_gap=extra, tilt=(1e-4, -2e-4), tilt_rate=(0.1, 0.3)),
        ),
        ((4e-6, -6e-6, 0.02, 0.0, -800.0, 2000.0, MU), dict(dt=1e-4, extra_gap=extra)),
        # transient with the surfaces touching (ε = 1.01: negative cell gaps, so s1 < 0 in a
        # transient too and the θ_P coefficient is needed)
        ((1.01 * C, 0.0, 0.0, 0.3 * C * OJ, OJ, OR, MU), dict(dt=2 * math.pi / OJ / 50)),
    ]
    for args, kw in cases:
        sa, sb = _pair(model)
        _close(sa.solve(*args, **kw), sb.solve(*args, **kw))


@pytest.mark.parametrize("model", ["jfo", "reynolds", "full_film"])
def test_overlapping_surfaces_converge(model: str) -> None:
    """Overlap by 5 % of c in a transient (a Newton iterate past contact; face gaps at
    h_floor, pressures ~1e15 Pa, so tol·p_scale lies below the rounding noise of p): the
    reference kernel at its ω = 1.6 hits the sweep limit; the fast solver (|Δp| test floored
    at the rounding level, ω safeguard) converges at its default ω, to the reference
    kernel's solution at ω = 1.3 (which converges directly)."""
    mk = lambda k, om: FilmSolver(  # noqa: E731
        FilmGeometry(R, C, LEN), FilmGrid(64, 16), model, Supply(feeds=FEEDS), kernel=k,
        tol=1e-10, omega=om,
    )  # fmt: skip
    args = (1.05 * C, 0.0, 0.0, 0.3 * C * OJ, OJ, OR, MU)
    ra = mk("reference", 1.3).solve(*args, dt=2 * math.pi / OJ / 50)
    rb = mk("fast", None).solve(*args, dt=2 * math.pi / OJ / 50)
    _close(ra, rb)


def test_fast_odd_nz_and_power_identity() -> None:
    sa, sb = _pair("jfo", nx=24, nz=7)
    kw: dict[str, Any] = dict(tilt_rate=(0.2, -0.1), tilt=(1e-4, 0.0))
    r = sb.solve(6e-6, 2e-6, 0.03, -0.01, OJ, OR, MU, **kw)
    _close(sa.solve(6e-6, 2e-6, 0.03, -0.01, OJ, OR, MU, **kw), r)
    p = -(r.torque_inner * OJ + r.torque_outer * OR) - (
        r.force_x * 0.03 + r.force_y * -0.01 + r.moment_x * 0.2 + r.moment_y * -0.1
    )
    assert r.power_loss == pytest.approx(p, rel=1e-12)


def test_odd_n_theta_falls_back_to_reference() -> None:
    s = FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(33, 8), "jfo", Supply(feeds=FEEDS))
    ref = FilmSolver(
        FilmGeometry(R, C, LEN), FilmGrid(33, 8), "jfo", Supply(feeds=FEEDS), kernel="reference"
    )
    a = s.solve(5e-6, 0.0, 0.0, 0.01, OJ, OR, MU)
    b = ref.solve(5e-6, 0.0, 0.0, 0.01, OJ, OR, MU)
    assert a.force == b.force and a.iterations == b.iterations


def test_fast_state_round_trip() -> None:
    """get_state/set_state restore the fast solver exactly (rejected steps, Newton)."""
    s = FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(32, 8), "jfo", Supply(feeds=FEEDS))
    dt = 1e-5
    s.solve(5e-6, 0.0, 0.0, 0.01, OJ, OR, MU, dt=dt)
    s.accept()
    s.solve(5e-6, 1e-6, 0.01, 0.01, OJ, OR, MU, dt=dt)
    s.accept()
    st = s.get_state()
    a = s.solve(5e-6, 2e-6, 0.01, 0.01, OJ, OR, MU, dt=dt, copy_fields=True)
    s.solve(7e-6, -2e-6, 0.0, 0.0, OJ, OR, MU, dt=dt)
    s.set_state(st)
    b = s.solve(5e-6, 2e-6, 0.01, 0.01, OJ, OR, MU, dt=dt)
    assert a.force == b.force and a.iterations == b.iterations
    assert np.array_equal(a.pressure, b.pressure)


def test_kernel_argument_checked() -> None:
    with pytest.raises(ValueError, match="kernel"):
        FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(32, 8), kernel="gpu")


@pytest.mark.parametrize("model", ["jfo", "reynolds"])
def test_single_precision_sweeps_reach_the_float64_solution(model: str) -> None:
    """64×16 (large enough for the float32 stage): the fast kernel's float32 sweeps followed
    by float64 sweeps end at the reference kernel's solution (tol 1e-10) on a transient orbit
    with rotating feeds, and the float32 stage did run; with it switched off the sweeps are
    float64 only."""
    # a supply pressure that float32 does not represent: the feed cells must still hold it
    p_feed = 1e6 / 3
    feeds = tuple(Feed(angle=f.angle, pressure=p_feed, width=f.width,
                       axial_length=f.axial_length) for f in FEEDS)
    mk = lambda k, **kw: FilmSolver(  # noqa: E731
        FilmGeometry(R, C, LEN), FilmGrid(64, 16), model, Supply(feeds=feeds), kernel=k,
        tol=1e-10, **kw,
    )  # fmt: skip
    sa, sb, sc = mk("reference"), mk("fast"), mk("fast", single_precision_tol=0.0)
    dt = 2 * math.pi / OJ / 50
    w = 0.25 * (OJ + OR)  # whirl at half the half-sum speed: a loaded film (at the half-sum
    # speed itself the force vanishes, analytic.md)
    for k in range(12):
        t = k * dt
        eps = 0.5 + 0.2 * math.sin(w * t / 1.3)
        ex, ey = eps * C * math.cos(w * t), eps * C * math.sin(w * t)
        args = (ex, ey, -w * ey, w * ex, OJ, OR, MU)
        ra = sa.solve(*args, dt=dt, feed_rotation=OR * t)
        rb = sb.solve(*args, dt=dt, feed_rotation=OR * t)
        rc = sc.solve(*args, dt=dt, feed_rotation=OR * t)
        _close(ra, rb)
        assert 0 < rb.single_precision_sweeps < rb.iterations
        assert rc.single_precision_sweeps == 0
        assert np.all(rb.pressure[sb.feed_mask.astype(bool)] == p_feed)
        for s in (sa, sb, sc):
            s.accept()


def test_single_precision_stage_skipped_where_surfaces_overlap() -> None:
    """ε = 1.05 in a transient (cells at h_floor): no float32 sweeps (the per-sweep change is
    no error measure there), the float64 sweeps alone as before."""
    s = FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(64, 16), "jfo", Supply(feeds=FEEDS))
    r = s.solve(1.05 * C, 0.0, 0.0, 0.3 * C * OJ, OJ, OR, MU, dt=2 * math.pi / OJ / 50)
    assert r.converged and r.single_precision_sweeps == 0


def test_extra_gap_changes_reach_the_fast_kernel() -> None:
    """The fast kernel keeps the extra gap in its own (slot) layout: a solve with an extra
    gap array written in place since the last solve (``solve`` repacks whenever it is given
    one; a ``kernel_args`` caller says ``extra_gap_changed``) and a solve without one after
    solves with one each equal the reference kernel's solve of the same sequence."""
    from worker.engine.films.batch import load_state, state_row
    from worker.engine.films.fast import fast_step

    rng = np.random.default_rng(7)
    sa, sb = _pair("jfo")
    buf = 3e-7 * rng.standard_normal((32, 8))
    args = (5e-6, 3e-6, 0.01, -0.02, OJ, OR, MU)
    _close(sa.solve(*args, extra_gap=buf), sb.solve(*args, extra_gap=buf))
    buf *= -2.0  # in place
    _close(sa.solve(*args, extra_gap=buf), sb.solve(*args, extra_gap=buf))
    _close(sa.solve(*args), sb.solve(*args))
    kargs = sb.kernel_args(buf)
    buf[:] = 2e-7 * rng.standard_normal((32, 8))
    sb.extra_gap_changed()
    load_state(kargs[0], state_row(args[:4], args[4:6], MU, extra_gap_given=True))
    fast_step(*kargs)
    _close(sa.solve(*args, extra_gap=buf), sb.kernel_result(copy_fields=True))


def test_accepted_levels_reach_the_fast_kernel_after_set_state() -> None:
    """A fresh fast solver given another's state (``set_state``: fields and accepted levels)
    solves the next transient step exactly as the original does (the kernel regathers the
    levels' θ into its slot layout)."""
    sa = FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(32, 8), "jfo", Supply(feeds=FEEDS))
    sb = FilmSolver(FilmGeometry(R, C, LEN), FilmGrid(32, 8), "jfo", Supply(feeds=FEEDS))
    dt = 2 * math.pi / OJ / 50
    for k in range(6):  # a whirling journal: a cavitated zone with θ < 1 in the levels
        ex, ey = 8e-6 * math.cos(0.4 * k), 8e-6 * math.sin(0.4 * k)
        sa.solve(ex, ey, -0.4 / dt * ey, 0.4 / dt * ex, OJ, OR, MU, dt=dt)
        sa.accept()
    assert sa.fluid_fraction_prev.min() < 0.9
    sb.set_state(sa.get_state())
    step = (8e-6, -1e-6, 0.02, 0.03, OJ, OR, MU)
    a = sa.solve(*step, dt=dt, copy_fields=True)
    b = sb.solve(*step, dt=dt, copy_fields=True)
    assert a.force == b.force and a.iterations == b.iterations
    assert np.array_equal(a.fluid_fraction, b.fluid_fraction)


def test_fast_equals_reference_with_asperity_contact() -> None:
    """Greenwood–Tripp contact engaged (ε 0.97, h_min ≈ 0.45 µm ≈ σ): the fast kernel's
    contact pressure, forces and boundary friction equal the reference kernel's (both from
    the same cell gaps: to rounding)."""
    from worker.engine.contact import GreenwoodTripp

    sg = 0.5e-6
    gt = GreenwoodTripp(sigma=sg, beta=100 * sg, eta=0.04 / (sg * 100 * sg))
    sa, sb = _pair("jfo", contact=gt)
    args = (0.97 * C * math.cos(0.3), 0.97 * C * math.sin(0.3), 0.0, 0.0, OJ, OR, MU)
    ra, rb = sa.solve(*args), sb.solve(*args)
    assert rb.p_contact_max > 0.0
    _close(ra, rb)
    f = math.hypot(ra.contact_force_x, ra.contact_force_y)
    assert math.hypot(ra.contact_force_x - rb.contact_force_x,
                      ra.contact_force_y - rb.contact_force_y) < 1e-9 * f
    assert rb.p_contact_max == pytest.approx(ra.p_contact_max, rel=1e-12)


@pytest.mark.parametrize("model", ["jfo", "reynolds", "half_sommerfeld", "full_film"])
@pytest.mark.parametrize("nz", [7, 1])
def test_fast_equals_reference_odd_nz(model: str, nz: int) -> None:
    """Odd n_z leaves one unused slot per column in the packed layout: it must not enter the
    forces, torques, flows, storage or the cavitated fraction (every model counts its p ≤ 0
    cells differently)."""
    sa, sb = _pair(model, nx=16, nz=nz)
    dt = 2 * math.pi / OJ / 50
    for k in range(4):
        args = (6e-6 * math.cos(0.3 * k), 6e-6 * math.sin(0.3 * k), 0.02, -0.01, OJ, OR, MU)
        _close(sa.solve(*args, dt=dt), sb.solve(*args, dt=dt))
        sa.accept()
        sb.accept()


def test_perturbed_solves_keep_the_extra_gap_state() -> None:
    """``batch._perturbed`` restores the solver's parameters afterwards: what the kernel's
    inputs planes hold of the extra gap must follow the planes, not the saved parameters
    (perturbed solves without the extra gap, then a solve with it)."""
    from worker.engine.films.batch import _perturbed, load_state, state_row
    from worker.engine.films.fast import fast_step
    from worker.engine.films.loads import NOUT

    rng = np.random.default_rng(11)
    sa, sb = _pair("jfo")
    buf = 4e-7 * rng.standard_normal((32, 8))
    args = (5e-6, 3e-6, 0.01, -0.02, OJ, OR, MU)
    kargs = sb.kernel_args(buf)
    with_gap = state_row(args[:4], args[4:6], MU, extra_gap_given=True)
    load_state(kargs[0], with_gap)
    fast_step(*kargs)  # the planes now hold buf
    _perturbed(kargs, state_row(args[:4], args[4:6], MU), np.full(4, 1e-9), np.zeros((5, NOUT)),
               np.zeros((5, 32 * 8)), False, 0.0)  # without: the planes are cleared
    load_state(kargs[0], with_gap)
    fast_step(*kargs)
    _close(sa.solve(*args, extra_gap=buf), sb.kernel_result(copy_fields=True))
