"""The Jacobian J = ∂f/∂y of the full model from the films' forward differences, compiled.

y = [u, u̇, Ω_R] (``model.py``); with K_f, C_f the film derivatives −∂(F, M)/∂(e, ė) and the
ring torque's ∂T/∂(e, ė) of each film (``FilmSet.perturb``, forward differences in the
transient film), H_f = ∂(Dᵀ p ΔA)/∂(e, ė) the outer films' elastic housing load (D = U W:
H_f = Wᵀ (U ΔA)ᵀ ∂p/∂(e, ė), ``model.low_rank``):

    J = [[0, I, 0],
         [−M⁻¹ K_t, −M⁻¹ C_t, 0],
         [J_R⁻¹ Σ ∂T/∂e E, J_R⁻¹ Σ ∂T/∂ė E, J_R⁻¹ ∂T/∂Ω_R]]
    K_t = K − Σ_f (E_fᵀ ∂F/∂e E_f + A_fᵀ ∂M/∂e E_f + S_hᵀ H_f,e E_f),   C_t likewise with ∂/∂ė
          and D + Ω G in place of K,

S_h the housing rows (n_r … n_r + n_h), A_f the inner films' tilt maps, ∂T/∂Ω_R = the Petroff
slope. E_f's rows are sparse (journal rows over the rotor coordinates, bore centre over the
housing ones, the ring's two), so the updates run over their non-zero entries: ~65 µs per
Jacobian against ~195 µs for the NumPy statement it replaced (``tests/engine/
test_full_jacobian.py`` checks it against central differences of the right-hand side).
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
from numba import njit

from worker.engine.films import loads as ld
from worker.engine.films.cache_guard import guard


@njit(cache=True, inline="always")
def _derivative(outs: np.ndarray, steps: np.ndarray, col: int, c: int) -> float:
    """∂ out[col] / ∂ (e_x, e_y, ė_x, ė_y)[c] by the forward difference of outs (5 × NOUT)."""
    return (outs[1 + c, col] - outs[0, col]) / steps[c]


@njit(cache=True)
def _film_rows(G: np.ndarray, R: np.ndarray, r0: int) -> tuple[np.ndarray, np.ndarray]:
    """Σ_b G[a, b] R[r0 + b, :] (the e columns of G) and Σ_b G[a, 2 + b] R[r0 + b, :] (the ė
    columns), per row a of G: the film derivatives carried to the coordinates u."""
    n_l, n = G.shape[0], R.shape[1]
    gk = np.empty((n_l, n))
    gc = np.empty((n_l, n))
    for a in range(n_l):
        for j in range(n):
            gk[a, j] = G[a, 0] * R[r0, j] + G[a, 1] * R[r0 + 1, j]
            gc[a, j] = G[a, 2] * R[r0, j] + G[a, 3] * R[r0 + 1, j]
    return gk, gc


@njit(cache=True)
def _subtract_map(Kt: np.ndarray, Ct: np.ndarray, L: np.ndarray, l0: int, R: np.ndarray,
                  r0: int, G: np.ndarray) -> None:
    """Kt[i, j] −= Σ_a L[l0 + a, i] Σ_b G[a, b] R[r0 + b, j] (a, b ∈ {0, 1}; b the e columns
    of G), Ct likewise with the ė columns G[a, 2 + b]: Lᵀ G R over L's non-zero entries."""
    gk, gc = _film_rows(G, R, r0)
    n = Kt.shape[1]
    for i in range(L.shape[1]):
        for a in range(2):
            w = L[l0 + a, i]
            if w != 0.0:
                for j in range(n):
                    Kt[i, j] -= w * gk[a, j]
                    Ct[i, j] -= w * gc[a, j]


@njit(cache=True)
def _subtract_rows(Kt: np.ndarray, Ct: np.ndarray, row0: int, R: np.ndarray, r0: int,
                   G: np.ndarray) -> None:
    """Kt[row0 + a, j] −= Σ_b G[a, b] R[r0 + b, j], Ct likewise (rows a of G: the housing
    coordinates' loads)."""
    gk, gc = _film_rows(G, R, r0)
    for a in range(G.shape[0]):
        for j in range(Kt.shape[1]):
            Kt[row0 + a, j] -= gk[a, j]
            Ct[row0 + a, j] -= gc[a, j]


