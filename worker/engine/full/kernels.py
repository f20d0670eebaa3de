"""Compiled right-hand side of the full model: the work of one Newton iteration in one call.

``film_loads``: the four films' state rows from the coupling maps (``film_states``: e = E u,
ė = E u̇, the journal's slopes a = A u as inner-film tilt, surface speeds, the ring angle as
the inner films' feed rotation), the films (``films.batch.solve_four``: two films per
Numba thread; with a housing ``solve_four_loaded``, whose threads also sum their outer film's
housing load), their outputs (columns below), the generalized film load

    Q = E_allᵀ F + A_allᵀ M_inner + [0, Σ_c p_c ΔA_c D_k[c, :], 0]   (outer films, housing rows)

and the ring torques T_k = T_ring,inner + T_ring,outer. ``full_rhs`` adds the structure
(``FullModel.structural_accel``):

    ü = M⁻¹ (s Ω² (cos ϑ u_c + sin ϑ u_s) + f_grav − a_bᵀ W + Q − (D + Ω G) u̇ − K u)
        + Ω̇ (sin ϑ u_c − cos ϑ u_s) on the rotor rows (ramp),   Ω̇_R = T / J_R,

and returns dy = [u̇, ü, Ω̇_R]. Film order: bearing 0 inner, outer, bearing 1 inner, outer.
"""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np
from numba import njit, prange

from worker.engine.dense_lu import lu_solve
from worker.engine.films import loads as ld
from worker.engine.films.batch import (
    S_AX,
    S_AY,
    S_DAX,
    S_DAY,
    S_DEX,
    S_DEY,
    S_DT,
    S_EX,
    S_EY,
    S_OMIN,
    S_OMOUT,
    S_ROT,
    solve_four,
    solve_four_serial,
    solve_pair,
)
from worker.engine.films.cache_guard import guard
from worker.engine.films.fast import POWER

# LLVM may reassociate and contract floating-point sums here (so the dot products and the
# housing projection vectorise) but not assume finite values: the Newton loop tests for NaN
SUMS = {"nsz", "arcp", "contract", "reassoc"}

# outputs per film (row of FilmSet.out)
FX, FY, T_IN, T_OUT, PMAX, HMIN, POW, ITER, FC, MX, MY = range(11)
N_OUT = 11


@njit(nogil=True, cache=True, inline="always")
def _copy_out(raw: np.ndarray, o: np.ndarray) -> None:
    """One film's solver outputs into its FilmSet.out row."""
    o[FX] = raw[ld.FX]
    o[FY] = raw[ld.FY]
    o[T_IN] = raw[ld.TIN]
    o[T_OUT] = raw[ld.TOUT]
    o[PMAX] = raw[ld.PMAX]
    o[HMIN] = raw[ld.HMIN]
    o[POW] = raw[POWER]
    o[ITER] = raw[ld.ITERS]
    o[FC] = math.hypot(raw[ld.FCX], raw[ld.FCY])
    o[MX] = raw[ld.MX]
    o[MY] = raw[ld.MY]


@njit(nogil=True, cache=True, inline="always", fastmath=SUMS)
def _project(st: np.ndarray, proj: np.ndarray, coords: np.ndarray, q: np.ndarray,
             q0: int) -> None:
    """q[q0 + m] += Σ_k coords[k, m] Σ_c p_c proj[c, k] over the pressurised cells
    (c = i n_z + j): the housing load Dᵀ (p ΔA) with D = U W, proj = U ΔA, coords = W
    (``model.low_rank``); the cell sums go into a local vector (which the compiler can keep
    apart from proj)."""
    nx, nz = st.shape[0], st.shape[1] - 2
    r_n = proj.shape[1]
    acc = np.zeros(r_n)
    for i in range(nx):
        for j in range(nz):
            p = st[i, j + 1, 0]
            if p != 0.0:
                c = i * nz + j
                for k in range(r_n):
                    acc[k] += p * proj[c, k]
    for m in range(coords.shape[1]):
        s = 0.0
        for k in range(r_n):
            s += coords[k, m] * acc[k]
        q[q0 + m] += s


