"""The Newton matrix's Jacobian (``Integrator.jacobian``, compiled in ``full/newton_matrix.py``)
against central differences of the compiled right-hand side (``Integrator.rhs``) in the ring
displacements, and against the NumPy statement of the same assembly.

A ring displacement moves both films of its bearing, so its column of ∂f/∂u carries the film
stiffness on the rotor, the ring and the housing: the rigid bore-centre load (−centreᵀ F) and
the elastic one (deformationᵀ p ΔA, the outer film's pressure on the deformable bore). The
Jacobian builds these from the films' forward differences (1e-3 c); the reference here perturbs
the whole right-hand side by ±1e-4 c from the same film state, with the bore deformation held
(as in a Newton iteration). Measured: rotor and ring rows within 0.3–1.6 %, housing rows
within 0.7–5 % (forward differences at the perturbed solves' film tol 1e-5); found this way
(eighth session): the elastic housing rows were overwritten, and the housing rows were then
72–77 % off (the elastic load is ~¾ of ∂Q_h/∂x_ring). On since the ninth session (the Newton
failures blamed on them came from modified Newton near contact, ``Integrator._full_newton``).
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


def _state(m: FullModel, rpm: float) -> np.ndarray:
    """Journals and rings off centre and moving, a small housing deflection, rings at ~0.3 Ω."""
    om = rpm * math.pi / 30.0
    n_d = m.n_d
    rng = np.random.default_rng(3)
    typ = m.scales(rpm)
    y = np.zeros(m.n_state)
    y[:n_d] = 0.3 * typ[:n_d] * rng.standard_normal(n_d)
    y[n_d:2 * n_d] = 0.05 * typ[n_d:2 * n_d] * rng.standard_normal(n_d)
    y[2 * n_d:] = (0.28 * om, 0.31 * om)
    return y


def _film_differences(films: FilmSet, f: int, steps: np.ndarray) -> np.ndarray:
    """Film f's ∂(F_x, F_y, T_ring[, M_x, M_y])/∂(e_x, e_y, ė_x, ė_y) from ``FilmSet.perturb``'s
    solves; outer films with a housing add the rows ∂(deformationᵀ p ΔA)/∂(e, ė)."""
    o = films.jac_outputs[f]
    outer = f % 2 == 1
    rows = [ld.FX, ld.FY, ld.TIN] if outer else [ld.FX, ld.FY, ld.TOUT, ld.MX, ld.MY]
    J = ((o[1:, rows] - o[0, rows]) / steps[:, None]).T
    if outer and films.model.housing is not None:
        dp = (films.jac_fields[f][1:] - films.jac_fields[f][0]) / steps[:, None]
        k = f // 2
        J = np.vstack([J, films.coords[k].T @ (films.projections[k].T @ dp.T)])
    return J


def _numpy_jacobian(itg: Integrator, jf: list[np.ndarray], om: float) -> np.ndarray:
    """J from the per-film differences (``_film_differences``), as matrix products."""
    m, n_d = itg.m, itg.n_d
    n = 2 * n_d + 2
    J = np.zeros((n, n))
    J[:n_d, n_d:2 * n_d] = np.eye(n_d)
    Kt = m.K.copy()
    Ct = m.D + om * m.G
    slope = itg.films.petroff_torque_slope()
    h = slice(m.n_r, m.n_r + m.n_h)
    for k in range(2):
        for f, E in ((2 * k, m.E_inner[k]), (2 * k + 1, m.E_outer[k])):
            Jf = jf[f]
            Kt -= E.T @ Jf[:2, :2] @ E
            Ct -= E.T @ Jf[:2, 2:] @ E
            J[2 * n_d + k, :n_d] += Jf[2, :2] @ E / itg.J_R[k]
            J[2 * n_d + k, n_d:2 * n_d] += Jf[2, 2:] @ E / itg.J_R[k]
            if f % 2 == 0:
                Kt -= m.A_inner[k].T @ Jf[3:5, :2] @ E
                Ct -= m.A_inner[k].T @ Jf[3:5, 2:] @ E
            elif Jf.shape[0] > 3:
                Kt[h] -= Jf[3:, :2] @ E
                Ct[h] -= Jf[3:, 2:] @ E
        J[2 * n_d + k, 2 * n_d + k] = slope[k] / itg.J_R[k]
    J[n_d:2 * n_d, :n_d] = -Kt / m.mass[:, None]
    J[n_d:2 * n_d, n_d:2 * n_d] = -Ct / m.mass[:, None]
    return J


@pytest.mark.slow
def test_compiled_jacobian_equals_numpy_statement() -> None:
    """Same differences, two assemblies: equal to rounding in every row block (journal tilt on,
    so the inner films' moment terms take part)."""
    m = FullModel.build(design(0.5, housing="builtin", journal_tilt=True))
    rpm, dt = 90000.0, 1e-5
    om = rpm * math.pi / 30.0
    y = _state(m, rpm)
    ring_angle = np.array([0.7, 2.1])
    films = FilmSet(m)
    itg = Integrator(m, films, rpm, dt, 1e-3)
    itg._freeze_bore(y)
    start = films.save_states()
    J = itg.jacobian(0.0, y, ring_angle, dt)
    films.restore_states(start)
    n_d = m.n_d
    steps = films.perturb(y[:n_d], y[n_d:2 * n_d], om, y[2 * n_d:], ring_angle, dt)
    jf = [_film_differences(films, f, steps[f]) for f in range(4)]
    ref = _numpy_jacobian(itg, jf, om)
    for r in (slice(0, n_d), slice(n_d, n_d + m.n_r), slice(n_d + m.n_r, n_d + m.n_r + m.n_h),
              slice(n_d + m.n_r + m.n_h, 2 * n_d), slice(2 * n_d, 2 * n_d + 2)):
        scale = float(np.abs(ref[r]).max())
        assert scale > 0.0
        assert float(np.abs(J[r] - ref[r]).max()) <= 1e-12 * scale, r


@pytest.mark.slow
def test_jacobian_ring_columns_match_central_differences() -> None:
    """Rotor, ring and housing rows (the housing's with the elastic bore load; without it they
    were 72–77 % off)."""
    m = FullModel.build(design(0.5, housing="builtin"))
    assert m.housing is not None
    rpm, dt = 90000.0, 1e-5
    n_d, n_r, n_h = m.n_d, m.n_r, m.n_h
    y = _state(m, rpm)
    ring_angle = np.array([0.7, 2.1])
    films = FilmSet(m)
    itg = Integrator(m, films, rpm, dt, 1e-3)
    itg._freeze_bore(y)
    itg.rhs(0.0, y, 0.0, ring_angle, dt)  # warm films at y (the reference's start too)
    start = films.save_states()
    J = itg.jacobian(0.0, y, ring_angle, dt)
    rows = {"housing": slice(n_d + n_r, n_d + n_r + n_h), "rotor": slice(n_d, n_d + n_r),
            "rings": slice(n_d + n_r + n_h, 2 * n_d)}
    for k in range(2):
        c_o = films.solvers[2 * k + 1].geometry.clearance
        for axis in range(2):
            col = n_r + n_h + 2 * k + axis
            d = 1e-4 * c_o
            diff = []
            for sign in (1.0, -1.0):
                films.restore_states(start)
                yp = y.copy()
                yp[col] += sign * d
                diff.append(itg.rhs(0.0, yp, 0.0, ring_angle, dt)[0])
            fd = (diff[0] - diff[1]) / (2.0 * d)
            for name, r in rows.items():
                ref = fd[r]
                err = float(np.linalg.norm(J[r, col] - ref) / np.linalg.norm(ref))
                assert err < 0.1, (k, axis, name, err)
