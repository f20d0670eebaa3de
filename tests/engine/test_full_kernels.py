"""The compiled right-hand side (``full.kernels.full_rhs``, used by the transient) against the
NumPy statement of the same equations: ``FullModel.structural_accel`` on the loads of the four
films solved one by one with ``FilmSolver.solve`` (Q = Σ Eᵀ F + Aᵀ M + deformationᵀ (p ΔA)).

Both solve the same films from the same warm start, so they agree to rounding; a wrong map,
sign, index or a missing term (gravity, unbalance, ramp, foundation, housing load, tilt
moments, ring torques) shows up far above it. The coarse built-in housing, journal tilt on and a
moving mount exercise every term.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.engine.test_full_linear import design
from worker.engine.films import loads as ld
from worker.engine.full.films import FilmSet
from worker.engine.full.model import FullModel
from worker.engine.full.transient import Integrator


def _numpy_rhs(m: FullModel, films: FilmSet, y: np.ndarray, om: float, phi: float,
               ring_angle: np.ndarray, dt: float, scale: float, alpha: float,
               base: np.ndarray) -> np.ndarray:
    n_d = m.n_d
    u, v, omr = y[:n_d], y[n_d:2 * n_d], y[2 * n_d:]
    Q = np.zeros(n_d)
    torque = np.zeros(2)
    for k in range(2):
        ei, dei = m.E_inner[k] @ u, m.E_inner[k] @ v
        a, da = m.A_inner[k] @ u, m.A_inner[k] @ v
        ri = films.solvers[2 * k].solve(ei[0], ei[1], dei[0], dei[1], om, omr[k], films.mu[2 * k],
                                        (a[0], a[1]), (da[0], da[1]), dt=dt,
                                        feed_rotation=float(ring_angle[k]))
        Q += m.E_inner[k].T @ np.array([ri.force_x, ri.force_y])
        Q += m.A_inner[k].T @ np.array([ri.moment_x, ri.moment_y])
        eo, deo = m.E_outer[k] @ u, m.E_outer[k] @ v
        assert m.housing is not None
        gap = (m.housing.deformation[k] @ u[m.n_r:m.n_r + m.n_h]).reshape(
            films.solvers[2 * k + 1].grid.n_theta, -1)
        ro = films.solvers[2 * k + 1].solve(eo[0], eo[1], deo[0], deo[1], omr[k], 0.0,
                                            films.mu[2 * k + 1], extra_gap=gap, dt=dt)
        Q += m.E_outer[k].T @ np.array([ro.force_x, ro.force_y])
        Q[m.n_r:m.n_r + m.n_h] += m.housing.deformation[k].T @ (
            ro.pressure.ravel() * films.cell_area[k])
        torque[k] = ri.out[ld.TOUT] + ro.out[ld.TIN]
    acc = m.structural_accel(u, v, om, phi, Q, base, scale)
    c, s = math.cos(phi), math.sin(phi)
    acc[:m.rotor.n] += alpha * (s * m.unb_cos - c * m.unb_sin)[:m.rotor.n]
    return np.concatenate([v, acc, torque / np.array([b.ring_J_kgm2 for b in m.inputs.bearings])])


@pytest.mark.slow
@pytest.mark.parametrize("threaded", [True, False])
def test_compiled_rhs_equals_numpy_statement(threaded: bool) -> None:
    """Threaded, the outer films' housing loads are summed on the film threads
    (``solve_four_loaded``), serially after the films (``_project``): both against NumPy."""
    from worker.engine.films.batch import ThreadChoice

    des = design(0.5, housing="builtin", journal_tilt=True)
    m = FullModel.build(des)
    rpm = 90000.0
    om = rpm * math.pi / 30.0
    dt = 1e-5
    rng = np.random.default_rng(7)
    n_d = m.n_d
    y = np.zeros(m.n_state)
    # journals and rings off centre, moving; a small housing deflection; rings at ~0.3 Ω
    typ = m.scales(rpm)
    y[:n_d] = 0.3 * typ[:n_d] * rng.standard_normal(n_d)
    y[n_d:2 * n_d] = 0.05 * typ[n_d:2 * n_d] * rng.standard_normal(n_d)
    y[2 * n_d:] = (0.28 * om, 0.31 * om)
    ring_angle = np.array([0.7, 2.1])
    phi, alpha = 1.3, 2.0e4
    fade, t = 1e-3, 5e-4  # half-way through the unbalance fade-in: scale ½(1 − cos π/2) = ½
    base_acc = np.array([3.0, -1.5])

    class Mount:  # a moving mount with a fixed acceleration (the rhs reads only this)
        def acceleration(self, t: float) -> np.ndarray:
            return base_acc

    compiled, reference = FilmSet(m), FilmSet(m)
    compiled.threads = ThreadChoice(threaded)  # (its first round runs as ``threaded``)
    itg = Integrator(m, compiled, rpm, dt, 1e-3, accel_rad_s2=alpha, unbalance_fade_s=fade)
    itg.base = Mount()  # type: ignore[assignment]
    dy, out, Q = itg.rhs(t, y, phi, ring_angle, dt)
    ref = _numpy_rhs(m, reference, y, om + alpha * t, phi, ring_angle, dt, 0.5, alpha,
                     base_acc)
    typ_all = np.concatenate([typ[:n_d] * om, typ[n_d:2 * n_d] * om, [om * om, om * om]])
    err = np.abs(dy - ref) / (np.abs(ref) + typ_all)  # rounding of the largest terms
    assert float(err.max()) < 1e-10, int(err.argmax())
    # every term is present: the film load moves the accelerations by far more than rounding
    assert float(np.abs(Q).max()) > 0.0
    assert np.all(np.abs(out[:, 0]) > 0.0)


def test_reduced_newton_update_solves_the_full_newton_system() -> None:
    """``newton_update`` through the reduced system (δu = r_u + γh δv eliminated) against a
    dense solve of the full (I − γh J) δ = r (numpy.linalg.solve), for a random J with the
    model's structure (displacement rows [0, I, 0]); also its norm, the index of the norm and
    the eccentricity change. A J without that structure is refused."""
    from worker.engine.dense_lu import lu_factor
    from worker.engine.full.kernels import newton_update, reduced_newton_matrix

    rng = np.random.default_rng(7)
    n_d, g = 9, 2e-5
    n = 2 * n_d + 2
    J = rng.standard_normal((n, n)) * 1e4
    J[:n_d] = 0.0
    J[:n_d, n_d:2 * n_d] = np.eye(n_d)
    y, psi, dy = rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n)
    r = y - psi - g * dy
    expected = np.linalg.solve(np.eye(n) - g * J, r)
    S, C = reduced_newton_matrix(J, n_d, g)
    assert S.shape == (n_d + 2, n_d + 2)
    piv = np.zeros(S.shape[0], dtype=np.int64)
    assert lu_factor(S, piv) == 0
    scale = np.linspace(0.5, 1.5, n)
    E_all = rng.standard_normal((8, n_d))
    c_all = np.full(8, 2.0)
    delta = np.empty(n)
    nrm, de, worst = newton_update(y, psi, g, dy, S, piv, C, scale, E_all, c_all, delta)
    assert np.allclose(delta, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
    w = np.abs(expected) / scale
    assert nrm == pytest.approx(w.max(), rel=1e-10)
    assert worst == int(w.argmax())
    assert de == pytest.approx(np.abs(E_all @ expected[:n_d]).max() / 2.0, rel=1e-10)
    J[0, 0] = 1.0  # not u' = v
    with pytest.raises(ValueError, match="displacement rows"):
        reduced_newton_matrix(J, n_d, g)


def test_newton_update_reports_a_non_finite_state() -> None:
    """The kernels may reassociate sums (``kernels.SUMS``) but must not assume finite values:
    a NaN in f(y) gives a NaN norm (the Newton loop's STATUS_NONFINITE: "the simulation blew
    up"; with LLVM's nnan flag the NaN test in ``newton_update`` would fold away), an infinity
    an infinite one."""
    from worker.engine.dense_lu import lu_factor
    from worker.engine.full.kernels import newton_update, reduced_newton_matrix

    n_d = 3
    n = 2 * n_d + 2
    J = np.zeros((n, n))
    J[:n_d, n_d:2 * n_d] = np.eye(n_d)
    S, C = reduced_newton_matrix(J, n_d, 1e-5)
    piv = np.zeros(S.shape[0], dtype=np.int64)
    assert lu_factor(S, piv) == 0
    for bad in (math.nan, math.inf):
        dy = np.ones(n)
        dy[n_d + 1] = bad
        delta = np.empty(n)
        nrm, _, _ = newton_update(np.zeros(n), np.zeros(n), 1e-5, dy, S, piv, C, np.ones(n),
                                  np.ones((8, n_d)), np.ones(8), delta)
        assert not math.isfinite(nrm), bad


def test_bore_deformation_is_the_low_rank_product() -> None:
    """``kernels.bore_deformation`` (compiled, in place) against the NumPy statement
    δ = U (W q) reshaped to the film grid, on a random low-rank map."""
    from worker.engine.full.kernels import bore_deformation

    rng = np.random.default_rng(3)
    nt, nz, r, n_h = 8, 5, 4, 11
    U, W = rng.standard_normal((nt * nz, r)), rng.standard_normal((r, n_h))
    q = rng.standard_normal(n_h)
    out = np.full((nt, nz), np.nan)
    bore_deformation(np.ascontiguousarray(U.T), W, q, out)
    assert np.allclose(out, (U @ (W @ q)).reshape(nt, nz), rtol=1e-12, atol=1e-14)


def test_step_start_and_checks_equal_their_numpy_statements() -> None:
    """``bdf2_start`` (ψ, predictor, γ), ``scaled_max_difference`` and ``film_closure`` against
    the NumPy statements the step loop used before they were compiled: bitwise for the first
    two (the same IEEE operations in the same order), to rounding for the dot products."""
    from worker.engine.full.kernels import (
        HMIN,
        bdf2_start,
        film_closure,
        scaled_max_difference,
    )

    rng = np.random.default_rng(5)
    hist = [rng.standard_normal(12) for _ in range(3)]
    for n in (1, 2, 3):
        psi, y0 = np.empty(12), np.empty(12)
        gamma = bdf2_start(hist[0], hist[min(1, n - 1)], hist[min(2, n - 1)], n, psi, y0)
        h = hist[:n]
        ref_psi = (4.0 * h[0] - h[1]) / 3.0 if n >= 2 else h[0]
        ref_y0 = (3.0 * h[0] - 3.0 * h[1] + h[2] if n == 3 else
                  2.0 * h[0] - h[1] if n == 2 else h[0])
        assert gamma == (2.0 / 3.0 if n >= 2 else 1.0)
        assert np.array_equal(psi, ref_psi) and np.array_equal(y0, ref_y0), n
    typ = rng.uniform(0.5, 2.0, 12)
    assert scaled_max_difference(hist[0], hist[1], typ) == float(
        np.max(np.abs(hist[0] - hist[1]) / typ))
    E_all, y = rng.standard_normal((8, 12)), rng.standard_normal(12)
    out = rng.uniform(0.1, 1.0, (4, 11))
    c = rng.uniform(0.5, 2.0, 4)
    emax, f, h_rel = film_closure(E_all, y, out, c)
    e = E_all @ y
    assert emax == pytest.approx(float(np.max(np.hypot(e[0::2], e[1::2]) / c)), rel=1e-12)
    assert f == int(np.argmin(out[:, HMIN] / c))
    assert h_rel == float(np.min(out[:, HMIN] / c))
    # a NaN passes through as in NumPy
    a = hist[0].copy()
    a[4] = math.nan
    assert math.isnan(scaled_max_difference(a, hist[1], typ))
    out[2, HMIN] = math.nan
    emax, f, h_rel = film_closure(E_all, np.where(np.arange(12) == 3, math.nan, y), out, c)
    assert math.isnan(emax) and math.isnan(h_rel) and f == 2