@njit(nogil=True, cache=True, fastmath=SUMS)
def housing_load(st: np.ndarray, proj: np.ndarray, coords: np.ndarray,
                 load: np.ndarray) -> None:
    """load[m] = ``_project``'s addition to q[q0 + m] (one outer film's housing load
    Dᵀ (p ΔA)): for the film threads of ``solve_four_loaded``, which add it where they solved
    the film (a separate function: inlined, its sums would take the caller's flags)."""
    load[:] = 0.0
    _project(st, proj, coords, load, 0)


@njit(parallel=True, nogil=True, cache=True)
def solve_four_loaded(a0: tuple, a1: tuple, a2: tuple, a3: tuple, states: np.ndarray,
                      proj0: np.ndarray, proj1: np.ndarray, coords0: np.ndarray,
                      coords1: np.ndarray, loads: np.ndarray) -> None:
    """``films.batch.solve_four`` (films 0, 3 on one thread, 1, 2 on the other) with each
    thread's outer film's housing load (``housing_load``) into loads[0] (film 1) and loads[1]
    (film 3) on the thread that solved it: its pressures are in that core's cache, and the
    two projections (~5 µs each) run side by side instead of after the join."""
    for k in prange(2):
        if k == 0:
            solve_pair(a0, a3, states, 0, 3)
            housing_load(a3[9][0], proj1, coords1, loads[1])
        else:
            solve_pair(a1, a2, states, 1, 2)
            housing_load(a1[9][0], proj0, coords0, loads[0])


@njit(nogil=True, cache=True, fastmath=SUMS)
def bore_deformation(basis_t: np.ndarray, coords: np.ndarray, q: np.ndarray,
                     out: np.ndarray) -> None:
    """out (n_θ, n_z, C order) ← the outer film's elastic bore deformation δ = U (W q) [m] from
    the housing coordinates q, with D = U W (``model.low_rank``: basis_t = Uᵀ (r × n_cells, C
    order, so that each mode is one unit-stride pass over the cells), coords W (r × n_h))."""
    r = coords.shape[0]
    flat = out.reshape(-1)
    flat[:] = 0.0
    for k in range(r):
        w = 0.0
        for h in range(q.shape[0]):
            w += coords[k, h] * q[h]
        for c in range(flat.shape[0]):
            flat[c] += basis_t[k, c] * w


@njit(nogil=True, cache=True, fastmath=SUMS)
def film_states(u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
                ring_angle: np.ndarray, dt: float, E_all: np.ndarray, A_all: np.ndarray,
                states: np.ndarray) -> None:
    """The four films' state rows (``films.batch`` layout; μ and the extra-gap flag preset)
    from the coupling maps: e, ė of film r from rows 2r, 2r + 1 of E_all, the inner films'
    tilt from A_all, surface speeds, the ring angle as the inner films' feed rotation."""
    for r in range(4):
        ex, ey, dex, dey = _pair_dot(E_all, r, u, v)
        states[r, S_EX] = ex
        states[r, S_EY] = ey
        states[r, S_DEX] = dex
        states[r, S_DEY] = dey
        states[r, S_DT] = dt
    for k in range(2):
        fi = 2 * k
        states[fi, S_AX], states[fi, S_AY], states[fi, S_DAX], states[fi, S_DAY] = _pair_dot(
            A_all, k, u, v)
        states[fi, S_OMIN] = omega
        states[fi, S_OMOUT] = om_r[k]
        states[fi, S_ROT] = ring_angle[k]
        states[fi + 1, S_OMIN] = om_r[k]
        states[fi + 1, S_OMOUT] = 0.0
        states[fi + 1, S_ROT] = 0.0


