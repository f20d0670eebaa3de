"""BDF2 integrator (worker/engine/integrate.py) vs exact solutions of linear test problems."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from worker.engine.integrate import OBS_SIG, RHS_SIG, STATUS_NEWTON, STATUS_OK, bdf2_run


@njit(RHS_SIG)
def _oscillator(t, y, dy, p):
    dy[0] = y[1]
    dy[1] = -p[0] * p[0] * y[0] - p[1] * y[1]
    return 0


@njit(RHS_SIG)
def _prothero_robinson(t, y, dy, p):
    dy[0] = p[0] * (y[0] - math.cos(t)) - math.sin(t)
    return 0


@njit(RHS_SIG)
def _blow_up(t, y, dy, p):
    dy[0] = y[0] * y[0]
    return 1 if y[0] > 1e3 else 0


@njit(OBS_SIG)
def _obs(t, y, p, row):
    row[0] = t
    row[1] = y[0]
    return 0


def _run(rhs, y0, dt, n, p, n_settle=0):
    y0 = np.asarray(y0, dtype=float)
    return bdf2_run(rhs, _obs, y0, 0.0, dt, n_settle, n, np.asarray(p, dtype=float),
                    1e-12 * np.ones(y0.size), np.ones(y0.size), 1e-12, 2)


def test_second_order_convergence_on_oscillator():
    """Reference: x(t) = cos t of x'' = −x; BDF2 global error ∝ dt² (ratio 4 on halving)."""
    errs = []
    for n in (200, 400, 800):
        status, y, rec, _ = _run(_oscillator, [1.0, 0.0], 2.0 / n, n, [1.0, 0.0])
        assert status == STATUS_OK
        errs.append(abs(y[0] - math.cos(2.0)))
    assert 3.6 < errs[0] / errs[1] < 4.4
    assert 3.6 < errs[1] / errs[2] < 4.4


def test_stiff_prothero_robinson_is_stable_and_accurate():
    """Reference: exact y = cos t of y' = λ(y − cos t) − sin t; λ dt = −1e4 (L-stability)."""
    status, y, rec, info = _run(_prothero_robinson, [1.0], 0.01, 300, [-1.0e6])
    assert status == STATUS_OK
    assert np.max(np.abs(rec[:, 1] - np.cos(rec[:, 0]))) < 1e-6
    assert info[4] >= 1  # a Jacobian was formed


def test_settle_steps_are_not_recorded():
    """Recording starts after n_settle steps: the first recorded time is (n_settle + 1) dt."""
    status, _, rec, _ = _run(_oscillator, [1.0, 0.0], 0.01, 5, [1.0, 0.0], n_settle=7)
    assert status == STATUS_OK
    assert rec[0, 0] == (7 + 1) * 0.01
    assert rec.shape == (5, 2)


def test_model_failure_code_is_returned():
    """Blow-up of y' = y² (y(0) = 1, singular at t = 1) surfaces as a failure, not a hang."""
    status, _, _, info = _run(_blow_up, [1.0], 0.01, 200, [0.0])
    assert status != STATUS_OK
    assert info[2] < 1.0 + 0.02
    assert status == STATUS_NEWTON or info[1] == 1
