"""Fixed-step implicit integrator (BDF2, L-stable) with modified Newton, in Numba.

    y_{n+1} − (4 y_n − y_{n−1})/3 = (2/3) dt f(t_{n+1}, y_{n+1})      (BDF2)
    y_1 − y_0 = dt f(t_1, y_1)                                         (first step: backward Euler)

Newton on R(y) = y − ψ − γ dt f(y) with the iteration matrix I − γ dt J, J a forward-difference
Jacobian of f refreshed only when Newton converges slowly (> ``SLOW_ITERS`` iterations, or a
contraction worse than ``SLOW_RATE``: then at the current iterate). A step whose Newton fails is
retried as ``N_SUB`` (then N_SUB², N_SUB³) backward-Euler sub-steps before the run gives up.
Convergence: weighted max-norm of the update max_i |Δy_i| / (atol_i + rtol |y_i|) ≤ 1.

Models plug in through Numba first-class functions (so that ``cache=True`` holds across
processes):

    rhs(t, y, dy, p) -> int      writes dy = f(t, y); returns 0 or a model failure code > 0
    obs(t, y, p, row) -> int     writes one row of recorded observables

The whole time loop runs inside Numba. Status codes of :func:`bdf2_run`: 0 ok, 1 Newton did not
converge, 2 the model flagged a failure at a converged state (code in ``info[1]``), 3 non-finite
state. ``info`` = [step index of failure (or n_steps), model code, t_fail (or t_end), n_rhs, n_jac,
n_newton_iter, n_substepped_steps, then (status 1) the rejected Newton iterate y].
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

from worker.engine.dense_lu import lu_factor, lu_solve

RHS_SIG = types.int64(types.float64, types.float64[::1], types.float64[::1], types.float64[::1])
OBS_SIG = types.int64(types.float64, types.float64[::1], types.float64[::1], types.float64[::1])
RHS_TYPE = types.FunctionType(RHS_SIG)
OBS_TYPE = types.FunctionType(OBS_SIG)

MAX_ITERS = 20
SLOW_ITERS = 4
SLOW_RATE = 0.3
MAX_REFRESH = 4
N_SUB = 4

STATUS_OK = 0
STATUS_NEWTON = 1
STATUS_MODEL = 2
STATUS_NONFINITE = 3


@njit(cache=True)
def fd_jacobian(rhs, t, y, f0, p, typ, jac, work, fwork) -> int:
    """Forward-difference Jacobian J_ij = ∂f_i/∂y_j, step 1e-7 max(|y_j|, typ_j)."""
    n = y.size
    for j in range(n):
        work[j] = y[j]
    for j in range(n):
        d = 1e-7 * max(abs(y[j]), typ[j])
        work[j] = y[j] + d
        code = rhs(t, work, fwork, p)
        work[j] = y[j]
        if code != 0:
            return code
        inv = 1.0 / d
        for i in range(n):
            jac[i, j] = (fwork[i] - f0[i]) * inv
    return 0


@njit(cache=True)
def newton_solve(rhs, t, y, psi, gh, p, atol, typ, rtol, ws, ctl):
    """Solve y − ψ − gh f(t, y) = 0 in place (y holds the predictor on entry).

    ``ws`` = (f, r, jac, lu, piv, work, fwork) work arrays; ``ctl`` = [have_jac, lu_gh,
    n_rhs, n_jac, n_it] persists across steps (modified Newton: J is kept while Newton contracts
    fast and refreshed at the current iterate when it does not). Returns (converged, code).
    """
    f, r, jac, lu, piv, work, fwork = ws
    n = y.size
    prev_norm = 1e300
    n_fresh = 0
    for it in range(MAX_ITERS):
        code = rhs(t, y, f, p)
        ctl[2] += 1
        if code != 0:
            return False, code
        if ctl[0] == 0.0:
            if n_fresh >= MAX_REFRESH:
                return False, 0
            code = fd_jacobian(rhs, t, y, f, p, typ, jac, work, fwork)
            ctl[2] += n
            ctl[3] += 1
            if code != 0:
                return False, code
            ctl[0] = 1.0
            ctl[1] = -1.0
            n_fresh += 1
        if ctl[1] != gh:
            for i in range(n):
                for j in range(n):
                    lu[i, j] = -gh * jac[i, j]
                lu[i, i] += 1.0
            if lu_factor(lu, piv) != 0:
                return False, 0
            ctl[1] = gh
        for i in range(n):
            r[i] = -(y[i] - psi[i] - gh * f[i])
        lu_solve(lu, piv, r)
        norm = 0.0
        for i in range(n):
            y[i] += r[i]
            w = abs(r[i]) / (atol[i] + rtol * abs(y[i]))
            if not w < 1e300:  # catches NaN
                norm = 1e300
            elif w > norm:
                norm = w
        ctl[4] += 1
        if norm <= 1.0:
            if it + 1 > SLOW_ITERS:
                ctl[0] = 0.0  # refresh at the next step
            return True, 0
        if norm >= 1e300:
            return False, 0
        if it >= 1 and norm > SLOW_RATE * prev_norm:
            ctl[0] = 0.0  # slow or diverging: new Jacobian at the current iterate
        prev_norm = norm
    return False, 0


_RUN_SIG = types.Tuple((types.int64, types.float64[::1], types.float64[:, ::1],
                        types.float64[::1]))(
    RHS_TYPE, OBS_TYPE, types.float64[::1], types.float64, types.float64, types.int64,
    types.int64, types.float64[::1], types.float64[::1], types.float64[::1], types.float64,
    types.int64,
)


@njit(_RUN_SIG, cache=True)
def bdf2_run(rhs, obs, y0, t0, dt, n_settle, n_record, p, atol, typ, rtol, n_obs):
    """Integrate ``n_settle + n_record`` BDF2 steps of size ``dt`` from ``(t0, y0)``.

    Records ``obs`` after each of the last ``n_record`` steps. A step whose Newton iteration
    fails is retried as 4, 16, then 64 backward-Euler sub-steps before giving up.
    Returns ``(status, y_end, records[n_record, n_obs], info)``; see the module docstring.
    """
    n = y0.size
    y_nm1 = y0.copy()
    y_n = y0.copy()
    y = y0.copy()
    psi = np.empty(n)
    ws = (np.empty(n), np.empty(n), np.zeros((n, n)), np.zeros((n, n)),
          np.zeros(n, dtype=np.int64), np.empty(n), np.empty(n))
    ctl = np.zeros(5)
    ctl[1] = -1.0
    f = ws[0]
    rec = np.zeros((max(n_record, 1), n_obs))
    info = np.zeros(7 + n)
    n_total = n_settle + n_record
    n_substepped = 0
    for k in range(n_total):
        t_new = t0 + (k + 1) * dt
        if k == 0:
            gh = dt
            for i in range(n):
                psi[i] = y_n[i]
                y[i] = y_n[i]
        else:
            gh = 2.0 / 3.0 * dt
            for i in range(n):
                psi[i] = (4.0 * y_n[i] - y_nm1[i]) / 3.0
                y[i] = 2.0 * y_n[i] - y_nm1[i]  # linear predictor
        ok, code = newton_solve(rhs, t_new, y, psi, gh, p, atol, typ, rtol, ws, ctl)
        if not ok:
            # fallback: backward-Euler sub-steps from y_n (N_SUB, N_SUB², N_SUB³ of them)
            n_substepped += 1
            n_sub = 1
            for _level in range(3):
                n_sub *= N_SUB
                h = dt / n_sub
                for i in range(n):
                    y[i] = y_n[i]
                ctl[0] = 0.0
                for sub in range(n_sub):
                    for i in range(n):
                        psi[i] = y[i]
                    ok, code = newton_solve(rhs, t_new - dt + (sub + 1) * h, y, psi, h, p,
                                            atol, typ, rtol, ws, ctl)
                    if not ok:
                        break
                if ok:
                    break
            ctl[0] = 0.0
        if not ok:
            info[0] = k
            info[1] = code
            info[2] = t_new
            info[3:6] = ctl[2:5]
            info[6] = n_substepped
            info[7:] = y  # the last (rejected) Newton iterate, for diagnostics
            return STATUS_NEWTON, y_n.copy(), rec, info
        for i in range(n):
            if not abs(y[i]) < 1e300:
                info[0] = k
                info[2] = t_new
                return STATUS_NONFINITE, y_n.copy(), rec, info
        code = rhs(t_new, y, f, p)
        ctl[2] += 1
        if code != 0:
            info[0] = k
            info[1] = code
            info[2] = t_new
            info[3:6] = ctl[2:5]
            info[6] = n_substepped
            return STATUS_MODEL, y.copy(), rec, info
        for i in range(n):
            y_nm1[i] = y_n[i]
            y_n[i] = y[i]
        if k >= n_settle:
            obs(t_new, y_n, p, rec[k - n_settle])
    info[0] = n_total
    info[2] = t0 + n_total * dt
    info[3:6] = ctl[2:5]
    info[6] = n_substepped
    return STATUS_OK, y_n.copy(), rec, info