@njit(nogil=True, cache=True, inline="always", fastmath=SUMS)
def _pair_dot(M: np.ndarray, r: int, u: np.ndarray, v: np.ndarray
              ) -> tuple[float, float, float, float]:
    """(M[2r] u, M[2r + 1] u, M[2r] v, M[2r + 1] v)."""
    x = y = dx = dy = 0.0
    for i in range(u.shape[0]):
        x += M[2 * r, i] * u[i]
        y += M[2 * r + 1, i] * u[i]
        dx += M[2 * r, i] * v[i]
        dy += M[2 * r + 1, i] * v[i]
    return x, y, dx, dy


@njit(nogil=True, cache=True, fastmath=SUMS)
def film_loads(u: np.ndarray, v: np.ndarray, omega: float, om_r: np.ndarray,
               ring_angle: np.ndarray, dt: float, E_all: np.ndarray, A_all: np.ndarray,
               states: np.ndarray, a0: tuple, a1: tuple, a2: tuple, a3: tuple,
               proj0: np.ndarray, proj1: np.ndarray, coords0: np.ndarray, coords1: np.ndarray,
               q_housing: int, threaded: bool, solve_films: bool, out: np.ndarray,
               Q: np.ndarray, torque: np.ndarray) -> None:
    """Solve the four films at (u, u̇, Ω, Ω_R) (``threaded``: the bearings on two threads;
    not ``solve_films``: they are solved there already, by a Jacobian's base solves with
    ``keep_base``); fill out (4 × N_OUT), Q (n_d), torque (2).
    states: (4, N_STATE), see ``film_states``; a0…a3: the solvers' kernel arguments;
    proj0/1, coords0/1: the outer films' bore-deformation maps D = U W as the ΔA-weighted
    basis U ΔA (n_cells × r) and the coordinates W (r × n_h); the housing load Dᵀ (p ΔA) is
    added to Q from index q_housing (r = 0: no housing)."""
    n_d = u.shape[0]
    film_states(u, v, omega, om_r, ring_angle, dt, E_all, A_all, states)
    n_h = coords0.shape[1] if proj0.shape[1] > 0 else 0
    loads = np.empty((2, n_h))
    loaded = solve_films and threaded and n_h > 0
    if loaded:
        solve_four_loaded(a0, a1, a2, a3, states, proj0, proj1, coords0, coords1, loads)
    elif solve_films and threaded:
        solve_four(a0, a1, a2, a3, states)
    elif solve_films:
        solve_four_serial(a0, a1, a2, a3, states)
    _copy_out(a0[16], out[0])
    _copy_out(a1[16], out[1])
    _copy_out(a2[16], out[2])
    _copy_out(a3[16], out[3])
    for i in range(n_d):
        acc = 0.0
        for r in range(4):
            acc += E_all[2 * r, i] * out[r, FX] + E_all[2 * r + 1, i] * out[r, FY]
        for k in range(2):
            acc += A_all[2 * k, i] * out[2 * k, MX] + A_all[2 * k + 1, i] * out[2 * k, MY]
        Q[i] = acc
    if loaded:  # (film 1's, then film 3's: the order of the sums below)
        for m in range(n_h):
            Q[q_housing + m] += loads[0, m]
        for m in range(n_h):
            Q[q_housing + m] += loads[1, m]
    else:
        if proj0.shape[1] > 0:
            _project(a1[9][0], proj0, coords0, Q, q_housing)
        if proj1.shape[1] > 0:
            _project(a3[9][0], proj1, coords1, Q, q_housing)
    for k in range(2):
        torque[k] = out[2 * k, T_OUT] + out[2 * k + 1, T_IN]


