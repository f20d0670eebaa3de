"""Short-bearing (Ocvirk) film with half-Sommerfeld cavitation and squeeze terms (Numba kernel).

Film between an inner surface (centre r_in, spin Ω_in) and an outer surface (centre r_out,
spin Ω_out); e = r_in − r_out, θ from +x in the direction of rotation:

    h(θ) = c − e_x cos θ − e_y sin θ
    p(θ, z) = −6 μ G(θ) / h³ · (L²/4 − z²),   G = ω̄ ∂h/∂θ + ∂h/∂t,   ω̄ = (Ω_in + Ω_out)/2
    G = A sin θ + B cos θ,  A = ω̄ e_x − ė_y,  B = −ω̄ e_y − ė_x

(Reynolds equation without the circumferential pressure-flow term, integrated twice in z with
p = 0 at z = ±L/2.) Half-Sommerfeld: p⁺ = max(p, 0); the region G < 0 is exactly a half circle,
so the force integrals are smooth there and use Gauss–Legendre:

    F_in = −R ∫∫ p⁺ (cos θ, sin θ) dz dθ = μ R L³ ∫_{G<0} G/h³ (cos θ, sin θ) dθ

Torques (R film radius, full-film Couette over 360°, Raimondi–Boyd convention):
    T_c = μ (Ω_in − Ω_out) R³ L ∫₀^{2π} dθ/h = 2π μ (Ω_in − Ω_out) R³ L / (c √(1 − ε²))
    T_p = R ∫∫ p ∂h/∂θ dθ dz,  ∂h/∂θ = e_x sin θ − e_y cos θ
    T_on_inner = −T_c + T_p/2,   T_on_outer = +T_c + T_p/2,   T_in + T_out = T_p = −(e × F_in)
Sources: Ocvirk short-bearing theory; closed forms in shared/reference/analytic.md.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: eccentricity ratio at which the film is declared ruptured (contact); forces become singular.
EPS_CONTACT = 0.999


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [−1, 1] (contiguous float64 arrays)."""
    x, w = np.polynomial.legendre.leggauss(n)
    return np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(w, dtype=np.float64)


def half_circle_rule(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes x, weights w on [−1, 1] and cos/sin of the node offsets
    φ_k = π/2 (1 + x_k) on a half circle (θ_k = θ₀ + φ_k: cos θ_k by angle addition)."""
    x, w = gauss_legendre(n)
    phi = 0.5 * np.pi * (1.0 + x)
    return x, w, np.ascontiguousarray(np.cos(phi)), np.ascontiguousarray(np.sin(phi))


@njit(cache=True)
def _g_over_h3(th: float, A: float, B: float, ex: float, ey: float, c: float) -> float:
    ct = math.cos(th)
    st = math.sin(th)
    h = c - ex * ct - ey * st
    return (A * st + B * ct) / (h * h * h)


@njit(cache=True)
def _golden_min(lo: float, hi: float, A: float, B: float, ex: float, ey: float,
                c: float) -> float:
    """Minimum of G/h³ on [lo, hi] by golden-section search (40 iterations)."""
    r = 0.6180339887498949
    a, b = lo, hi
    x1 = b - r * (b - a)
    x2 = a + r * (b - a)
    f1 = _g_over_h3(x1, A, B, ex, ey, c)
    f2 = _g_over_h3(x2, A, B, ex, ey, c)
    for _ in range(40):
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - r * (b - a)
            f1 = _g_over_h3(x1, A, B, ex, ey, c)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + r * (b - a)
            f2 = _g_over_h3(x2, A, B, ex, ey, c)
    return min(f1, f2)


@njit(cache=True)
def short_bearing_film(
    ex: float, ey: float, dex: float, dey: float, om_in: float, om_out: float,
    R: float, L: float, c: float, mu: float, xg: np.ndarray, wg: np.ndarray,
    cg: np.ndarray, sg: np.ndarray, refine_peak: bool = False,
) -> tuple[float, float, float, float, float, float]:
    """Film forces and torques of one short-bearing film.

    Args (SI): relative position e = r_in − r_out (m) and velocity ė (m/s); spins Ω_in, Ω_out
    (rad/s); film radius R, length L, radial clearance c (m); viscosity μ (Pa s); the
    :func:`half_circle_rule` arrays (x, w, cos φ, sin φ).

    Returns ``(Fx, Fy, T_in, T_out, p_max, eps)``: force on the inner surface (N), torques on the
    inner and outer surfaces about their own centres (N m, positive in the rotation direction),
    peak film pressure at mid-plane (Pa; the largest quadrature node, or with ``refine_peak``
    golden-section refined between its neighbours) and eccentricity ratio ε.
    ε ≥ ``EPS_CONTACT`` means rupture/contact: the caller must check ``eps``; the forces are then
    evaluated at ε clipped to ``EPS_CONTACT`` so that they stay finite.
    """
    e = math.sqrt(ex * ex + ey * ey)
    eps = e / c
    exc, eyc = ex, ey
    if eps >= EPS_CONTACT:
        s = EPS_CONTACT / eps
        exc, eyc = ex * s, ey * s
    eps_c = min(eps, EPS_CONTACT)
    wbar = 0.5 * (om_in + om_out)
    A = wbar * exc - dey
    B = -wbar * eyc - dex
    M = math.sqrt(A * A + B * B)
    Ic = 0.0
    Is = 0.0
    It = 0.0
    gmin = 0.0
    kmin = -1
    th0 = 0.0
    if M > 0.0:
        # A sin θ + B cos θ = M sin(θ + ψ) < 0  for  θ + ψ ∈ (π, 2π)
        psi = math.atan2(B, A)
        th0 = math.pi - psi
        half = 0.5 * math.pi
        c0 = math.cos(th0)
        s0 = math.sin(th0)
        for k in range(xg.size):
            ct = c0 * cg[k] - s0 * sg[k]
            st = s0 * cg[k] + c0 * sg[k]
            h = c - exc * ct - eyc * st
            g = (A * st + B * ct) / (h * h * h)
            wk = half * wg[k]
            Ic += wk * g * ct
            Is += wk * g * st
            It += wk * g * (exc * st - eyc * ct)
            if g < gmin:
                gmin = g
                kmin = k
        if refine_peak and kmin >= 0:
            lo = th0 + half * (1.0 + (xg[kmin - 1] if kmin > 0 else -1.0))
            hi = th0 + half * (1.0 + (xg[kmin + 1] if kmin < xg.size - 1 else 1.0))
            gmin = min(gmin, _golden_min(lo, hi, A, B, exc, eyc, c))
    k3 = mu * R * L * L * L
    Fx = k3 * Ic
    Fy = k3 * Is
    Tp = -k3 * It
    Tc = (2.0 * math.pi * mu * (om_in - om_out) * R * R * R * L
          / (c * math.sqrt(1.0 - eps_c * eps_c)))
    p_max = -1.5 * mu * L * L * gmin
    return Fx, Fy, -Tc + 0.5 * Tp, Tc + 0.5 * Tp, p_max, eps