@njit(cache=True)
def _housing_load_derivative(fields: np.ndarray, steps: np.ndarray, proj: np.ndarray,
                             coords: np.ndarray) -> np.ndarray:
    """H (n_h × 4) = Wᵀ (U ΔA)ᵀ ∂p/∂(e, ė), ∂p by the forward differences of the pressure
    fields (5 × n_cells; row 0 the base solve)."""
    n_c, r_n = proj.shape
    z = np.zeros((4, r_n))
    inv = 1.0 / steps
    for cell in range(n_c):
        p0 = fields[0, cell]
        for c in range(4):
            dp = (fields[1 + c, cell] - p0) * inv[c]
            for r in range(r_n):
                z[c, r] += dp * proj[cell, r]
    n_h = coords.shape[1]
    H = np.zeros((n_h, 4))
    for m in range(n_h):
        for c in range(4):
            s = 0.0
            for r in range(r_n):
                s += coords[r, m] * z[c, r]
            H[m, c] = s
    return H


@njit(cache=True)
def full_jacobian(outs: np.ndarray, steps: np.ndarray, fields1: np.ndarray,
                  fields3: np.ndarray, E_all: np.ndarray, A_all: np.ndarray,
                  proj0: np.ndarray, proj1: np.ndarray, coords0: np.ndarray,
                  coords1: np.ndarray, K: np.ndarray, D: np.ndarray, G: np.ndarray,
                  mass: np.ndarray, J_R: np.ndarray, slope: np.ndarray, omega: float,
                  n_r: int, J: np.ndarray) -> None:
    """Fill J (n × n, n = 2 n_d + 2; module doc). outs (4, 5, NOUT), steps (4, 4): each film's
    base and perturbed outputs and steps; fields1/3 (5, n_cells): the outer films' pressure
    fields of the same solves; E_all (8 × n_d) the film maps in film order (bearing 0 inner,
    outer, bearing 1 inner, outer), A_all (4 × n_d) the inner films' tilt maps; proj/coords:
    the outer films' U ΔA and W (no housing: 0 columns); slope (2): ∂T/∂Ω_R per bearing."""
    n_d = mass.shape[0]
    Kt = K.copy()
    Ct = D + omega * G
    F = np.empty((3, 4))
    J[:, :] = 0.0
    for f in range(4):
        k = f // 2
        inner = f % 2 == 0
        o = outs[f]
        s = steps[f]
        t_col = ld.TOUT if inner else ld.TIN
        for c in range(4):
            F[0, c] = _derivative(o, s, ld.FX, c)
            F[1, c] = _derivative(o, s, ld.FY, c)
            F[2, c] = _derivative(o, s, t_col, c)
        _subtract_map(Kt, Ct, E_all, 2 * f, E_all, 2 * f, F)
        if inner:  # tilt moments of the inner film on the journal's slopes
            Mo = np.empty((2, 4))
            for c in range(4):
                Mo[0, c] = _derivative(o, s, ld.MX, c)
                Mo[1, c] = _derivative(o, s, ld.MY, c)
            _subtract_map(Kt, Ct, A_all, 2 * k, E_all, 2 * f, Mo)
        else:  # elastic housing load of the outer film: the housing rows
            proj = proj0 if k == 0 else proj1
            if proj.shape[1] > 0:
                H = _housing_load_derivative(fields1 if k == 0 else fields3, s, proj,
                                             coords0 if k == 0 else coords1)
                _subtract_rows(Kt, Ct, n_r, E_all, 2 * f, H)
        ring = 2 * n_d + k
        for j in range(n_d):
            J[ring, j] += (F[2, 0] * E_all[2 * f, j] + F[2, 1] * E_all[2 * f + 1, j]) / J_R[k]
            J[ring, n_d + j] += ((F[2, 2] * E_all[2 * f, j] + F[2, 3] * E_all[2 * f + 1, j])
                                 / J_R[k])
    for k in range(2):
        J[2 * n_d + k, 2 * n_d + k] = slope[k] / J_R[k]
    for i in range(n_d):
        J[i, n_d + i] = 1.0
        for j in range(n_d):
            J[n_d + i, j] = -Kt[i, j] / mass[i]
            J[n_d + i, n_d + j] = -Ct[i, j] / mass[i]


def _deps() -> list[ModuleType]:
    from worker.engine.films import loads

    return [loads]


for _f in (full_jacobian, _film_rows, _subtract_map, _subtract_rows,
           _housing_load_derivative, _derivative):
    guard(_f, _deps())