@njit(nogil=True, cache=True, fastmath=SUMS)
def full_rhs(y: np.ndarray, omega: float, phi: float, unbalance_scale: float, alpha: float,
             base_acc: np.ndarray, ring_angle: np.ndarray, dt: float,
             E_all: np.ndarray, A_all: np.ndarray, states: np.ndarray,
             a0: tuple, a1: tuple, a2: tuple, a3: tuple,
             proj0: np.ndarray, proj1: np.ndarray, coords0: np.ndarray, coords1: np.ndarray,
             q_housing: int, threaded: bool, n_rotor: int,
             J_R: np.ndarray, K: np.ndarray, D: np.ndarray, G: np.ndarray, mass: np.ndarray,
             unb_cos: np.ndarray, unb_sin: np.ndarray, f_grav: np.ndarray,
             weight_xy: np.ndarray, out: np.ndarray, Q: np.ndarray, torque: np.ndarray,
             dy: np.ndarray, solve_films: bool) -> None:
    """dy = f(t, y) of the full model (module doc); base_acc = the mount's acceleration
    (x, y) [m/s²] (zeros: none); out, Q, torque, solve_films as in ``film_loads``
    (solve_films last: callers pass the rest as one tuple, ``newton_loop``)."""
    n_d = mass.shape[0]
    u = y[:n_d]
    v = y[n_d:2 * n_d]
    film_loads(u, v, omega, y[2 * n_d:2 * n_d + 2], ring_angle, dt, E_all, A_all, states,
               a0, a1, a2, a3, proj0, proj1, coords0, coords1, q_housing, threaded,
               solve_films, out, Q, torque)
    c, s = math.cos(phi), math.sin(phi)
    w2 = unbalance_scale * omega * omega
    for i in range(n_d):
        f = w2 * (c * unb_cos[i] + s * unb_sin[i]) + f_grav[i] + Q[i]
        f -= base_acc[0] * weight_xy[0, i] + base_acc[1] * weight_xy[1, i]
        for j in range(n_d):
            f -= (D[i, j] + omega * G[i, j]) * v[j] + K[i, j] * u[j]
        a = f / mass[i]
        if i < n_rotor and alpha != 0.0:
            a += alpha * (s * unb_cos[i] - c * unb_sin[i])
        dy[i] = v[i]
        dy[n_d + i] = a
    for k in range(2):
        dy[2 * n_d + k] = torque[k] / J_R[k]


@njit(nogil=True, cache=True, fastmath=SUMS)
def newton_update(y: np.ndarray, psi: np.ndarray, gamma_h: float, dy: np.ndarray,
                  lu: np.ndarray, piv: np.ndarray, coupling: np.ndarray, scale: np.ndarray,
                  E_all: np.ndarray, c_all: np.ndarray, delta: np.ndarray
                  ) -> tuple[float, float, int]:
    """One modified-Newton update of y − ψ − γh f(y) = 0 (f(y) = dy given) into ``delta``, by
    the reduced system of ``reduced_newton_matrix``: with r = (r_u, r_vw) and g = γh,
    S δ_vw = r_vw + g C r_u (``lu``, ``piv``: the LU of S; C = ``coupling``), then
    δ_u = r_u + g δ_v. Returns (‖δ‖ = max_i |δ_i| / scale_i, the largest film-eccentricity
    change max_r |(E_all δ_u)_r| / c_r, in clearances; the i of ‖δ‖) for the caller's
    convergence test, damping and trace."""
    n = y.shape[0]
    n_d = coupling.shape[1]
    for i in range(n):
        delta[i] = y[i] - psi[i] - gamma_h * dy[i]
    for i in range(coupling.shape[0]):
        acc = 0.0
        for j in range(n_d):
            acc += coupling[i, j] * delta[j]
        delta[n_d + i] += gamma_h * acc
    lu_solve(lu, piv, delta[n_d:])
    for i in range(n_d):
        delta[i] += gamma_h * delta[n_d + i]
    nrm = 0.0
    worst = 0
    for i in range(n):
        w = abs(delta[i]) / scale[i]
        if w > nrm or w != w:  # (a NaN stays: the caller reports a non-finite state)
            nrm = w
            worst = i
    de = 0.0
    for r in range(E_all.shape[0]):
        acc = 0.0
        for i in range(n_d):
            acc += E_all[r, i] * delta[i]
        de = max(de, abs(acc) / c_all[r])
    return nrm, de, worst


@njit(nogil=True, cache=True)
def bdf2_start(y_n: np.ndarray, y_1: np.ndarray, y_2: np.ndarray, n_hist: int,
               psi: np.ndarray, y0: np.ndarray) -> float:
    """A step's BDF2 history term ψ and predictor y0 from the last states (y_n most recent;
    ``n_hist`` of them given): ψ = (4 y_n − y_{n−1})/3 and γ = 2/3 with two or more (else
    ψ = y_n, γ = 1: backward Euler); y0 = 3 y_n − 3 y_{n−1} + y_{n−2} (quadratic), 2 y_n −
    y_{n−1} (linear) or y_n. Returns γ. (The same operations as the NumPy statement.)"""
    for i in range(y_n.shape[0]):
        a = y_n[i]
        if n_hist >= 2:
            b = y_1[i]
            psi[i] = (4.0 * a - b) / 3.0
            y0[i] = 3.0 * a - 3.0 * b + y_2[i] if n_hist >= 3 else 2.0 * a - b
        else:
            psi[i] = a
            y0[i] = a
    return 2.0 / 3.0 if n_hist >= 2 else 1.0


@njit(nogil=True, cache=True)
def scaled_max_difference(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> float:
    """max_i |a_i − b_i| / scale_i (the step's local error estimate, before its factor); NaN
    if any term is NaN, as ``np.max``."""
    m = 0.0
    for i in range(a.shape[0]):
        d = abs(a[i] - b[i]) / scale[i]
        if d != d:
            return d
        m = max(m, d)
    return m


@njit(nogil=True, cache=True)
def film_closure(E_all: np.ndarray, y: np.ndarray, out: np.ndarray, c_film: np.ndarray
                 ) -> tuple[float, int, float]:
    """The run-up's rupture checks after a step: (max_r |e_r| / c_r over the four films'
    centre eccentricities e = E_all u, the film r with the smallest h_min / c_r, that ratio);
    a NaN passes through as in ``np.max`` / ``np.min`` / ``np.argmin`` (the first NaN)."""
    emax = 0.0
    f_min = -1
    h_min = math.inf
    u = y[:E_all.shape[1]]
    for r in range(E_all.shape[0] // 2):
        ex, ey, _, _ = _pair_dot(E_all, r, u, u)
        er = math.hypot(ex, ey) / c_film[r]
        emax = er if (er != er or er > emax) else emax
        h = out[r, HMIN] / c_film[r]
        if h_min == h_min and (h != h or h < h_min):  # (a NaN found first stays)
            h_min = h
            f_min = r
    return emax, max(f_min, 0), h_min


def reduced_newton_matrix(J: np.ndarray, n_d: int, gamma_h: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """The Newton matrix I − gJ (g = γh) reduced to the velocity and ring-speed unknowns.

    The displacement rows of J are [0, I, 0] (u̇ = v), so δ_u = r_u + g δ_v eliminates δ_u:
    S = I − g J_{vw,vw} − g² [J_{vw,u}, 0] with the right-hand side r_vw + g J_{vw,u} r_u.
    Returns (S, C = J_{vw,u}); the LU of S (n_d + 2 unknowns) costs ~1/8 of the full one and
    its back-substitution with the coupling product ~1/2. ValueError if the displacement rows
    are not [0, I, 0]."""
    if (J[:n_d, :n_d].any() or J[:n_d, 2 * n_d:].any()
            or not np.array_equal(J[:n_d, n_d:2 * n_d], np.eye(n_d))):
        raise ValueError("reduced_newton_matrix: the displacement rows of J are not u' = v")
    m = J.shape[0] - n_d
    C = np.ascontiguousarray(J[n_d:, :n_d])
    S = np.eye(m) - gamma_h * J[n_d:, n_d:]
    S[:, :n_d] -= gamma_h * gamma_h * C
    return np.ascontiguousarray(S), C


def _deps() -> list[ModuleType]:
    from worker.engine import dense_lu
    from worker.engine.films import batch, fast, loads

    return [batch, fast, loads, dense_lu, *fast._deps()]


for _f in (film_states, film_loads, full_rhs, _copy_out, _project, housing_load,
           solve_four_loaded, _pair_dot, newton_update,
           bore_deformation, bdf2_start, scaled_max_difference, film_closure):
    guard(_f, _deps())
